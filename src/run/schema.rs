//! The run-file contract: channel topics, message encodings, metadata and event names.
//!
//! A run is one MCAP file (<https://mcap.dev/spec>) with profile [`PROFILE`]. Nothing in a run
//! is only decoded: every sensor channel carries the bytes as they came off the wire, so any
//! later decoder can re-derive everything.
//!
//! | topic | encoding | one message is | log time | publish time |
//! |---|---|---|---|---|
//! | `/<sensor>` e.g. `/lms111`, `/gps` | the sensor's [`Protocol::encoding`] | one telegram/sentence/frame, bytes as received (NMEA with its CR LF) | host receive time, UTC ns | sensor's own time (ns) where it has one, else the log time |
//! | `/<sensor>` of a camera, e.g. `/camera` | `jpeg` | one frame, a whole JPEG image as received | host receive time | the camera's exposure time stamp (UTC ns) where it sends one, else the log time |
//! | `/<sensor>/unframed` | `octets` | bytes between frames (junk, bad checksums), as received | host receive time | = log time |
//! | `/events` | `json` | one [`Event`] | host time | = log time |
//! | `/timesync` | `json` | one clock estimate (see `timesync`) | host time | = log time |
//!
//! Channel metadata: `kind` (the [`SensorKind`] name), `protocol`, `source` (address or
//! device path), `configured_rate_hz` where known. Metadata records are named by the
//! `META_*` constants; each holds string keys, the survey configuration also in full
//! (`toml` key).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// MCAP header profile of roadscan runs.
pub const PROFILE: &str = "roadscan";
/// Topic of the event channel.
pub const EVENTS_TOPIC: &str = "/events";
/// Topic of the time-alignment channel.
pub const TIMESYNC_TOPIC: &str = "/timesync";
/// Suffix of a sensor's unframed-bytes channel.
pub const UNFRAMED_SUFFIX: &str = "/unframed";
/// Encoding of JSON channels ([MCAP registry, well-known message encodings]).
pub const JSON_ENCODING: &str = "json";
/// Encoding of opaque byte runs.
pub const OCTETS_ENCODING: &str = "octets";

/// Metadata: the survey configuration (`toml`: the file as read, plus `path`).
pub const META_SURVEY: &str = "roadscan.survey";
/// Metadata: calibration (mounts, lever arms) as `key = value` strings from the survey file.
pub const META_CALIBRATION: &str = "roadscan.calibration";
/// Metadata: software (`name`, `version`, `profile`).
pub const META_SOFTWARE: &str = "roadscan.software";
/// Metadata: operator (`name`).
pub const META_OPERATOR: &str = "roadscan.operator";
/// Metadata: route (`name`, `description`).
pub const META_ROUTE: &str = "roadscan.route";
/// Metadata written when the run closes: final time-alignment estimates (clock → JSON).
pub const META_TIMESYNC: &str = "roadscan.timesync";
/// Metadata written when the run closes: per-sensor counters (sensor → JSON).
pub const META_COUNTERS: &str = "roadscan.counters";

/// Channel metadata keys.
pub const CH_KIND: &str = "kind";
pub const CH_PROTOCOL: &str = "protocol";
pub const CH_SOURCE: &str = "source";
pub const CH_CONFIGURED_RATE_HZ: &str = "configured_rate_hz";

/// What a sensor is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    Lms111,
    Lms400,
    Gps,
    Imu,
    Odometer,
    /// A camera whose frames are JPEG images (MJPEG over HTTP, V4L2 MJPG).
    Camera,
}

impl SensorKind {
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Lms111 => "lms111",
            SensorKind::Lms400 => "lms400",
            SensorKind::Gps => "gps",
            SensorKind::Imu => "imu",
            SensorKind::Odometer => "odometer",
            SensorKind::Camera => "camera",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [
            SensorKind::Lms111,
            SensorKind::Lms400,
            SensorKind::Gps,
            SensorKind::Imu,
            SensorKind::Odometer,
            SensorKind::Camera,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }
}

/// Wire protocol of a channel's bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// SICK CoLa-B frames (STX STX STX STX, u32 length, payload, XOR) [SICK telegram listing].
    ColaB,
    /// SICK CoLa-A frames (STX payload ETX).
    ColaA,
    /// NMEA 0183 sentences, each with its line end.
    Nmea,
    /// Xsens Xbus frames carrying MTData2.
    Mtdata2,
    /// u-blox UBX frames (sync, class, id, length, payload, Fletcher checksum).
    Ubx,
    /// The plain odometer counter line `$PRSODO,…*hh` (NMEA framing).
    CounterLine,
    /// One complete JPEG image a message, SOI (FF D8) to EOI (FF D9), bytes as received
    /// (ITU-T T.81 Annex B); MJPEG frames may omit the Huffman tables (RFC 2435 §3.1.9 /
    /// the USB video class MJPEG payload), readers fill in the standard ones.
    Jpeg,
}

impl Protocol {
    /// MCAP message encoding of the channel.
    pub fn encoding(self) -> &'static str {
        match self {
            Protocol::ColaB => "sick-cola-b",
            Protocol::ColaA => "sick-cola-a",
            Protocol::Nmea => "nmea0183",
            Protocol::Mtdata2 => "xsens-xbus",
            Protocol::Ubx => "ublox-ubx",
            Protocol::CounterLine => "roadscan-counter-line",
            Protocol::Jpeg => "jpeg",
        }
    }

    pub fn from_encoding(encoding: &str) -> Option<Self> {
        [
            Protocol::ColaB,
            Protocol::ColaA,
            Protocol::Nmea,
            Protocol::Mtdata2,
            Protocol::Ubx,
            Protocol::CounterLine,
            Protocol::Jpeg,
        ]
        .into_iter()
        .find(|p| p.encoding() == encoding)
    }

    pub fn name(self) -> &'static str {
        match self {
            Protocol::ColaB => "cola-b",
            Protocol::ColaA => "cola-a",
            Protocol::Nmea => "nmea",
            Protocol::Mtdata2 => "mtdata2",
            Protocol::Ubx => "ubx",
            Protocol::CounterLine => "counter-line",
            Protocol::Jpeg => "jpeg",
        }
    }
}

/// Topic of a sensor's raw channel.
pub fn sensor_topic(sensor: &str) -> String {
    format!("/{sensor}")
}

/// Topic of a sensor's unframed-bytes channel.
pub fn unframed_topic(sensor: &str) -> String {
    format!("/{sensor}{UNFRAMED_SUFFIX}")
}

/// Channel metadata of a sensor's raw channel.
pub fn sensor_channel_metadata(
    kind: SensorKind,
    protocol: Protocol,
    source: &str,
    configured_rate_hz: Option<f64>,
) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert(CH_KIND.to_owned(), kind.name().to_owned());
    m.insert(CH_PROTOCOL.to_owned(), protocol.name().to_owned());
    m.insert(CH_SOURCE.to_owned(), source.to_owned());
    if let Some(hz) = configured_rate_hz {
        m.insert(CH_CONFIGURED_RATE_HZ.to_owned(), hz.to_string());
    }
    m
}

/// Kinds of event records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The run started (first record of `/events`).
    RunStart,
    /// The run is being closed cleanly.
    RunStop,
    /// Operator mark (bridge start, km post, …): its `text` says what.
    Mark,
    /// An alarm raised by the monitor or the recorder.
    Alarm,
    SensorConnected,
    SensorDisconnected,
    /// Telegrams missing (counter jump) or a silent link: `count`/`duration_ns` say how much.
    Gap,
    /// Bytes that did not frame on a serial line (`count` bytes).
    Garbage,
    /// A sensor or the recorder was reconfigured.
    ConfigChange,
    /// The recorder stopped because of an error (disk full, write error).
    Error,
}

/// One event record (the JSON of an `/events` message).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub kind: EventKind,
    /// Operator's label for marks (`bridge_start`); free text otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub text: String,
    /// Missing telegrams or garbage bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Length of a gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_ns: Option<u64>,
    /// Odometer distance since the recorder started, m (the recorder stamps it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chainage_m: Option<f64>,
    /// Last GPS position, WGS84 degrees (the recorder stamps it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon_deg: Option<f64>,
    /// What an alarm measured (marker fade: lateral position, remission, fade index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<serde_json::Value>,
}

impl Event {
    pub fn new(kind: EventKind, text: impl Into<String>) -> Self {
        Self {
            kind,
            label: None,
            sensor: None,
            text: text.into(),
            count: None,
            duration_ns: None,
            chainage_m: None,
            lat_deg: None,
            lon_deg: None,
            detail: None,
        }
    }

    #[must_use]
    pub fn sensor(mut self, sensor: &str) -> Self {
        self.sensor = Some(sensor.to_owned());
        self
    }

    #[must_use]
    pub fn count(mut self, count: u64) -> Self {
        self.count = Some(count);
        self
    }

    #[must_use]
    pub fn label(mut self, label: &str) -> Self {
        self.label = Some(label.to_owned());
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in ["lms111", "lms400", "gps", "imu", "odometer"] {
            assert_eq!(SensorKind::from_name(k).map(SensorKind::name), Some(k));
        }
        for p in [Protocol::ColaB, Protocol::Nmea, Protocol::Ubx] {
            assert_eq!(Protocol::from_encoding(p.encoding()), Some(p));
        }
        assert_eq!(SensorKind::from_name("lidar"), None);
    }

    #[test]
    fn event_json_is_compact() {
        let e = Event::new(EventKind::Gap, "").sensor("lms111").count(3);
        let j = serde_json::to_string(&e).unwrap();
        assert_eq!(j, r#"{"kind":"gap","sensor":"lms111","count":3}"#);
        let back: Event = serde_json::from_str(&j).unwrap();
        assert_eq!(back, e);
    }
}
