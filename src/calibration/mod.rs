//! The vehicle's calibration, one typed and versioned record: per sensor name its model and
//! mount, the odometer's source and scale, the LMS range-bias tables, the IMU's rotation and
//! lever arm, the GNSS antenna's lever arm and the cameras' intrinsics and extrinsics.
//!
//! It is read from a survey file's `[calibration]` (keys per sensor name: `[calibration.roof]`
//! for the scanner `roof`; docs/mounting.md), written into every run as one metadata record
//! (`roadscan.calibration`: `version` and `json`; docs/run-format.md) by `roadscan record` and
//! `roadscan sim --out`, and read back by every analysis. Runs of earlier versions carry the
//! table flattened to strings (`lms111.y_m = "0.324"`); [`Calibration::from_metadata`] reads
//! those too.

mod toml_table;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::monitor::cartesian::{mounting_from_roll, vehicle_from_scanner, Mounting};
use crate::survey::LmsModel;

pub use toml_table::{from_table, SensorRole};

/// The version [`Calibration::to_metadata`] writes and this build reads.
pub const VERSION: u32 = 1;
/// Keys of the run's `roadscan.calibration` record.
pub const META_VERSION: &str = "version";
pub const META_JSON: &str = "json";

/// A calibration that cannot be read; every message names the key at fault.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum CalibrationError {
    #[error("calibration.{key}: expected {expected}, got {got}")]
    Malformed {
        key: String,
        expected: &'static str,
        got: String,
    },
    #[error("calibration.{key}: missing ({why})")]
    Missing { key: String, why: &'static str },
    #[error("calibration.{key}: unknown key (known: {known})")]
    Unknown { key: String, known: &'static str },
    #[error("roadscan.calibration: version {got}; this build reads version {VERSION}")]
    Version { got: String },
    #[error("roadscan.calibration: {0}")]
    Json(String),
}

/// A rigid mount in the vehicle frame of docs/mounting.md (x forward, y left, z up, m; origin
/// on the road under the vehicle's centre line): position of the sensor's reference point and
/// its roll about +x, pitch about +y, yaw about +z (right-handed, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Mount {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

impl Mount {
    /// The cross-section transform's mounting of a scanner (thesis Algorithm 1): its scan
    /// plane is the cross-section, so only y, z and roll enter.
    pub fn mounting(&self) -> Mounting {
        mounting_from_roll(self.y_m, self.z_m, self.roll_deg)
    }

    /// Vehicle-frame direction of the scanner's device angle `device_deg`, degrees from +y
    /// towards +z in [0, 360) (270 = straight down).
    pub fn direction_deg(&self, device_deg: f64) -> f64 {
        vehicle_from_scanner(&self.mounting())
            .beam_direction_deg(device_deg)
            .rem_euclid(360.0)
    }

    /// Whether the beam at `device_deg` points at the road: within `within_deg` of straight
    /// down.
    pub fn faces_down(&self, device_deg: f64, within_deg: f64) -> bool {
        (self.direction_deg(device_deg) - 270.0).abs() <= within_deg
    }
}

/// A range-bias table (measured − true, mm, per device beam angle, increasing degrees), as
/// `roadscan-workbench calibrate` measures it (thesis §3.6).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RangeBiasTable {
    pub angles_deg: Vec<f64>,
    pub bias_mm: Vec<f64>,
}

/// Most entries of a range-bias table (1° over the LMS111's 270° field: 271).
pub const MAX_RANGE_BIAS_ENTRIES: usize = 272;

impl RangeBiasTable {
    /// Checks the table; `key` is its place (`lms111.range_bias`) for the error.
    pub fn validate(&self, key: &str) -> Result<(), CalibrationError> {
        let bad = |k: &str, expected, got: String| CalibrationError::Malformed {
            key: format!("{key}.{k}"),
            expected,
            got,
        };
        let n = self.angles_deg.len();
        if n == 0 || n > MAX_RANGE_BIAS_ENTRIES {
            return Err(bad("angles_deg", "1…272 angles", format!("{n} entries")));
        }
        if self.bias_mm.len() != n {
            return Err(bad(
                "bias_mm",
                "as many entries as angles_deg",
                format!("{} entries for {n} angles", self.bias_mm.len()),
            ));
        }
        for (i, (a, b)) in self.angles_deg.iter().zip(&self.bias_mm).enumerate() {
            if !a.is_finite() || !b.is_finite() {
                return Err(bad("angles_deg", "finite numbers", format!("entry {i}")));
            }
            if i > 0 && self.angles_deg.get(i - 1).is_some_and(|p| p >= a) {
                return Err(bad(
                    "angles_deg",
                    "increasing angles",
                    format!("{a} at entry {i}"),
                ));
            }
        }
        Ok(())
    }
}

/// A laser scanner: its model, where it sits, and its unit's range bias.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scanner {
    pub model: LmsModel,
    /// `None`: the survey names the scanner but gives no mount (an analysis that needs it
    /// says so).
    pub mount: Option<Mount>,
    pub range_bias: Option<RangeBiasTable>,
}

/// Where the odometer's ticks come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OdometerSource {
    /// `$PRSODO` counter lines.
    CounterLine,
    /// u-blox UBX ESF-MEAS wheel ticks.
    UbxEsf,
}

impl OdometerSource {
    pub fn name(self) -> &'static str {
        match self {
            OdometerSource::CounterLine => "counter-line",
            OdometerSource::UbxEsf => "ubx-esf",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Odometer {
    /// The sensor's survey name (`[calibration.<sensor>]`).
    pub sensor: String,
    pub source: Option<OdometerSource>,
    /// Wheel ticks per metre (> 0).
    pub ticks_per_m: f64,
}

/// The IMU: `mount` is its lever arm (x, y, z) and its rotation to the vehicle frame (roll,
/// pitch, yaw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    pub sensor: String,
    pub mount: Mount,
}

/// The GNSS antenna's phase centre in the vehicle frame, m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gnss {
    pub sensor: String,
    pub antenna_x_m: f64,
    pub antenna_y_m: f64,
    pub antenna_z_m: f64,
}

/// A camera (for visual odometry): pinhole intrinsics in pixels, distortion coefficients
/// (OpenCV order k1, k2, p1, p2, k3), and its mount (extrinsics).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Camera {
    pub width_px: Option<u32>,
    pub height_px: Option<u32>,
    pub fx_px: Option<f64>,
    pub fy_px: Option<f64>,
    pub cx_px: Option<f64>,
    pub cy_px: Option<f64>,
    pub distortion: Vec<f64>,
    pub mount: Option<Mount>,
}

/// The whole calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub version: u32,
    /// Laser scanners by survey name.
    pub scanners: BTreeMap<String, Scanner>,
    pub odometer: Option<Odometer>,
    pub imu: Option<Imu>,
    pub gnss: Option<Gnss>,
    /// Cameras by survey name.
    #[serde(default)]
    pub cameras: BTreeMap<String, Camera>,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            version: VERSION,
            scanners: BTreeMap::new(),
            odometer: None,
            imu: None,
            gnss: None,
            cameras: BTreeMap::new(),
        }
    }
}

impl Calibration {
    /// The one scanner of `model`: `Ok(None)` without one; an error naming both when there
    /// are two (which one an analysis should take is not for it to guess).
    pub fn scanner_of(
        &self,
        model: LmsModel,
    ) -> Result<Option<(&str, &Scanner)>, CalibrationError> {
        let mut found = self.scanners.iter().filter(|(_, s)| s.model == model);
        let first = found.next();
        if let (Some((a, _)), Some((b, _))) = (first, found.next()) {
            return Err(CalibrationError::Malformed {
                key: format!("{a}.model"),
                expected: "one scanner of each model",
                got: format!("{} and {b} are both {}", a, model.name()),
            });
        }
        Ok(first.map(|(n, s)| (n.as_str(), s)))
    }

    /// The mount of the one scanner of `model`, with its name; an error naming the key when
    /// there is no such scanner or it has no mount.
    pub fn scanner_mount(&self, model: LmsModel) -> Result<(&str, Mount), CalibrationError> {
        match self.scanner_of(model)? {
            Some((name, s)) => s.mount.map(|m| (name, m)).ok_or(CalibrationError::Missing {
                key: format!("{name}.y_m"),
                why: "the scanner's mount: x_m, y_m, z_m, roll_deg, pitch_deg, yaw_deg",
            }),
            None => Err(CalibrationError::Missing {
                key: "<name>.model".into(),
                why: match model {
                    LmsModel::Lms111 => "no scanner of model lms111",
                    LmsModel::Lms400 => "no scanner of model lms400",
                },
            }),
        }
    }

    /// Odometer ticks per metre, if calibrated.
    pub fn ticks_per_m(&self) -> Option<f64> {
        self.odometer.as_ref().map(|o| o.ticks_per_m)
    }

    /// Every value in range (what the TOML reader checks, for a record read from JSON).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        if self.version != VERSION {
            return Err(CalibrationError::Version {
                got: self.version.to_string(),
            });
        }
        let finite = |key: String, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(CalibrationError::Malformed {
                    key,
                    expected: "a finite number",
                    got: v.to_string(),
                })
            }
        };
        let mount = |name: &str, m: &Mount| -> Result<(), CalibrationError> {
            for (k, v) in [
                ("x_m", m.x_m),
                ("y_m", m.y_m),
                ("z_m", m.z_m),
                ("roll_deg", m.roll_deg),
                ("pitch_deg", m.pitch_deg),
                ("yaw_deg", m.yaw_deg),
            ] {
                finite(format!("{name}.{k}"), v)?;
            }
            Ok(())
        };
        for (name, s) in &self.scanners {
            if let Some(m) = &s.mount {
                mount(name, m)?;
            }
            if let Some(t) = &s.range_bias {
                t.validate(&format!("{name}.range_bias"))?;
            }
        }
        if let Some(o) = &self.odometer {
            if !(o.ticks_per_m.is_finite() && o.ticks_per_m > 0.0) {
                return Err(CalibrationError::Malformed {
                    key: format!("{}.ticks_per_m", o.sensor),
                    expected: "a positive number",
                    got: o.ticks_per_m.to_string(),
                });
            }
        }
        if let Some(i) = &self.imu {
            mount(&i.sensor, &i.mount)?;
        }
        if let Some(g) = &self.gnss {
            for (k, v) in [
                ("antenna_x_m", g.antenna_x_m),
                ("antenna_y_m", g.antenna_y_m),
                ("antenna_z_m", g.antenna_z_m),
            ] {
                finite(format!("{}.{k}", g.sensor), v)?;
            }
        }
        for (name, c) in &self.cameras {
            if let Some(m) = &c.mount {
                mount(name, m)?;
            }
        }
        Ok(())
    }

    /// The run's `roadscan.calibration` record: the version and the calibration as JSON.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        BTreeMap::from([
            (META_VERSION.to_owned(), self.version.to_string()),
            (
                META_JSON.to_owned(),
                serde_json::to_string(self).unwrap_or_default(),
            ),
        ])
    }

    /// A run's `roadscan.calibration` record: this version's JSON, or the flattened table of
    /// earlier runs (`lms111.y_m = "0.324"`, the sensors known by their names).
    pub fn from_metadata(meta: &BTreeMap<String, String>) -> Result<Calibration, CalibrationError> {
        let Some(json) = meta.get(META_JSON) else {
            return from_table(&toml_table::unflatten(meta), &BTreeMap::new());
        };
        match meta.get(META_VERSION) {
            Some(v) if v.trim() == VERSION.to_string() => {}
            other => {
                return Err(CalibrationError::Version {
                    got: other.cloned().unwrap_or_else(|| "(none)".into()),
                })
            }
        }
        let cal: Calibration =
            serde_json::from_str(json).map_err(|e| CalibrationError::Json(e.to_string()))?;
        cal.validate()?;
        Ok(cal)
    }
}

impl LmsModel {
    /// The model's name as the survey writes it.
    pub fn name(self) -> &'static str {
        match self {
            LmsModel::Lms111 => "lms111",
            LmsModel::Lms400 => "lms400",
        }
    }

    /// Its data sheet (`sensors::lms::datasheet`).
    pub fn datasheet(self) -> crate::sensors::lms::datasheet::Datasheet {
        match self {
            LmsModel::Lms111 => crate::sensors::lms::datasheet::LMS111,
            LmsModel::Lms400 => crate::sensors::lms::datasheet::LMS400,
        }
    }
}

#[cfg(test)]
mod tests;
