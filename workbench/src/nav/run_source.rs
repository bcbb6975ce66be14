//! The filter's input from a run: the IMU (Xsens MTData2 rate of turn and specific force), the
//! GNSS (NMEA GGA with RMC speed and course and GST σ), the odometer (counter lines or UBX
//! ticks, turned into speed), all on UTC through the run's clock alignment (`/timesync`:
//! each sensor clock's fit to the host clock, and the GNSS's UTC fit to it), the IMU rotated
//! into the vehicle frame and the antenna's lever arm from the run's calibration record.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use roadscan::calibration::Calibration;
use roadscan::run::schema::{SensorKind, META_CALIBRATION, TIMESYNC_TOPIC};
use roadscan::run::stamp;
use roadscan::run::{read_run, ChannelInfo, RunItem};
use roadscan::sensors::gps::nmea::{self, SentenceData, UtcDate};
use roadscan::sensors::imu::mtdata2::SAMPLE_TIME_FINE_HZ;
use roadscan::sensors::imu::sample as imu_sample;
use roadscan::sensors::odo::reading::{self as odometer_reading, OdometerSource};
use roadscan::timesync::{ClockEstimate, Unwrapper};
use thiserror::Error;

use super::earth::Geodetic;
use super::gnss::{self, GnssFix};
use super::{ImuSample, NavInput, OdometerSpeed};

/// Knots to m/s (1852 m / 3600 s, exact).
const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;
/// Half-width of the odometer's speed difference, s (50 ticks/m over 0.5 s: ≈ 0.02 m/s of
/// quantisation).
const ODOMETER_HALF_WINDOW_S: f64 = 0.25;
/// Odometer speed samples per second.
const ODOMETER_RATE_HZ: f64 = 10.0;
/// SampleTimeFine wraps at 2³² ticks.
const SAMPLE_TIME_FINE_MODULUS: u64 = 1 << 32;

#[derive(Debug, Error)]
pub enum RunSourceError {
    #[error(transparent)]
    Reader(#[from] roadscan::run::ReaderError),
    #[error("{path}: no {what} in the run ({found})")]
    Missing {
        path: PathBuf,
        what: &'static str,
        found: String,
    },
    #[error("{path}: calibration record: {source}")]
    Calibration {
        path: PathBuf,
        #[source]
        source: roadscan::calibration::CalibrationError,
    },
}

/// What the run gave besides the samples.
#[derive(Debug, Clone, Default)]
pub struct RunNotes {
    /// UTC of the first GNSS fix, s since 1970: the zero of `--outage` windows for runs.
    pub first_fix_utc_s: Option<f64>,
    /// Sensors whose times fell back to the host receive time (no clock fit in the run).
    pub host_timed: Vec<String>,
    /// The calibration had no IMU or GNSS record (identity rotation, zero lever arm assumed).
    pub calibration_defaults: Vec<&'static str>,
    pub decode_failures: u64,
    /// The GNSS receiver's UTC against the host clock (`None`: the run has no fit, and host
    /// time stands for UTC): what puts other channels' log times on the trajectory's scale.
    pub utc_clock: Option<ClockFits>,
}

impl RunNotes {
    /// UTC (s since 1970) of a host log time, on the trajectory's time axis: by the GNSS
    /// clock fit, or the host time itself where the run has none (as the navigation does).
    pub fn utc_of_host(&self, host_ns: u64) -> f64 {
        let h = host_ns as f64;
        self.utc_clock
            .as_ref()
            .and_then(|c| c.sensor_of(h))
            .unwrap_or(h)
            * 1e-9
    }
}

/// One sensor clock's fits over the run, in host time order.
#[derive(Debug, Clone, Default)]
pub struct ClockFits(Vec<(u64, ClockEstimate)>);

impl ClockFits {
    /// The fit nearest before `host_ns` (the first one before any).
    fn at(&self, host_ns: u64) -> Option<&ClockEstimate> {
        let i = self.0.partition_point(|(h, _)| *h <= host_ns);
        self.0.get(i.saturating_sub(1)).map(|(_, e)| e)
    }

    /// Host ns of sensor ns `s`, by the fit in force at `host_ns`.
    fn host_of(&self, s_ns: f64, host_ns: u64) -> Option<f64> {
        let e = self.at(host_ns)?;
        let (off, r) = (e.offset_ns?, e.ref_sensor_ns? as f64);
        Some(s_ns + off + e.drift_ppm.unwrap_or(0.0) * 1e-6 * (s_ns - r))
    }

    /// Sensor ns (for the GNSS clock: UTC ns since 1970) of host ns `h`, by the fit in force
    /// then.
    pub fn sensor_of(&self, h_ns: f64) -> Option<f64> {
        let e = self.at(h_ns.max(0.0) as u64)?;
        let (off, r) = (e.offset_ns?, e.ref_sensor_ns? as f64);
        let d = e.drift_ppm.unwrap_or(0.0) * 1e-6;
        // h = s + off + d (s − r)  ⇒  s = (h − off + d r) / (1 + d)
        Some((h_ns - off + d * r) / (1.0 + d))
    }
}

fn sensor_of(channel: &ChannelInfo) -> Option<SensorKind> {
    if channel
        .topic
        .ends_with(roadscan::run::schema::UNFRAMED_SUFFIX)
    {
        return None;
    }
    channel
        .metadata
        .get("kind")
        .and_then(|k| SensorKind::from_name(k))
        .or_else(|| {
            let t = channel.topic.to_ascii_lowercase();
            [SensorKind::Gps, SensorKind::Imu, SensorKind::Odometer]
                .into_iter()
                .find(|k| t.contains(k.name()))
        })
}

/// The clock name of a channel: its sensor name (topic without the slash).
fn clock_name(channel: &ChannelInfo) -> String {
    channel.topic.trim_start_matches('/').to_owned()
}

/// One IMU message: host receive time, the IMU's clock (ns, unwrapped), rate of turn and
/// specific force in the IMU frame.
#[derive(Debug, Clone, Copy)]
struct RawImu {
    host_ns: u64,
    sensor_ns: Option<u64>,
    gyro: [f64; 3],
    accel: [f64; 3],
}

/// One GGA fix: its UTC (ns), position (ellipsoidal height) and HDOP.
#[derive(Debug, Clone, Copy)]
struct RawFix {
    utc_ns: u64,
    lat_deg: f64,
    lon_deg: f64,
    height_m: f64,
    hdop: Option<f64>,
}

#[derive(Debug, Default)]
struct Raw {
    imu: Vec<RawImu>,
    imu_clock: String,
    /// GGA fixes; RMC velocities and GST σ by the UTC they name.
    gga: Vec<RawFix>,
    rmc: BTreeMap<u64, [f64; 2]>,
    gst: BTreeMap<u64, [f64; 3]>,
    /// (host ns, sensor ms, source, count).
    odo: Vec<(u64, u64, OdometerSource, u32)>,
    odo_clock: String,
    gps_clock: String,
    clocks: BTreeMap<String, ClockFits>,
    calibration: Option<BTreeMap<String, String>>,
    failures: u64,
}

fn read_raw(path: &Path) -> Result<Raw, RunSourceError> {
    let mut raw = Raw::default();
    let mut date: Option<UtcDate> = None;
    let mut imu_clock = Unwrapper::default();
    read_run(path, |item| match item {
        RunItem::Metadata { name, metadata } if name == META_CALIBRATION => {
            raw.calibration.get_or_insert_with(|| metadata.clone());
        }
        RunItem::Message {
            channel,
            log_time_ns,
            data,
            ..
        } => {
            if channel.topic == TIMESYNC_TOPIC {
                if let Ok(e) = serde_json::from_slice::<ClockEstimate>(data) {
                    if e.offset_ns.is_some() && e.ref_sensor_ns.is_some() {
                        raw.clocks
                            .entry(e.clock.clone())
                            .or_default()
                            .0
                            .push((log_time_ns, e));
                    }
                }
                return;
            }
            match sensor_of(channel) {
                Some(SensorKind::Imu) => match imu_sample::decode(data) {
                    Some(s) => {
                        if let (Some(w), Some(a)) = (s.rate_of_turn_rad_s, s.acc_mps2) {
                            let st = s.sample_time_fine.map(|t| {
                                imu_clock.unwrap(u64::from(t), SAMPLE_TIME_FINE_MODULUS)
                                    * 1_000_000_000
                                    / u64::from(SAMPLE_TIME_FINE_HZ)
                            });
                            raw.imu.push(RawImu {
                                host_ns: log_time_ns,
                                sensor_ns: st,
                                gyro: w,
                                accel: a,
                            });
                            raw.imu_clock = clock_name(channel);
                        }
                    }
                    None => raw.failures += 1,
                },
                Some(SensorKind::Gps) => {
                    let utc = stamp::nmea_line(data, &mut date).utc_ns;
                    let Some(sentence) = nmea::parse_line(data) else {
                        raw.failures += 1;
                        return;
                    };
                    raw.gps_clock = clock_name(channel);
                    match (&sentence.data, utc) {
                        (SentenceData::Gga(g), Some(u)) => {
                            if let (Some(lat), Some(lon), Some(alt), Some(q)) =
                                (g.lat_deg, g.lon_deg, g.alt_m, g.fix_quality)
                            {
                                if q > 0 {
                                    let h = alt + g.geoid_sep_m.unwrap_or(0.0);
                                    raw.gga.push(RawFix {
                                        utc_ns: u,
                                        lat_deg: lat,
                                        lon_deg: lon,
                                        height_m: h,
                                        hdop: g.hdop,
                                    });
                                }
                            }
                        }
                        (SentenceData::Rmc(r), Some(u)) => {
                            if let (Some('A'), Some(kn), Some(c)) =
                                (r.status, r.speed_kn, r.course_deg)
                            {
                                let v = kn * MPS_PER_KNOT;
                                let c = c.to_radians();
                                raw.rmc.insert(u, [v * c.cos(), v * c.sin()]);
                            }
                        }
                        (SentenceData::Gst(g), _) => {
                            // GST names the time of its fix; the date is the last one seen.
                            let u = g.utc_time.zip(date).and_then(|(t, d)| stamp::utc_ns(d, t));
                            if let (Some(u), Some(a), Some(b), Some(c)) =
                                (u, g.sigma_lat_m, g.sigma_lon_m, g.sigma_alt_m)
                            {
                                raw.gst.insert(u, [a, b, c]);
                            }
                        }
                        _ => {}
                    }
                }
                Some(SensorKind::Odometer) => {
                    if let Some(r) = odometer_reading::decode(data) {
                        raw.odo
                            .push((log_time_ns, r.sensor_time_ms, r.source, r.count));
                        raw.odo_clock = clock_name(channel);
                    }
                }
                _ => {}
            }
        }
        _ => {}
    })?;
    Ok(raw)
}

/// Cumulative distance (m) at `t`, linear between readings; `None` outside the readings or
/// across a gap of more than 1 s.
pub fn distance_at(d: &[(f64, f64)], t: f64) -> Option<f64> {
    let i = d.partition_point(|x| x.0 < t);
    let (a, b) = (d.get(i.checked_sub(1)?)?, d.get(i)?);
    if b.0 - a.0 > 1.0 {
        return None;
    }
    let f = if b.0 > a.0 {
        (t - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + f * (b.1 - a.1))
}

/// Reads `path` into the filter's input (times: UTC seconds since 1970).
pub fn read(path: &Path) -> Result<(NavInput, RunNotes), RunSourceError> {
    let raw = read_raw(path)?;
    let mut notes = RunNotes {
        decode_failures: raw.failures,
        ..RunNotes::default()
    };
    let found = format!(
        "{} IMU samples with rate of turn and acceleration, {} GNSS fixes, {} odometer readings",
        raw.imu.len(),
        raw.gga.len(),
        raw.odo.len()
    );
    if raw.imu.len() < 10 {
        return Err(RunSourceError::Missing {
            path: path.into(),
            what: "IMU samples",
            found,
        });
    }
    if raw.gga.is_empty() {
        return Err(RunSourceError::Missing {
            path: path.into(),
            what: "GNSS fixes (GGA)",
            found,
        });
    }
    let calibration =
        match &raw.calibration {
            Some(m) => Some(Calibration::from_metadata(m).map_err(|source| {
                RunSourceError::Calibration {
                    path: path.into(),
                    source,
                }
            })?),
            None => None,
        };
    let gps = raw.clocks.get(&raw.gps_clock);
    // Host → UTC by the GNSS clock fit (its sensor time is UTC); host time itself without one.
    let utc_of_host = |h: f64| gps.and_then(|c| c.sensor_of(h)).unwrap_or(h);
    if gps.is_none() {
        notes.host_timed.push(raw.gps_clock.clone());
    }
    notes.utc_clock = gps.cloned();
    let to_s = |ns: f64| ns * 1e-9;
    // IMU rotation and lever arm.
    let (imu_rot, imu_at) = match calibration.as_ref().and_then(|c| c.imu.as_ref()) {
        Some(i) => (
            Rotation3::from_euler_angles(
                i.mount.roll_deg.to_radians(),
                i.mount.pitch_deg.to_radians(),
                i.mount.yaw_deg.to_radians(),
            ),
            Vector3::new(i.mount.x_m, i.mount.y_m, i.mount.z_m),
        ),
        None => {
            notes.calibration_defaults.push("imu");
            (Rotation3::identity(), Vector3::zeros())
        }
    };
    let antenna = match calibration.as_ref().and_then(|c| c.gnss.as_ref()) {
        Some(g) => Vector3::new(g.antenna_x_m, g.antenna_y_m, g.antenna_z_m),
        None => {
            notes.calibration_defaults.push("gnss");
            imu_at
        }
    };
    let imu_fits = raw.clocks.get(&raw.imu_clock);
    if imu_fits.is_none() {
        notes.host_timed.push(raw.imu_clock.clone());
    }
    let mut imu: Vec<ImuSample> = raw
        .imu
        .iter()
        .map(|m| {
            let h = m.host_ns;
            let host = match (imu_fits, m.sensor_ns) {
                (Some(c), Some(s)) => c.host_of(s as f64, h).unwrap_or(h as f64),
                _ => h as f64,
            };
            let w = imu_rot * Vector3::from(m.gyro);
            let a = imu_rot * Vector3::from(m.accel);
            ImuSample {
                t_s: to_s(utc_of_host(host)),
                gyro_rad_s: [w.x, w.y, w.z],
                accel_mps2: [a.x, a.y, a.z],
            }
        })
        .collect();
    imu.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    imu.dedup_by(|b, a| b.t_s <= a.t_s);
    // GNSS: each GGA with its epoch's RMC velocity and GST σ.
    let mut fixes: Vec<GnssFix> = raw
        .gga
        .iter()
        .filter_map(|g| {
            let u = g.utc_ns;
            let sigma = gnss::sigma_of(raw.gst.get(&u).copied(), g.hdop)?;
            Some(GnssFix {
                t_s: to_s(u as f64),
                pos: Geodetic::from_deg(g.lat_deg, g.lon_deg, g.height_m),
                sigma_m: sigma,
                vel_ne: raw.rmc.get(&u).map(|v| (*v, gnss::VELOCITY_SIGMA_MPS)),
            })
        })
        .collect();
    fixes.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    fixes.dedup_by(|b, a| b.t_s <= a.t_s);
    notes.first_fix_utc_s = fixes.first().map(|f| f.t_s);
    let odometer = speeds(&odometer_distance(&raw, calibration.as_ref(), &mut notes));
    let lever = antenna - imu_at;
    Ok((
        NavInput {
            imu,
            gnss: fixes,
            odometer,
            antenna_lever_m: [lever.x, lever.y, lever.z],
            vo_turns: Vec::new(),
        },
        notes,
    ))
}

/// The odometer's cumulative distance (UTC s, m), in time order: one source (the counter
/// line where both are sent), unwrapped, on UTC by the run's clock fits; empty without
/// readings or without the calibration's ticks per metre.
fn odometer_distance(
    raw: &Raw,
    calibration: Option<&Calibration>,
    notes: &mut RunNotes,
) -> Vec<(f64, f64)> {
    let Some(k) = calibration.and_then(Calibration::ticks_per_m) else {
        return Vec::new();
    };
    if raw.odo.is_empty() {
        return Vec::new();
    }
    let gps = raw.clocks.get(&raw.gps_clock);
    let utc_of_host = |h: f64| gps.and_then(|c| c.sensor_of(h)).unwrap_or(h);
    let source = if raw.odo.iter().any(|o| o.2 == OdometerSource::CounterLine) {
        OdometerSource::CounterLine
    } else {
        OdometerSource::UbxSingleTick
    };
    let fits = raw.clocks.get(&raw.odo_clock);
    if fits.is_none() {
        notes.host_timed.push(raw.odo_clock.clone());
    }
    let mut unwrap = Unwrapper::default();
    let mut d: Vec<(f64, f64)> = raw
        .odo
        .iter()
        .filter(|o| o.2 == source)
        .map(|&(h, ms, src, count)| {
            let host = fits
                .and_then(|c| c.host_of(ms as f64 * 1e6, h))
                .unwrap_or(h as f64);
            let n = unwrap.unwrap(u64::from(count), src.modulus());
            (utc_of_host(host) * 1e-9, n as f64 / k)
        })
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d
}

/// What a run gives to aid another sensor's track (visual odometry): the odometer's distance
/// and the GNSS velocity, on UTC, and the run's calibration.
#[derive(Debug, Clone, Default)]
pub struct Track {
    /// Cumulative odometer distance (UTC s, m), time order; see [`distance_at`].
    pub odometer_m: Vec<(f64, f64)>,
    /// GNSS velocity over ground from RMC (UTC s, [north, east] m/s), time order.
    pub gnss_velocity: Vec<(f64, [f64; 2])>,
    /// The run's calibration record, if it has one.
    pub calibration: Option<Calibration>,
    pub notes: RunNotes,
}

/// Reads the odometer, the GNSS velocity and the calibration of `path` (no IMU needed).
pub fn read_track(path: &Path) -> Result<Track, RunSourceError> {
    let raw = read_raw(path)?;
    let mut notes = RunNotes {
        decode_failures: raw.failures,
        ..RunNotes::default()
    };
    let calibration =
        match &raw.calibration {
            Some(m) => Some(Calibration::from_metadata(m).map_err(|source| {
                RunSourceError::Calibration {
                    path: path.into(),
                    source,
                }
            })?),
            None => None,
        };
    notes.utc_clock = raw.clocks.get(&raw.gps_clock).cloned();
    let odometer_m = odometer_distance(&raw, calibration.as_ref(), &mut notes);
    let gnss_velocity = raw
        .rmc
        .iter()
        .map(|(&u, &v)| (u as f64 * 1e-9, v))
        .collect();
    Ok(Track {
        odometer_m,
        gnss_velocity,
        calibration,
        notes,
    })
}

/// Speeds at [`ODOMETER_RATE_HZ`] from cumulative distances by central differences.
pub fn speeds(d: &[(f64, f64)]) -> Vec<OdometerSpeed> {
    let (Some(first), Some(last)) = (d.first(), d.last()) else {
        return Vec::new();
    };
    let w = ODOMETER_HALF_WINDOW_S;
    let n = ((last.0 - first.0 - 2.0 * w) * ODOMETER_RATE_HZ)
        .floor()
        .max(0.0) as usize;
    (0..=n)
        .filter_map(|i| {
            let t = first.0 + w + i as f64 / ODOMETER_RATE_HZ;
            let (a, b) = (distance_at(d, t - w)?, distance_at(d, t + w)?);
            Some(OdometerSpeed {
                t_s: t,
                speed_mps: (b - a) / (2.0 * w),
            })
        })
        .collect()
}
