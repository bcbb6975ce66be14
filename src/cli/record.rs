//! `roadscan record --config survey.toml --out RUN.mcap [--duration S]`: the acquisition
//! process. Runs without a terminal (SIGHUP ignored; `--detach` starts it in its own
//! session with its log beside the run), stops cleanly on SIGINT/SIGTERM or `roadscan stop`.

use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{ExitCode, Stdio};
use std::time::Duration;

use anyhow::Context as _;
use roadscan::control::default_socket;
use roadscan::record::{record, sim_state, RecordOptions};
use roadscan::survey::SurveyFile;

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
    /// Start in the background, in its own session, logging to RUN.log; prints the pid.
    #[arg(long)]
    pub detach: bool,
}

pub fn run(args: Args, verbose: u8) -> anyhow::Result<ExitCode> {
    if args.detach {
        return detach(&args, verbose);
    }
    let survey = SurveyFile::load(&args.config)?;
    let socket = args
        .socket
        .clone()
        .or_else(|| survey.survey.run.socket.clone())
        .unwrap_or_else(default_socket);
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

fn detach(args: &Args, verbose: u8) -> anyhow::Result<ExitCode> {
    let exe = std::env::current_exe().context("cannot find the roadscan binary")?;
    let log_path = args.out.with_extension("log");
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("cannot open {}", log_path.display()))?;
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
    let child = cmd.spawn().context("cannot start the recorder")?;
    println!(
        "recorder started: pid {}, log {}",
        child.id(),
        log_path.display()
    );
    Ok(ExitCode::SUCCESS)
}
