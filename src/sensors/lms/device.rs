//! Device models and their valid scan settings, in one table; settings are validated before
//! any byte is sent.
//!
//! Sources (reference §7): LMS111 pairs from sicktoolbox `SickLMS1xx` enums and sick_scan_xd,
//! 50 Hz/0.5° confirmed by the real capture (541 points, −45°…225°). LMS400-0000 limits from
//! Player `sicklms400.cc` (200–500 Hz, 0.1–1°, field 55°…125°). The thesis ran the LMS400 at
//! 370 Hz/0.25° and 500 Hz/0.3636°, which are not 0.1° multiples, so the resolution is a
//! range here, not a list.
//!
//! **LMS400 rate cap (derived).** Points per second = frequency · span / step. Over the 70°
//! field the thesis pairs give 370·70/0.25 = 103 600 and 500·70/0.3636 ≈ 96 260 points/s;
//! 500 Hz at 0.25° would give 140 000 and the thesis did *not* use it, stepping the
//! resolution up to 0.3636° to reach 500 Hz — exactly what a cap of about 104 000 points/s
//! forces (500·70/104 000 = 0.337° minimum at 500 Hz). We therefore take the highest
//! thesis rate, 103 600 points/s, rounded up to [`LMS400_MAX_POINTS_PER_S`] = 104 000, as
//! the cap. It refuses 500 Hz/0.1° (350 000 points/s). No SICK document was available to
//! confirm the figure; it is the tightest cap consistent with both thesis pairs.

use thiserror::Error;

use super::command::Request;
use super::config::ScanConfig;
use super::telegram::ScanConfigStatus;

/// Tolerance when comparing requested with table values (Hz and degrees).
const MATCH_TOLERANCE: f64 = 1e-6;

/// LMS111 angular field, degrees [reference §7].
pub const LMS111_START_DEG: f64 = -45.0;
pub const LMS111_STOP_DEG: f64 = 225.0;
/// LMS111 valid (frequency Hz, step °) pairs [reference §7].
pub const LMS111_PAIRS: [(f64, f64); 2] = [(25.0, 0.25), (50.0, 0.5)];
/// LMS400 angular field, degrees [reference §7, Player].
pub const LMS400_START_DEG: f64 = 55.0;
pub const LMS400_STOP_DEG: f64 = 125.0;
/// LMS400-0000 scan frequency range, Hz [reference §7, Player].
pub const LMS400_MIN_FREQUENCY_HZ: f64 = 200.0;
pub const LMS400_MAX_FREQUENCY_HZ: f64 = 500.0;
/// LMS400 angular step range, degrees [reference §7, Player].
pub const LMS400_MIN_STEP_DEG: f64 = 0.1;
pub const LMS400_MAX_STEP_DEG: f64 = 1.0;
/// Derived measurement-rate cap over the field, points per second (module doc).
pub const LMS400_MAX_POINTS_PER_S: f64 = 104_000.0;

/// Supported scanner models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Model {
    Lms111,
    Lms400,
}

impl Model {
    pub fn name(self) -> &'static str {
        match self {
            Model::Lms111 => "LMS111",
            Model::Lms400 => "LMS400",
        }
    }

    /// The angular field (start, stop), degrees.
    pub fn field_deg(self) -> (f64, f64) {
        match self {
            Model::Lms111 => (LMS111_START_DEG, LMS111_STOP_DEG),
            Model::Lms400 => (LMS400_START_DEG, LMS400_STOP_DEG),
        }
    }

    /// The factory settings roadscan starts from: LMS111 50 Hz/0.5°, LMS400 370 Hz/0.25°
    /// (the thesis defaults).
    pub fn default_settings(self) -> ScanSettings {
        let (f, r) = match self {
            Model::Lms111 => (50.0, 0.5),
            Model::Lms400 => (370.0, 0.25),
        };
        settings(self, f, r)
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A validated combination of frequency and angular step over the model's full field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanSettings {
    pub model: Model,
    pub scan_frequency_hz: f64,
    pub angular_step_deg: f64,
    pub start_angle_deg: f64,
    pub stop_angle_deg: f64,
}

/// Why settings were refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    #[error(
        "LMS111 supports 25 Hz/0.25° and 50 Hz/0.5°; {freq_hz} Hz/{step_deg}° is not a valid pair"
    )]
    Lms111Pair { freq_hz: f64, step_deg: f64 },
    #[error("LMS400 scan frequency {freq_hz} Hz is outside 200–500 Hz")]
    Lms400Frequency { freq_hz: f64 },
    #[error("LMS400 angular step {step_deg}° is outside 0.1–1°")]
    Lms400Step { step_deg: f64 },
    #[error(
        "LMS400 at {freq_hz} Hz/{step_deg}° would measure {points_per_s:.0} points/s over 70°, \
         above the {max:.0} points/s the thesis settings imply (e.g. 370 Hz/0.25°, 500 Hz/0.3636°)"
    )]
    Lms400Rate {
        freq_hz: f64,
        step_deg: f64,
        points_per_s: f64,
        max: f64,
    },
    #[error("{what} must be a finite positive number, got {value}")]
    NotPositive { what: &'static str, value: f64 },
    #[error("{model} field {start_deg}°…{stop_deg}° is outside {min_deg}°…{max_deg}° (or empty)")]
    Field {
        model: Model,
        start_deg: f64,
        stop_deg: f64,
        min_deg: f64,
        max_deg: f64,
    },
}

impl SettingsError {
    /// The `mLMPsetscancfg` status a device answers for this refusal [reference §4]:
    /// 1 frequency, 2 resolution, 3 both, 4 scan area, 5 other.
    pub fn scan_config_status(&self) -> ScanConfigStatus {
        let close = |a: f64, b: f64| (a - b).abs() < MATCH_TOLERANCE;
        match self {
            SettingsError::Lms111Pair { freq_hz, step_deg } => {
                let freq_known = LMS111_PAIRS.iter().any(|(f, _)| close(*f, *freq_hz));
                let step_known = LMS111_PAIRS.iter().any(|(_, r)| close(*r, *step_deg));
                match (freq_known, step_known) {
                    (true, _) => ScanConfigStatus::ResolutionError,
                    (false, true) => ScanConfigStatus::FrequencyError,
                    (false, false) => ScanConfigStatus::FrequencyAndResolutionError,
                }
            }
            SettingsError::Lms400Frequency { .. } => ScanConfigStatus::FrequencyError,
            SettingsError::Lms400Step { .. } => ScanConfigStatus::ResolutionError,
            SettingsError::Lms400Rate { .. } => ScanConfigStatus::FrequencyAndResolutionError,
            SettingsError::Field { .. } => ScanConfigStatus::ScanAreaError,
            SettingsError::NotPositive { .. } => ScanConfigStatus::OtherError,
        }
    }
}

fn settings(model: Model, f: f64, r: f64) -> ScanSettings {
    let (start, stop) = model.field_deg();
    ScanSettings {
        model,
        scan_frequency_hz: f,
        angular_step_deg: r,
        start_angle_deg: start,
        stop_angle_deg: stop,
    }
}

/// Checks a frequency/step pair against the model's table.
pub fn validate(model: Model, freq_hz: f64, step_deg: f64) -> Result<ScanSettings, SettingsError> {
    for (what, value) in [("scan frequency", freq_hz), ("angular step", step_deg)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SettingsError::NotPositive { what, value });
        }
    }
    match model {
        Model::Lms111 => LMS111_PAIRS
            .iter()
            .find(|(f, r)| {
                (f - freq_hz).abs() < MATCH_TOLERANCE && (r - step_deg).abs() < MATCH_TOLERANCE
            })
            .map(|&(f, r)| settings(model, f, r))
            .ok_or(SettingsError::Lms111Pair { freq_hz, step_deg }),
        Model::Lms400 => {
            if !(LMS400_MIN_FREQUENCY_HZ - MATCH_TOLERANCE
                ..=LMS400_MAX_FREQUENCY_HZ + MATCH_TOLERANCE)
                .contains(&freq_hz)
            {
                return Err(SettingsError::Lms400Frequency { freq_hz });
            }
            if !(LMS400_MIN_STEP_DEG - MATCH_TOLERANCE..=LMS400_MAX_STEP_DEG + MATCH_TOLERANCE)
                .contains(&step_deg)
            {
                return Err(SettingsError::Lms400Step { step_deg });
            }
            let span = LMS400_STOP_DEG - LMS400_START_DEG;
            let points_per_s = freq_hz * span / step_deg;
            if points_per_s > LMS400_MAX_POINTS_PER_S {
                return Err(SettingsError::Lms400Rate {
                    freq_hz,
                    step_deg,
                    points_per_s,
                    max: LMS400_MAX_POINTS_PER_S,
                });
            }
            Ok(settings(model, freq_hz, step_deg))
        }
    }
}

/// As [`validate`], with an output field `start_deg…stop_deg` inside the model's field.
/// The LMS400 rate cap is still taken over the full 70° field (the mirror sweeps it whatever
/// part is output), which is the conservative reading of the thesis pairs.
pub fn validate_with_field(
    model: Model,
    freq_hz: f64,
    step_deg: f64,
    start_deg: f64,
    stop_deg: f64,
) -> Result<ScanSettings, SettingsError> {
    let mut s = validate(model, freq_hz, step_deg)?;
    let (min_deg, max_deg) = model.field_deg();
    let inside = |a: f64| a >= min_deg - MATCH_TOLERANCE && a <= max_deg + MATCH_TOLERANCE;
    if !(start_deg.is_finite() && stop_deg.is_finite() && inside(start_deg) && inside(stop_deg))
        || stop_deg <= start_deg
    {
        return Err(SettingsError::Field {
            model,
            start_deg,
            stop_deg,
            min_deg,
            max_deg,
        });
    }
    s.start_angle_deg = start_deg;
    s.stop_angle_deg = stop_deg;
    Ok(s)
}

/// Validates the arguments of an `mLMPsetscancfg` request (telegram units) for `model`;
/// what the emulator does before answering with [`SettingsError::scan_config_status`].
pub fn validate_scan_config(model: Model, cfg: &ScanConfig) -> Result<ScanSettings, SettingsError> {
    validate_with_field(
        model,
        f64::from(cfg.scan_frequency_centihz) / 100.0,
        f64::from(cfg.angular_step_1e4deg) / 10_000.0,
        f64::from(cfg.start_angle_1e4deg) / 10_000.0,
        f64::from(cfg.stop_angle_1e4deg) / 10_000.0,
    )
}

impl ScanSettings {
    /// Points in one scan: field / step + 1 (LMS111 50 Hz/0.5°: 541, 25 Hz/0.25°: 1081).
    pub fn points_per_scan(&self) -> u32 {
        let span = self.stop_angle_deg - self.start_angle_deg;
        (span / self.angular_step_deg + 1e-9).floor() as u32 + 1
    }

    /// Measured points per second.
    pub fn points_per_second(&self) -> f64 {
        f64::from(self.points_per_scan()) * self.scan_frequency_hz
    }

    /// Telegram unit: 1/100 Hz.
    pub fn scan_frequency_centihz(&self) -> u32 {
        (self.scan_frequency_hz * 100.0).round() as u32
    }

    /// Telegram unit: 1/10 000 °.
    pub fn angular_step_1e4deg(&self) -> u32 {
        (self.angular_step_deg * 10_000.0).round() as u32
    }

    pub fn start_angle_1e4deg(&self) -> i32 {
        (self.start_angle_deg * 10_000.0).round() as i32
    }

    pub fn stop_angle_1e4deg(&self) -> i32 {
        (self.stop_angle_deg * 10_000.0).round() as i32
    }

    /// The LMS111 `mLMPsetscancfg` arguments (one sector).
    pub fn to_scan_config(&self) -> ScanConfig {
        ScanConfig {
            scan_frequency_centihz: self.scan_frequency_centihz(),
            sectors: 1,
            angular_step_1e4deg: self.angular_step_1e4deg(),
            start_angle_1e4deg: self.start_angle_1e4deg(),
            stop_angle_1e4deg: self.stop_angle_1e4deg(),
        }
    }

    /// The request that applies these settings on the model.
    pub fn to_request(&self) -> Request {
        match self.model {
            Model::Lms111 => Request::SetScanConfig(self.to_scan_config()),
            Model::Lms400 => Request::Lms400SetScanConfig {
                frequency_hz: self.scan_frequency_hz,
                angular_step_deg: self.angular_step_deg,
                start_angle_deg: self.start_angle_deg,
                span_deg: self.stop_angle_deg - self.start_angle_deg,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lms111_pairs() {
        let s = validate(Model::Lms111, 50.0, 0.5).unwrap();
        assert_eq!(s.points_per_scan(), 541);
        assert_eq!(
            s.to_scan_config(),
            ScanConfig {
                scan_frequency_centihz: 5000,
                sectors: 1,
                angular_step_1e4deg: 5000,
                start_angle_1e4deg: -450000,
                stop_angle_1e4deg: 2250000
            }
        );
        assert_eq!(
            validate(Model::Lms111, 25.0, 0.25)
                .unwrap()
                .points_per_scan(),
            1081
        );
        let err = validate(Model::Lms111, 50.0, 0.25).unwrap_err();
        assert_eq!(
            err.to_string(),
            "LMS111 supports 25 Hz/0.25° and 50 Hz/0.5°; 50 Hz/0.25° is not a valid pair"
        );
    }

    #[test]
    fn refusals_map_to_device_status_codes() {
        let status = |m, f, r| validate(m, f, r).unwrap_err().scan_config_status();
        assert_eq!(
            status(Model::Lms111, 50.0, 0.25),
            ScanConfigStatus::ResolutionError
        );
        assert_eq!(
            status(Model::Lms111, 35.0, 0.5),
            ScanConfigStatus::FrequencyError
        );
        assert_eq!(
            status(Model::Lms111, 35.0, 0.1),
            ScanConfigStatus::FrequencyAndResolutionError
        );
        assert_eq!(
            status(Model::Lms400, 500.0, 0.1),
            ScanConfigStatus::FrequencyAndResolutionError
        );
        let cfg = ScanConfig {
            scan_frequency_centihz: 5000,
            sectors: 1,
            angular_step_1e4deg: 5000,
            start_angle_1e4deg: -450000,
            stop_angle_1e4deg: 2250000,
        };
        let s = validate_scan_config(Model::Lms111, &cfg).unwrap();
        assert_eq!(s.to_scan_config(), cfg);
        let wide = ScanConfig {
            stop_angle_1e4deg: 2300000,
            ..cfg
        };
        let err = validate_scan_config(Model::Lms111, &wide).unwrap_err();
        assert_eq!(err.scan_config_status(), ScanConfigStatus::ScanAreaError);
        let narrow = validate_with_field(Model::Lms400, 370.0, 0.25, 60.0, 120.0).unwrap();
        assert_eq!(narrow.points_per_scan(), 241);
    }

    #[test]
    fn lms400_thesis_pairs_pass_and_fast_fine_scans_fail() {
        assert_eq!(
            validate(Model::Lms400, 370.0, 0.25)
                .unwrap()
                .points_per_scan(),
            281
        );
        assert!(validate(Model::Lms400, 500.0, 0.3636).is_ok());
        assert!(validate(Model::Lms400, 200.0, 1.0).is_ok());
        assert!(matches!(
            validate(Model::Lms400, 500.0, 0.1),
            Err(SettingsError::Lms400Rate { .. })
        ));
        assert!(matches!(
            validate(Model::Lms400, 500.0, 0.25),
            Err(SettingsError::Lms400Rate { .. })
        ));
        assert!(matches!(
            validate(Model::Lms400, 600.0, 0.5),
            Err(SettingsError::Lms400Frequency { .. })
        ));
        assert!(matches!(
            validate(Model::Lms400, 300.0, 0.05),
            Err(SettingsError::Lms400Step { .. })
        ));
        assert!(matches!(
            validate(Model::Lms400, f64::NAN, 0.5),
            Err(SettingsError::NotPositive { .. })
        ));
    }
}
