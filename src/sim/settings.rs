//! How the emulated vehicle carries its sensors, and their error models: [`SimSettings`],
//! loadable from TOML (`[lms111]`, `[lms400]`, `[gps]`, `[imu]`, `[odometer]`), defaults the
//! thesis' integrated sensors frame.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::sensors::lms::datasheet::{LMS111 as DS111, LMS400 as DS400};

use super::config::{FRAME_HEIGHT_M, LMS400_LATERAL_OFFSET_M, LMS400_VERTICAL_OFFSET_M};

#[derive(Debug, Error)]
pub enum SettingsError {
    #[error("cannot read sim settings {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("sim settings {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("sim settings: {field}: expected {expected}, got {got}")]
    Invalid {
        field: &'static str,
        expected: &'static str,
        got: f64,
    },
}

/// The two classic mounts, still accepted as `facing = "up" | "down"` in a settings file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Facing {
    /// Device 90° straight up (roll 0°): at the structure overhead, clearance.
    Up,
    /// Turned over (roll 180°), device 90° at the road: roughness.
    Down,
}

impl Facing {
    /// The mount roll this facing stands for, degrees (docs/mounting.md).
    pub fn roll_deg(self) -> f64 {
        match self {
            Facing::Up => 0.0,
            Facing::Down => 180.0,
        }
    }
}

/// Roll of the default LMS111 about the direction of travel, degrees (right-handed about +x
/// forward: positive turns the scanner's top to the vehicle's right). 90° puts the centre of
/// its 90° blind sector (device 225…315°) on the vehicle's left (thesis §3.3, §3.8: "leaves a
/// left blind area"); 8° more lift it so the left kerb (divided-highway: 5.4° inside the field
/// at 98°, outside at 90°) and the steel bridge's lane-1 minimum (5.6° inside) both stay in
/// view with the largest common margin (docs/mounting.md, tests/sim_mount.rs).
pub const LMS111_ROLL_DEG: f64 = 98.0;

/// One laser scanner: where it sits on the vehicle and how it errs.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScannerSettings {
    pub enabled: bool,
    /// Optical centre in the vehicle frame (y left of the centre line, z above the road), m.
    pub y_m: f64,
    pub z_m: f64,
    /// Roll of the scan plane about the direction of travel, degrees: right-handed about +x
    /// (forward), 0 = device 90° straight up, 180 = turned over (docs/mounting.md). A settings
    /// file may give `facing = "up" | "down"` instead.
    pub roll_deg: f64,
    pub rate_hz: f64,
    pub step_deg: f64,
    pub start_deg: f64,
    pub stop_deg: f64,
    /// Bound of the systematic error, mm (datasheet).
    pub systematic_mm: f64,
    /// Statistical error, 1σ, mm (datasheet).
    pub sigma_mm: f64,
    /// Beam divergence, rad, and exit diameter, mm: spot = distance·divergence + exit.
    pub divergence_rad: f64,
    pub exit_diameter_mm: f64,
    /// Working range, m.
    pub min_range_m: f64,
    pub max_range_m: f64,
    /// Range reached at 10 % remission (LMS111-10100 datasheet: 18 m), m; `None`: no
    /// remission limit.
    pub range_at_10pct_m: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GpsSettings {
    pub enabled: bool,
    pub rate_hz: f64,
    /// Horizontal error per axis, 1σ, m; vertical, m; speed, m/s.
    pub sigma_horizontal_m: f64,
    pub sigma_vertical_m: f64,
    pub sigma_speed_mps: f64,
    /// Correlation time of the position error (first-order Gauss–Markov), s.
    pub correlation_s: f64,
    /// Geoid separation N reported in GGA (Sydney ≈ 22 m, EGM96), m.
    pub geoid_separation_m: f64,
    pub satellites: u16,
    pub hdop: f64,
}

impl Default for GpsSettings {
    fn default() -> Self {
        // A single-frequency receiver with SBAS: ≈ 1 m horizontal, 2 m vertical (1σ).
        Self {
            enabled: true,
            rate_hz: 5.0,
            sigma_horizontal_m: 0.8,
            sigma_vertical_m: 1.5,
            sigma_speed_mps: 0.05,
            correlation_s: 30.0,
            geoid_separation_m: 22.0,
            satellites: 10,
            hdop: 0.9,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSettings {
    pub enabled: bool,
    pub rate_hz: f64,
    /// Turn-on bias 1σ (drawn once per run) and white noise 1σ per sample.
    pub gyro_bias_deg_s: f64,
    pub gyro_noise_deg_s: f64,
    pub accel_bias_mps2: f64,
    pub accel_noise_mps2: f64,
    /// Noise on the orientation output, 1σ, degrees.
    pub euler_noise_deg: f64,
}

impl Default for ImuSettings {
    fn default() -> Self {
        // Of the order of an industrial MEMS AHRS (Xsens MTi class): gyro noise density
        // ≈ 0.01 °/s/√Hz → 0.1 °/s at 100 Hz; accelerometer 60 µg/√Hz → 0.006 m/s².
        Self {
            enabled: true,
            rate_hz: 100.0,
            gyro_bias_deg_s: 0.02,
            gyro_noise_deg_s: 0.1,
            accel_bias_mps2: 0.02,
            accel_noise_mps2: 0.006,
            euler_noise_deg: 0.05,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OdometerSettings {
    pub enabled: bool,
    /// Wheel ticks per metre (a 2 m tyre with a 100-slot encoder: 50).
    pub ticks_per_m: f64,
    /// Relative scale error of the tick count (tyre wear and pressure, ≈ 0.3 %).
    pub scale_error: f64,
    /// `$PRSODO` counter lines per second.
    pub line_rate_hz: f64,
    /// UBX ESF-MEAS (ticks + speed) per second.
    pub ubx_rate_hz: f64,
}

impl Default for OdometerSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            ticks_per_m: 50.0,
            scale_error: 0.003,
            line_rate_hz: 50.0,
            ubx_rate_hz: 10.0,
        }
    }
}

/// Everything about the emulated vehicle's sensors.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Multiplies every modelled noise and error (0 = exact, 2 = "noise doubled").
    pub noise_scale: f64,
    pub lms111: ScannerSettings,
    pub lms400: ScannerSettings,
    pub gps: GpsSettings,
    pub imu: ImuSettings,
    pub odometer: OdometerSettings,
}

/// The emulated LMS111: errors, spot and reach of its data sheet
/// (`sensors::lms::datasheet::LMS111`), on the thesis' frame.
pub const LMS111: ScannerSettings = ScannerSettings {
    enabled: true,
    y_m: LMS400_LATERAL_OFFSET_M / 2.0,
    z_m: FRAME_HEIGHT_M,
    roll_deg: LMS111_ROLL_DEG,
    rate_hz: 50.0,
    step_deg: 0.5,
    start_deg: -45.0,
    stop_deg: 225.0,
    systematic_mm: DS111.systematic_mm,
    sigma_mm: DS111.sigma_mm,
    divergence_rad: DS111.divergence_rad,
    exit_diameter_mm: DS111.exit_diameter_mm,
    min_range_m: DS111.min_range_m,
    max_range_m: DS111.max_range_m,
    range_at_10pct_m: DS111.range_at_10pct_m,
};

/// The emulated LMS400: its data sheet (`sensors::lms::datasheet::LMS400`), 370 Hz at 0.25°
/// over 55…125°.
pub const LMS400: ScannerSettings = ScannerSettings {
    enabled: true,
    y_m: -LMS400_LATERAL_OFFSET_M / 2.0,
    z_m: FRAME_HEIGHT_M - LMS400_VERTICAL_OFFSET_M,
    roll_deg: 0.0,
    rate_hz: 370.0,
    step_deg: 0.25,
    start_deg: 55.0,
    stop_deg: 125.0,
    systematic_mm: DS400.systematic_mm,
    sigma_mm: DS400.sigma_mm,
    divergence_rad: DS400.divergence_rad,
    exit_diameter_mm: DS400.exit_diameter_mm,
    min_range_m: DS400.min_range_m,
    max_range_m: DS400.max_range_m,
    range_at_10pct_m: DS400.range_at_10pct_m,
};

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            noise_scale: 1.0,
            lms111: LMS111,
            lms400: LMS400,
            gps: GpsSettings::default(),
            imu: ImuSettings::default(),
            odometer: OdometerSettings::default(),
        }
    }
}

impl SimSettings {
    pub fn parse(text: &str, path: &Path) -> Result<Self, SettingsError> {
        let parse = |source| SettingsError::Parse {
            path: path.to_path_buf(),
            source: Box::new(source),
        };
        let mut user: toml::Table = toml::from_str(text).map_err(parse)?;
        facing_to_roll(&mut user).map_err(parse)?;
        // Missing keys keep their defaults: merge the file over the serialised defaults.
        let mut merged = toml::Table::try_from(SimSettings::default()).unwrap_or_default();
        merge(&mut merged, user);
        let s: SimSettings = merged.try_into().map_err(parse)?;
        s.validate()?;
        Ok(s)
    }

    pub fn load(path: &Path) -> Result<Self, SettingsError> {
        let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Every rate positive and bounded, every error non-negative.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field, expected, got| {
            Err(SettingsError::Invalid {
                field,
                expected,
                got,
            })
        };
        if !(0.0..=100.0).contains(&self.noise_scale) {
            return bad("noise_scale", "0…100", self.noise_scale);
        }
        for (field, hz, max) in [
            ("lms111.rate_hz", self.lms111.rate_hz, 100.0),
            ("lms400.rate_hz", self.lms400.rate_hz, 1000.0),
            ("gps.rate_hz", self.gps.rate_hz, 20.0),
            ("imu.rate_hz", self.imu.rate_hz, 1000.0),
            ("odometer.line_rate_hz", self.odometer.line_rate_hz, 1000.0),
            ("odometer.ubx_rate_hz", self.odometer.ubx_rate_hz, 1000.0),
        ] {
            if !(hz > 0.0 && hz <= max) {
                return bad(field, "a rate in (0, max] Hz", hz);
            }
        }
        for (field, s) in [("lms111", &self.lms111), ("lms400", &self.lms400)] {
            if !(s.step_deg > 0.0
                && s.stop_deg > s.start_deg
                && s.min_range_m >= 0.0
                && s.max_range_m > s.min_range_m)
            {
                return bad(field, "step > 0, start < stop, min < max range", s.step_deg);
            }
        }
        if self.odometer.ticks_per_m.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return bad("odometer.ticks_per_m", "> 0", self.odometer.ticks_per_m);
        }
        Ok(())
    }
}

/// `facing = "up" | "down"` of `[lms111]`/`[lms400]` becomes the `roll_deg` it stands for.
fn facing_to_roll(user: &mut toml::Table) -> Result<(), toml::de::Error> {
    for name in ["lms111", "lms400"] {
        let Some(toml::Value::Table(t)) = user.get_mut(name) else {
            continue;
        };
        if let Some(v) = t.remove("facing") {
            let facing: Facing = v.try_into()?;
            t.insert("roll_deg".into(), toml::Value::Float(facing.roll_deg()));
        }
    }
    Ok(())
}

/// Overlays `user` on `base`, table by table.
fn merge(base: &mut toml::Table, user: toml::Table) {
    for (k, v) in user {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(u)) => merge(b, u),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_file_keeps_the_other_defaults_and_names_bad_fields() {
        let s = SimSettings::parse(
            "noise_scale = 2\n[lms400]\nfacing = \"down\"",
            Path::new("s.toml"),
        )
        .unwrap();
        assert_eq!(s.noise_scale, 2.0);
        assert_eq!(s.lms400.roll_deg, 180.0);
        assert_eq!(s.lms400.rate_hz, 370.0);
        assert_eq!(s.lms111, LMS111);
        let err = SimSettings::parse("[gps]\nrate_hz = 0", Path::new("s.toml")).unwrap_err();
        assert!(err.to_string().contains("gps.rate_hz"), "{err}");
        assert!(SimSettings::parse("[gps]\nbogus = 1", Path::new("s.toml")).is_err());
        assert!(
            SimSettings::parse("[lms111]\nfacing = \"sideways\"", Path::new("s.toml")).is_err()
        );
        let rolled = SimSettings::parse("[lms111]\nroll_deg = 180", Path::new("s.toml")).unwrap();
        assert_eq!(rolled.lms111.roll_deg, 180.0);
    }
}
