//! `roadscan console`: the field console. Attaches to the running recorder over its control
//! socket, starting one with `--config` if none runs; `--sim SCENE` brings up the emulator and
//! the recorder first (detached, in their own sessions, logs in the runs directory), so they
//! outlive the console and the SSH session. The terminal is set up and restored only here.

use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{ExitCode, Stdio};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{bail, Context as _};
use crossterm::event::{Event, EventStream};
use crossterm::terminal::{self, EnterAlternateScreen, LeaveAlternateScreen};
use futures::StreamExt as _;
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use roadscan::console::theme::{Palette, Theme};
use roadscan::console::update::{STATUS_HZ, STATUS_HZ_LOW_BANDWIDTH};
use roadscan::console::{update, Cmd, Model, Msg, RecorderStatus};
use roadscan::control::{default_socket, ControlClient, Request};
use roadscan::record::sim_state;
use roadscan::survey::{LmsModel, SurveyFile};
use serde_json::Value;
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::sync::{mpsc, watch};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Survey configuration for a recorder started by the console (none running, or --sim).
    #[arg(long, value_name = "PATH")]
    pub config: Option<PathBuf>,
    /// Training/demo: start the emulator on this scene (samples/scenes/NAME.toml or a path),
    /// then a recorder on it (with --config, default the built-in samples/survey.toml), then
    /// attach.
    #[arg(long, value_name = "SCENE")]
    pub sim: Option<String>,
    /// Emulator settings (mounts, noise) for --sim, e.g. samples/sim-roughness.toml.
    #[arg(long, value_name = "PATH", requires = "sim")]
    pub sim_settings: Option<PathBuf>,
    /// Where runs started by the console go: <DIR>/<UTC date-time>.mcap, logs beside them.
    #[arg(long, value_name = "DIR", default_value = "runs")]
    pub runs_dir: PathBuf,
    /// Control socket (default: the survey's run.socket, else $XDG_RUNTIME_DIR/roadscan/
    /// control.sock or /tmp/roadscan-$UID/control.sock).
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// The emulator's state file (passed to the emulator and the recorder with --sim).
    #[arg(long, value_name = "PATH")]
    pub sim_state: Option<PathBuf>,
    /// Low-bandwidth mode: 1 frame/s, no canvas, no animation, status at 1 Hz.
    #[arg(long)]
    pub low_bandwidth: bool,
    /// Colours: auto (from TERM/COLORTERM), 256 or 16.
    #[arg(long, default_value = "auto", value_parser = ["auto", "256", "16"])]
    pub colors: String,
}

/// Frame period, normal and low-bandwidth.
const FRAME: Duration = Duration::from_millis(200);
const FRAME_LOW_BANDWIDTH: Duration = Duration::from_secs(1);
/// How long to wait for the emulator and the recorder to come up.
const START_TIMEOUT: Duration = Duration::from_secs(15);

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    // --sim without --config: the built-in sample survey (the emulator's sensors), so the
    // console trains anywhere, not only in a checkout of the repository.
    let survey = match (&args.config, &args.sim) {
        (Some(p), _) => Some(SurveyFile::load(p)?),
        (None, Some(_)) => Some(SurveyFile::sample()?),
        (None, None) => None,
    };
    let socket = args
        .socket
        .clone()
        .or_else(|| survey.as_ref().and_then(|s| s.survey.run.socket.clone()))
        .unwrap_or_else(default_socket);
    let running = std::os::unix::net::UnixStream::connect(&socket).is_ok();
    let mut started = Vec::new();
    if !running {
        if let Some(survey) = &survey {
            started = start_processes(&args, survey, &socket)?;
        }
    }
    let palette = match args.colors.as_str() {
        "256" => Palette::Indexed256,
        "16" => Palette::Ansi16,
        _ => Palette::detect(
            std::env::var("TERM").ok().as_deref(),
            std::env::var("COLORTERM").ok().as_deref(),
        ),
    };
    let mut model = Model::new(Theme::new(palette), args.low_bandwidth);
    for line in started {
        model.log(line);
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    install_panic_hook();
    terminal::enable_raw_mode().context("cannot put the terminal in raw mode")?;
    let mut stdout = std::io::stdout();
    let setup = crossterm::execute!(stdout, EnterAlternateScreen, crossterm::cursor::Hide);
    let result = match setup {
        Ok(()) => match Terminal::new(CrosstermBackend::new(std::io::stdout())) {
            Ok(term) => runtime.block_on(event_loop(term, model, socket)),
            Err(e) => Err(e.into()),
        },
        Err(e) => Err(e.into()),
    };
    restore_terminal();
    result?;
    writeln!(
        std::io::stdout(),
        "console detached; the recorder goes on (`roadscan status`, `roadscan stop`)"
    )?;
    Ok(ExitCode::SUCCESS)
}

fn restore_terminal() {
    let _ = terminal::disable_raw_mode();
    let _ = crossterm::execute!(
        std::io::stdout(),
        LeaveAlternateScreen,
        crossterm::cursor::Show
    );
}

fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore_terminal();
        previous(info);
    }));
}

type Term = Terminal<CrosstermBackend<std::io::Stdout>>;

async fn event_loop(mut term: Term, mut model: Model, socket: PathBuf) -> anyhow::Result<()> {
    let start = Instant::now();
    let (tx, mut rx) = mpsc::channel::<Msg>(32);
    let rate = if model.low_bandwidth {
        STATUS_HZ_LOW_BANDWIDTH
    } else {
        STATUS_HZ
    };
    let (rate_tx, rate_rx) = watch::channel(rate);
    tokio::spawn(subscription(socket.clone(), rate_rx, tx.clone(), start));
    let mut events = EventStream::new();
    let mut frame = tokio::time::interval(if model.low_bandwidth {
        FRAME_LOW_BANDWIDTH
    } else {
        FRAME
    });
    frame.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut draw_ms = 0.0;
    loop {
        let msg = tokio::select! {
            _ = frame.tick() => {
                let t0 = Instant::now();
                term.draw(|f| f.render_widget(&model, f.area()))?;
                draw_ms = t0.elapsed().as_secs_f64() * 1e3;
                Msg::Tick { draw_ms, now_s: start.elapsed().as_secs_f64() }
            }
            ev = events.next() => match ev {
                Some(Ok(Event::Key(k))) => Msg::Key(k),
                Some(Ok(Event::Resize(..))) => { term.autoresize()?; continue; }
                Some(Ok(_)) => continue,
                Some(Err(e)) => return Err(e.into()),
                None => return Ok(()),
            },
            Some(m) = rx.recv() => m,
        };
        let was_key = matches!(msg, Msg::Key(_));
        let low = model.low_bandwidth;
        if let Some(cmd) = update(&mut model, msg) {
            match cmd {
                Cmd::Quit => return Ok(()),
                Cmd::Bell => {
                    let mut out = std::io::stdout();
                    let _ = out.write_all(b"\x07");
                    let _ = out.flush();
                }
                Cmd::Resubscribe { rate_hz } => {
                    let _ = rate_tx.send(rate_hz);
                }
                Cmd::Send { request, what } => {
                    let tx = tx.clone();
                    let socket = socket.clone();
                    tokio::task::spawn_blocking(move || {
                        let result = ControlClient::connect(&socket)
                            .and_then(|mut c| c.request(&request))
                            .map(|v| answer_text(&v))
                            .map_err(|e| e.to_string());
                        let _ = tx.blocking_send(Msg::Answer { what, result });
                    });
                }
            }
        }
        if model.low_bandwidth != low {
            frame = tokio::time::interval(if model.low_bandwidth {
                FRAME_LOW_BANDWIDTH
            } else {
                FRAME
            });
            frame.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            term.clear()?;
        }
        if was_key {
            term.draw(|f| f.render_widget(&model, f.area()))?;
        }
        let _ = draw_ms;
    }
}

fn answer_text(v: &Value) -> String {
    v.get("detail")
        .and_then(Value::as_str)
        .or_else(|| v.get("cmd").and_then(Value::as_str))
        .unwrap_or("ok")
        .to_owned()
}

/// The status subscription: reconnects every second while the recorder is away, and again
/// with the new rate when low-bandwidth mode changes it.
async fn subscription(
    socket: PathBuf,
    mut rate: watch::Receiver<f64>,
    tx: mpsc::Sender<Msg>,
    start: Instant,
) {
    loop {
        let rate_hz = *rate.borrow_and_update();
        let why = match subscribe_once(&socket, rate_hz, &tx, &mut rate, start).await {
            Ok(()) => continue,
            Err(e) => e,
        };
        if tx.send(Msg::LinkLost(why)).await.is_err() {
            return;
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(1)) => {}
            _ = rate.changed() => {}
        }
    }
}

/// One subscription; `Ok` when the rate changed (resubscribe), `Err` when the link broke.
async fn subscribe_once(
    socket: &Path,
    rate_hz: f64,
    tx: &mpsc::Sender<Msg>,
    rate: &mut watch::Receiver<f64>,
    start: Instant,
) -> Result<(), String> {
    let mut stream = tokio::net::UnixStream::connect(socket)
        .await
        .map_err(|e| format!("{}: {e}", socket.display()))?;
    let req = serde_json::to_string(&Request::Subscribe {
        rate_hz,
        live: true,
    })
    .map_err(|e| e.to_string())?;
    stream
        .write_all(format!("{req}\n").as_bytes())
        .await
        .map_err(|e| e.to_string())?;
    let mut lines = BufReader::new(stream).lines();
    loop {
        let line = tokio::select! {
            l = lines.next_line() => l.map_err(|e| e.to_string())?,
            _ = rate.changed() => return Ok(()),
        };
        let Some(line) = line else {
            return Err("the recorder closed the connection".into());
        };
        let v: Value = serde_json::from_str(&line).map_err(|e| format!("bad status: {e}"))?;
        if v.get("type").and_then(Value::as_str) == Some("error") {
            return Err(v
                .get("error")
                .and_then(Value::as_str)
                .unwrap_or("error")
                .into());
        }
        let status = RecorderStatus::from_json(&v).map_err(|e| format!("bad status: {e}"))?;
        let msg = Msg::Status {
            status: Box::new(status),
            now_s: start.elapsed().as_secs_f64(),
        };
        if tx.send(msg).await.is_err() {
            return Ok(());
        }
    }
}

/// `YYYYMMDDTHHMMSSZ` of now (UTC), for run names.
fn utc_stamp() -> String {
    let secs = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (y, m, d) = roadscan::run::stamp::civil_from_days(days);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// A process started by the console, with the log its error goes to.
struct Started {
    child: std::process::Child,
    log: PathBuf,
    log_start: u64,
}

impl Started {
    fn pid(&self) -> u32 {
        self.child.id()
    }

    /// `Err` with the process's own words when it has exited.
    fn check_alive(&mut self, what: &str) -> anyhow::Result<()> {
        let Some(exit) = self
            .child
            .try_wait()
            .context("cannot watch a started process")?
        else {
            return Ok(());
        };
        let said = super::record::log_since(&self.log, self.log_start);
        if said.is_empty() {
            bail!("{what} exited at once ({exit}); see {}", self.log.display());
        }
        bail!("{what} exited at once ({exit}):\n{said}");
    }
}

fn detached(args: &[&std::ffi::OsStr], log: &Path) -> anyhow::Result<Started> {
    let exe = std::env::current_exe().context("cannot find the roadscan binary")?;
    let out = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .with_context(|| format!("cannot open {}", log.display()))?;
    let log_start = out.metadata().map_or(0, |m| m.len());
    let err = out.try_clone()?;
    let mut cmd = std::process::Command::new(exe);
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::from(out))
        .stderr(Stdio::from(err));
    // SAFETY: setsid is async-signal-safe; it only detaches the child from our terminal.
    unsafe {
        cmd.pre_exec(|| {
            if libc::setsid() < 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let child = cmd.spawn().context("cannot start a roadscan process")?;
    Ok(Started {
        child,
        log: log.to_owned(),
        log_start,
    })
}

/// The shipped scenes, built in so `console --sim NAME` trains outside the repository too.
const BUILT_IN_SCENES: &[(&str, &str)] = &[
    (
        "concrete-car-park",
        include_str!("../../samples/scenes/concrete-car-park.toml"),
    ),
    (
        "divided-highway",
        include_str!("../../samples/scenes/divided-highway.toml"),
    ),
    (
        "gravel-track",
        include_str!("../../samples/scenes/gravel-track.toml"),
    ),
    (
        "moore-park-tunnel",
        include_str!("../../samples/scenes/moore-park-tunnel.toml"),
    ),
    (
        "pedestrian-bridge",
        include_str!("../../samples/scenes/pedestrian-bridge.toml"),
    ),
    (
        "residential-loop",
        include_str!("../../samples/scenes/residential-loop.toml"),
    ),
    (
        "steel-bridge",
        include_str!("../../samples/scenes/steel-bridge.toml"),
    ),
    (
        "urban-street",
        include_str!("../../samples/scenes/urban-street.toml"),
    ),
];

/// The scene file for `--sim SCENE`: a path, `samples/scenes/SCENE.toml` of a checkout, or a
/// built-in scene of that name written into `dir` (as `STAMP.scene.toml`).
fn scene_path(scene: &str, dir: &Path, stamp: &str) -> anyhow::Result<PathBuf> {
    let p = PathBuf::from(scene);
    if p.exists() {
        return Ok(p);
    }
    let name = p
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let in_checkout = PathBuf::from("samples/scenes").join(format!("{name}.toml"));
    if in_checkout.exists() {
        return Ok(in_checkout);
    }
    let Some((_, text)) = BUILT_IN_SCENES.iter().find(|(n, _)| *n == name) else {
        let names: Vec<&str> = BUILT_IN_SCENES.iter().map(|(n, _)| *n).collect();
        bail!(
            "no scene {scene}: give a scene file or one of {}",
            names.join(", ")
        );
    };
    let out = dir.join(format!("{stamp}.scene.toml"));
    roadscan::output::write(&out, text.as_bytes(), false)?;
    Ok(out)
}

/// Waits for `ready`; a process that exits meanwhile is reported at once with its own error
/// (the emulator's "address in use"), not after the timeout.
fn wait_until(
    what: &str,
    started: &mut Started,
    mut ready: impl FnMut() -> bool,
) -> anyhow::Result<()> {
    let t0 = Instant::now();
    while !ready() {
        started.check_alive(what)?;
        if t0.elapsed() > START_TIMEOUT {
            bail!(
                "{what} did not come up within {} s",
                START_TIMEOUT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(())
}

/// Starts the emulator (with `--sim`) and the recorder, detached; lines for the event log.
fn start_processes(args: &Args, survey: &SurveyFile, socket: &Path) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(&args.runs_dir)
        .with_context(|| format!("cannot create {}", args.runs_dir.display()))?;
    let stamp = utc_stamp();
    let run = args.runs_dir.join(format!("{stamp}.mcap"));
    // The recorder reads its survey from a file: the built-in one is written beside the run.
    let survey_path = match &args.config {
        Some(p) => p.clone(),
        None => {
            let p = args.runs_dir.join(format!("{stamp}.survey.toml"));
            roadscan::output::write(&p, survey.text.as_bytes(), false)?;
            p
        }
    };
    let state = args
        .sim_state
        .clone()
        .or_else(|| survey.survey.sim.state_file.clone())
        .unwrap_or_else(sim_state::default_state_file);
    let mut log = Vec::new();
    let mut sim_pid = None;
    if let Some(scene) = &args.sim {
        let scene = scene_path(scene, &args.runs_dir, &stamp)?;
        let _ = std::fs::remove_file(&state);
        let mut a: Vec<std::ffi::OsString> =
            vec!["sim".into(), "--scene".into(), scene.clone().into()];
        for l in &survey.survey.lms {
            let flag = match l.model {
                LmsModel::Lms111 => "--lms111",
                LmsModel::Lms400 => "--lms400",
            };
            a.push(flag.into());
            a.push(l.address.clone().into());
        }
        // A camera at an explicit loopback URL is served there (`url = "sim"`: the default).
        let camera = survey.survey.camera.iter().find_map(|c| {
            let url = roadscan::sensors::camera::CameraUrl::parse(c.url.as_deref()?).ok()?;
            url.socket_address().parse::<std::net::SocketAddr>().ok()
        });
        if let Some(addr) = camera {
            a.push("--camera".into());
            a.push(addr.to_string().into());
        }
        if let Some(p) = &args.sim_settings {
            a.push("--settings".into());
            a.push(p.into());
        }
        a.push("--state".into());
        a.push(state.clone().into());
        let refs: Vec<&std::ffi::OsStr> = a.iter().map(|s| s.as_os_str()).collect();
        let mut sim = detached(&refs, &args.runs_dir.join(format!("{stamp}.sim.log")))?;
        let pid = sim.pid();
        wait_until("the emulator", &mut sim, || {
            std::fs::read_to_string(&state)
                .ok()
                .and_then(|t| serde_json::from_str::<Value>(&t).ok())
                .and_then(|v| v.get("pid").and_then(Value::as_u64))
                == Some(u64::from(pid))
        })?;
        log.push(format!(
            "emulator started: pid {pid}, scene {}",
            scene.display()
        ));
        sim_pid = Some(pid);
    }
    let a: Vec<std::ffi::OsString> = vec![
        "record".into(),
        "--config".into(),
        survey_path.into(),
        "--out".into(),
        run.clone().into(),
        "--socket".into(),
        socket.into(),
        "--sim-state".into(),
        state.into(),
    ];
    let refs: Vec<&std::ffi::OsStr> = a.iter().map(|s| s.as_os_str()).collect();
    let mut recorder = detached(&refs, &run.with_extension("log"))?;
    let rec = recorder.pid();
    wait_until("the recorder", &mut recorder, || {
        std::os::unix::net::UnixStream::connect(socket).is_ok()
    })?;
    log.push(format!(
        "recorder started: pid {rec}, run {}",
        run.display()
    ));
    if let Some(sim) = sim_pid {
        // The emulator lives as long as the recorder: `roadscan stop` ends both.
        let watch = format!("while kill -0 {rec} 2>/dev/null; do sleep 1; done; kill {sim}");
        let mut cmd = std::process::Command::new("sh");
        cmd.arg("-c")
            .arg(watch)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // SAFETY: as in `detached`.
        unsafe {
            cmd.pre_exec(|| {
                libc::setsid();
                Ok(())
            });
        }
        cmd.spawn()
            .context("cannot start the emulator's watchdog")?;
    }
    Ok(log)
}
