//! One laser scanner: a self-healing [`ScanStream`], every telegram recorded as framed on
//! the wire, losses and reconnects turned into events, reconfiguration on request.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{mpsc, oneshot, watch};
use tracing::{info, warn};

use super::run_state::Shared;
use super::sim_state;
use super::status::{LinkState, LmsSettings};
use crate::run::schema::{Event, EventKind};
use crate::sensors::lms::client::{ClientOptions, Scan, ScanStream, ScanTelegram, StreamStats};
use crate::sensors::lms::framing::{encode_frame, Dialect};
use crate::sensors::lms::{validate, Model, ScanSettings};
use crate::survey::{LmsDialect, LmsModel, LmsSensor, SIM_DEVICE};
use crate::timesync::Unwrapper;

/// Wait between attempts when the scanner does not answer at all.
const RETRY_DELAY: Duration = Duration::from_secs(1);
/// LMDscandata's time since power-up is a u32 of µs [SICK telegram listing, LMDscandata].
const LMS_CLOCK_MODULUS_US: u64 = 1 << 32;

/// A request to change a scanner's settings.
pub struct Reconfigure {
    pub frequency_hz: f64,
    pub resolution_deg: f64,
    pub done: oneshot::Sender<Result<String, String>>,
}

pub fn model(cfg: &LmsSensor) -> Model {
    match cfg.model {
        LmsModel::Lms111 => Model::Lms111,
        LmsModel::Lms400 => Model::Lms400,
    }
}

/// The settings the survey asks for, checked against the model's table.
pub fn settings(cfg: &LmsSensor) -> Result<Option<ScanSettings>, String> {
    match cfg.frequency_hz.zip(cfg.resolution_deg) {
        Some((f, r)) => validate(model(cfg), f, r)
            .map(Some)
            .map_err(|e| format!("scanner {}: {e}", cfg.name)),
        None => Ok(None),
    }
}

pub async fn run(
    shared: Arc<Shared>,
    index: usize,
    cfg: LmsSensor,
    sim_state_file: PathBuf,
    mut control: mpsc::Receiver<Reconfigure>,
    mut stop: watch::Receiver<bool>,
) {
    let dialect = match cfg.dialect {
        LmsDialect::ColaB => Dialect::ColaB,
        LmsDialect::ColaA => Dialect::ColaA,
    };
    let mut options = ClientOptions::new(model(&cfg), dialect);
    // The road monitor finds markings by their remission: ask the LMS1xx for RSSI1.
    options.content.remission = true;
    let mut wanted = match settings(&cfg) {
        Ok(s) => s,
        Err(e) => {
            shared.with_sensor(index, |s| {
                s.state = LinkState::Error;
                s.error = Some(e);
            });
            return;
        }
    };
    let mut task = LmsTask {
        shared,
        index,
        name: cfg.name.clone(),
        clock: Unwrapper::default(),
        last: StreamStats::default(),
        last_received: None,
    };
    while !*stop.borrow() {
        let address = if cfg.address == SIM_DEVICE {
            match sim_state::address_for(&sim_state_file, cfg.kind()) {
                Ok(a) => a,
                Err(e) => {
                    task.failed(&e.to_string());
                    tokio::select! {
                        _ = tokio::time::sleep(RETRY_DELAY) => {}
                        _ = stop.changed() => {}
                    }
                    continue;
                }
            }
        } else {
            cfg.address.clone()
        };
        let open = ScanStream::open_with(&address, options.clone(), wanted);
        let mut stream = tokio::select! {
            r = open => match r {
                Ok(s) => s,
                Err(e) => {
                    task.failed(&e.to_string());
                    tokio::select! {
                        _ = tokio::time::sleep(RETRY_DELAY) => {}
                        _ = stop.changed() => {}
                    }
                    continue;
                }
            },
            _ = stop.changed() => break,
        };
        task.connected(wanted);
        loop {
            tokio::select! {
                r = stream.next() => match r {
                    Ok(t) => task.telegram(&t, stream.stats()),
                    Err(e) => { task.failed(&e.to_string()); break; }
                },
                Some(req) = control.recv() => {
                    match validate(model(&cfg), req.frequency_hz, req.resolution_deg) {
                        Ok(new) => {
                            stream.close().await;
                            wanted = Some(new);
                            let text = format!(
                                "{}: {} Hz, {}°",
                                cfg.name, new.scan_frequency_hz, new.angular_step_deg
                            );
                            task.shared.event(Event::new(EventKind::ConfigChange, &text).sensor(&cfg.name));
                            let _ = req.done.send(Ok(text));
                            break;
                        }
                        Err(e) => { let _ = req.done.send(Err(e.to_string())); }
                    }
                }
                _ = stop.changed() => {
                    stream.close().await;
                    return;
                }
            }
        }
        task.last = StreamStats::default();
    }
}

struct LmsTask {
    shared: Arc<Shared>,
    index: usize,
    name: String,
    clock: Unwrapper,
    last: StreamStats,
    last_received: Option<tokio::time::Instant>,
}

impl LmsTask {
    fn failed(&self, e: &str) {
        warn!(sensor = %self.name, error = %e, "scanner not reachable");
        self.shared.with_sensor(self.index, |s| {
            s.state = LinkState::Connecting;
            s.error = Some(e.to_owned());
        });
    }

    fn connected(&self, settings: Option<ScanSettings>) {
        info!(sensor = %self.name, "scanner streaming");
        self.shared
            .event(Event::new(EventKind::SensorConnected, "").sensor(&self.name));
        self.shared.with_sensor(self.index, |s| {
            s.state = LinkState::Streaming;
            s.error = None;
            if let Some(st) = settings {
                // After a reconfigure the rate to compare with is the one now applied.
                s.configured_rate_hz = Some(st.scan_frequency_hz);
                s.lms = Some(LmsSettings {
                    frequency_hz: Some(st.scan_frequency_hz),
                    resolution_deg: Some(st.angular_step_deg),
                });
            }
        });
    }

    fn telegram(&mut self, t: &ScanTelegram, stats: StreamStats) {
        let at = t.received.into_std();
        let wire = encode_frame(t.frame.dialect, &t.frame.payload);
        let sensor_ns = match &t.scan {
            Scan::Lmd(s) => {
                let us = self
                    .clock
                    .unwrap(u64::from(s.time_since_startup_us), LMS_CLOCK_MODULUS_US);
                Some(us * 1_000)
            }
            Scan::Lms400(_) => None,
        };
        self.shared.record(self.index, false, at, sensor_ns, &wire);
        super::live::on_scan(&self.shared, self.index, &t.scan, at);
        if let Some(ns) = sensor_ns {
            self.shared.clock_sample(&self.name, i128::from(ns), at);
        }
        let lost = stats.lost.saturating_sub(self.last.lost);
        if lost > 0 {
            self.shared.event(
                Event::new(EventKind::Gap, "telegram counter jumped")
                    .sensor(&self.name)
                    .count(lost),
            );
        }
        if stats.reconnects > self.last.reconnects {
            let silent = self.last_received.map(|l| t.received.duration_since(l));
            let mut e = Event::new(EventKind::Gap, "link dead, reconnected").sensor(&self.name);
            e.duration_ns = silent.map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
            self.shared
                .event(Event::new(EventKind::SensorDisconnected, "no scans").sensor(&self.name));
            self.shared.event(e);
            self.shared
                .event(Event::new(EventKind::SensorConnected, "reconnected").sensor(&self.name));
        }
        let hz = match &t.scan {
            Scan::Lmd(s) => Some(s.scan_frequency_hz()),
            Scan::Lms400(s) => Some(f64::from(s.scan_frequency)),
        };
        self.shared.with_sensor(self.index, |s| {
            s.message(at, wire.len());
            s.lost = stats.lost;
            s.reconnects = stats.reconnects;
            let lms = s.lms.get_or_insert_with(LmsSettings::default);
            if hz.is_some_and(|h| h > 0.0) {
                lms.frequency_hz = hz;
            }
        });
        self.last = stats;
        self.last_received = Some(t.received);
    }
}
