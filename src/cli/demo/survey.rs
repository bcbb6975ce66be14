//! The emulated survey end to end: `roadscan sim` serving a scene on loopback ports and
//! pseudo-terminals, `roadscan record` recording it as on the vehicle, then
//! `roadscan-workbench process` and `report`. Each step is this machine's own binary run as
//! a child process, so the demo exercises exactly what a crew and an engineer run.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use roadscan::sim::camera::{CameraSpec, CAMERA_NAME};
use serde::Deserialize as _;

use super::Args;

/// Long enough for the default scene's vehicle (60 km/h) to pass the APB and the tunnel's
/// lowest points (Moore Park: minima 19.93 m and 82.60 m into the tunnel).
pub const DEFAULT_SECONDS: f64 = 40.0;

/// The default scene and survey configuration, embedded so the demo runs anywhere.
const SCENE: &str = include_str!("../../../samples/scenes/moore-park-tunnel.toml");
const SURVEY: &str = include_str!("../../../samples/survey.toml");

/// How long the emulator may take to open its ports and write its state file.
const SIM_START_TIMEOUT: Duration = Duration::from_secs(20);

pub fn run(args: &Args, seconds: f64) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        seconds > 0.0 && seconds.is_finite(),
        "--seconds must be a positive number, got {seconds}"
    );
    anyhow::ensure!(
        args.required > 0.0 && args.required < 20.0,
        "--required must be a height in metres (0…20), got {}",
        args.required
    );
    let dir = match &args.out {
        Some(d) => {
            anyhow::ensure!(
                !d.exists(),
                "{} exists already: the demo writes a new folder (nothing is overwritten)",
                d.display()
            );
            d.clone()
        }
        None => free_folder(Path::new("."), "roadscan-demo"),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let dir = dir.canonicalize().unwrap_or(dir);
    let exe = std::env::current_exe().context("cannot find the roadscan binary")?;
    let workbench = workbench_beside(&exe)?;

    let scene = dir.join("scene.toml");
    let scene_toml = scene_text(args.scene.as_deref())?;
    std::fs::write(&scene, &scene_toml)
        .with_context(|| format!("cannot write {}", scene.display()))?;
    let state = dir.join("sim.json");
    let config = dir.join("survey.toml");
    std::fs::write(
        &config,
        survey_text(&state, &dir.join("control.sock"), &scene_toml)?,
    )
    .with_context(|| format!("cannot write {}", config.display()))?;
    let run = dir.join("run.mcap");

    eprintln!("demo: emulator on loopback ({})", scene.display());
    let mut sim = Emulator::start(&exe, &scene, &state, &dir.join("sim.log"))?;
    sim.wait_ready(&state)?;

    eprintln!("demo: recording {seconds} s to {}", run.display());
    let recorded = step(
        Command::new(&exe)
            .arg("record")
            .arg("--config")
            .arg(&config)
            .arg("--out")
            .arg(&run)
            .arg("--duration")
            .arg(format!("{seconds}")),
        &dir.join("record.log"),
    );
    sim.stop();
    let code = recorded?;
    anyhow::ensure!(
        code == Some(0) && run.exists(),
        "the recorder failed (exit {code:?}); see {}",
        dir.join("record.log").display()
    );

    let processed = dir.join("processed");
    eprintln!("demo: processing into {}", processed.display());
    let code = step(
        Command::new(&workbench)
            .arg("process")
            .arg(&run)
            .arg("--out")
            .arg(&processed)
            .arg("--required")
            .arg(format!("{}", args.required)),
        &dir.join("process.log"),
    )?;
    // 3: processed, a lane below --required (a result, not a failure).
    anyhow::ensure!(
        matches!(code, Some(0) | Some(3)),
        "processing failed (exit {code:?}); see {}",
        dir.join("process.log").display()
    );

    let report = dir.join("report.pdf");
    eprintln!("demo: report {}", report.display());
    let code = step(
        Command::new(&workbench)
            .arg("report")
            .arg(&run)
            .arg("--out")
            .arg(&report)
            .arg("--required")
            .arg(format!("{}", args.required)),
        &dir.join("report.log"),
    )?;
    anyhow::ensure!(
        matches!(code, Some(0) | Some(3)) && report.exists(),
        "the report failed (exit {code:?}); see {}",
        dir.join("report.log").display()
    );

    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "folder": dir,
                "run": run,
                "tables": processed,
                "report": report,
            })
        );
    } else {
        println!("run:    {}", run.display());
        println!("tables: {}", processed.display());
        println!("report: {}", report.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `base/name`, or `base/name-2`, `-3` … the first that does not exist.
fn free_folder(base: &Path, name: &str) -> PathBuf {
    let first = base.join(name);
    if !first.exists() {
        return first;
    }
    (2u32..)
        .map(|k| base.join(format!("{name}-{k}")))
        .find(|p| !p.exists())
        .unwrap_or(first)
}

/// `roadscan-workbench` beside this binary (both come from one `cargo build --workspace`).
fn workbench_beside(exe: &Path) -> anyhow::Result<PathBuf> {
    let name = format!("roadscan-workbench{}", std::env::consts::EXE_SUFFIX);
    let path = exe.with_file_name(name);
    anyhow::ensure!(
        path.exists(),
        "the demo needs roadscan-workbench beside {} (build both: cargo build --release \
         --workspace)",
        exe.display()
    );
    Ok(path)
}

/// The scene: a file, a name in samples/scenes/, or the embedded default.
fn scene_text(scene: Option<&str>) -> anyhow::Result<String> {
    let Some(s) = scene else {
        return Ok(SCENE.to_owned());
    };
    let file = Path::new(s);
    let named = Path::new("samples/scenes").join(format!("{s}.toml"));
    let path = if file.is_file() {
        file
    } else if named.is_file() {
        named.as_path()
    } else {
        anyhow::bail!("--scene {s}: no such file, nor samples/scenes/{s}.toml");
    };
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// The sample survey with its scanners at the addresses the emulator's state file names,
/// the state file and the control socket in the demo's folder (nothing shared with another
/// recorder or emulator on this machine); with the emulator's camera (`url = "sim"`, its
/// intrinsics and mount calibrated) when the scene has one.
fn survey_text(state: &Path, socket: &Path, scene: &str) -> anyhow::Result<String> {
    let mut doc: toml::Table = SURVEY
        .parse()
        .context("the embedded samples/survey.toml does not parse")?;
    let table = |doc: &mut toml::Table, key: &str| -> anyhow::Result<toml::Table> {
        Ok(match doc.remove(key) {
            Some(toml::Value::Table(t)) => t,
            None => toml::Table::new(),
            Some(_) => anyhow::bail!("embedded survey: [{key}] is not a table"),
        })
    };
    let mut sim = table(&mut doc, "sim")?;
    sim.insert("state_file".into(), state.display().to_string().into());
    doc.insert("sim".into(), sim.into());
    let mut run = table(&mut doc, "run")?;
    run.insert("socket".into(), socket.display().to_string().into());
    run.insert(
        "description".into(),
        "roadscan demo: emulated survey".into(),
    );
    doc.insert("run".into(), run.into());
    let Some(toml::Value::Array(lms)) = doc.get_mut("lms") else {
        anyhow::bail!("embedded survey: no [[lms]] scanners");
    };
    for l in lms.iter_mut() {
        if let Some(t) = l.as_table_mut() {
            t.insert("address".into(), "sim".into());
        }
    }
    if let Some(spec) = scene_camera(scene)? {
        let mut camera = toml::Table::new();
        camera.insert("name".into(), CAMERA_NAME.into());
        camera.insert("url".into(), "sim".into());
        camera.insert("rate_hz".into(), spec.rate_hz.into());
        doc.insert("camera".into(), toml::Value::Array(vec![camera.into()]));
        let c = spec.calibration();
        let m = spec.mount();
        let mut cal = toml::Table::new();
        cal.insert("width_px".into(), i64::from(spec.width_px).into());
        cal.insert("height_px".into(), i64::from(spec.height_px).into());
        for (k, v) in [
            ("fx_px", c.fx_px),
            ("fy_px", c.fy_px),
            ("cx_px", c.cx_px),
            ("cy_px", c.cy_px),
        ] {
            if let Some(v) = v {
                cal.insert(k.into(), v.into());
            }
        }
        for (k, v) in [
            ("x_m", m.x_m),
            ("y_m", m.y_m),
            ("z_m", m.z_m),
            ("roll_deg", m.roll_deg),
            ("pitch_deg", m.pitch_deg),
            ("yaw_deg", m.yaw_deg),
        ] {
            cal.insert(k.into(), v.into());
        }
        let mut calibration = table(&mut doc, "calibration")?;
        calibration.insert(CAMERA_NAME.into(), cal.into());
        doc.insert("calibration".into(), calibration.into());
    }
    Ok(toml::to_string(&doc)?)
}

/// The scene's `[camera]` table, typed (`None` without one).
fn scene_camera(scene: &str) -> anyhow::Result<Option<CameraSpec>> {
    let doc: toml::Table = scene.parse().context("the scene is not TOML")?;
    match doc.get("camera") {
        None => Ok(None),
        Some(v) => Ok(Some(
            CameraSpec::deserialize(v.clone()).context("the scene's [camera]")?,
        )),
    }
}

/// Runs one step to its end, its output into `log`; its exit code.
fn step(cmd: &mut Command, log: &Path) -> anyhow::Result<Option<i32>> {
    let out = File::create(log).with_context(|| format!("cannot create {}", log.display()))?;
    let err = out.try_clone()?;
    let status = cmd
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .status()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    Ok(status.code())
}

/// The emulator child; stopped (SIGTERM, then killed) when dropped.
struct Emulator(Option<Child>);

impl Emulator {
    fn start(exe: &Path, scene: &Path, state: &Path, log: &Path) -> anyhow::Result<Self> {
        let out = File::create(log).with_context(|| format!("cannot create {}", log.display()))?;
        let err = out.try_clone()?;
        let child = Command::new(exe)
            .arg("sim")
            .arg("--scene")
            .arg(scene)
            .arg("--state")
            .arg(state)
            .args(["--lms111", "127.0.0.1:0", "--lms400", "127.0.0.1:0"])
            .args(["--camera", "127.0.0.1:0"])
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .context("cannot start the emulator")?;
        Ok(Self(Some(child)))
    }

    /// Waits for the state file (written once every port and pty is open).
    fn wait_ready(&mut self, state: &Path) -> anyhow::Result<()> {
        let start = Instant::now();
        while start.elapsed() < SIM_START_TIMEOUT {
            if state.exists() {
                return Ok(());
            }
            if let Some(child) = self.0.as_mut() {
                if let Some(status) = child.try_wait()? {
                    anyhow::bail!("the emulator stopped at start ({status})");
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        anyhow::bail!(
            "the emulator wrote no state file in {} s",
            SIM_START_TIMEOUT.as_secs()
        )
    }

    fn stop(&mut self) {
        if let Some(mut child) = self.0.take() {
            // SIGTERM: the emulator closes its ports and removes its state file.
            let pid = child.id() as libc::pid_t;
            // SAFETY: kill(2) on our own child's pid, which has not been reaped yet.
            unsafe {
                libc::kill(pid, libc::SIGTERM);
            }
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(5) {
                if matches!(child.try_wait(), Ok(Some(_))) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_survey_points_at_the_emulator_of_the_demo() {
        let text = survey_text(Path::new("/d/sim.json"), Path::new("/d/c.sock"), SCENE).unwrap();
        let doc: toml::Table = text.parse().unwrap();
        assert_eq!(doc["sim"]["state_file"].as_str(), Some("/d/sim.json"));
        assert_eq!(doc["run"]["socket"].as_str(), Some("/d/c.sock"));
        let lms = doc["lms"].as_array().unwrap();
        assert_eq!(lms.len(), 2);
        assert!(lms.iter().all(|l| l["address"].as_str() == Some("sim")));
        // The calibration survives the round trip.
        assert_eq!(
            doc["calibration"]["lms111"]["roll_deg"].as_float(),
            Some(98.0)
        );
        // The default scene has no camera.
        assert!(!doc.contains_key("camera"));
    }

    #[test]
    fn a_scene_with_a_camera_puts_the_emulators_camera_in_the_survey() {
        let scene = format!("{SCENE}\n[camera]\nwidth_px = 640\nheight_px = 480\nrate_hz = 12\n");
        let text = survey_text(Path::new("/d/sim.json"), Path::new("/d/c.sock"), &scene).unwrap();
        let f = roadscan::survey::SurveyFile::from_text("demo.toml".into(), text).unwrap();
        let c = &f.survey.camera[0];
        assert_eq!(
            (c.name.as_str(), c.url.as_deref(), c.rate_hz),
            ("camera", Some("sim"), Some(12.0))
        );
        let cal = &f.calibration.cameras["camera"];
        // The image centre, the spec's default focal length and mount (the scene gave none).
        assert_eq!(
            (cal.width_px, cal.cx_px, cal.cy_px),
            (Some(640), Some(320.0), Some(240.0))
        );
        let spec = CameraSpec::default();
        assert_eq!(cal.fx_px, Some(spec.fx_px));
        assert_eq!(cal.mount, Some(spec.mount()));
    }

    #[test]
    fn a_taken_folder_gets_the_next_number() {
        let base = std::env::temp_dir().join(format!("rs-demo-{}", std::process::id()));
        std::fs::create_dir_all(base.join("x")).unwrap();
        assert_eq!(free_folder(&base, "x"), base.join("x-2"));
        assert_eq!(free_folder(&base, "y"), base.join("y"));
        std::fs::remove_dir_all(&base).unwrap();
    }
}
