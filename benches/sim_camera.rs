//! Whether the emulated camera keeps `sim --out` faster than real time: one frame of the
//! urban-street scene's camera (800×600, its `[camera]` defaults), rendered and JPEG-encoded,
//! and the same frame's render alone. At the scene's 10 Hz a frame must take < 100 ms of
//! wall time (with both cores) for the camera alone to keep pace; the scanners, IMU, GPS and
//! odometer add what `sim_world` measures.
//!
//! The whole `sim --out` of urban-street (26.7 s of survey: every sensor and 268 camera
//! frames, written to a run file) is timed too: faster than real time = under 26.7 s an
//! iteration.
//!
//! `cargo bench --bench sim_camera -- frame` (one frame, frames/s = the throughput) and
//! `cargo bench --bench sim_camera -- sim_out` (the whole run; 10 samples).

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sim::camera::{CameraRig, CameraSpec};
use roadscan::sim::{Scene, SimSettings, World, WorldModel};

/// Emulator time of the frame, s: on the curve, kerbs, lines and the "ED ONLY" marking ahead.
const FRAME_T_S: f64 = 12.0;
/// Emulator time of the tunnel frame, s (60 km/h: 320 m in, 30 m before the upgrade).
const TUNNEL_T_S: f64 = 19.0;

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
    g.bench_function("frame_urban_street_800x600_render_and_jpeg", |b| {
        b.iter(|| black_box(rig.frame_jpeg(black_box(FRAME_T_S)).map(|j| j.len())))
    });
    g.bench_function("frame_urban_street_800x600_render", |b| {
        b.iter(|| black_box(rig.frame_rgb(black_box(FRAME_T_S)).map(|j| j.len())))
    });
    // Inside the Moore Park tunnel (walls, arch, lights, bulges; the road rising ahead) with
    // the default camera: the costliest view the shipped scenes give.
    let tunnel =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/moore-park-tunnel.toml");
    let tunnel = Scene::load(&tunnel).unwrap_or_else(|e| panic!("{e}"));
    let tunnel = Arc::new(
        WorldModel::new(tunnel, &SimSettings::default(), 1).unwrap_or_else(|e| panic!("{e}")),
    );
    let in_tunnel = CameraRig::new(tunnel, CameraSpec::default());
    g.bench_function("frame_moore_park_tunnel_800x600_render_and_jpeg", |b| {
        b.iter(|| black_box(in_tunnel.frame_jpeg(black_box(TUNNEL_T_S)).map(|j| j.len())))
    });
    g.finish();
    let mut g = c.benchmark_group("sim_camera_run");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    let dir =
        std::env::temp_dir().join(format!("roadscan-bench-sim-camera-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let mut k = 0u64;
    g.bench_function("sim_out_urban_street_all_sensors_and_camera", |b| {
        b.iter(|| {
            k += 1;
            let out = dir.join(format!("run-{k}.mcap"));
            let world = World::from_model(Arc::clone(&model));
            let summary = roadscan::sim::run_file::write_world(world, &out, &path)
                .unwrap_or_else(|e| panic!("{e}"));
            let _ = std::fs::remove_file(&out);
            black_box(summary.messages)
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
