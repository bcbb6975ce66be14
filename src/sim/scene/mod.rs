//! Scene files: a road described by chainage, with everything the emulator's sensors can see.
//!
//! A scene is TOML (`samples/scenes/*.toml`, documented in `samples/scenes/README.md`):
//! the route (straights, curves, grades), the cross-section along it (lanes, lines, kerbs,
//! medians, walls), surface markings, overhead structures, surface roughness per wheel path,
//! GPS outage zones and the vehicle's lane and speed profile.
//!
//! Frames (all metres):
//! * road frame: chainage `s` along the route's reference line, which is the road's **left
//!   border**; lateral offset `u` from that border, positive to the right; height `z` above
//!   the nominal road surface, measured perpendicular to the road;
//! * vehicle frame: x forward, y left, z up (ISO 8855);
//! * world frame: local east-north-up around the scene's [`Origin`], reported as WGS-84.

pub mod cross_section;
pub mod markings;
pub mod route;
pub mod slicing;
pub mod structures;
pub mod surface;

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

pub use cross_section::{CrossSectionSpec, Layout};
pub use markings::Marking;
pub use route::{Route, RouteSegment};
pub use structures::{Structure, StructureKind};
pub use surface::{SurfaceSpec, WheelPaths};

/// Why a scene cannot be used; each names the file and the field.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("cannot read scene {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("scene {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("scene {path}: {field}: expected {expected}, got {got}")]
    Invalid {
        path: PathBuf,
        field: String,
        expected: &'static str,
        got: String,
    },
    #[error("scene {path}: {field}: profile file: {source}")]
    Profile {
        path: PathBuf,
        field: String,
        source: Box<crate::profile::ProfileError>,
    },
}

/// Where the route starts on the globe and which way it heads.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Ellipsoidal height of the road at chainage 0, m.
    pub height_m: f64,
    /// Initial heading, degrees clockwise from true north.
    pub heading_deg: f64,
}

impl Default for Origin {
    /// Moore Park, Sydney (the thesis' tunnel), heading north.
    fn default() -> Self {
        Self {
            lat_deg: -33.8925,
            lon_deg: 151.2210,
            height_m: 40.0,
            heading_deg: 0.0,
        }
    }
}

/// A zone without GPS fix (tunnels lose the fix on their own).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outage {
    pub from_m: f64,
    pub to_m: f64,
}

/// The vehicle: which lane, how fast, and its geometry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Lane driven, numbered from the left from 1.
    pub lane: u32,
    /// Speed profile: `[chainage_m, speed_kmh]` points, linear in between, held at the ends.
    pub speed_kmh: Vec<[f64; 2]>,
    /// Distance between axles, m (a survey van: 3.0 m).
    #[serde(default = "default_wheelbase_m")]
    pub wheelbase_m: f64,
    /// Distance between the wheel paths, m (1.7 m: the wheel-path spacing used for IRI).
    #[serde(default = "default_track_m")]
    pub track_m: f64,
}

fn default_wheelbase_m() -> f64 {
    3.0
}
fn default_track_m() -> f64 {
    1.7
}

/// One scene file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Start of the simulated survey, UTC, `YYYY-MM-DDThh:mm:ssZ`.
    #[serde(default = "default_start")]
    pub start_utc: String,
    #[serde(default)]
    pub origin: Origin,
    pub route: Vec<RouteSegment>,
    pub cross_section: Vec<CrossSectionSpec>,
    #[serde(default)]
    pub markings: Vec<Marking>,
    #[serde(default)]
    pub structures: Vec<Structure>,
    #[serde(default)]
    pub surface: Vec<SurfaceSpec>,
    #[serde(default)]
    pub gps_outages: Vec<Outage>,
    pub vehicle: VehicleSpec,
    /// The emulated camera (`[camera]`; none without the table).
    #[serde(default)]
    pub camera: Option<crate::sim::camera::CameraSpec>,
    /// Directory of the scene file: profile files are found relative to it.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The file, for error messages.
    #[serde(skip)]
    pub path: PathBuf,
}

fn default_start() -> String {
    "2026-03-02T01:00:00Z".to_owned()
}

impl Scene {
    /// Parses and validates a scene text; `path` names it in errors and anchors profile files.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let mut scene: Scene = toml::from_str(text).map_err(|source| SceneError::Parse {
            path: path.to_path_buf(),
            source: Box::new(source),
        })?;
        scene.path = path.to_path_buf();
        scene.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        scene.validate()?;
        Ok(scene)
    }

    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// An error naming `field` in this scene.
    pub fn invalid(&self, field: String, expected: &'static str, got: impl ToString) -> SceneError {
        SceneError::Invalid {
            path: self.path.clone(),
            field,
            expected,
            got: got.to_string(),
        }
    }

    /// Length of the route, m.
    pub fn length_m(&self) -> f64 {
        self.route.iter().map(RouteSegment::length_m).sum()
    }

    /// Seconds since the Unix epoch of `start_utc`.
    pub fn start_unix_s(&self) -> Result<i64, SceneError> {
        parse_utc(&self.start_utc).ok_or_else(|| {
            self.invalid("start_utc".into(), "YYYY-MM-DDThh:mm:ssZ", &self.start_utc)
        })
    }

    fn validate(&self) -> Result<(), SceneError> {
        if self.route.is_empty() {
            return Err(self.invalid("route".into(), "at least one segment", "none"));
        }
        for (i, seg) in self.route.iter().enumerate() {
            seg.validate(self, i)?;
        }
        if self.cross_section.is_empty() {
            return Err(self.invalid("cross_section".into(), "at least one section", "none"));
        }
        for (i, cs) in self.cross_section.iter().enumerate() {
            cs.validate(self, i)?;
        }
        for (i, m) in self.markings.iter().enumerate() {
            m.validate(self, i)?;
        }
        for (i, st) in self.structures.iter().enumerate() {
            st.validate(self, i)?;
        }
        for (i, sf) in self.surface.iter().enumerate() {
            sf.validate(self, i)?;
        }
        for (i, o) in self.gps_outages.iter().enumerate() {
            if !(o.from_m.is_finite() && o.to_m > o.from_m) {
                return Err(self.invalid(
                    format!("gps_outages[{i}]"),
                    "from_m < to_m",
                    format!("{}…{}", o.from_m, o.to_m),
                ));
            }
        }
        let v = &self.vehicle;
        if v.speed_kmh.is_empty()
            || v.speed_kmh
                .iter()
                .any(|p| !(p[1] > 0.0 && p[1] < 300.0 && p[0].is_finite()))
        {
            return Err(self.invalid(
                "vehicle.speed_kmh".into(),
                "[chainage_m, speed 0 < km/h < 300] points",
                format!("{:?}", v.speed_kmh),
            ));
        }
        if v.speed_kmh.windows(2).any(|w| w[1][0] <= w[0][0]) {
            return Err(self.invalid(
                "vehicle.speed_kmh".into(),
                "increasing chainages",
                format!("{:?}", v.speed_kmh),
            ));
        }
        let lanes = self
            .cross_section
            .iter()
            .map(|c| c.lanes)
            .min()
            .unwrap_or(0);
        if v.lane == 0 || v.lane > lanes {
            return Err(self.invalid(
                "vehicle.lane".into(),
                "a lane number 1…lanes (every section)",
                v.lane,
            ));
        }
        for (name, x) in [
            ("vehicle.wheelbase_m", v.wheelbase_m),
            ("vehicle.track_m", v.track_m),
        ] {
            if !(x > 0.1 && x < 10.0) {
                return Err(self.invalid(name.into(), "0.1…10 m", x));
            }
        }
        if let Some(c) = &self.camera {
            c.validate(self)?;
        }
        self.start_unix_s()?;
        Ok(())
    }

    /// The cross-section spec in force at chainage `s_m` (the last one starting at or before it).
    pub fn section_at(&self, s_m: f64) -> &CrossSectionSpec {
        let mut current = &self.cross_section[0];
        for cs in &self.cross_section {
            if cs.from_m <= s_m {
                current = cs;
            }
        }
        current
    }

    /// The structure over chainage `s_m`, if any.
    pub fn structure_at(&self, s_m: f64) -> Option<&Structure> {
        self.structures.iter().find(|st| st.covers(s_m))
    }

    /// No GPS fix at `s_m`: an outage zone or a tunnel.
    pub fn gps_blocked(&self, s_m: f64) -> bool {
        self.gps_outages
            .iter()
            .any(|o| (o.from_m..=o.to_m).contains(&s_m))
            || self
                .structures
                .iter()
                .any(|st| st.kind == StructureKind::Tunnel && st.covers(s_m))
    }
}

/// Seconds since the Unix epoch of `YYYY-MM-DDThh:mm:ssZ`.
pub fn parse_utc(text: &str) -> Option<i64> {
    let b = text.as_bytes();
    if b.len() != 20
        || b[4] != b'-'
        || b[7] != b'-'
        || b[10] != b'T'
        || b[13] != b':'
        || b[16] != b':'
        || b[19] != b'Z'
    {
        return None;
    }
    let n = |a: usize, e: usize| text.get(a..e)?.parse::<i64>().ok();
    let (y, m, d) = (n(0, 4)?, n(5, 7)?, n(8, 10)?);
    let (hh, mm, ss) = (n(11, 13)?, n(14, 16)?, n(17, 19)?);
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) || hh > 23 || mm > 59 || ss > 60 {
        return None;
    }
    crate::civil_time::unix_seconds(crate::civil_time::CivilTime {
        year: y,
        month: m as u8,
        day: d as u8,
        hour: hh as u8,
        minute: mm as u8,
        second: ss as u8,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_parses_to_unix_seconds() {
        // 2026-03-02T01:00:00Z: 20 514 days after 1970-01-01 (date(1) says so).
        assert_eq!(parse_utc("1970-01-01T00:00:00Z"), Some(0));
        assert_eq!(parse_utc("2000-03-01T00:00:00Z"), Some(951_868_800));
        assert_eq!(parse_utc("2026-03-02T01:00:00Z"), Some(1_772_413_200));
        assert_eq!(parse_utc("2026-13-02T01:00:00Z"), None);
    }

    #[test]
    fn errors_name_the_field() {
        let text = r#"
name = "x"
[[route]]
kind = "straight"
length_m = -5
[[cross_section]]
from_m = 0
lanes = 2
[vehicle]
lane = 1
speed_kmh = [[0, 50]]
"#;
        let err = Scene::parse(text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("route[0].length_m") && err.contains("x.toml"),
            "{err}"
        );
        let err = Scene::parse(
            &text.replace("-5", "100").replace("lane = 1", "lane = 3"),
            Path::new("x.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("vehicle.lane"), "{err}");
    }
}
