//! The survey configuration (`survey.toml`): which sensors, where, at what settings, and who
//! drives which route. The same file serves the emulator and the real vehicle: a serial
//! sensor's `device` is a path, or `"sim"` to take the emulator's pseudo-terminal from its
//! state file. `samples/survey.toml` documents every field.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::calibration::{Calibration, CalibrationError, OdometerSource, SensorRole};
use crate::run::schema::{Protocol, SensorKind};

/// `device = "sim"`: the path comes from the emulator's state file.
pub const SIM_DEVICE: &str = "sim";

/// The sample survey (`samples/survey.toml`), built in: the default of `roadscan sim --survey`,
/// and the agreed mount of the scanners (docs/mounting.md).
pub const SAMPLE_SURVEY_TOML: &str = include_str!("../samples/survey.toml");
/// What the built-in sample survey is called in messages and run metadata.
pub const SAMPLE_SURVEY_NAME: &str = "samples/survey.toml (built in)";

#[derive(Debug, Error)]
pub enum SurveyError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: sensor {sensor:?}: {message}")]
    Invalid {
        path: PathBuf,
        sensor: String,
        message: String,
    },
    #[error("{path}: {source}")]
    Calibration {
        path: PathBuf,
        source: CalibrationError,
    },
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    #[serde(default)]
    pub operator: Option<String>,
    #[serde(default)]
    pub route: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    /// Close the run cleanly once the file reaches this size.
    #[serde(default)]
    pub max_size_mb: Option<f64>,
    /// Control socket (default `$XDG_RUNTIME_DIR/roadscan/control.sock`).
    #[serde(default)]
    pub socket: Option<PathBuf>,
    /// The lane the vehicle starts the run in, numbered from the road's left border from 1
    /// (recorded in the run as `roadscan.route` `vehicle_lane`: the office numbers lanes from
    /// it where the left border lies in the LMS111's blind sector).
    #[serde(default)]
    pub vehicle_lane: Option<u32>,
    /// Lanes of the road surveyed, counted from its left border (`roadscan.route` `lanes`).
    #[serde(default)]
    pub lanes: Option<u32>,
}

impl RunSection {
    /// The crew's lane setting of this section.
    pub fn lane_setting(&self) -> LaneSetting {
        LaneSetting {
            vehicle_lane: self.vehicle_lane,
            lanes: self.lanes,
        }
    }
}

/// Most lanes a road has in a survey setting (the emulator's scenes allow 1…8; a carriageway
/// of more is surveyed in parts).
pub const MAX_LANES: u32 = 8;
/// `roadscan.route` key of the lane the vehicle starts in (from the left border, from 1).
pub const ROUTE_VEHICLE_LANE: &str = "vehicle_lane";
/// `roadscan.route` key of the road's lane count.
pub const ROUTE_LANES: &str = "lanes";
/// `roadscan.route` key of the road's shoulder, m: from the left border to lane 1's left edge
/// line (the road's layout, from its drawings or a tape). Where the border lies in the
/// LMS111's blind sector, offsets from it rest on this.
pub const ROUTE_LEFT_SHOULDER: &str = "left_shoulder_m";

/// The crew's lane setting: which lane the run starts in and how many lanes the road has,
/// both from the road's left border. It is the crew's input (what they see through the
/// windscreen), written by the recorder from `[run]` and by the emulator from its scene.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LaneSetting {
    pub vehicle_lane: Option<u32>,
    pub lanes: Option<u32>,
}

impl LaneSetting {
    /// Why the setting cannot be (a lane outside 1…[`MAX_LANES`] or beyond the lane count).
    pub fn check(&self) -> Result<(), String> {
        for (key, v) in [("vehicle_lane", self.vehicle_lane), ("lanes", self.lanes)] {
            if let Some(v) = v {
                if !(1..=MAX_LANES).contains(&v) {
                    return Err(format!("{key}: expected 1…{MAX_LANES}, got {v}"));
                }
            }
        }
        if let (Some(v), Some(n)) = (self.vehicle_lane, self.lanes) {
            if v > n {
                return Err(format!("vehicle_lane {v} is beyond lanes = {n}"));
            }
        }
        Ok(())
    }

    /// The `roadscan.route` entries of the setting (none for what is not set).
    pub fn to_metadata(&self) -> Vec<(String, String)> {
        [
            (ROUTE_VEHICLE_LANE, self.vehicle_lane),
            (ROUTE_LANES, self.lanes),
        ]
        .into_iter()
        .filter_map(|(k, v)| Some((k.to_owned(), v?.to_string())))
        .collect()
    }

    /// The setting recorded in a run's `roadscan.route` metadata; an entry that is not a lane
    /// number is an error naming it (the run is outside input).
    pub fn from_metadata(route: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |key: &str| -> Result<Option<u32>, String> {
            route
                .get(key)
                .map(|v| {
                    v.trim().parse::<u32>().map_err(|_| {
                        format!("roadscan.route {key}: expected a lane number, got {v:?}")
                    })
                })
                .transpose()
        };
        let s = Self {
            vehicle_lane: get(ROUTE_VEHICLE_LANE)?,
            lanes: get(ROUTE_LANES)?,
        };
        s.check().map_err(|e| format!("roadscan.route {e}"))?;
        Ok(s)
    }

    /// `self` with `over`'s values where it has them.
    pub fn overridden_by(self, over: LaneSetting) -> Self {
        Self {
            vehicle_lane: over.vehicle_lane.or(self.vehicle_lane),
            lanes: over.lanes.or(self.lanes),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// The emulator's state file (pty paths); default: the emulator's default path.
    #[serde(default)]
    pub state_file: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum LmsModel {
    Lms111,
    Lms400,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LmsDialect {
    #[default]
    ColaB,
    ColaA,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LmsSensor {
    pub name: String,
    pub model: LmsModel,
    /// `host:port` of the scanner (SICK port 2111/2112), or `"sim"`: the emulator's address
    /// from its state file.
    pub address: String,
    #[serde(default)]
    pub dialect: LmsDialect,
    /// Scan frequency to apply; with `resolution_deg`, or neither (keep the device's).
    #[serde(default)]
    pub frequency_hz: Option<f64>,
    #[serde(default)]
    pub resolution_deg: Option<f64>,
}

impl LmsSensor {
    pub fn kind(&self) -> SensorKind {
        match self.model {
            LmsModel::Lms111 => SensorKind::Lms111,
            LmsModel::Lms400 => SensorKind::Lms400,
        }
    }

    pub fn protocol(&self) -> Protocol {
        match self.dialect {
            LmsDialect::ColaB => Protocol::ColaB,
            LmsDialect::ColaA => Protocol::ColaA,
        }
    }
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Parity {
    #[default]
    None,
    Odd,
    Even,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum FlowControl {
    #[default]
    None,
    Software,
    Hardware,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum PpsLine {
    #[default]
    None,
    /// Pulse-per-second on the DCD modem line (the common wiring, gpsd's default).
    Dcd,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SerialSensor {
    pub name: String,
    pub kind: SerialKind,
    pub protocol: SerialProtocol,
    /// Device path (`/dev/ttyUSB0`) or `"sim"`.
    pub device: String,
    #[serde(default = "default_baud")]
    pub baud: u32,
    #[serde(default = "default_data_bits")]
    pub data_bits: u8,
    #[serde(default)]
    pub parity: Parity,
    #[serde(default = "default_stop_bits")]
    pub stop_bits: u8,
    #[serde(default)]
    pub flow_control: FlowControl,
    #[serde(default)]
    pub pps: PpsLine,
    /// The rate the sensor is set to send at (for status and gap detection).
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SerialKind {
    Gps,
    Imu,
    Odometer,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SerialProtocol {
    Nmea,
    Mtdata2,
    Ubx,
    CounterLine,
}

impl SerialSensor {
    pub fn sensor_kind(&self) -> SensorKind {
        match self.kind {
            SerialKind::Gps => SensorKind::Gps,
            SerialKind::Imu => SensorKind::Imu,
            SerialKind::Odometer => SensorKind::Odometer,
        }
    }

    pub fn protocol(&self) -> Protocol {
        match self.protocol {
            SerialProtocol::Nmea => Protocol::Nmea,
            SerialProtocol::Mtdata2 => Protocol::Mtdata2,
            SerialProtocol::Ubx => Protocol::Ubx,
            SerialProtocol::CounterLine => Protocol::CounterLine,
        }
    }

    pub fn from_sim(&self) -> bool {
        self.device == SIM_DEVICE
    }
}

/// A camera, one `[[camera]]` each: its frames recorded as JPEG on `/<name>`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraSensor {
    pub name: String,
    /// `http://host[:port]/path` of an MJPEG stream (`multipart/x-mixed-replace`), or
    /// `"sim"`: the emulator's camera from its state file.
    #[serde(default)]
    pub url: Option<String>,
    /// A V4L2 device (`/dev/video0`) giving Motion-JPEG: recorded with the `v4l2` feature,
    /// refused with why without it.
    #[serde(default)]
    pub device: Option<String>,
    /// The frame rate the camera is set to (status, and frames lost from gaps in its time
    /// stamps).
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

impl CameraSensor {
    /// Where the frames come from, as the run's channel metadata names it.
    pub fn source(&self) -> &str {
        self.url.as_deref().or(self.device.as_deref()).unwrap_or("")
    }

    pub fn from_sim(&self) -> bool {
        self.url.as_deref() == Some(SIM_DEVICE)
    }

    /// Why the entry cannot be recorded from (checked when the survey is read).
    fn check(&self) -> Result<(), String> {
        match (&self.url, &self.device) {
            (Some(_), Some(_)) => Err("give url or device, not both".into()),
            (None, None) => {
                Err("give url = \"http://host:port/path\" (MJPEG over HTTP) or \"sim\"".into())
            }
            (None, Some(d)) if cfg!(feature = "v4l2") => {
                if d.trim().is_empty() {
                    Err("device = \"\": expected a V4L2 device path such as /dev/video0".into())
                } else {
                    Ok(())
                }
            }
            (None, Some(d)) => Err(format!(
                "device = {d:?}: V4L2 capture is not in this build (cargo feature `v4l2`); \
                 serve the camera as MJPEG over HTTP (e.g. mjpg-streamer) and give its url"
            )),
            (Some(u), None) if u == SIM_DEVICE => Ok(()),
            (Some(u), None) => crate::sensors::camera::CameraUrl::parse(u)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        }?;
        match self.rate_hz {
            Some(hz) if !(hz.is_finite() && hz > 0.0) => {
                Err(format!("rate_hz = {hz}: expected a positive frame rate"))
            }
            _ => Ok(()),
        }
    }
}

/// 115 200 Bd: what u-blox, Xsens and the emulator use by default.
fn default_baud() -> u32 {
    115_200
}
/// 8N1 framing, the NMEA 0183 / RS-232 norm.
fn default_data_bits() -> u8 {
    8
}
fn default_stop_bits() -> u8 {
    1
}

/// The whole file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Survey {
    #[serde(default)]
    pub run: RunSection,
    #[serde(default)]
    pub sim: SimSection,
    #[serde(default)]
    pub lms: Vec<LmsSensor>,
    #[serde(default)]
    pub serial: Vec<SerialSensor>,
    #[serde(default)]
    pub camera: Vec<CameraSensor>,
    /// Mounting, lever arms, odometer scale, range bias per sensor name, as written; typed by
    /// [`Survey::calibration`] (`crate::calibration`).
    #[serde(default)]
    pub calibration: toml::Table,
    /// The real-time road monitor and its alarms.
    #[serde(default)]
    pub monitor: MonitorSection,
}

/// `[monitor]`: thresholds of the real-time road monitor (the console shows them).
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MonitorSection {
    /// Marker-fade alarm when a marking's fade index (0 fresh … 1 gone) exceeds this;
    /// default 0.5 (`monitor::fade::FadeConfig`).
    #[serde(default)]
    pub fade_alarm_above: Option<f64>,
    /// Largest acceptable gap between LMS400 scans along the road, mm (console warning).
    #[serde(default)]
    pub max_scan_gap_mm: Option<f64>,
}

impl Survey {
    /// What each named sensor of the `[[lms]]`, `[[serial]]` and `[[camera]]` lists is.
    pub fn sensor_roles(&self) -> BTreeMap<String, SensorRole> {
        let lms = self
            .lms
            .iter()
            .map(|l| (l.name.clone(), SensorRole::Scanner(l.model)));
        let serial = self.serial.iter().map(|s| {
            let role = match s.kind {
                SerialKind::Gps => SensorRole::Gnss,
                SerialKind::Imu => SensorRole::Imu,
                SerialKind::Odometer => SensorRole::Odometer(match s.protocol {
                    SerialProtocol::Ubx => Some(OdometerSource::UbxEsf),
                    SerialProtocol::CounterLine => Some(OdometerSource::CounterLine),
                    _ => None,
                }),
            };
            (s.name.clone(), role)
        });
        let cameras = self
            .camera
            .iter()
            .map(|c| (c.name.clone(), SensorRole::Camera));
        lms.chain(serial).chain(cameras).collect()
    }

    /// The `[calibration]` typed: every `[[lms]]` scanner listed with its model (and its
    /// mount, when the table gives one).
    pub fn calibration(&self) -> Result<Calibration, CalibrationError> {
        let mut cal = crate::calibration::from_table(&self.calibration, &self.sensor_roles())?;
        for l in &self.lms {
            cal.scanners
                .entry(l.name.clone())
                .or_insert(crate::calibration::Scanner {
                    model: l.model,
                    mount: None,
                    range_bias: None,
                });
        }
        Ok(cal)
    }
}

/// A loaded survey and the text it came from (recorded verbatim in the run).
#[derive(Debug, Clone)]
pub struct SurveyFile {
    pub path: PathBuf,
    pub text: String,
    pub survey: Survey,
    /// Its `[calibration]`, typed (what the run's `roadscan.calibration` records).
    pub calibration: Calibration,
}

impl SurveyFile {
    /// The built-in sample survey ([`SAMPLE_SURVEY_TOML`]).
    pub fn sample() -> Result<Self, SurveyError> {
        Self::from_text(
            PathBuf::from(SAMPLE_SURVEY_NAME),
            SAMPLE_SURVEY_TOML.to_owned(),
        )
    }

    /// A survey from its text (`path` names it in errors and in the run).
    pub fn from_text(path: PathBuf, text: String) -> Result<Self, SurveyError> {
        let survey = parse(&text, &path)?;
        let calibration = survey
            .calibration()
            .map_err(|source| SurveyError::Calibration {
                path: path.clone(),
                source,
            })?;
        Ok(Self {
            path,
            text,
            survey,
            calibration,
        })
    }

    pub fn load(path: &Path) -> Result<Self, SurveyError> {
        let text = std::fs::read_to_string(path).map_err(|source| SurveyError::Read {
            path: path.into(),
            source,
        })?;
        Self::from_text(path.into(), text)
    }
}

/// Parses and checks a survey file's text (`path` only names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Survey, SurveyError> {
    let survey: Survey = toml::from_str(text).map_err(|e| SurveyError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    let invalid = |sensor: &str, message: String| SurveyError::Invalid {
        path: path.into(),
        sensor: sensor.to_owned(),
        message,
    };
    let mut names = std::collections::HashSet::new();
    let all = survey
        .lms
        .iter()
        .map(|l| l.name.as_str())
        .chain(survey.serial.iter().map(|s| s.name.as_str()))
        .chain(survey.camera.iter().map(|c| c.name.as_str()));
    for name in all {
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(invalid(name, "names are letters, digits and _".into()));
        }
        if !names.insert(name) {
            return Err(invalid(name, "name used twice".into()));
        }
    }
    survey
        .run
        .lane_setting()
        .check()
        .map_err(|message| SurveyError::Parse {
            path: path.into(),
            message: format!("[run] {message}"),
        })?;
    for l in &survey.lms {
        if l.frequency_hz.is_some() != l.resolution_deg.is_some() {
            return Err(invalid(
                &l.name,
                "give frequency_hz and resolution_deg together, or neither".into(),
            ));
        }
    }
    for s in &survey.serial {
        if !(5..=8).contains(&s.data_bits) || !(1..=2).contains(&s.stop_bits) || s.baud == 0 {
            return Err(invalid(
                &s.name,
                format!(
                    "framing {} Bd {}{}: data bits 5–8, stop bits 1–2",
                    s.baud, s.data_bits, s.stop_bits
                ),
            ));
        }
    }
    for c in &survey.camera {
        c.check().map_err(|m| invalid(&c.name, m))?;
    }
    Ok(survey)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_survey_parses() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/survey.toml");
        let f = SurveyFile::load(&path).unwrap();
        let s = &f.survey;
        assert!(s.lms.iter().any(|l| l.model == LmsModel::Lms111));
        assert!(s.serial.iter().any(|l| l.kind == SerialKind::Gps));
        let (name, m) = f.calibration.scanner_mount(LmsModel::Lms111).unwrap();
        assert_eq!((name, m.z_m, m.roll_deg), ("lms111", 2.3, 98.0));
        assert_eq!(f.calibration.ticks_per_m(), Some(50.0));
        let on_disk = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/survey.toml");
        assert_eq!(SurveyFile::load(&on_disk).unwrap().text, SAMPLE_SURVEY_TOML);
    }

    #[test]
    fn a_bad_calibration_value_names_the_file_and_key() {
        let text = "[[lms]]\nname='roof'\nmodel='lms111'\naddress='x'\n\
                    [calibration.roof]\ny_m=0\nz_m=2\nroll_deg='up'";
        let e = SurveyFile::from_text("s.toml".into(), text.into()).unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("s.toml") && e.contains("calibration.roof.roll_deg: expected a number"),
            "{e}"
        );
    }

    #[test]
    fn bad_files_name_the_problem() {
        let p = Path::new("x.toml");
        let e = parse("[[lms]]\nname='a'\nmodel='lms999'\naddress='x'", p).unwrap_err();
        assert!(e.to_string().contains("x.toml"), "{e}");
        let dup = "[[lms]]\nname='a'\nmodel='lms111'\naddress='x'\n[[serial]]\nname='a'\nkind='gps'\nprotocol='nmea'\ndevice='sim'";
        assert!(parse(dup, p).unwrap_err().to_string().contains("twice"));
        let half = "[[lms]]\nname='a'\nmodel='lms111'\naddress='x'\nfrequency_hz=50";
        assert!(parse(half, p).unwrap_err().to_string().contains("together"));
        let e = parse("[run]\nvehicle_lane = 3\nlanes = 2", p).unwrap_err();
        assert!(e.to_string().contains("[run] vehicle_lane 3"), "{e}");
        let e = parse("[run]\nvehicle_lane = 0", p).unwrap_err();
        assert!(e.to_string().contains("vehicle_lane: expected 1"), "{e}");
    }

    #[test]
    fn cameras_are_named_with_their_stream_and_calibration() {
        let text = "[[camera]]\nname = 'front'\nurl = 'http://10.0.0.9:8080/?action=stream'\nrate_hz = 10\n\
                    [calibration.front]\nwidth_px = 800\nheight_px = 600\nfx_px = 700.0\n\
                    x_m = 1.5\nz_m = 2.4\npitch_deg = 10";
        let f = SurveyFile::from_text("s.toml".into(), text.into()).unwrap();
        let c = &f.survey.camera[0];
        assert_eq!(
            (c.source(), c.rate_hz),
            ("http://10.0.0.9:8080/?action=stream", Some(10.0))
        );
        let cal = &f.calibration.cameras["front"];
        assert_eq!((cal.width_px, cal.fx_px), (Some(800), Some(700.0)));
        assert_eq!(cal.mount.map(|m| m.pitch_deg), Some(10.0));
        let p = Path::new("x.toml");
        let v4l2 = parse("[[camera]]\nname = 'c'\ndevice = '/dev/video0'", p);
        if cfg!(feature = "v4l2") {
            assert_eq!(
                v4l2.map(|s| s.camera[0].source().to_owned())
                    .ok()
                    .as_deref(),
                Some("/dev/video0")
            );
            assert!(parse("[[camera]]\nname = 'c'\ndevice = ' '", p).is_err());
        } else {
            let e = v4l2.unwrap_err();
            assert!(
                e.to_string().contains("V4L2 capture is not in this build"),
                "{e}"
            );
        }
        let e = parse("[[camera]]\nname = 'c'\nurl = 'rtsp://cam/'", p).unwrap_err();
        assert!(
            e.to_string().contains("sensor \"c\"") && e.to_string().contains("http://"),
            "{e}"
        );
        let e = parse("[[camera]]\nname = 'c'", p).unwrap_err();
        assert!(e.to_string().contains("give url"), "{e}");
        let e = parse("[[camera]]\nname = 'gps'\nurl = 'sim'\n[[serial]]\nname='gps'\nkind='gps'\nprotocol='nmea'\ndevice='sim'", p).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
    }

    /// The commented-out camera of samples/survey.toml is a working example.
    #[test]
    fn the_sample_surveys_camera_example_parses_when_uncommented() {
        let mut text = String::new();
        let mut on = false;
        for line in SAMPLE_SURVEY_TOML.lines() {
            if line == "# [[camera]]" || line == "# [calibration.camera]" {
                on = true;
            }
            if on && !line.starts_with("# ") {
                on = false;
            }
            text.push_str(if on { &line[2..] } else { line });
            text.push('\n');
        }
        let f = SurveyFile::from_text("s.toml".into(), text).unwrap();
        assert_eq!(f.survey.camera[0].url.as_deref(), Some(SIM_DEVICE));
        let c = &f.calibration.cameras["camera"];
        assert_eq!(
            (c.width_px, c.height_px, c.distortion.len()),
            (Some(800), Some(600), 5)
        );
        assert_eq!(c.mount.map(|m| m.pitch_deg), Some(10.0));
    }

    #[test]
    fn the_lane_setting_round_trips_through_the_route_metadata() {
        let s = parse("[run]\nvehicle_lane = 2\nlanes = 3", Path::new("x.toml")).unwrap();
        let set = s.run.lane_setting();
        assert_eq!(
            set,
            LaneSetting {
                vehicle_lane: Some(2),
                lanes: Some(3)
            }
        );
        let meta: BTreeMap<String, String> = set.to_metadata().into_iter().collect();
        assert_eq!(LaneSetting::from_metadata(&meta), Ok(set));
        assert_eq!(
            LaneSetting::from_metadata(&BTreeMap::new()),
            Ok(LaneSetting::default())
        );
        let bad = BTreeMap::from([("vehicle_lane".to_owned(), "left".to_owned())]);
        let e = LaneSetting::from_metadata(&bad).unwrap_err();
        assert!(e.contains("vehicle_lane") && e.contains("left"), "{e}");
        let over = LaneSetting {
            vehicle_lane: Some(1),
            lanes: None,
        };
        assert_eq!(set.overridden_by(over).vehicle_lane, Some(1));
        assert_eq!(set.overridden_by(over).lanes, Some(3));
    }
}
