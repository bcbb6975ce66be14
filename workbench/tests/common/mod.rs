//! Emulated runs for the end-to-end tests: the emulator's World in-process, its bytes decoded
//! by the same functions the run reader uses.

use std::path::{Path, PathBuf};

use roadscan::sim::{Scene, SimSettings, SimSensor, World};
use roadscan_workbench::run_input::{decode_counter_line, decode_euler, decode_lms111, decode_lms400, Input, InputSummary};
use roadscan_workbench::survey::{Calibration, Collector, Survey};

pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/scenes")
}

/// Emulates `scene` with `noise_scale`; returns the reduced survey and the truth as JSON.
pub fn emulate(scene: &Path, noise_scale: f64, seed: u64) -> (Survey, serde_json::Value) {
    let scene = Scene::load(scene).unwrap_or_else(|e| panic!("{}: {e}", scene.display()));
    let settings = SimSettings {
        noise_scale,
        ..SimSettings::default()
    };
    let mut world = World::new(scene, &settings, seed).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let mut c = Collector::new(Calibration::default());
    let mut scan = roadscan::sensors::lms::ScanData::default();
    while let Some(m) = world.next() {
        let t_ns = m.t_ns;
        match m.sensor {
            SimSensor::Lms111 => {
                decode_lms111(&m.bytes, &mut scan).unwrap();
                c.push(&Input::Lms111 { t_ns, scan: &scan });
            }
            SimSensor::Lms400 => {
                let scan = decode_lms400(&m.bytes).unwrap();
                c.push(&Input::Lms400 { t_ns, scan: &scan });
            }
            SimSensor::Odometer => {
                if let Some(ticks) = decode_counter_line(&m.bytes) {
                    c.push(&Input::Odometer { t_ns, ticks });
                }
            }
            SimSensor::Imu => {
                if let Some([r, p, y]) = decode_euler(&m.bytes) {
                    c.push(&Input::Imu { t_ns, roll_deg: r, pitch_deg: p, yaw_deg: y });
                }
            }
            SimSensor::Gps => {}
        }
    }
    (c.finish(InputSummary::default()), truth)
}
