//! Emulator configuration (`roadscan sim --config sim.toml`): scanners, addresses, mounts, scene.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use super::raycast::Mount;
use super::slice::{FlatRoad, Point};
use crate::sensors::lms::device::Model;

/// Errors reading an emulator configuration file.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read emulator config {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("emulator config {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("emulator config {path}: scanner {index} ({model:?}): {field} = {value} out of range {expected}")]
    OutOfRange {
        path: PathBuf,
        index: usize,
        model: ScannerModel,
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
}

/// The scanner models the emulator can play.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScannerModel {
    Lms111,
    Lms400,
}

/// Whole emulator configuration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Seed of the range noise; the same seed gives the same scans.
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub scene: FlatRoad,
    #[serde(default)]
    pub lms: Vec<ScannerConfig>,
}

fn default_seed() -> u64 {
    1
}

/// One emulated scanner.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScannerConfig {
    pub model: ScannerModel,
    /// Address to listen on; port 0 picks a free port.
    pub listen: SocketAddr,
    /// Where the scanner sits; default: the model's usual mount (see [`ScannerConfig::new`]).
    pub mount: Option<MountConfig>,
    /// Standard deviation of the range noise, mm; default: the model's statistical error.
    pub noise_sigma_mm: Option<f64>,
}

/// Mount of a scanner in the cross-section (see [`Mount`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountConfig {
    pub lateral_m: f64,
    pub height_m: f64,
    pub rotation_deg: f64,
}

/// Height of the sensor frame above the road, m (DESIGN.md "Mounting", thesis ISF).
pub const FRAME_HEIGHT_M: f64 = 2.3;
/// Horizontal distance of the LMS400 from the LMS111, m (DESIGN.md "Mounting").
pub const LMS400_LATERAL_OFFSET_M: f64 = 0.648;
/// LMS400 below the LMS111 after calibration, m (DESIGN.md "Mounting").
pub const LMS400_VERTICAL_OFFSET_M: f64 = 0.0335;
/// Statistical range error of the LMS111 as measured in the thesis, mm (reference §7).
pub const LMS111_NOISE_SIGMA_MM: f64 = 12.0;
/// Statistical range error of the LMS400 as measured in the thesis, mm (reference §7).
pub const LMS400_NOISE_SIGMA_MM: f64 = 3.0;

impl From<Model> for ScannerModel {
    fn from(model: Model) -> Self {
        match model {
            Model::Lms111 => ScannerModel::Lms111,
            Model::Lms400 => ScannerModel::Lms400,
        }
    }
}

impl ScannerModel {
    /// The protocol's model.
    pub fn model(self) -> Model {
        match self {
            ScannerModel::Lms111 => Model::Lms111,
            ScannerModel::Lms400 => Model::Lms400,
        }
    }

    /// The default mount: LMS111 upright at frame height (device 90° straight up); LMS400
    /// upside down beside it, looking at the road surface (device 90° straight down).
    pub fn default_mount(self) -> MountConfig {
        match self {
            ScannerModel::Lms111 => MountConfig {
                lateral_m: 0.0,
                height_m: FRAME_HEIGHT_M,
                rotation_deg: 0.0,
            },
            ScannerModel::Lms400 => MountConfig {
                lateral_m: LMS400_LATERAL_OFFSET_M,
                height_m: FRAME_HEIGHT_M - LMS400_VERTICAL_OFFSET_M,
                rotation_deg: 180.0,
            },
        }
    }

    pub fn default_noise_sigma_mm(self) -> f64 {
        match self {
            ScannerModel::Lms111 => LMS111_NOISE_SIGMA_MM,
            ScannerModel::Lms400 => LMS400_NOISE_SIGMA_MM,
        }
    }
}

impl ScannerConfig {
    /// A scanner with the model's default mount and noise.
    pub fn new(model: ScannerModel, listen: SocketAddr) -> Self {
        Self {
            model,
            listen,
            mount: None,
            noise_sigma_mm: None,
        }
    }

    pub fn mount(&self) -> Mount {
        let m = self.mount.unwrap_or(self.model.default_mount());
        Mount {
            position: Point {
                y_m: m.lateral_m,
                z_m: m.height_m,
            },
            rotation_deg: m.rotation_deg,
        }
    }

    pub fn noise_sigma_mm(&self) -> f64 {
        self.noise_sigma_mm
            .unwrap_or(self.model.default_noise_sigma_mm())
    }
}

impl SimConfig {
    /// Parses a configuration text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let config: SimConfig = toml::from_str(text).map_err(|source| ConfigError::Parse {
            path: path.to_path_buf(),
            source: Box::new(source),
        })?;
        for (index, scanner) in config.lms.iter().enumerate() {
            let sigma = scanner.noise_sigma_mm();
            if !(0.0..=1000.0).contains(&sigma) {
                return Err(ConfigError::OutOfRange {
                    path: path.to_path_buf(),
                    index,
                    model: scanner.model,
                    field: "noise_sigma_mm",
                    value: sigma,
                    expected: "0…1000",
                });
            }
        }
        Ok(config)
    }

    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_sample_parses() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/sim.toml");
        let config = SimConfig::load(&path).unwrap();
        assert_eq!(config.lms.len(), 2);
        assert_eq!(config.lms[0].model, ScannerModel::Lms111);
        assert_eq!(config.lms[1].model, ScannerModel::Lms400);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let path = Path::new("x.toml");
        let err = SimConfig::parse(
            "[[lms]]\nmodel = \"lms999\"\nlisten = \"127.0.0.1:1\"",
            path,
        )
        .unwrap_err();
        assert!(err.to_string().contains("x.toml"), "{err}");
        let err = SimConfig::parse(
            "[[lms]]\nmodel = \"lms111\"\nlisten = \"127.0.0.1:1\"\nnoise_sigma_mm = -1",
            path,
        )
        .unwrap_err();
        assert!(err.to_string().contains("noise_sigma_mm"), "{err}");
    }
}
