//! The acquisition daemon behind `roadscan record`: every sensor of the survey on its own
//! task or thread, one run file written by the single writer, a control socket, and a clean
//! stop on SIGINT/SIGTERM, `--duration`, `{"cmd":"stop"}` or a write failure. SIGHUP (the
//! SSH session closing) is ignored: recording outlives the terminal.

pub mod camera_task;
pub mod fade_alarm;
pub mod live;
#[cfg(test)]
pub(crate) mod live_tests;
pub mod lms_task;
pub mod run_state;
pub mod serial_task;
pub mod sim_state;
pub mod split;
pub mod status;

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use thiserror::Error;
use tokio::signal::unix::{signal, SignalKind};
use tokio::sync::{mpsc, watch};
use tracing::{info, warn};

use crate::control::server::{self, ControlContext, ControlError, DaemonCommand};
use crate::run::schema::{Event, EventKind, Protocol, SensorKind};
use crate::run::WriterError;
use crate::survey::SurveyFile;
use run_state::{ClosedRun, SensorSpec, Shared};

/// How often time-alignment estimates go into the run.
pub const TIMESYNC_INTERVAL: Duration = Duration::from_secs(1);
/// Time allowed for sensor tasks to close their links at stop.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(5);

#[derive(Debug, Error)]
pub enum RecordError {
    #[error("{0}")]
    Survey(String),
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error(transparent)]
    Writer(#[from] WriterError),
    #[error("cannot watch signals: {0}")]
    Signals(std::io::Error),
}

pub struct RecordOptions {
    pub survey: SurveyFile,
    pub out: PathBuf,
    pub duration: Option<Duration>,
    pub socket: PathBuf,
    /// The emulator's state file, for `device = "sim"`.
    pub sim_state: PathBuf,
    pub max_bytes: Option<u64>,
}

/// How the recorder ended.
#[derive(Debug)]
pub struct RecordOutcome {
    /// Runs closed by this recorder, in order.
    pub runs: Vec<ClosedRun>,
    /// Why recording stopped early (disk full, size limit, write error).
    pub failure: Option<String>,
}

fn sensor_specs(survey: &SurveyFile) -> Vec<SensorSpec> {
    let s = &survey.survey;
    let lms = s.lms.iter().map(|l| SensorSpec {
        name: l.name.clone(),
        kind: l.kind(),
        protocol: l.protocol(),
        source: l.address.clone(),
        configured_rate_hz: l.frequency_hz,
        unframed: false,
        extra_metadata: BTreeMap::new(),
    });
    let serial = s.serial.iter().map(|c| SensorSpec {
        name: c.name.clone(),
        kind: c.sensor_kind(),
        protocol: c.protocol(),
        source: c.device.clone(),
        configured_rate_hz: c.rate_hz,
        unframed: true,
        extra_metadata: BTreeMap::new(),
    });
    let cameras = s.camera.iter().map(|c| SensorSpec {
        name: c.name.clone(),
        kind: SensorKind::Camera,
        protocol: Protocol::Jpeg,
        source: c.source().to_owned(),
        configured_rate_hz: c.rate_hz,
        unframed: true,
        extra_metadata: camera_task::channel_metadata(survey.calibration.cameras.get(&c.name)),
    });
    lms.chain(serial).chain(cameras).collect()
}

/// The odometer's scale from the calibration (an integer `ticks_per_m = 50` as well).
fn ticks_per_m(survey: &SurveyFile) -> Option<f64> {
    survey.calibration.ticks_per_m()
}

/// Records until stopped; the run file is closed whole in every case but a kill.
pub async fn record(opts: RecordOptions) -> Result<RecordOutcome, RecordError> {
    for l in &opts.survey.survey.lms {
        lms_task::settings(l).map_err(RecordError::Survey)?;
    }
    let specs = sensor_specs(&opts.survey);
    let n_lms = opts.survey.survey.lms.len();
    let listener = server::bind(&opts.socket)?;
    let shared = Arc::new(Shared::new(
        opts.survey.clone(),
        specs,
        &opts.socket,
        opts.max_bytes,
    ));
    if let Err(e) = shared.start_run(&opts.out) {
        let _ = std::fs::remove_file(&opts.socket);
        return Err(e.into());
    }
    info!(run = %opts.out.display(), socket = %opts.socket.display(), "recording");

    let mut term = signal(SignalKind::terminate()).map_err(RecordError::Signals)?;
    let mut int = signal(SignalKind::interrupt()).map_err(RecordError::Signals)?;
    let mut hup = signal(SignalKind::hangup()).map_err(RecordError::Signals)?;

    let (stop_tx, stop_rx) = watch::channel(false);
    let stop_flag = Arc::new(AtomicBool::new(false));
    let mut scanners = HashMap::new();
    let mut lms_tasks = Vec::new();
    for (index, cfg) in opts.survey.survey.lms.iter().enumerate() {
        let (tx, rx) = mpsc::channel(4);
        scanners.insert(cfg.name.clone(), tx);
        lms_tasks.push(tokio::spawn(lms_task::run(
            shared.clone(),
            index,
            cfg.clone(),
            opts.sim_state.clone(),
            rx,
            stop_rx.clone(),
        )));
    }
    let n_serial = opts.survey.survey.serial.len();
    let mut camera_tasks = Vec::new();
    for (i, cfg) in opts.survey.survey.camera.iter().enumerate() {
        camera_tasks.push(tokio::spawn(camera_task::run(
            shared.clone(),
            n_lms + n_serial + i,
            cfg.clone(),
            opts.survey.calibration.cameras.get(&cfg.name).cloned(),
            opts.sim_state.clone(),
            stop_rx.clone(),
        )));
    }
    let mut serial_threads = Vec::new();
    for (i, cfg) in opts.survey.survey.serial.iter().enumerate() {
        let ctx = serial_task::SerialContext {
            shared: shared.clone(),
            index: n_lms + i,
            cfg: cfg.clone(),
            sim_state: opts.sim_state.clone(),
            ticks_per_m: ticks_per_m(&opts.survey),
            stop: stop_flag.clone(),
        };
        let name = format!("serial-{}", cfg.name);
        match std::thread::Builder::new()
            .name(name)
            .spawn(move || serial_task::run(ctx))
        {
            Ok(t) => serial_threads.push(t),
            Err(e) => warn!(sensor = %cfg.name, %e, "cannot start the serial thread"),
        }
    }
    let (daemon_tx, mut daemon_rx) = mpsc::channel(8);
    let control = tokio::spawn(server::serve(
        listener,
        ControlContext {
            shared: shared.clone(),
            scanners,
            daemon: daemon_tx,
        },
        stop_rx.clone(),
    ));

    let mut runs = Vec::new();
    let mut failure = None;
    let deadline = opts.duration.map(|d| tokio::time::Instant::now() + d);
    let mut tick = tokio::time::interval(TIMESYNC_INTERVAL);
    loop {
        let until_deadline = async {
            match deadline {
                Some(d) => tokio::time::sleep_until(d).await,
                None => std::future::pending().await,
            }
        };
        tokio::select! {
            _ = term.recv() => { info!("SIGTERM: stopping"); break; }
            _ = int.recv() => { info!("SIGINT: stopping"); break; }
            _ = hup.recv() => info!("SIGHUP ignored: recording goes on without a terminal"),
            _ = until_deadline => { info!("duration reached: stopping"); break; }
            cmd = daemon_rx.recv() => match cmd {
                Some(DaemonCommand::Stop) | None => { info!("stop requested"); break; }
                Some(DaemonCommand::StartRun { out, done }) => {
                    let s = shared.clone();
                    let out2 = out.clone();
                    let r = tokio::task::spawn_blocking(move || s.start_run(&out2)).await;
                    let _ = done.send(match r {
                        Ok(Ok(())) => Ok(out.display().to_string()),
                        Ok(Err(e)) => Err(e.to_string()),
                        Err(e) => Err(e.to_string()),
                    });
                }
                Some(DaemonCommand::StopRun { done }) => {
                    let closed = close_run(&shared, "stop_run requested").await;
                    let _ = done.send(match &closed {
                        Some(c) => Ok(format!("{}: {} messages", c.path.display(), c.messages)),
                        None => Err("no run is being recorded".to_owned()),
                    });
                    runs.extend(closed);
                }
            },
            _ = tick.tick() => {
                if let Some(why) = shared.writer_failure() {
                    warn!(%why, "recording stopped");
                    shared.event(Event::new(EventKind::Error, &why));
                    failure = Some(why);
                    break;
                }
                write_timesync(&shared);
            }
        }
    }

    let _ = stop_tx.send(true);
    stop_flag.store(true, Ordering::Relaxed);
    for t in lms_tasks {
        if tokio::time::timeout(SHUTDOWN_GRACE, t).await.is_err() {
            warn!("a scanner did not close in time");
        }
    }
    for t in camera_tasks {
        if tokio::time::timeout(SHUTDOWN_GRACE, t).await.is_err() {
            warn!("a camera did not close in time");
        }
    }
    let _ = tokio::task::spawn_blocking(move || {
        for t in serial_threads {
            let _ = t.join();
        }
    })
    .await;
    let why = failure.as_deref().unwrap_or("recorder stopped");
    runs.extend(close_run(&shared, why).await);
    control.abort();
    let _ = std::fs::remove_file(&opts.socket);
    if failure.is_none() {
        failure = runs.iter().find_map(|r| r.error.clone());
    }
    Ok(RecordOutcome { runs, failure })
}

async fn close_run(shared: &Arc<Shared>, why: &str) -> Option<ClosedRun> {
    let s = shared.clone();
    let why = why.to_owned();
    tokio::task::spawn_blocking(move || s.stop_run(&why))
        .await
        .ok()
        .flatten()
}

fn write_timesync(shared: &Shared) {
    let now = std::time::Instant::now();
    let now_ns = i128::from(shared.clock.utc_ns(now));
    let estimates: Vec<_> = shared
        .clocks
        .lock()
        .map(|c| c.values().map(|t| t.estimate(now_ns)).collect())
        .unwrap_or_default();
    for e in estimates {
        if let Ok(v) = serde_json::to_value(&e) {
            shared.timesync(&v);
        }
    }
}
