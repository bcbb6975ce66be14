#!/usr/bin/env bash
# Records the emulator at full rate (LMS400 500 Hz, LMS111 50 Hz, IMU 400 Hz, GPS 10 Hz,
# odometer 100 Hz) for DURATION seconds (default 60) and reports the recorder's CPU share of
# one core, its peak resident memory, and lost telegrams per channel.
#   usage: scripts/measure-record.sh [DURATION_S] [SCENE]
# Needs a release build (cargo build --release -p roadscan). Budget (DESIGN.md): zero lost,
# < 15 % of one core, < 100 MB resident.
#
# Measured 2026-12-12 on the shared 2-core machine (other builds running), 60 s, scene
# concrete-car-park, release build, run in `unshare -n` (own loopback, since another emulator
# held ports 2111/2112):
#   67 458 messages; LMS400 29 997 (499.99 Hz), LMS111 3 000 (50.00 Hz), IMU 24 002
#   (400.01 Hz), GPS 3 612 sentences (10 Hz epochs), odometer 6 603; lost telegrams 0;
#   recorder CPU 4.9 % of one core (user 1.45 s + sys 1.47 s); peak RSS 11.1 MB.
set -euo pipefail
cd "$(dirname "$0")/.."
RS=$PWD/target/release/roadscan
[ -x "$RS" ] || { echo "build first: cargo build --release -p roadscan"; exit 1; }
DUR=${1:-60}
SCENE=${2:-$(ls samples/scenes/*.toml | head -1)}
TMP=$(mktemp -d)
trap 'kill $SIM 2>/dev/null || true; rm -rf "$TMP"' EXIT
"$RS" sim --scene "$SCENE" --settings scripts/full-rate-sim.toml --state "$TMP/sim.json" >"$TMP/sim.log" 2>&1 &
SIM=$!
sleep 3
/usr/bin/time -f '%U %S %e %M' -o "$TMP/time" \
  "$RS" record --config samples/survey.toml --sim-state "$TMP/sim.json" \
  --socket "$TMP/ctl/control.sock" --out "$TMP/run.mcap" --duration "$DUR" >"$TMP/rec.log" 2>&1
read -r user sys wall rss_kb <"$TMP/time"
"$RS" info "$TMP/run.mcap" --json >"$TMP/info.json"
python3 - "$TMP/info.json" "$user" "$sys" "$wall" "$rss_kb" <<'PY'
import json, sys
info = json.load(open(sys.argv[1]))
user, sys_, wall, rss = (float(x) for x in sys.argv[2:6])
cpu = 100.0 * (user + sys_) / wall
print(f"recorded {info['duration_s']:.1f} s, {info['messages']} messages, complete={info['complete']}")
print(f"{'channel':<20} {'messages':>9} {'rate Hz':>9} {'lost':>6} {'gaps':>5}")
for c in info['channels']:
    rate = c['rate_hz'] if c['rate_hz'] is not None else float('nan')
    print(f"{c['name']:<20} {c['messages']:>9} {rate:>9.2f} {str(c['lost']):>6} {c['gaps']:>5}")
lost = sum(c['lost'] or 0 for c in info['channels'])
print(f"lost telegrams: {lost}")
print(f"recorder CPU: {cpu:.1f} % of one core (user {user:.2f} s + sys {sys_:.2f} s over {wall:.1f} s)")
print(f"recorder peak resident memory: {rss/1024:.1f} MB")
PY
