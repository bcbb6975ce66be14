//! Every shipped scene loads, its truth is computed from the geometry and matches the thesis'
//! figures where the scene reproduces one, and a few seconds of every sensor are emitted.

use std::path::{Path, PathBuf};

use roadscan::sim::{Scene, SimSensor, SimSettings, World};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes")
}

fn load(name: &str) -> Scene {
    Scene::load(&scenes_dir().join(format!("{name}.toml"))).unwrap()
}

#[test]
fn moore_park_tunnel_truth_matches_the_thesis() {
    let world = World::new(load("moore-park-tunnel"), &SimSettings::default(), 1).unwrap();
    let truth = world.truth();
    let tunnel = truth
        .structures
        .iter()
        .find(|s| s.name == "Moore Park tunnel")
        .unwrap();
    // Thesis Table 4.1 and §4.5: 4.55 m left (19.93 m, 1.81 m), 4.53 m right (82.60 m, 6.23 m).
    let l = &tunnel.lanes;
    assert_eq!(l.len(), 2);
    println!("{l:?}");
    assert!((l[0].min_clearance_m - 4.55).abs() < 0.005, "{:?}", l[0]);
    assert!((l[1].min_clearance_m - 4.53).abs() < 0.005, "{:?}", l[1]);
    assert!(
        (l[0].chainage_m - 19.93).abs() < 0.05
            && (l[0].offset_from_left_border_m - 1.81).abs() < 0.02
    );
    assert!(
        (l[1].chainage_m - 82.60).abs() < 0.05
            && (l[1].offset_from_left_border_m - 6.23).abs() < 0.02
    );
    assert!(l[0].vehicle_lane && !l[1].vehicle_lane);
    let apb = truth.structures.iter().find(|s| s.name == "APB").unwrap();
    let apb_min = apb
        .lanes
        .iter()
        .map(|x| x.min_clearance_m)
        .fold(f64::INFINITY, f64::min);
    assert!((apb_min - 4.43).abs() < 0.005, "{apb_min}");
}

#[test]
fn a_few_seconds_of_every_sensor_come_in_time_order() {
    let mut world = World::new(load("moore-park-tunnel"), &SimSettings::default(), 7).unwrap();
    let mut last = 0;
    let mut counts = [0usize; 5];
    let mut t0 = None::<u64>;
    for msg in world.by_ref() {
        let t0v = *t0.get_or_insert(msg.t_ns);
        assert!(msg.t_ns >= last);
        last = msg.t_ns;
        if msg.t_ns - t0v > 2_000_000_000 {
            break;
        }
        counts[msg.sensor as usize] += 1;
    }
    // 2 s: LMS111 50 Hz, LMS400 370 Hz, GPS 5 Hz × 6 sentences, IMU 100 Hz, odometer 50 + 10 Hz.
    assert_eq!(counts[SimSensor::Lms111 as usize], 101);
    assert_eq!(counts[SimSensor::Lms400 as usize], 741);
    assert_eq!(counts[SimSensor::Gps as usize], 11 * 6);
    assert_eq!(counts[SimSensor::Imu as usize], 201);
    assert_eq!(counts[SimSensor::Odometer as usize], 101 + 21);
}
