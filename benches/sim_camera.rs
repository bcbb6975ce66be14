//! Whether the emulated camera keeps `sim --out` faster than real time: one frame of the
//! urban-street scene's camera (800×600, its `[camera]` defaults), rendered and JPEG-encoded,
//! and the same frame's render alone. At the scene's 10 Hz a frame must take < 100 ms of
//! wall time (with both cores) for the camera alone to keep pace; the scanners, IMU, GPS and
//! odometer add what `sim_world` measures.
//!
//! `cargo bench --bench sim_camera` (release). Frames/s = the reported throughput.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sim::camera::CameraRig;
use roadscan::sim::{Scene, SimSettings, WorldModel};

/// Emulator time of the frame, s: on the curve, kerbs, lines and the "ED ONLY" marking ahead.
const FRAME_T_S: f64 = 12.0;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/urban-street.toml");
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let model = Arc::new(
        WorldModel::new(scene, &SimSettings::default(), 1).unwrap_or_else(|e| panic!("{e}")),
    );
    let rig = CameraRig::of_scene(&model).unwrap_or_else(|| panic!("urban-street has a [camera]"));
    let mut g = c.benchmark_group("sim_camera");
    g.sample_size(20);
    g.throughput(Throughput::Elements(1));
    g.bench_function("urban_street_800x600_render_and_jpeg", |b| {
        b.iter(|| black_box(rig.frame_jpeg(black_box(FRAME_T_S)).map(|j| j.len())))
    });
    g.bench_function("urban_street_800x600_render", |b| {
        b.iter(|| black_box(rig.frame_rgb(black_box(FRAME_T_S)).map(|j| j.len())))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
