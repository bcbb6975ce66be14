//! Real-time road monitor throughput: LMS111 scans per second through `Monitor::process`
//! (ground fit, first-echo correction, boundaries, stripes, fuzzy filter, lanes). The
//! console's budget is 100 ms per scan; at 50 Hz one core must sustain well over 50 scans/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::monitor::cartesian::PolarScan;
use roadscan::monitor::{Monitor, MonitorConfig};
use roadscan::sensors::lms::{split_frame, ScanData};
use roadscan::sim::scene::Scene;
use roadscan::sim::{SimSensor, SimSettings, World};
use std::path::Path;

/// A few hundred real emulated LMS111 scans of the tunnel scene.
fn scans() -> Vec<(Vec<f32>, Vec<f32>, f64, f64)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/moore-park-tunnel.toml");
    let scene = Scene::load(&path).expect("scene");
    let world = World::new(scene, &SimSettings::default(), 1).expect("world");
    let mut out = Vec::new();
    for m in world
        .filter(|m| m.sensor == SimSensor::Lms111)
        .step_by(4)
        .take(400)
    {
        let (dialect, payload, _) = split_frame(&m.bytes, 1 << 20).expect("frame");
        let scan = ScanData::decode(payload, dialect).expect("scan");
        let dist = scan.channel_16bit(b"DIST1").expect("DIST1");
        let rssi = scan.channel_8bit(b"RSSI1").expect("RSSI1");
        out.push((
            dist.values.iter().map(|&d| f32::from(d) / 1000.0).collect(),
            rssi.values.iter().map(|&r| f32::from(r) / 255.0).collect(),
            dist.start_angle_deg(),
            dist.angular_step_deg(),
        ));
    }
    out
}

fn bench(c: &mut Criterion) {
    let scans = scans();
    let cfg = MonitorConfig::new(roadscan::monitor::cartesian::Mounting {
        lateral_m: 0.324,
        height_m: 2.3,
        rotation_deg: 180.0,
        mirrored: true,
    });
    let mut monitor = Monitor::new(cfg);
    let mut g = c.benchmark_group("monitor");
    g.throughput(Throughput::Elements(scans.len() as u64));
    g.bench_function("lms111_scans", |b| {
        b.iter(|| {
            let mut lanes = 0;
            for (r, rem, start, step) in &scans {
                let cs = monitor.process(&PolarScan {
                    start_angle_deg: *start,
                    step_deg: *step,
                    ranges_m: r,
                    remission: rem,
                });
                lanes += cs.lanes.lanes.len();
            }
            lanes
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
