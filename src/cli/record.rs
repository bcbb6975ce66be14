//! `roadscan record --config survey.toml --out RUN.mcap [--duration S]`: the acquisition
//! process. Runs without a terminal (SIGHUP ignored; `--detach` starts it in its own
//! session with its log beside the run), stops cleanly on SIGINT/SIGTERM or `roadscan stop`.

use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{ExitCode, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use roadscan::control::{default_socket, ControlClient, Request};
use roadscan::record::status::Status;
use roadscan::record::{record, sim_state, RecordOptions};
use roadscan::survey::SurveyFile;
use serde::Deserialize as _;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Survey configuration (sensors, devices, calibration), e.g. samples/survey.toml.
    #[arg(long, value_name = "PATH")]
    pub config: PathBuf,
    /// The run file to write; an existing file is never overwritten.
    #[arg(long, value_name = "RUN.mcap")]
    pub out: PathBuf,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Control socket (default: the survey's `run.socket`, else
    /// $XDG_RUNTIME_DIR/roadscan/control.sock or /tmp/roadscan-$UID/control.sock).
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// The emulator's state file for `device = "sim"` (default: the survey's
    /// `sim.state_file`, else the emulator's default).
    #[arg(long, value_name = "PATH")]
    pub sim_state: Option<PathBuf>,
    /// Close the run cleanly at this size (overrides the survey's `run.max_size_mb`).
    #[arg(long, value_name = "MB")]
    pub max_size_mb: Option<f64>,
    /// Start in the background, in its own session, logging to RUN.log; returns once the run
    /// is open and every sensor has answered (exit 0, prints the pid), or with the reason.
    #[arg(long)]
    pub detach: bool,
    /// With --detach: how long to wait for every sensor's first message, s.
    #[arg(long, value_name = "S", default_value_t = 15.0, requires = "detach")]
    pub ready_timeout: f64,
}

/// The control socket: `--socket`, else the survey's `[run] socket`, else the default path.
fn control_socket(args: &Args, survey: &SurveyFile) -> PathBuf {
    args.socket
        .clone()
        .or_else(|| survey.survey.run.socket.clone())
        .unwrap_or_else(default_socket)
}

pub fn run(args: Args, verbose: u8) -> anyhow::Result<ExitCode> {
    if args.detach {
        return detach(&args, verbose);
    }
    let survey = SurveyFile::load(&args.config)?;
    let socket = control_socket(&args, &survey);
    let sim_state = args
        .sim_state
        .clone()
        .or_else(|| survey.survey.sim.state_file.clone())
        .unwrap_or_else(sim_state::default_state_file);
    let max_bytes = args
        .max_size_mb
        .or(survey.survey.run.max_size_mb)
        .map(|mb| (mb * 1e6) as u64);
    if let Some(d) = args.duration {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--duration {d}: expected seconds > 0"
        );
    }
    let opts = RecordOptions {
        survey,
        out: args.out.clone(),
        duration: args.duration.map(Duration::from_secs_f64),
        socket,
        sim_state,
        max_bytes,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    let outcome = runtime.block_on(record(opts))?;
    // The terminal may be gone: a failed write is not an error.
    let mut out = std::io::stdout();
    for r in &outcome.runs {
        let _ = writeln!(
            out,
            "{}: {} messages, {:.1} MB",
            r.path.display(),
            r.messages,
            r.bytes as f64 / 1e6
        );
    }
    match outcome.failure {
        Some(why) => {
            let _ = writeln!(
                std::io::stderr(),
                "error: recording stopped: {why}. The run holds everything written before; \
                 `roadscan info` reads it, `roadscan recover` makes a cut file whole."
            );
            Ok(ExitCode::from(super::EXIT_FAILURE))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Starts the recorder in its own session and waits until it records with every sensor
/// answering; a child that dies is reported with its own error and exit code.
fn detach(args: &Args, verbose: u8) -> anyhow::Result<ExitCode> {
    // What the child would refuse, refused here with the reason on this terminal.
    roadscan::output::ensure_new_run(&args.out)?;
    anyhow::ensure!(
        args.ready_timeout.is_finite() && args.ready_timeout > 0.0,
        "--ready-timeout {}: expected seconds > 0",
        args.ready_timeout
    );
    let survey = SurveyFile::load(&args.config)?;
    let socket = control_socket(args, &survey);
    let exe = std::env::current_exe().context("cannot find the roadscan binary")?;
    let log_path = args.out.with_extension("log");
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("cannot open {}", log_path.display()))?;
    let log_start = log.metadata().map_or(0, |m| m.len());
    let log2 = log.try_clone()?;
    let mut cmd = std::process::Command::new(exe);
    if verbose > 0 {
        cmd.arg(format!("-{}", "v".repeat(usize::from(verbose))));
    }
    cmd.arg("record")
        .arg("--config")
        .arg(&args.config)
        .arg("--out")
        .arg(&args.out);
    if let Some(d) = args.duration {
        cmd.arg("--duration").arg(d.to_string());
    }
    if let Some(s) = &args.socket {
        cmd.arg("--socket").arg(s);
    }
    if let Some(s) = &args.sim_state {
        cmd.arg("--sim-state").arg(s);
    }
    if let Some(m) = args.max_size_mb {
        cmd.arg("--max-size-mb").arg(m.to_string());
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::from(log))
        .stderr(Stdio::from(log2));
    // SAFETY: setsid is async-signal-safe; it only detaches the child from our terminal.
    unsafe {
        cmd.pre_exec(|| {
            if libc::setsid() < 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd.spawn().context("cannot start the recorder")?;
    let deadline = Instant::now() + Duration::from_secs_f64(args.ready_timeout);
    let mut waiting = "the control socket".to_owned();
    loop {
        if let Some(exit) = child.try_wait().context("cannot watch the recorder")? {
            let said = log_since(&log_path, log_start);
            eprintln!(
                "error: the recorder exited at once ({exit}){}",
                if said.is_empty() {
                    format!("; see {}", log_path.display())
                } else {
                    format!(":\n{said}")
                }
            );
            let code = exit
                .code()
                .and_then(|c| u8::try_from(c).ok())
                .filter(|&c| c != 0);
            return Ok(ExitCode::from(code.unwrap_or(super::EXIT_FAILURE)));
        }
        if let Some(v) = status_of(&socket, child.id()) {
            match not_ready(&v) {
                None => {
                    writeln!(
                        std::io::stdout(),
                        "recorder started: pid {}, run {}, log {}",
                        child.id(),
                        args.out.display(),
                        log_path.display()
                    )?;
                    return Ok(ExitCode::SUCCESS);
                }
                Some(why) => waiting = why,
            }
        }
        if Instant::now() >= deadline {
            eprintln!(
                "error: the recorder (pid {}) runs, but after {} s still waits for {waiting}; \
                 it keeps trying (log {}); `roadscan stop` ends it",
                child.id(),
                args.ready_timeout,
                log_path.display()
            );
            return Ok(ExitCode::from(super::EXIT_FAILURE));
        }
        std::thread::sleep(READY_POLL);
    }
}

/// How often `--detach` asks the new recorder whether it is ready.
const READY_POLL: Duration = Duration::from_millis(200);

/// The status of the recorder with process id `pid` on `socket`, if it answers.
fn status_of(socket: &std::path::Path, pid: u32) -> Option<Status> {
    let mut client = ControlClient::connect(socket).ok()?;
    let v = client.request(&Request::Status).ok()?;
    let status = Status::deserialize(&v).ok()?;
    (status.pid == pid).then_some(status)
}

/// What a recorder's status still lacks to be recording: the run open and a first message
/// from every sensor. `None` once ready.
fn not_ready(status: &Status) -> Option<String> {
    if !status.recording {
        return Some("the run to open".to_owned());
    }
    let silent: Vec<String> = status
        .sensors
        .iter()
        .filter(|s| s.messages == 0)
        .map(|s| match &s.error {
            Some(e) => format!("{} ({e})", s.name),
            None => s.name.clone(),
        })
        .collect();
    (!silent.is_empty()).then(|| format!("a first message from {}", silent.join(", ")))
}

/// What the child wrote to its log after `start` (its error), trimmed.
pub(super) fn log_since(path: &std::path::Path, start: u64) -> String {
    use std::io::{Read, Seek, SeekFrom};
    let mut text = String::new();
    if let Ok(mut f) = std::fs::File::open(path) {
        if f.seek(SeekFrom::Start(start)).is_ok() {
            let _ = f.take(64 * 1024).read_to_string(&mut text);
        }
    }
    text.trim().to_owned()
}
