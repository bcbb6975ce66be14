"""Where the comma2k19 segment's clocks disagree: the u-blox fixes, the wheel speeds, the IMU
and the reference `global_pose`, compared with each other outside the filter (NumPy only).

Usage: python3 scripts/comma2k19-timing.py [SEGMENT_DIR]
(default: ../shared/data/nav/comma2k19-segment/b0c9d2329ad1606b_2018-08-02--08-34-47/40)

A fix's time is its `utc_timestamp` (ms, UTC; GPS = UTC + 18 s), mapped to boot time through
`global_pose/frame_gps_times` against `frame_times` (an exact line). Each line printed is the
shift s that best matches a(t) with b(t + s): by RMS for speeds and positions, by correlation
for the IMU's forward specific force against d/dt of a speed (both high-passed over 5 s, so
the road's grade drops out).
"""
import sys
import numpy as np

D = sys.argv[1] if len(sys.argv) > 1 else \
    '../shared/data/nav/comma2k19-segment/b0c9d2329ad1606b_2018-08-02--08-34-47/40'
L = lambda p: np.load(open(f'{D}/{p}', 'rb'))
ft = L('global_pose/frame_times'); fg = L('global_pose/frame_gps_times')
fp = L('global_pose/frame_positions'); fv = L('global_pose/frame_velocities')
ws_t = L('processed_log/CAN/wheel_speed/t'); wheel = L('processed_log/CAN/wheel_speed/value').mean(axis=1)
g = L('processed_log/GNSS/live_gnss_ublox/value')
it = L('processed_log/IMU/accelerometer/t'); ia = L('processed_log/IMU/accelerometer/value')[:, 0]
boot_of_tow = np.polyfit(fg[:, 1], ft, 1)
gps = g[:, 3] / 1000.0 - 315964800 + 18  # Unix ms -> GPS s (18 leap seconds in 2018)
gb = np.polyval(boot_of_tow, gps - np.floor(gps / 604800) * 604800)
pose_speed = np.linalg.norm(fv, axis=1)


def rms_shift(ta, a, tb, b):
    best = (0.0, np.inf)
    for s in np.arange(-0.4, 0.4001, 0.005):
        m = (ta + s > tb[0]) & (ta + s < tb[-1])
        r = np.sqrt(np.mean((a[m] - np.interp(ta[m] + s, tb, b)) ** 2))
        best = min(best, (s, r), key=lambda x: x[1])
    return best


print('speed, by RMS (s: b read s later):')
for name, (ta, a, tb, b) in {
    'fix speed vs wheel speed': (gb, g[:, 2], ws_t, wheel),
    'fix speed vs global_pose speed': (gb, g[:, 2], ft, pose_speed),
    'global_pose speed vs wheel speed': (ft, pose_speed, ws_t, wheel),
}.items():
    s, r = rms_shift(ta, a, tb, b)
    print(f'  {name}: {s:+.3f} s (RMS {r:.3f} m/s)')

grid = np.arange(max(it[0], ws_t[0], gb[0], ft[0]) + 1, min(it[-1], ws_t[-1], gb[-1], ft[-1]) - 1, 0.01)
box = lambda x, n: np.convolve(x, np.ones(n) / n, 'same')
hp = lambda x: x - box(x, 500)
acc = hp(box(np.interp(grid, it, ia), 25))
print('IMU forward specific force vs d/dt speed, by correlation:')
for name, (t, v) in {'wheel': (ws_t, wheel), 'fix': (gb, g[:, 2]), 'global_pose': (ft, pose_speed)}.items():
    d = hp(box(np.gradient(np.interp(grid, t, v), grid), 25))
    k, c = max(((k, np.corrcoef(acc[100:-100], np.roll(d, -k)[100:-100])[0, 1]) for k in range(-40, 41)),
               key=lambda x: x[1])
    print(f'  {name}: {k * 0.01:+.2f} s (correlation {c:.2f})')


def ecef(lat, lon, h):
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f); la, lo = np.radians(lat), np.radians(lon)
    n = a / np.sqrt(1 - e2 * np.sin(la) ** 2)
    return np.stack([(n + h) * np.cos(la) * np.cos(lo), (n + h) * np.cos(la) * np.sin(lo),
                     (n * (1 - e2) + h) * np.sin(la)], 1)


X = ecef(g[:, 0], g[:, 1], g[:, 4])
la, lo = np.radians(g[0, 0]), np.radians(g[0, 1])
ne = np.array([[-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)], [-np.sin(lo), np.cos(lo), 0]])
print('fix positions vs global_pose read s later, horizontal:')
for s in (0.0, 0.03, 0.06, 0.09, 0.12, 0.15):
    m = (gb + s > ft[0]) & (gb + s < ft[-1])
    p = np.stack([np.interp(gb[m] + s, ft, fp[:, k]) for k in range(3)], 1)
    h = np.linalg.norm((X[m] - p) @ ne.T, axis=1)
    print(f'  {s:.2f} s: RMS {np.sqrt(np.mean(h ** 2)):.2f} m, max {h.max():.2f} m')
