//! The recorder's shared state: the host clock, the live status, the clocks being aligned,
//! and the run being written (if any). Sensor tasks call [`Shared::record`]; the control
//! server and the daemon start and stop runs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, RwLock};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde_json::Value;
use tracing::warn;

use super::status::{NavStatus, SensorStatus, Status};
use crate::run::schema::{
    self, Event, EventKind, Protocol, SensorKind, EVENTS_TOPIC, JSON_ENCODING, META_CALIBRATION,
    META_COUNTERS, META_OPERATOR, META_ROUTE, META_SOFTWARE, META_SURVEY, META_TIMESYNC,
    OCTETS_ENCODING, TIMESYNC_TOPIC,
};
use crate::run::{ChannelId, ChannelSpec, Envelope, RunSender, RunSpec, RunWriter, WriterError};
use crate::survey::SurveyFile;
use crate::timesync::ClockTracker;

/// Host monotonic clock tied to UTC once, at start: log times never jump with NTP steps.
#[derive(Debug, Clone, Copy)]
pub struct HostClock {
    start: Instant,
    start_utc_ns: u64,
}

impl HostClock {
    pub fn now() -> Self {
        let start_utc_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        Self {
            start: Instant::now(),
            start_utc_ns,
        }
    }

    pub fn utc_ns(&self, at: Instant) -> u64 {
        let since = at.saturating_duration_since(self.start).as_nanos();
        self.start_utc_ns + u64::try_from(since).unwrap_or(u64::MAX)
    }
}

/// One sensor of the survey, as the run and the status know it.
#[derive(Debug, Clone)]
pub struct SensorSpec {
    pub name: String,
    pub kind: SensorKind,
    pub protocol: Protocol,
    pub source: String,
    pub configured_rate_hz: Option<f64>,
    /// Serial sensors and cameras have an `unframed` channel too.
    pub unframed: bool,
    /// Channel metadata beyond the common keys (a camera's `width_px`, `height_px`).
    pub extra_metadata: BTreeMap<String, String>,
}

/// The run being written.
struct ActiveRun {
    writer: RunWriter,
    sender: RunSender,
    raw: Vec<ChannelId>,
    unframed: Vec<Option<ChannelId>>,
    events: ChannelId,
    timesync: ChannelId,
    path: PathBuf,
    started: Instant,
}

pub struct Shared {
    pub clock: HostClock,
    pub sensors: Vec<SensorSpec>,
    pub survey: SurveyFile,
    pub status: Mutex<Status>,
    pub clocks: Mutex<BTreeMap<String, ClockTracker>>,
    /// Latest scans and the road monitor with its marker-fade alarm (console's live view).
    pub live: Mutex<super::live::Live>,
    run: RwLock<Option<ActiveRun>>,
    max_bytes: Option<u64>,
}

/// What the recorder says when a run closes.
#[derive(Debug, Clone)]
pub struct ClosedRun {
    pub path: PathBuf,
    pub messages: u64,
    pub bytes: u64,
    pub error: Option<String>,
}

impl Shared {
    pub fn new(
        survey: SurveyFile,
        sensors: Vec<SensorSpec>,
        socket: &Path,
        max_bytes: Option<u64>,
    ) -> Self {
        let status = Status {
            kind: super::status::StatusType::Status,
            recording: false,
            run: None,
            pid: std::process::id(),
            socket: socket.display().to_string(),
            duration_s: None,
            file_bytes: None,
            free_disk_bytes: None,
            messages: None,
            writer_error: None,
            sensors: sensors
                .iter()
                .map(|s| SensorStatus::new(&s.name, s.kind, &s.source, s.configured_rate_hz))
                .collect(),
            nav: NavStatus::default(),
            timesync: Vec::new(),
            events: Default::default(),
            live: None,
        };
        let live = super::live::Live::new(&survey);
        Self {
            clock: HostClock::now(),
            sensors,
            survey,
            status: Mutex::new(status),
            clocks: Mutex::new(BTreeMap::new()),
            live: Mutex::new(live),
            run: RwLock::new(None),
            max_bytes,
        }
    }

    fn spec(&self) -> RunSpec {
        let mut channels = Vec::new();
        for s in &self.sensors {
            let mut metadata = schema::sensor_channel_metadata(
                s.kind,
                s.protocol,
                &s.source,
                s.configured_rate_hz,
            );
            metadata.extend(s.extra_metadata.clone());
            channels.push(ChannelSpec {
                topic: schema::sensor_topic(&s.name),
                encoding: s.protocol.encoding().into(),
                metadata,
            });
            if s.unframed {
                let mut m = BTreeMap::new();
                m.insert(schema::CH_KIND.to_owned(), s.kind.name().to_owned());
                channels.push(ChannelSpec {
                    topic: schema::unframed_topic(&s.name),
                    encoding: OCTETS_ENCODING.into(),
                    metadata: m,
                });
            }
        }
        for topic in [EVENTS_TOPIC, TIMESYNC_TOPIC] {
            channels.push(ChannelSpec {
                topic: topic.into(),
                encoding: JSON_ENCODING.into(),
                metadata: BTreeMap::new(),
            });
        }
        let run = &self.survey.survey.run;
        let map = |pairs: &[(&str, Option<&str>)]| -> BTreeMap<String, String> {
            pairs
                .iter()
                .filter_map(|(k, v)| v.map(|v| ((*k).to_owned(), v.to_owned())))
                .collect()
        };
        let metadata = vec![
            (
                META_SURVEY.to_owned(),
                map(&[
                    ("path", Some(&self.survey.path.display().to_string())),
                    ("toml", Some(&self.survey.text)),
                ]),
            ),
            (
                META_CALIBRATION.to_owned(),
                self.survey.calibration.to_metadata(),
            ),
            (
                META_SOFTWARE.to_owned(),
                map(&[
                    ("name", Some("roadscan")),
                    ("version", Some(env!("CARGO_PKG_VERSION"))),
                    ("profile", Some(schema::PROFILE)),
                ]),
            ),
            (
                META_OPERATOR.to_owned(),
                map(&[("name", run.operator.as_deref())]),
            ),
            (META_ROUTE.to_owned(), {
                let mut route = map(&[
                    ("name", run.route.as_deref()),
                    ("description", run.description.as_deref()),
                ]);
                // The crew's lane setting: the office numbers lanes from it.
                route.extend(run.lane_setting().to_metadata());
                route
            }),
        ];
        RunSpec {
            channels,
            metadata,
            max_bytes: self.max_bytes,
            sync: true,
            clock_chunks: true,
        }
    }

    /// Opens a new run file; fails if one is open or the file exists.
    pub fn start_run(&self, path: &Path) -> Result<(), WriterError> {
        let mut slot = self.run.write().map_err(|_| poisoned())?;
        if let Some(active) = slot.as_ref() {
            return Err(WriterError::Stopped {
                reason: format!("{} is being recorded; stop it first", active.path.display()),
            });
        }
        let writer = RunWriter::create(path, self.spec())?;
        let mut raw = Vec::new();
        let mut unframed = Vec::new();
        for s in &self.sensors {
            raw.push(writer.channel(&schema::sensor_topic(&s.name))?);
            unframed.push(if s.unframed {
                Some(writer.channel(&schema::unframed_topic(&s.name))?)
            } else {
                None
            });
        }
        let active = ActiveRun {
            sender: writer.sender(),
            events: writer.channel(EVENTS_TOPIC)?,
            timesync: writer.channel(TIMESYNC_TOPIC)?,
            writer,
            raw,
            unframed,
            path: path.into(),
            started: Instant::now(),
        };
        *slot = Some(active);
        drop(slot);
        if let Ok(mut st) = self.status.lock() {
            st.recording = true;
            st.run = Some(path.display().to_string());
            st.writer_error = None;
        }
        self.event(Event::new(EventKind::RunStart, path.display().to_string()));
        Ok(())
    }

    /// Closes the open run: a stop event, the closing metadata, summary and footer.
    pub fn stop_run(&self, why: &str) -> Option<ClosedRun> {
        self.event(Event::new(EventKind::RunStop, why));
        let active = self.run.write().ok()?.take()?;
        let now_ns = i128::from(self.clock.utc_ns(Instant::now()));
        let timesync: BTreeMap<String, String> = self
            .clocks
            .lock()
            .map(|c| {
                c.iter()
                    .filter_map(|(k, t)| {
                        let json = serde_json::to_string(&t.estimate(now_ns)).ok()?;
                        Some((k.clone(), json))
                    })
                    .collect()
            })
            .unwrap_or_default();
        let counters: BTreeMap<String, String> = self
            .status
            .lock()
            .map(|st| {
                st.sensors
                    .iter()
                    .filter_map(|s| Some((s.name.clone(), serde_json::to_string(s).ok()?)))
                    .collect()
            })
            .unwrap_or_default();
        let _ = active.sender.metadata(META_TIMESYNC, timesync);
        let _ = active.sender.metadata(META_COUNTERS, counters);
        let stats = active.sender.stats().clone();
        let path = active.path.clone();
        let result = active.writer.finish();
        if let Ok(mut st) = self.status.lock() {
            st.recording = false;
        }
        let (messages, error) = match result {
            Ok(s) => (s.messages, None),
            Err(e) => (
                stats.messages.load(std::sync::atomic::Ordering::Relaxed),
                Some(e.to_string()),
            ),
        };
        Some(ClosedRun {
            path,
            messages,
            bytes: std::fs::metadata(&active.path).map_or(0, |m| m.len()),
            error,
        })
    }

    /// Records one piece of a sensor's stream (`unframed` for bytes between frames);
    /// `false` when a run is open and the piece could not be written to it.
    pub fn record(
        &self,
        sensor: usize,
        unframed: bool,
        at: Instant,
        publish_ns: Option<u64>,
        data: &[u8],
    ) -> bool {
        let log = self.clock.utc_ns(at);
        let Ok(slot) = self.run.read() else {
            return false;
        };
        let Some(run) = slot.as_ref() else {
            return true;
        };
        let channel = if unframed {
            run.unframed.get(sensor).copied().flatten()
        } else {
            run.raw.get(sensor).copied()
        };
        let Some(channel) = channel else {
            return false;
        };
        let env = Envelope {
            channel,
            log_time_ns: log,
            publish_time_ns: publish_ns.unwrap_or(log),
            data: data.to_vec(),
        };
        match run.sender.record(env) {
            Ok(()) => true,
            Err(e) => {
                warn!(%e, "message not recorded");
                false
            }
        }
    }

    /// Writes an event to the run (if one is open) and to the status.
    pub fn event(&self, mut event: Event) {
        let now = Instant::now();
        if let Ok(st) = self.status.lock() {
            event.chainage_m = event.chainage_m.or(st.nav.odometer.distance_m);
            event.lat_deg = event.lat_deg.or(st.nav.gps.lat_deg);
            event.lon_deg = event.lon_deg.or(st.nav.gps.lon_deg);
        }
        let json = serde_json::to_value(&event).unwrap_or(Value::Null);
        if let Ok(mut st) = self.status.lock() {
            let mut shown = json.clone();
            if let Some(o) = shown.as_object_mut() {
                o.insert("log_time_ns".into(), self.clock.utc_ns(now).into());
            }
            st.push_event(shown);
        }
        self.json_message(now, true, &json);
    }

    /// A `/timesync` estimate.
    pub fn timesync(&self, estimate: &Value) {
        self.json_message(Instant::now(), false, estimate);
    }

    fn json_message(&self, at: Instant, event: bool, json: &Value) {
        let Ok(slot) = self.run.read() else { return };
        let Some(run) = slot.as_ref() else { return };
        let log = self.clock.utc_ns(at);
        let Ok(data) = serde_json::to_vec(json) else {
            return;
        };
        let channel = if event { run.events } else { run.timesync };
        let _ = run.sender.record(Envelope {
            channel,
            log_time_ns: log,
            publish_time_ns: log,
            data,
        });
    }

    /// Adds a clock sample to the tracker `clock`.
    pub fn clock_sample(&self, clock: &str, sensor_ns: i128, at: Instant) {
        let host = i128::from(self.clock.utc_ns(at));
        if let Ok(mut c) = self.clocks.lock() {
            c.entry(clock.to_owned())
                .or_insert_with(|| ClockTracker::new(clock))
                .add(sensor_ns, host);
        }
    }

    /// Refreshes the derived status fields; returns a snapshot.
    pub fn snapshot(&self) -> Status {
        let now = Instant::now();
        let now_ns = i128::from(self.clock.utc_ns(now));
        let estimates = self
            .clocks
            .lock()
            .map(|c| c.values().map(|t| t.estimate(now_ns)).collect())
            .unwrap_or_default();
        let run_info = self.run.read().ok().and_then(|slot| {
            slot.as_ref().map(|r| {
                let stats = r.sender.stats();
                (
                    r.path.clone(),
                    now.duration_since(r.started).as_secs_f64(),
                    stats.bytes.load(std::sync::atomic::Ordering::Relaxed),
                    stats.messages.load(std::sync::atomic::Ordering::Relaxed),
                    stats.error(),
                )
            })
        });
        let Ok(mut st) = self.status.lock() else {
            return self.empty_status();
        };
        for s in &mut st.sensors {
            s.refresh(now);
        }
        st.timesync = estimates;
        match run_info {
            Some((path, duration, bytes, messages, error)) => {
                st.duration_s = Some(duration);
                st.file_bytes = Some(bytes);
                st.messages = Some(messages);
                st.free_disk_bytes = super::status::free_disk_bytes(&path);
                if error.is_some() {
                    st.writer_error = error;
                }
            }
            None => {
                st.duration_s = None;
                st.file_bytes = None;
                st.messages = None;
            }
        }
        st.clone()
    }

    fn empty_status(&self) -> Status {
        Status {
            kind: super::status::StatusType::Status,
            recording: false,
            run: None,
            pid: std::process::id(),
            socket: String::new(),
            duration_s: None,
            file_bytes: None,
            free_disk_bytes: None,
            messages: None,
            writer_error: Some("status lock poisoned".into()),
            sensors: Vec::new(),
            nav: NavStatus::default(),
            timesync: Vec::new(),
            events: Default::default(),
            live: None,
        }
    }

    /// A status snapshot with the live view (scans, markings, fade alarm) attached.
    pub fn snapshot_live(&self) -> Status {
        let mut st = self.snapshot();
        st.live = self.live.lock().ok().map(|l| l.view());
        st
    }

    /// The writer's error, once it has failed (disk full, size limit, I/O).
    pub fn writer_failure(&self) -> Option<String> {
        let slot = self.run.read().ok()?;
        let run = slot.as_ref()?;
        let stats = run.sender.stats();
        if stats.failed.load(std::sync::atomic::Ordering::Relaxed) {
            Some(stats.error().unwrap_or_else(|| "writer stopped".into()))
        } else {
            None
        }
    }

    pub fn with_sensor(&self, index: usize, f: impl FnOnce(&mut SensorStatus)) {
        if let Ok(mut st) = self.status.lock() {
            if let Some(s) = st.sensors.get_mut(index) {
                f(s);
            }
        }
    }

    /// Runs `f` on the live navigation values; `None` when the status lock is poisoned.
    pub fn with_nav<R>(&self, f: impl FnOnce(&mut NavStatus) -> R) -> Option<R> {
        self.status.lock().ok().map(|mut st| f(&mut st.nav))
    }
}

fn poisoned() -> WriterError {
    WriterError::Stopped {
        reason: "run state lock poisoned".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crews_lane_setting_is_recorded_in_the_route_metadata() {
        let text = crate::survey::SAMPLE_SURVEY_TOML.replacen(
            "[run]\n",
            "[run]\nvehicle_lane = 2\nlanes = 3\n",
            1,
        );
        let survey = SurveyFile::from_text("s.toml".into(), text).unwrap();
        let shared = Shared::new(survey, Vec::new(), Path::new("/nonexistent.sock"), None);
        let spec = shared.spec();
        let route = spec
            .metadata
            .iter()
            .find(|(name, _)| name == META_ROUTE)
            .map(|(_, m)| m)
            .unwrap();
        assert_eq!(route.get("vehicle_lane").map(String::as_str), Some("2"));
        assert_eq!(route.get("lanes").map(String::as_str), Some("3"));
        assert_eq!(route.get("name").map(String::as_str), Some("sample scene"));
    }
}
