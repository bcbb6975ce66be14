//! The channels a roughness run needs, read from a run file: LMS400 scans (ranges per beam),
//! IMU samples (orientation, specific force, rate of turn) and odometer ticks.
//!
//! A small reader of its own on top of [`roadscan::run::read_run`]: the clearance verbs'
//! `run_input` keeps only the IMU's orientation and insists on an LMS111, while roughness needs
//! the accelerations and rates and only the down-facing LMS400.

use std::path::{Path, PathBuf};

use roadscan::run::schema::SensorKind;
use roadscan::run::{read_run, ChannelInfo, RunItem};
use roadscan::sensors::imu::sample as imu_sample;
use roadscan::sensors::lms::lms400::LMS400_DISTANCE_SCALING_PER_M;
use roadscan::sensors::odo::reading::{self as odometer_reading, OdometerReading};
use thiserror::Error;

/// LMS400 angles are sent in 1/10 000 degree [LMS400 telegram listing, "Start angle"].
const LMS400_ANGLE_UNITS_PER_DEG: f64 = 10_000.0;

#[derive(Debug, Error)]
pub enum InputError {
    #[error(transparent)]
    Reader(#[from] roadscan::run::ReaderError),
    #[error("{path}: no {what} in the run ({found})")]
    Missing {
        path: PathBuf,
        what: &'static str,
        found: String,
    },
}

/// One LMS400 scan: beam `i` at device angle `start_deg + i·step_deg`, range in m or `None`
/// (no echo: the device sends 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    pub t_ns: u64,
    pub start_deg: f64,
    pub step_deg: f64,
    pub ranges_m: Vec<Option<f32>>,
}

/// One IMU sample in the vehicle frame (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    pub t_ns: u64,
    /// Roll, pitch, yaw, rad (Xsens ENU convention).
    pub euler_rad: [f64; 3],
    /// Specific force, m/s².
    pub specific_force_mps2: [f64; 3],
    /// Rate of turn, rad/s.
    pub rate_rad_s: [f64; 3],
}

/// What a roughness analysis reads from a run.
#[derive(Debug, Clone, Default)]
pub struct RoughnessInput {
    pub scans: Vec<Scan>,
    pub imu: Vec<ImuSample>,
    /// `(receive time ns, reading)` of each odometer frame (counter line or UBX ticks).
    pub odometer: Vec<(u64, OdometerReading)>,
    /// Messages that did not decode (kept out, counted).
    pub decode_failures: u64,
    /// The run ended with its footer.
    pub complete: bool,
    /// The run's `roadscan.calibration` record, if it has one.
    pub calibration: Option<std::collections::BTreeMap<String, String>>,
}

fn sensor_of(channel: &ChannelInfo) -> Option<SensorKind> {
    if channel.topic.ends_with("/unframed") {
        return None;
    }
    if let Some(k) = channel
        .metadata
        .get("kind")
        .and_then(|k| SensorKind::from_name(k))
    {
        return Some(k);
    }
    let t = channel.topic.to_ascii_lowercase();
    [SensorKind::Lms400, SensorKind::Imu, SensorKind::Odometer]
        .into_iter()
        .find(|k| t.contains(k.name()))
}

/// Reads the LMS400, IMU and odometer channels of `path`.
pub fn read(path: &Path) -> Result<RoughnessInput, InputError> {
    let mut input = RoughnessInput::default();
    let outcome = read_run(path, |item| {
        if let RunItem::Metadata { name, metadata } = &item {
            if *name == roadscan::run::schema::META_CALIBRATION && input.calibration.is_none() {
                input.calibration = Some((*metadata).clone());
            }
            return;
        }
        let RunItem::Message {
            channel,
            log_time_ns,
            data,
            ..
        } = item
        else {
            return;
        };
        let t_ns = log_time_ns;
        let ok = match sensor_of(channel) {
            Some(SensorKind::Lms400) => decode_lms400(t_ns, data).map(|s| input.scans.push(s)),
            Some(SensorKind::Imu) => decode_imu(t_ns, data).map(|s| input.imu.push(s)),
            // Other UBX messages on the odometer channel are not failures.
            Some(SensorKind::Odometer) => {
                if let Some(reading) = odometer_reading::decode(data) {
                    input.odometer.push((t_ns, reading));
                }
                Some(())
            }
            _ => Some(()),
        };
        if ok.is_none() {
            input.decode_failures += 1;
        }
    })?;
    input.complete = outcome.complete;
    let found = format!(
        "{} LMS400 scans, {} IMU samples, {} odometer lines",
        input.scans.len(),
        input.imu.len(),
        input.odometer.len()
    );
    for (what, n) in [
        ("LMS400 scans", input.scans.len()),
        (
            "IMU samples with orientation, acceleration and rate of turn",
            input.imu.len(),
        ),
        ("odometer lines", input.odometer.len()),
    ] {
        if n < 2 {
            return Err(InputError::Missing {
                path: path.into(),
                what,
                found,
            });
        }
    }
    Ok(input)
}

/// One CoLa frame holding an LMS400 measurement; `None` if it is anything else or corrupt.
pub fn decode_lms400(t_ns: u64, frame: &[u8]) -> Option<Scan> {
    let scan = crate::run_input::decode_lms400(frame).ok()?;
    let scale_m = f64::from(scan.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M;
    Some(Scan {
        t_ns,
        start_deg: f64::from(scan.start_angle_1e4deg) / LMS400_ANGLE_UNITS_PER_DEG,
        step_deg: f64::from(scan.angular_step_1e4deg) / LMS400_ANGLE_UNITS_PER_DEG,
        ranges_m: scan
            .distances
            .iter()
            .map(|&d| (d > 0).then(|| (f64::from(d) * scale_m) as f32))
            .collect(),
    })
}

/// Orientation, acceleration and rate of turn of an Xbus MTData2 frame; `None` if any is absent.
pub fn decode_imu(t_ns: u64, bytes: &[u8]) -> Option<ImuSample> {
    let s = imu_sample::decode(bytes)?;
    Some(ImuSample {
        t_ns,
        euler_rad: s.euler_deg?.map(f64::to_radians),
        specific_force_mps2: s.acc_mps2?,
        rate_rad_s: s.rate_of_turn_rad_s?,
    })
}
