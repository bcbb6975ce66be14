//! `roadscan sim`: emulated LMS111 / LMS400 scanners over TCP until Ctrl-C or SIGTERM.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use roadscan::sim::config::{ScannerConfig, ScannerModel, SimConfig};
use roadscan::sim::lms_device::EmulatedLms;
use roadscan::sim::server::LmsServer;
use roadscan::sim::slice::FlatRoad;
use tracing::info;

/// Default LMS111 address when nothing is given: loopback, the SICK port 2111.
const DEFAULT_LMS111: &str = "127.0.0.1:2111";
/// Default LMS400 address when nothing is given: loopback, the second SICK port 2112.
const DEFAULT_LMS400: &str = "127.0.0.1:2112";

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Emulate an LMS111 listening on ADDR (repeatable; port 0 picks a free port).
    #[arg(long, value_name = "ADDR")]
    pub(super) lms111: Vec<SocketAddr>,
    /// Emulate an LMS400 listening on ADDR (repeatable).
    #[arg(long, value_name = "ADDR")]
    pub(super) lms400: Vec<SocketAddr>,
    /// With --scene: serve the scene's camera (its `[camera]` table) as MJPEG over HTTP on
    /// ADDR, at http://ADDR/mjpeg (port 0 picks a free port); default 127.0.0.1:8080.
    #[arg(long, value_name = "ADDR", requires = "scene")]
    pub(super) camera: Option<SocketAddr>,
    /// Emulator configuration (scanners, mounts, scene), e.g. samples/sim.toml.
    #[arg(long, value_name = "PATH")]
    pub(super) config: Option<PathBuf>,
    /// Seed of the range noise (overrides the configuration's).
    #[arg(long)]
    pub(super) seed: Option<u64>,
    /// Exact ranges: no noise.
    #[arg(long)]
    pub(super) no_noise: bool,
    /// Drive a simulated vehicle through this scene (samples/scenes/*.toml): LMS over TCP,
    /// GPS/IMU/odometer over pseudo-terminals, paced in real time, looping the route.
    #[arg(long, value_name = "SCENE.toml")]
    pub(super) scene: Option<PathBuf>,
    /// Write the scene's ground truth (JSON, samples/scenes/truth.schema.json); without
    /// --out, write it and exit.
    #[arg(long, value_name = "FILE", requires = "scene")]
    pub(super) truth: Option<PathBuf>,
    /// Overwrite --truth if it exists already (a run given to --out is never overwritten).
    #[arg(long)]
    pub(super) force: bool,
    /// Record the emulated survey to a run file instead of serving it.
    #[arg(long, value_name = "RUN.mcap", requires = "scene")]
    pub(super) out: Option<PathBuf>,
    /// Sensor mounting and error models (TOML, see roadscan::sim::SimSettings).
    #[arg(long, value_name = "FILE", requires = "scene")]
    pub(super) settings: Option<PathBuf>,
    /// Survey file whose sensor names and [calibration] (scanner mounts, odometer…) --out
    /// records in the run's roadscan.calibration; default: the emulated mounts, range bias
    /// and odometer scale, the sensors named as in samples/survey.toml.
    #[arg(long, value_name = "FILE", requires = "out")]
    pub(super) survey: Option<PathBuf>,
    /// Multiply every modelled noise and error (2 = noise doubled, 0 = exact).
    #[arg(long, value_name = "F", requires = "scene")]
    pub(super) noise_scale: Option<f64>,
    /// Where to write the live emulator's state (pty paths, addresses) as JSON; default
    /// $XDG_RUNTIME_DIR/roadscan/sim.json, else /tmp/roadscan-sim-$UID.json.
    #[arg(long, value_name = "FILE", requires = "scene")]
    pub(super) state: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if let Some(scene) = &args.scene {
        return super::sim_scene::run(&args, scene);
    }
    let config = build_config(&args)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(serve(config))?;
    Ok(ExitCode::SUCCESS)
}

pub(super) fn build_config(args: &Args) -> anyhow::Result<SimConfig> {
    let mut config = match &args.config {
        Some(path) => SimConfig::load(path)?,
        None => SimConfig {
            seed: 1,
            scene: FlatRoad::default(),
            lms: Vec::new(),
        },
    };
    let from_flags: Vec<ScannerConfig> = args
        .lms111
        .iter()
        .map(|&a| ScannerConfig::new(ScannerModel::Lms111, a))
        .chain(
            args.lms400
                .iter()
                .map(|&a| ScannerConfig::new(ScannerModel::Lms400, a)),
        )
        .collect();
    if !from_flags.is_empty() {
        config.lms = from_flags;
    }
    if config.lms.is_empty() {
        config.lms = vec![
            ScannerConfig::new(ScannerModel::Lms111, DEFAULT_LMS111.parse()?),
            ScannerConfig::new(ScannerModel::Lms400, DEFAULT_LMS400.parse()?),
        ];
    }
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    if args.no_noise {
        for scanner in &mut config.lms {
            scanner.noise_sigma_mm = Some(0.0);
        }
    }
    Ok(config)
}

async fn serve(config: SimConfig) -> anyhow::Result<()> {
    let boot = Instant::now();
    let scene = config.scene.slice();
    let mut servers = Vec::new();
    for (index, scanner) in config.lms.iter().enumerate() {
        let seed = config.seed.wrapping_add(index as u64);
        let device = Arc::new(EmulatedLms::new(scanner, scene.clone(), seed, boot));
        let server = LmsServer::spawn(scanner.listen, device)
            .await
            .with_context(|| {
                format!("cannot listen on {} ({:?})", scanner.listen, scanner.model)
            })?;
        println!("{:?} listening on {}", scanner.model, server.local_addr());
        servers.push(server);
    }
    wait_for_stop().await?;
    info!("stopping the emulator");
    for server in servers {
        server.shutdown().await;
    }
    info!("emulator stopped");
    Ok(())
}

/// Resolves on Ctrl-C or SIGTERM.
pub(super) async fn wait_for_stop() -> anyhow::Result<()> {
    #[cfg(unix)]
    {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .context("cannot watch SIGTERM")?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r.context("cannot watch Ctrl-C")?,
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    tokio::signal::ctrl_c()
        .await
        .context("cannot watch Ctrl-C")?;
    Ok(())
}
