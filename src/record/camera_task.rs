//! One camera: an MJPEG-over-HTTP stream (or, with the `v4l2` feature, a V4L2 device), every frame recorded as received (publish time =
//! the camera's exposure stamp), parts that are not frames kept as unframed bytes, frames
//! lost counted from the stamps' gaps, and the stream reopened with back-off when it drops.
//! The camera has its own task: a camera that stalls holds up nothing else.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::watch;
use tracing::{info, warn};

use super::run_state::Shared;
use super::sim_state;
use super::status::{CameraCounters, LinkState};
use crate::calibration::Camera;
use crate::run::schema::{Event, EventKind, SensorKind};
use crate::sensors::camera::{
    CameraUrl, ClientOptions, FrameGaps, MjpegStream, NotFrame, Piece, Received,
};
use crate::sensors::lms::client::Backoff;
use crate::survey::CameraSensor;

/// First wait before reopening a camera, doubling up to [`RETRY_MAX`].
const RETRY_INITIAL: Duration = Duration::from_millis(250);
const RETRY_MAX: Duration = Duration::from_secs(5);
/// Garbage and gap events are written at most this often per camera (all is counted).
const EVENT_INTERVAL: Duration = Duration::from_secs(1);
/// A stamp further than this from the host's UTC is not UTC: mjpg-streamer passes on the
/// V4L2 buffer time, which is CLOCK_MONOTONIC on Linux since 3.x
/// (`V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC`), seconds since boot. Such a stamp still counts
/// gaps and is aligned in `/timesync`, but the publish time is then the receive time.
pub const UTC_PLAUSIBLE_NS: u64 = 24 * 3600 * 1_000_000_000;
/// Channel metadata keys of a camera's image size (the camera contract).
pub const CH_WIDTH_PX: &str = "width_px";
pub const CH_HEIGHT_PX: &str = "height_px";

/// The camera channel's `width_px` / `height_px`, from its calibration where it gives them.
pub fn channel_metadata(calibration: Option<&Camera>) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    if let Some(c) = calibration {
        for (k, v) in [(CH_WIDTH_PX, c.width_px), (CH_HEIGHT_PX, c.height_px)] {
            if let Some(v) = v {
                m.insert(k.to_owned(), v.to_string());
            }
        }
    }
    m
}

/// The publish time of a frame stamped `stamp_ns` received at host UTC `log_ns`: the stamp
/// when it reads as UTC ([`UTC_PLAUSIBLE_NS`]), else `None` (the log time is used).
pub fn publish_time(stamp_ns: Option<u64>, log_ns: u64) -> Option<u64> {
    stamp_ns.filter(|s| s.abs_diff(log_ns) <= UTC_PLAUSIBLE_NS)
}

/// The task body; returns when `stop` turns true.
pub async fn run(
    shared: Arc<Shared>,
    index: usize,
    cfg: CameraSensor,
    calibration: Option<Camera>,
    sim_state_file: PathBuf,
    mut stop: watch::Receiver<bool>,
) {
    let mut task = CameraTask::new(shared, index, &cfg);
    let mut backoff = Backoff::new(RETRY_INITIAL, RETRY_MAX);
    while !*stop.borrow() {
        let opened = tokio::select! {
            r = Source::open(&cfg, calibration.as_ref(), &sim_state_file) => r,
            _ = stop.changed() => break,
        };
        let mut source = match opened {
            Ok(s) => s,
            Err(e) => {
                task.failed(&e);
                tokio::select! {
                    _ = tokio::time::sleep(backoff.next_delay()) => {}
                    _ = stop.changed() => {}
                }
                continue;
            }
        };
        backoff.reset();
        task.connected(&source.address());
        loop {
            tokio::select! {
                r = source.next() => match r {
                    Ok(received) => task.received(received),
                    Err(e) => { task.lost_link(&e); break; }
                },
                _ = stop.changed() => return,
            }
        }
    }
}

/// Where a camera's frames come from: an MJPEG stream over HTTP, or (feature `v4l2`) a V4L2
/// device. Both yield the same pieces.
enum Source {
    Mjpeg(Box<MjpegStream>),
    #[cfg(feature = "v4l2")]
    V4l2(crate::sensors::camera::v4l2::V4l2Camera),
}

impl Source {
    async fn open(
        cfg: &CameraSensor,
        calibration: Option<&Camera>,
        sim_state_file: &std::path::Path,
    ) -> Result<Self, String> {
        #[cfg(feature = "v4l2")]
        if let Some(device) = &cfg.device {
            use crate::sensors::camera::v4l2::{V4l2Camera, V4l2Request};
            let request = V4l2Request {
                width_px: calibration.and_then(|c| c.width_px),
                height_px: calibration.and_then(|c| c.height_px),
                rate_hz: cfg.rate_hz,
            };
            return V4l2Camera::open(device, request)
                .await
                .map(Source::V4l2)
                .map_err(|e| e.to_string());
        }
        // Without the feature a `device` is refused when the survey is read.
        let _ = calibration;
        let url = resolve(cfg, sim_state_file)?;
        MjpegStream::open(&url, ClientOptions::default())
            .await
            .map(|s| Source::Mjpeg(Box::new(s)))
            .map_err(|e| e.to_string())
    }

    fn address(&self) -> String {
        match self {
            Source::Mjpeg(s) => s.address().to_owned(),
            #[cfg(feature = "v4l2")]
            Source::V4l2(c) => c.address(),
        }
    }

    async fn next(&mut self) -> Result<Received, String> {
        match self {
            Source::Mjpeg(s) => s.next().await.map_err(|e| e.to_string()),
            #[cfg(feature = "v4l2")]
            Source::V4l2(c) => c.next().await.map_err(|e| e.to_string()),
        }
    }
}

/// The camera's URL (`"sim"`: the emulator's, from its state file).
fn resolve(cfg: &CameraSensor, sim_state_file: &std::path::Path) -> Result<CameraUrl, String> {
    let url = if cfg.from_sim() {
        sim_state::address_for(sim_state_file, SensorKind::Camera).map_err(|e| e.to_string())?
    } else {
        cfg.url.clone().unwrap_or_default()
    };
    CameraUrl::parse(&url).map_err(|e| e.to_string())
}

struct CameraTask {
    shared: Arc<Shared>,
    index: usize,
    name: String,
    gaps: Option<FrameGaps>,
    counters: CameraCounters,
    unframed_since_event: u64,
    last_unframed_event: Option<Instant>,
    lost_since_event: u64,
    last_lost_event: Option<Instant>,
    /// The last frame's receive time (the silence of a reconnection is measured from it).
    last_frame: Option<Instant>,
    /// The link went down since the last frame.
    reconnecting: bool,
}

impl CameraTask {
    fn new(shared: Arc<Shared>, index: usize, cfg: &CameraSensor) -> Self {
        Self {
            shared,
            index,
            name: cfg.name.clone(),
            gaps: FrameGaps::new(cfg.rate_hz),
            counters: CameraCounters::default(),
            unframed_since_event: 0,
            last_unframed_event: None,
            lost_since_event: 0,
            last_lost_event: None,
            last_frame: None,
            reconnecting: false,
        }
    }

    fn failed(&self, e: &str) {
        warn!(sensor = %self.name, error = %e, "camera not reachable");
        self.shared.with_sensor(self.index, |s| {
            s.state = LinkState::Connecting;
            s.error = Some(e.to_owned());
        });
    }

    fn connected(&mut self, address: &str) {
        info!(sensor = %self.name, %address, "camera streaming");
        self.shared
            .event(Event::new(EventKind::SensorConnected, address).sensor(&self.name));
        self.shared.with_sensor(self.index, |s| {
            s.state = LinkState::Streaming;
            s.error = None;
        });
    }

    fn lost_link(&mut self, e: &str) {
        warn!(sensor = %self.name, error = %e, "camera stream lost");
        self.shared
            .event(Event::new(EventKind::SensorDisconnected, e).sensor(&self.name));
        self.reconnecting = true;
        self.failed(e);
        self.shared.with_sensor(self.index, |s| s.reconnects += 1);
    }

    fn received(&mut self, r: Received) {
        let at = r.at.into_std();
        match r.piece {
            Piece::Frame(f) => self.frame(&f.jpeg, f.timestamp_ns, at),
            Piece::Unframed { bytes, why } => self.unframed(&bytes, &why, at),
        }
    }

    fn frame(&mut self, jpeg: &[u8], stamp_ns: Option<u64>, at: Instant) {
        let publish = publish_time(stamp_ns, self.shared.clock.utc_ns(at));
        let written = self.shared.record(self.index, false, at, publish, jpeg);
        if let Some(ns) = stamp_ns {
            self.shared.clock_sample(&self.name, i128::from(ns), at);
        }
        let dropped = match (self.gaps.as_mut(), stamp_ns) {
            (Some(g), Some(ns)) => g.observe(ns),
            _ => 0,
        };
        if self.reconnecting {
            self.reconnecting = false;
            let mut e = Event::new(EventKind::Gap, "camera stream dropped, reopened")
                .sensor(&self.name)
                .count(dropped);
            e.duration_ns = self
                .last_frame
                .map(|l| u64::try_from(at.duration_since(l).as_nanos()).unwrap_or(u64::MAX));
            self.shared.event(e);
        } else if dropped > 0 {
            self.lost_since_event += dropped;
            let due = self
                .last_lost_event
                .is_none_or(|t| at.duration_since(t) >= EVENT_INTERVAL);
            if due {
                self.shared.event(
                    Event::new(
                        EventKind::Gap,
                        "frames missing from the camera's time stamps",
                    )
                    .sensor(&self.name)
                    .count(self.lost_since_event),
                );
                self.lost_since_event = 0;
                self.last_lost_event = Some(at);
            }
        }
        self.last_frame = Some(at);
        self.counters.dropped += dropped;
        self.counters.unwritten += u64::from(!written);
        let counters = self.counters;
        self.shared.with_sensor(self.index, |s| {
            s.message(at, jpeg.len());
            s.lost = counters.dropped + counters.unwritten;
            s.camera = Some(counters);
        });
    }

    fn unframed(&mut self, bytes: &[u8], why: &NotFrame, at: Instant) {
        self.shared.record(self.index, true, at, None, bytes);
        if *why != NotFrame::Junk {
            self.counters.bad_frames += 1;
        }
        let counters = self.counters;
        self.shared.with_sensor(self.index, |s| {
            s.unframed_bytes += bytes.len() as u64;
            s.camera = Some(counters);
        });
        self.unframed_since_event += bytes.len() as u64;
        let due = self
            .last_unframed_event
            .is_none_or(|t| at.duration_since(t) >= EVENT_INTERVAL);
        if due {
            warn!(sensor = %self.name, %why, "camera bytes kept unframed");
            self.shared.event(
                Event::new(EventKind::Garbage, format!("{why}, kept raw"))
                    .sensor(&self.name)
                    .count(self.unframed_since_event),
            );
            self.unframed_since_event = 0;
            self.last_unframed_event = Some(at);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_stamp_that_reads_as_utc_is_the_publish_time() {
        let now = 1_765_000_000_000_000_000; // 2025-12-06
        assert_eq!(
            publish_time(Some(now - 40_000_000), now),
            Some(now - 40_000_000)
        );
        // Seconds since boot (a V4L2 monotonic stamp) are not UTC.
        assert_eq!(publish_time(Some(86_400_123_000_000), now), None);
        assert_eq!(publish_time(None, now), None);
        let m = channel_metadata(Some(&Camera {
            width_px: Some(800),
            height_px: None,
            ..Camera::default()
        }));
        assert_eq!(m.get(CH_WIDTH_PX).map(String::as_str), Some("800"));
        assert!(!m.contains_key(CH_HEIGHT_PX));
    }
}
