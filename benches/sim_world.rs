//! How much faster than real time the emulator produces a survey of every sensor.
//!
//! One iteration = the first 60 s of the Moore Park tunnel scene at 35 km/h (APB, tunnel with
//! arch, bulges and lights, GPS outage): LMS111 50 Hz × 541 beams, LMS400 370 Hz × 281 beams,
//! GPS 5 Hz × 6 sentences, IMU 100 Hz, odometer 50 + 10 Hz, all framed as on the wire.
//! Speed-up = 60 s / the reported time per iteration.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sim::{Scene, SimSettings, World, WorldModel};
use std::sync::Arc;

/// Simulated seconds per iteration.
const SURVEY_S: u64 = 60;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/moore-park-tunnel.toml");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.vehicle.speed_kmh = vec![[0.0, 35.0], [scene.length_m(), 35.0]];
    let model = Arc::new(
        WorldModel::new(scene, &SimSettings::default(), 1).unwrap_or_else(|e| panic!("{e}")),
    );
    assert!(
        model.duration_s() > SURVEY_S as f64,
        "scene too short: {} s",
        model.duration_s()
    );
    let mut g = c.benchmark_group("sim_world");
    g.sample_size(10);
    g.throughput(Throughput::Elements(SURVEY_S));
    g.bench_function("60s_survey_all_sensors", |b| {
        b.iter(|| {
            let world = World::from_model(Arc::clone(&model));
            let t0 = model.t0_ns;
            let mut bytes = 0usize;
            for m in world.take_while(|m| m.t_ns - t0 <= SURVEY_S * 1_000_000_000) {
                bytes += m.bytes.len();
            }
            black_box(bytes)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
