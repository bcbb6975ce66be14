//! The recorder's live status: what `{"cmd":"status"}` answers and `roadscan status --json`
//! prints. Sensor tasks update it as bytes arrive; the control server serialises it; the
//! console and `--detach` read it back into the same types (one definition, no mirror).
//! Unknown fields are ignored on reading, so a newer recorder does not break an older console.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::run::schema::SensorKind;
use crate::sensors::gps::nmea::{self, SentenceData};
use crate::sensors::imu::sample as imu_sample;
use crate::sensors::odo::chainage::{CounterChainage, Step};
use crate::sensors::odo::reading::OdometerReading;
use crate::timesync::ClockEstimate;

/// Receive times kept per sensor for the rate (seconds of history).
pub const RATE_WINDOW: Duration = Duration::from_secs(2);
/// Events kept for the status.
pub const LAST_EVENTS: usize = 10;

/// Link state of one sensor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkState {
    /// Not connected yet, or reconnecting.
    #[default]
    Connecting,
    /// Data arriving.
    Streaming,
    /// Connected, but nothing for longer than a few periods.
    Silent,
    /// Device cannot be opened (the reason is in `error`).
    Error,
}

/// Which measurement epoch a message belongs to, for the rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Epoch {
    /// An epoch of its own (a scan, an IMU packet, an odometer line).
    Own,
    /// The epoch of this sensor time stamp, ns (messages of one GPS fix share the fix's time).
    Stamped(u64),
    /// No time of its own: part of the current epoch (an NMEA GSA/GSV after the fix's GGA).
    Current,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LmsSettings {
    pub frequency_hz: Option<f64>,
    pub resolution_deg: Option<f64>,
}

/// A camera's counters beside `lost` (which is their sum of dropped and unwritten frames).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct CameraCounters {
    /// Frames the camera did not send, from gaps in its exposure time stamps.
    pub dropped: u64,
    /// Frames received that the recorder could not write.
    pub unwritten: u64,
    /// Parts that were not a JPEG frame (kept on the `unframed` channel).
    pub bad_frames: u64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensorStatus {
    pub name: String,
    pub kind: SensorKind,
    #[serde(default)]
    pub source: String,
    #[serde(default)]
    pub state: LinkState,
    pub rate_hz: Option<f64>,
    pub configured_rate_hz: Option<f64>,
    #[serde(default)]
    pub messages: u64,
    #[serde(default)]
    pub bytes: u64,
    /// Telegrams missing by the sensor's counter.
    #[serde(default)]
    pub lost: u64,
    #[serde(default)]
    pub reconnects: u64,
    /// Bytes that did not frame (kept in the run's `unframed` channel).
    #[serde(default)]
    pub unframed_bytes: u64,
    pub last_age_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lms: Option<LmsSettings>,
    /// A camera's frame counters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraCounters>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    #[serde(skip)]
    recent: VecDeque<Instant>,
    #[serde(skip)]
    last: Option<Instant>,
    /// Sensor time of the last stamped epoch counted in the rate, and whether any epoch was
    /// counted yet (see [`Self::message_in_epoch`]).
    #[serde(skip)]
    last_epoch: Option<u64>,
    #[serde(skip)]
    epoch_seen: bool,
}

impl SensorStatus {
    pub fn new(
        name: &str,
        kind: SensorKind,
        source: &str,
        configured_rate_hz: Option<f64>,
    ) -> Self {
        Self {
            name: name.to_owned(),
            kind,
            source: source.to_owned(),
            state: LinkState::Connecting,
            rate_hz: None,
            configured_rate_hz,
            messages: 0,
            bytes: 0,
            lost: 0,
            reconnects: 0,
            unframed_bytes: 0,
            last_age_s: None,
            lms: None,
            camera: (kind == SensorKind::Camera).then(CameraCounters::default),
            error: None,
            recent: VecDeque::new(),
            last: None,
            last_epoch: None,
            epoch_seen: false,
        }
    }

    /// One message that is an epoch of its own (a scan, an IMU packet).
    pub fn message(&mut self, at: Instant, bytes: usize) {
        self.message_in_epoch(at, bytes, Epoch::Own);
    }

    /// One message of an epoch: `rate_hz` counts epochs, as `configured_rate_hz` is given, so a
    /// GPS sending seven NMEA sentences per 5 Hz fix reads 5 Hz, not 35.
    pub fn message_in_epoch(&mut self, at: Instant, bytes: usize, epoch: Epoch) {
        self.messages += 1;
        self.bytes += bytes as u64;
        self.state = LinkState::Streaming;
        self.error = None;
        self.last = Some(at);
        match epoch {
            Epoch::Current if self.epoch_seen => return,
            Epoch::Stamped(t) if self.last_epoch == Some(t) => return,
            Epoch::Stamped(t) => self.last_epoch = Some(t),
            Epoch::Own => self.last_epoch = None,
            Epoch::Current => {}
        }
        self.epoch_seen = true;
        self.recent.push_back(at);
        while self
            .recent
            .front()
            .is_some_and(|&t| at.duration_since(t) > RATE_WINDOW)
        {
            self.recent.pop_front();
        }
    }

    /// Refreshes the derived fields (rate, age, silence) for `now`.
    pub fn refresh(&mut self, now: Instant) {
        while self
            .recent
            .front()
            .is_some_and(|&t| now.saturating_duration_since(t) > RATE_WINDOW)
        {
            self.recent.pop_front();
        }
        self.rate_hz = match (self.recent.front(), self.recent.back()) {
            (Some(&a), Some(&b)) if self.recent.len() > 1 && b > a => {
                Some((self.recent.len() - 1) as f64 / (b - a).as_secs_f64())
            }
            _ => None,
        };
        self.last_age_s = self
            .last
            .map(|t| now.saturating_duration_since(t).as_secs_f64());
        let silent_after = self
            .configured_rate_hz
            .filter(|hz| *hz > 0.0)
            .map_or(1.0, |hz| (5.0 / hz).max(0.5));
        if self.state == LinkState::Streaming && self.last_age_s.is_some_and(|a| a > silent_after) {
            self.state = LinkState::Silent;
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GpsStatus {
    pub fix_quality: Option<u8>,
    pub satellites: Option<u16>,
    pub hdop: Option<f64>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub alt_m: Option<f64>,
    pub utc_time: Option<String>,
    pub speed_mps: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct OdometerStatus {
    pub ticks: Option<u32>,
    /// Travelled since the recorder started, from `calibration.odometer.ticks_per_m`:
    /// continuous across counter resets (`roadscan::sensors::odo::chainage`).
    pub distance_m: Option<f64>,
    pub speed_mps: Option<f64>,
    #[serde(skip)]
    counter: Option<LiveCounter>,
}

/// Equal when what is shown is equal (the live counter's state is the recorder's own).
impl PartialEq for OdometerStatus {
    fn eq(&self, other: &Self) -> bool {
        self.ticks == other.ticks
            && self.distance_m == other.distance_m
            && self.speed_mps == other.speed_mps
    }
}

/// The live chainage of the odometer, and its reading before (for the speed).
#[derive(Debug, Clone)]
struct LiveCounter {
    chainage: CounterChainage,
    previous: Option<OdometerReading>,
}

impl OdometerStatus {
    /// Takes one reading received at host time `at_ns`; readings of another source than
    /// the first one taken (a u-blox receiver interleaves forms) are left out. Returns the
    /// step, so that the caller records a reset or a gap.
    pub fn reading(
        &mut self,
        at_ns: u64,
        r: OdometerReading,
        ticks_per_m: Option<f64>,
    ) -> Option<Step> {
        if self.counter.is_none() {
            self.counter = Some(LiveCounter {
                chainage: CounterChainage::new(r.source, ticks_per_m?)?,
                previous: None,
            });
        }
        let c = self.counter.as_mut()?;
        if c.chainage.source() != r.source {
            return None;
        }
        let step = c.chainage.push(at_ns, r.count);
        let speed = match (step, c.previous) {
            (Step::Moved { ticks, .. }, Some(p)) if r.sensor_time_ms > p.sensor_time_ms => {
                let dt_s = (r.sensor_time_ms - p.sensor_time_ms) as f64 * 1e-3;
                Some(ticks as f64 / ticks_per_m? / dt_s)
            }
            _ => None,
        };
        c.previous = Some(r);
        self.ticks = Some(r.count);
        self.distance_m = Some(c.chainage.distance_m());
        if speed.is_some() || step.is_break() {
            self.speed_mps = speed;
        }
        Some(step)
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ImuStatus {
    pub roll_deg: Option<f64>,
    pub pitch_deg: Option<f64>,
    pub yaw_deg: Option<f64>,
}

/// Knots to metres per second (1 kn = 1852 m / 3600 s, exact by definition).
const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;

/// Navigation values shown live, decoded from the sentences as they pass.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NavStatus {
    pub gps: GpsStatus,
    pub odometer: OdometerStatus,
    pub imu: ImuStatus,
}

impl NavStatus {
    /// One NMEA sentence (a counter line goes to [`OdometerStatus::reading`]).
    pub fn nmea(&mut self, line: &[u8]) {
        let Some(sentence) = nmea::parse_line(line) else {
            return;
        };
        let g = &mut self.gps;
        match &sentence.data {
            SentenceData::Gga(gga) => {
                g.fix_quality = gga.fix_quality;
                g.satellites = gga.satellites;
                g.hdop = gga.hdop;
                g.lat_deg = gga.lat_deg;
                g.lon_deg = gga.lon_deg;
                g.alt_m = gga.alt_m;
                g.utc_time = gga.utc_time.map(|t| t.iso());
            }
            SentenceData::Rmc(rmc) => g.speed_mps = rmc.speed_kn.map(|kn| kn * MPS_PER_KNOT),
            _ => {}
        }
    }

    /// One Xbus frame: Euler angles when the IMU sends them.
    pub fn mtdata2(&mut self, frame: &[u8]) {
        if let Some([roll, pitch, yaw]) = imu_sample::decode(frame).and_then(|s| s.euler_deg) {
            self.imu.roll_deg = Some(roll);
            self.imu.pitch_deg = Some(pitch);
            self.imu.yaw_deg = Some(yaw);
        }
    }
}

/// The `type` tag of a status answer (docs/control-protocol.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StatusType {
    #[default]
    Status,
}

/// Everything the status answer holds.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Status {
    #[serde(rename = "type")]
    pub kind: StatusType,
    pub recording: bool,
    pub run: Option<String>,
    pub pid: u32,
    pub socket: String,
    pub duration_s: Option<f64>,
    pub file_bytes: Option<u64>,
    pub free_disk_bytes: Option<u64>,
    pub messages: Option<u64>,
    pub writer_error: Option<String>,
    pub sensors: Vec<SensorStatus>,
    #[serde(flatten)]
    pub nav: NavStatus,
    pub timesync: Vec<ClockEstimate>,
    pub events: VecDeque<Value>,
    /// Latest scans, markings and fade alarm; only for `subscribe` with `live: true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<super::live::LiveView>,
}

impl Status {
    pub fn push_event(&mut self, event: Value) {
        if self.events.len() == LAST_EVENTS {
            self.events.pop_front();
        }
        self.events.push_back(event);
    }
}

/// Free bytes for unprivileged users on the file system holding `path`.
pub fn free_disk_bytes(path: &std::path::Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = dir.unwrap_or(std::path::Path::new("."));
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a valid NUL-terminated path and `s` a writable statvfs.
    let rc = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    #[allow(clippy::useless_conversion)] // field widths differ between targets
    (rc == 0).then(|| u64::from(s.f_bavail) * u64::from(s.f_frsize))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::odo::reading::OdometerSource;

    #[test]
    fn rate_follows_arrivals_and_silence_is_noticed() {
        let mut s = SensorStatus::new("lms111", SensorKind::Lms111, "x", Some(50.0));
        let t0 = Instant::now();
        for i in 0..51 {
            s.message(t0 + Duration::from_millis(20 * i), 100);
        }
        s.refresh(t0 + Duration::from_millis(1000));
        assert!((s.rate_hz.unwrap() - 50.0).abs() < 1e-6);
        assert_eq!(s.state, LinkState::Streaming);
        s.refresh(t0 + Duration::from_millis(2000));
        assert_eq!(s.state, LinkState::Silent);
    }

    /// What the recorder sends, the console reads back whole: one definition, nothing dropped
    /// or renamed on the way (the console used to mirror these types by hand, and they drifted).
    #[test]
    fn status_round_trips_through_json() {
        let t0 = Instant::now();
        let mut lms = SensorStatus::new("roof", SensorKind::Lms111, "10.0.0.2:2111", Some(50.0));
        for i in 0..20 {
            lms.message(t0 + Duration::from_millis(20 * i), 2_000);
        }
        lms.lost = 3;
        lms.lms = Some(LmsSettings {
            frequency_hz: Some(50.0),
            resolution_deg: Some(0.5),
        });
        lms.refresh(t0 + Duration::from_millis(400));
        let mut gps = SensorStatus::new("gps", SensorKind::Gps, "/dev/ttyUSB0", Some(5.0));
        gps.state = LinkState::Error;
        gps.error = Some("cannot open /dev/ttyUSB0".into());
        let mut nav = NavStatus::default();
        nav.nmea(b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
        for (at_ns, time_ms, count) in [(0, 1000, 100), (100_000_000, 1100, 150)] {
            let r = OdometerReading {
                source: crate::sensors::odo::reading::OdometerSource::CounterLine,
                count,
                sensor_time_ms: time_ms,
                direction: None,
            };
            nav.odometer.reading(at_ns, r, Some(50.0));
        }
        let mut st = Status {
            recording: true,
            run: Some("/runs/a.mcap".into()),
            pid: 4242,
            socket: "/tmp/roadscan-0/control.sock".into(),
            duration_s: Some(12.5),
            file_bytes: Some(1_234_567),
            free_disk_bytes: Some(9_876_543_210),
            messages: Some(777),
            sensors: vec![lms, gps],
            nav,
            live: Some(crate::record::live::LiveView {
                fade_alarm_above: 0.6,
                max_scan_gap_mm: Some(55.0),
                road_remission: Some(0.2),
                ..Default::default()
            }),
            ..Status::default()
        };
        st.push_event(serde_json::json!({"kind": "mark", "label": "km_12"}));
        let sent = serde_json::to_value(&st).unwrap();
        assert_eq!(sent["type"], "status");
        assert_eq!(sent["gps"]["satellites"], 8, "nav is flattened: {sent}");
        let read = Status::deserialize(&sent).unwrap();
        assert_eq!(serde_json::to_value(&read).unwrap(), sent);
        assert_eq!(read.sensors[0].kind, SensorKind::Lms111);
        assert_eq!(read.sensors[1].state, LinkState::Error);
        assert_eq!(read.nav.odometer.distance_m, st.nav.odometer.distance_m);
    }

    #[test]
    fn the_rate_counts_epochs_not_sentences() {
        // 5 fixes per second, each of 7 sentences stamped with the fix's time.
        let mut s = SensorStatus::new("gps", SensorKind::Gps, "x", Some(5.0));
        let t0 = Instant::now();
        for fix in 0..11u64 {
            for k in 0..7u64 {
                let at = t0 + Duration::from_millis(200 * fix + k);
                let epoch = if k < 2 {
                    Epoch::Stamped(1_000_000_000 + fix * 200_000_000)
                } else {
                    Epoch::Current
                };
                s.message_in_epoch(at, 80, epoch);
            }
        }
        s.refresh(t0 + Duration::from_millis(2010));
        let hz = s.rate_hz.unwrap();
        assert!((hz - 5.0).abs() < 0.05, "{hz} Hz");
        assert_eq!(s.messages, 77);

        // 50 counter lines per second, a UBX ESF-MEAS beside every fifth: 50 Hz.
        let mut o = SensorStatus::new("odometer", SensorKind::Odometer, "x", Some(50.0));
        for i in 0..101u64 {
            o.message_in_epoch(t0 + Duration::from_millis(20 * i), 30, Epoch::Own);
            if i % 5 == 0 {
                let at = t0 + Duration::from_millis(20 * i + 1);
                o.message_in_epoch(at, 40, Epoch::Current);
            }
        }
        o.refresh(t0 + Duration::from_millis(2001));
        let hz = o.rate_hz.unwrap();
        assert!((hz - 50.0).abs() < 0.5, "{hz} Hz");
    }

    #[test]
    fn gga_fills_the_fix() {
        let mut n = NavStatus::default();
        n.nmea(b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
        assert_eq!(n.gps.satellites, Some(8));
        assert_eq!(n.gps.hdop, Some(0.9));
    }

    fn line(time_ms: u64, count: u32) -> OdometerReading {
        OdometerReading {
            source: OdometerSource::CounterLine,
            count,
            sensor_time_ms: time_ms,
            direction: None,
        }
    }

    #[test]
    fn the_odometer_distance_carries_on_across_a_counter_reset() {
        let mut o = OdometerStatus::default();
        let ms = 1_000_000;
        assert_eq!(
            o.reading(0, line(1000, 100), Some(1000.0)),
            Some(Step::Start)
        );
        o.reading(100 * ms, line(1100, 1100), Some(1000.0));
        assert_eq!(o.distance_m, Some(1.0));
        assert!((o.speed_mps.unwrap() - 10.0).abs() < 1e-9);
        // The emulator loops: count and clock start over. Not a 2^32 wrap.
        let step = o.reading(200 * ms, line(5, 7), Some(1000.0));
        assert!(
            matches!(step, Some(Step::Reset { from: 1100, to: 7 })),
            "{step:?}"
        );
        assert_eq!(o.distance_m, Some(1.0));
        o.reading(300 * ms, line(105, 1007), Some(1000.0));
        assert_eq!(o.distance_m, Some(2.0));
        // UBX ticks on the same line are not added to the counter line's.
        let ubx = OdometerReading {
            source: OdometerSource::UbxSingleTick,
            ..line(110, 500_000)
        };
        assert_eq!(o.reading(310 * ms, ubx, Some(1000.0)), None);
        assert_eq!(o.distance_m, Some(2.0));
    }
}
