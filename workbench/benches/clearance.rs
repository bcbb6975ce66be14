//! `clearance` + `road` on an emulated run, against the budget of ≥ 60× faster than the run
//! lasted (DESIGN.md "Budgets"). The run is the Moore Park tunnel scene (≈ 39 s of LMS111,
//! LMS400, IMU, GPS and odometer data) written once as an MCAP file; the figure to quote is
//! run duration / time per iteration.

use criterion::{criterion_group, criterion_main, Criterion};
use roadscan::monitor::fade::FadeConfig;
use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::clearance::clearance;
use roadscan_workbench::inventory::inventory;
use roadscan_workbench::survey::{collect, Calibration};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let scene_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/scenes/moore-park-tunnel.toml");
    let scene = Scene::load(&scene_path).expect("scene");
    let world = World::new(scene, &SimSettings::default(), 1).expect("world");
    let run = std::env::temp_dir().join(format!(
        "roadscan-bench-clearance-{}.mcap",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&run);
    roadscan::run::emulated::write_world(world, &run, &scene_path).expect("write run");
    let duration_s = collect(&run, Calibration::default())
        .expect("run")
        .duration_s;
    eprintln!("run lasts {duration_s:.1} s");
    let mut g = c.benchmark_group("workbench");
    g.sample_size(10);
    g.bench_function("clearance_and_road_moore_park", |b| {
        b.iter(|| {
            let survey = collect(&run, Calibration::default()).expect("run");
            let s = clearance(&survey, Some(4.3));
            let inv = inventory(&survey, &FadeConfig::default());
            (s.len(), inv.lines.len())
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&run);
}

criterion_group!(benches, bench);
criterion_main!(benches);
