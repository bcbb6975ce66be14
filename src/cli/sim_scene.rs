//! `roadscan sim --scene S`: a simulated vehicle in a scene. With `--truth` (and no `--out`)
//! writes the ground truth and exits; otherwise serves it live: LMS111/LMS400 over TCP,
//! GPS/IMU/odometer over pseudo-terminals, paced in real time, the vehicle looping the route.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context as _;
use roadscan::sim::camera::CameraRig;
use roadscan::sim::config::{ScannerConfig, ScannerModel};
use roadscan::sim::lms_device::EmulatedLms;
use roadscan::sim::mjpeg_server::{FrameSource, MjpegOptions, MjpegServer};
use roadscan::sim::pty::Pty;
use roadscan::sim::run_file::emulated_mount;
use roadscan::sim::server::LmsServer;
use roadscan::sim::world_source::WorldSource;
use roadscan::sim::{Scene, SimSensor, SimSettings, World, WorldModel};
use roadscan::survey::{LmsModel, SurveyFile};
use tracing::{info, warn};

use super::sim::{wait_for_stop, Args};

/// Default addresses (as without a scene): loopback, the SICK ports 2111 / 2112.
const DEFAULT_LMS111: &str = "127.0.0.1:2111";
const DEFAULT_LMS400: &str = "127.0.0.1:2112";
/// Default camera address: loopback, port 8080 (mjpg-streamer's default).
const DEFAULT_CAMERA: &str = "127.0.0.1:8080";

pub fn run(args: &Args, scene_path: &Path) -> anyhow::Result<ExitCode> {
    // Refused before any work; the run writer refuses an existing --out on its own.
    roadscan::output::ensure_free(args.truth.as_deref(), args.force)?;
    if let Some(out) = &args.out {
        roadscan::output::ensure_new_run(out)?;
    }
    let scene = Scene::load(scene_path)?;
    let mut settings = match &args.settings {
        Some(p) => SimSettings::load(p)?,
        None => SimSettings::default(),
    };
    if let Some(k) = args.noise_scale {
        settings.noise_scale = k;
    }
    if args.no_noise {
        settings.noise_scale = 0.0;
    }
    settings.validate()?;
    let seed = args.seed.unwrap_or(1);
    if let Some(out) = &args.out {
        let world = World::new(scene, &settings, seed)?;
        if let Some(truth_path) = &args.truth {
            write_truth(&world, truth_path, args.force)?;
        }
        let duration_s = world.duration_s();
        let summary = match &args.survey {
            Some(p) => {
                let survey = SurveyFile::load(p)?;
                warn_on_mount_mismatch(&survey, &settings);
                roadscan::sim::run_file::write_world_with_survey(world, out, scene_path, &survey)?
            }
            None => roadscan::sim::run_file::write_world(world, out, scene_path)?,
        };
        println!(
            "{}: {duration_s:.1} s emulated, {} messages",
            out.display(),
            summary.messages
        );
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(truth_path) = &args.truth {
        let world = World::new(scene, &settings, seed)?;
        write_truth(&world, truth_path, args.force)?;
        println!(
            "truth of {:.1} s written to {}",
            world.duration_s(),
            truth_path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    serve_live(args, scene, settings, seed)
}

/// The run will say the scanners sit where the survey file puts them; say so when the
/// emulator was told otherwise (e.g. `--settings samples/sim-roughness.toml` with a survey
/// whose LMS400 looks up).
fn warn_on_mount_mismatch(survey: &SurveyFile, settings: &SimSettings) {
    for (model, s) in [
        (LmsModel::Lms111, &settings.lms111),
        (LmsModel::Lms400, &settings.lms400),
    ] {
        if !s.enabled {
            continue;
        }
        let emulated = emulated_mount(s);
        match survey.calibration.scanner_of(model) {
            Ok(Some((_, sc))) if sc.mount.is_none() => {}
            Ok(Some((name, sc))) => {
                let m = sc.mount.unwrap_or_default();
                let same = |a: f64, b: f64| (a - b).abs() < 1e-6;
                let (x, y, z) = (m.x_m, m.y_m, m.z_m);
                let (r, p, w) = (m.roll_deg, m.pitch_deg, m.yaw_deg);
                if !(same(x, 0.0)
                    && same(y, emulated.y_m)
                    && same(z, emulated.z_m)
                    && same(r, emulated.roll_deg)
                    && same(p, 0.0)
                    && same(w, 0.0))
                {
                    warn!(
                        "{}: calibration.{name} (x {x} m, y {y} m, z {z} m, roll {r}°, pitch \
                         {p}°, yaw {w}°) differs from the emulated mount (y {} m, z {} m, roll \
                         {}°): the run records the survey's",
                        survey.path.display(),
                        emulated.y_m,
                        emulated.z_m,
                        emulated.roll_deg
                    );
                }
            }
            Ok(None) => {}
            Err(e) => warn!("{}: {e}", survey.path.display()),
        }
    }
}

fn write_truth(world: &World, path: &Path, force: bool) -> anyhow::Result<()> {
    let mut text = serde_json::to_vec(&world.truth()).context("cannot serialise the truth")?;
    text.push(b'\n');
    Ok(roadscan::output::write(path, &text, force)?)
}

/// Default state file: `$XDG_RUNTIME_DIR/roadscan/sim.json`, else `/tmp/roadscan-sim-$UID.json`.
pub fn default_state_path() -> PathBuf {
    match std::env::var_os("XDG_RUNTIME_DIR") {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir).join("roadscan").join("sim.json"),
        // SAFETY: getuid has no preconditions and cannot fail.
        _ => PathBuf::from(format!("/tmp/roadscan-sim-{}.json", unsafe {
            libc::getuid()
        })),
    }
}

fn serve_live(
    args: &Args,
    scene: Scene,
    settings: SimSettings,
    seed: u64,
) -> anyhow::Result<ExitCode> {
    let wall_ns = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let mut model = WorldModel::new(scene, &settings, seed)?;
    // Live: the simulated clock starts now, so NMEA and Xsens UTC read the real time.
    model.t0_ns = wall_ns;
    // The LMS are served by the TCP emulators; the pty stream carries the serial sensors only.
    model.settings.lms111.enabled = false;
    model.settings.lms400.enabled = false;
    let model = Arc::new(model);
    let start = Instant::now();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(async {
        let k = settings.noise_scale;
        let mut servers = Vec::new();
        let mut cameras = Vec::new();
        let mut lms_state = Vec::new();
        let pick = |given: &[std::net::SocketAddr], default: &str| -> anyhow::Result<Vec<std::net::SocketAddr>> {
            Ok(if given.is_empty() { vec![default.parse()?] } else { given.to_vec() })
        };
        let lms111 = pick(&args.lms111, DEFAULT_LMS111)?;
        let lms400 = pick(&args.lms400, DEFAULT_LMS400)?;
        let all = lms111.iter().map(|a| (ScannerModel::Lms111, *a, settings.lms111)).chain(lms400.iter().map(|a| (ScannerModel::Lms400, *a, settings.lms400)));
        for (i, (kind, addr, scanner)) in all.enumerate() {
            let mut cfg = ScannerConfig::new(kind, addr);
            cfg.noise_sigma_mm = Some(scanner.sigma_mm * k);
            let source = WorldSource { model: Arc::clone(&model), scanner, start };
            let device = Arc::new(EmulatedLms::in_world(&cfg, source, seed.wrapping_add(i as u64), start));
            let server = LmsServer::spawn(addr, device).await.with_context(|| format!("cannot listen on {addr} ({kind:?})"))?;
            println!("{kind:?} listening on {}", server.local_addr());
            lms_state.push((kind, server.local_addr()));
            servers.push(server);
        }
        let mut ptys = Vec::new();
        for sensor in [SimSensor::Gps, SimSensor::Imu, SimSensor::Odometer] {
            let pty = Pty::open()?;
            println!("{} on {}", sensor.name(), pty.path().display());
            ptys.push((sensor, pty));
        }
        let mut camera_url = None;
        if let Some((source, rate_hz)) = camera_source(&model) {
            let addr = match args.camera {
                Some(a) => a,
                None => DEFAULT_CAMERA.parse()?,
            };
            let options = MjpegOptions { rate_hz, start, t0_ns: wall_ns, skip: Default::default() };
            let server = MjpegServer::spawn(addr, source, options).await.with_context(|| format!("cannot listen on {addr} (camera)"))?;
            println!("camera {}", server.url());
            camera_url = Some(server.url());
            cameras.push(server);
        }
        let state_path = args.state.clone().unwrap_or_else(default_state_path);
        let state = serde_json::json!({
            "pid": std::process::id(),
            "scene": model.scene.name,
            "seed": seed,
            "started_utc_ns": wall_ns,
            "route_duration_s": model.duration_s(),
            "lms111": lms_state.iter().filter(|x| x.0 == ScannerModel::Lms111).map(|x| x.1.to_string()).collect::<Vec<_>>(),
            "lms400": lms_state.iter().filter(|x| x.0 == ScannerModel::Lms400).map(|x| x.1.to_string()).collect::<Vec<_>>(),
            "gps": ptys[0].1.path(),
            "imu": ptys[1].1.path(),
            "odometer": ptys[2].1.path(),
            "camera": camera_url,
        });
        if let Some(dir) = state_path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        std::fs::write(&state_path, serde_json::to_vec_pretty(&state)?).with_context(|| format!("cannot write {}", state_path.display()))?;
        println!("state in {}", state_path.display());
        let stop = Arc::new(AtomicBool::new(false));
        let pacer = {
            let (model, stop) = (Arc::clone(&model), Arc::clone(&stop));
            std::thread::spawn(move || pace(&model, start, ptys, &stop))
        };
        wait_for_stop().await?;
        info!("stopping the emulator");
        stop.store(true, Ordering::Relaxed);
        if pacer.join().is_err() {
            warn!("pty pacing thread panicked");
        }
        for server in servers {
            server.shutdown().await;
        }
        for camera in cameras {
            camera.shutdown().await;
        }
        let _ = std::fs::remove_file(&state_path);
        anyhow::Ok(())
    })?;
    Ok(ExitCode::SUCCESS)
}

/// The scene's camera (its `[camera]` table) as a frame source and its rate; `None` without
/// one. Live, the route loops: frames are rendered at the time into the current lap, as the
/// scanners measure (`WorldSource::sim_time_s`), while their stamps run on.
fn camera_source(model: &Arc<WorldModel>) -> Option<(Arc<dyn FrameSource>, f64)> {
    let rig = CameraRig::of_scene(model)?;
    let rate_hz = rig.spec().rate_hz;
    let duration_s = model.duration_s();
    let source = move |t_s: f64| {
        let t = if duration_s > 0.0 {
            t_s.rem_euclid(duration_s)
        } else {
            0.0
        };
        rig.frame_jpeg(t).map_err(|e| e.to_string())
    };
    Some((Arc::new(source), rate_hz))
}

/// Sends each serial sensor's bytes when the real clock reaches their simulated time; loops
/// the route with the clock running on.
fn pace(
    model: &Arc<WorldModel>,
    start: Instant,
    mut ptys: Vec<(SimSensor, Pty)>,
    stop: &AtomicBool,
) {
    let dur_ns = (model.duration_s() * 1e9) as u64;
    let base_ns = model.t0_ns;
    for lap in 0u64.. {
        let mut m = (**model).clone();
        m.t0_ns = base_ns + lap * dur_ns.max(1);
        for msg in World::from_model(Arc::new(m)) {
            let due = start + Duration::from_nanos(msg.t_ns - base_ns);
            loop {
                if stop.load(Ordering::Relaxed) {
                    let dropped: u64 = ptys.iter().map(|p| p.1.dropped_bytes).sum();
                    info!(dropped, "pty streams stopped");
                    return;
                }
                let now = Instant::now();
                if now >= due {
                    break;
                }
                std::thread::sleep((due - now).min(Duration::from_millis(50)));
            }
            if let Some((_, pty)) = ptys.iter_mut().find(|p| p.0 == msg.sensor) {
                pty.send(&msg.bytes);
            }
        }
        if dur_ns == 0 {
            return;
        }
    }
}
