//! `process` on a 10-minute emulated run — one read, then clearance and the road inventory side
//! by side, as `roadscan-workbench process` does them — against the budget of ≥ 300× faster
//! than the run lasted and ≤ 200 MB (DESIGN.md "Budgets"; the acceptance check
//! `checks/process-speed` times the binary itself).
//!
//! The run: an 11 km two-lane road driven at 65 km/h (≈ 10 min), repeating every 1.1 km the
//! shipped scenes' APB and tunnel (moore-park-tunnel), footbridge (pedestrian-bridge) and
//! steel bridge (steel-bridge), emulated with `roadscan::sim::World` and written with
//! `roadscan::sim::run_file::write_world`. It is generated once and cached under
//! `target/roadscan-bench/` (the name carries a hash of the scene and emulator settings).
//!
//! Throughput is declared as the run's duration in ms, so criterion's `Kelem/s` figure *is*
//! the ratio run duration / processing time (1 Kelem/s = 1 s of run per s; 300× is
//! 300 Kelem/s). The peak resident memory of one `process` is printed before the timing
//! (`VmHWM` of this process, Linux).

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::clearance::clearance;
use roadscan_workbench::inventory::{inventory_with, InventoryConfig};
use roadscan_workbench::reduce::Needs;
use roadscan_workbench::survey::{collect_run_with, CollectOptions, Survey};

/// Length of one block of structures, m; the route holds [`BLOCKS`] of them.
const BLOCK_M: f64 = 1100.0;
const BLOCKS: usize = 10;
const SPEED_KMH: f64 = 65.0;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/scenes")
}

/// The `[[structures]]` of a shipped scene.
fn structures_of(scene: &str) -> Vec<toml::Value> {
    let path = scenes_dir().join(scene);
    let text = std::fs::read_to_string(&path).expect("shipped scene");
    let v: toml::Value = toml::from_str(&text).expect("scene TOML");
    v.get("structures")
        .and_then(|s| s.as_array())
        .cloned()
        .unwrap_or_default()
}

/// The long scene as TOML text.
fn long_scene() -> String {
    let tunnel = structures_of("moore-park-tunnel.toml"); // APB at 60 m, tunnel 100–565 m
    let foot = structures_of("pedestrian-bridge.toml");
    let steel = structures_of("steel-bridge.toml");
    let length_m = BLOCK_M * BLOCKS as f64;
    let mut structures = Vec::new();
    for b in 0..BLOCKS {
        let base = b as f64 * BLOCK_M;
        let place = |s: &toml::Value, at_m: f64, n: usize| {
            let mut s = s.clone();
            if let Some(t) = s.as_table_mut() {
                t.insert("from_m".into(), toml::Value::Float(base + at_m));
                let name = t.get("name").and_then(|v| v.as_str()).unwrap_or("s");
                t.insert("name".into(), format!("{name} {}", b * 4 + n).into());
            }
            s
        };
        for (n, s) in tunnel.iter().enumerate() {
            let at = s
                .get("from_m")
                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
            structures.push(place(s, at.unwrap_or(100.0), n));
        }
        structures.extend(foot.iter().map(|s| place(s, 700.0, 2)));
        structures.extend(steel.iter().map(|s| place(s, 900.0, 3)));
    }
    let mut scene = toml::map::Map::new();
    scene.insert("name".into(), "bench-10-minutes".into());
    scene.insert(
        "description".into(),
        "11 km at 65 km/h: APB, tunnel, footbridge and steel bridge every 1.1 km".into(),
    );
    scene.insert("start_utc".into(), "2026-03-02T01:00:00Z".into());
    let origin: toml::Value = toml::from_str(
        "lat_deg = -33.8925\nlon_deg = 151.2210\nheight_m = 40.0\nheading_deg = 20.0",
    )
    .expect("origin");
    scene.insert("origin".into(), origin);
    let route: Vec<toml::Value> = (0..BLOCKS)
        .map(|_| {
            toml::from_str(&format!("kind = \"straight\"\nlength_m = {BLOCK_M}")).expect("route")
        })
        .collect();
    scene.insert("route".into(), route.into());
    let cross: toml::Value = toml::from_str(
        "from_m = 0\nlanes = 3\nlane_width_m = 3.5\nleft_shoulder_m = 0.5\nright_shoulder_m = 0.5",
    )
    .expect("cross section");
    scene.insert("cross_section".into(), vec![cross].into());
    scene.insert("structures".into(), structures.into());
    let surface: toml::Value = toml::from_str(&format!(
        "from_m = 0\nto_m = {length_m}\nleft = {{ model = \"psd\", class = \"A\" }}\nright = {{ model = \"psd\", class = \"A\" }}"
    ))
    .expect("surface");
    scene.insert("surface".into(), vec![surface].into());
    let vehicle: toml::Value = toml::from_str(&format!(
        "lane = 2\nspeed_kmh = [[0, {SPEED_KMH}], [{length_m}, {SPEED_KMH}]]"
    ))
    .expect("vehicle");
    scene.insert("vehicle".into(), vehicle);
    toml::to_string(&toml::Value::Table(scene)).expect("scene to TOML")
}

/// FNV-1a, to name the cached run after its scene.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The cached run (generated on first use), and whether it was generated now.
fn long_run() -> (PathBuf, bool) {
    let text = long_scene();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/roadscan-bench");
    std::fs::create_dir_all(&dir).expect("bench directory");
    // The emulator's settings (mounts, rates, noise) are part of what the run is.
    let id = fnv1a(&format!("{text}{:?}", SimSettings::default()));
    let run = dir.join(format!("ten-minutes-{id:016x}.mcap"));
    if run.exists() {
        return (run, false);
    }
    let scene_path = dir.join(format!("ten-minutes-{id:016x}.toml"));
    std::fs::write(&scene_path, &text).expect("scene file");
    let scene = Scene::parse(&text, &scene_path).expect("long scene");
    let world = World::new(scene, &SimSettings::default(), 1).expect("world");
    let partial = run.with_extension("partial.mcap");
    let _ = std::fs::remove_file(&partial);
    eprintln!("generating {} (once)…", run.display());
    roadscan::sim::run_file::write_world(world, &partial, &scene_path).expect("write run");
    std::fs::rename(&partial, &run).expect("cache run");
    (run, true)
}

fn read(run: &Path, needs: Needs) -> Survey {
    let options = CollectOptions {
        needs,
        ..CollectOptions::default()
    };
    collect_run_with(run, &CalibrationChoice::default(), &options).expect("run")
}

/// `process` without its output files: one read, the two analyses on a core each.
fn process(run: &Path) -> (usize, usize) {
    let survey = read(run, Needs::default());
    let cfg = InventoryConfig::default();
    let (s, inv) = rayon::join(
        || clearance(&survey, Some(4.3)),
        || inventory_with(&survey, &cfg),
    );
    (s.len(), inv.lines.len())
}

/// Peak resident set of this process so far, MB (`VmHWM`, Linux); `None` elsewhere.
fn peak_resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

fn bench(c: &mut Criterion) {
    let (run, generated) = long_run();
    let survey = read(&run, Needs::default());
    let duration_s = survey.duration_s;
    eprintln!(
        "run: {} s, {} LMS111 + {} LMS400 scans",
        duration_s.round(),
        survey.input.lms111_scans,
        survey.input.lms400_scans,
    );
    drop(survey);
    let (structures, lines) = process(&run);
    eprintln!(
        "process: {structures} structures, {lines} lines; peak resident {} (budget 200 MB)",
        match peak_resident_mb() {
            // The emulator's memory would count: the figure holds from the next run on.
            _ if generated => "not measured (the run was generated in this process)".into(),
            Some(mb) => format!("{mb:.0} MB"),
            None => "unknown".into(),
        }
    );
    let mut g = c.benchmark_group("ten_minute_run");
    g.sample_size(10);
    g.throughput(Throughput::Elements((duration_s * 1e3) as u64));
    g.bench_function("process", |b| b.iter(|| process(&run)));
    g.bench_function("collect", |b| {
        b.iter(|| read(&run, Needs::default()).sections.len())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
