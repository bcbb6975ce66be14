//! The emulated odometer over two laps of a scene, as `roadscan sim --scene` serves it live
//! (the route starts over, and the counter with it): the counter line and the UBX wheel
//! ticks each give a chainage through `roadscan::sensors::odo::chainage`, and both follow the
//! vehicle's true distance (the emulator's trajectory) across the loop, with one reset there.

use std::path::Path;
use std::sync::Arc;

use roadscan::sensors::odo::chainage::{self, Step};
use roadscan::sensors::odo::reading::{self, OdometerReading, OdometerSource};
use roadscan::sim::{Scene, SimSensor, SimSettings, World};

#[test]
fn counter_line_and_ubx_ticks_follow_the_true_distance_across_the_emulator_loop() {
    let scene = Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/pedestrian-bridge.toml"),
    )
    .unwrap();
    let mut settings = SimSettings::default();
    settings.lms111.enabled = false;
    settings.lms400.enabled = false;
    settings.gps.enabled = false;
    settings.imu.enabled = false;
    // Both forms at the same instants, so that they can be compared reading by reading.
    settings.odometer.line_rate_hz = 50.0;
    settings.odometer.ubx_rate_hz = 50.0;
    let model = World::new(scene, &settings, 4).unwrap().model().clone();
    let lap_s = model.duration_s();
    let lap_ns = (lap_s * 1e9) as u64;
    let route_m = model.trajectory.at(lap_s).distance_m;
    let mut readings: Vec<(u64, OdometerReading)> = Vec::new();
    let mut truth: Vec<(u64, f64)> = Vec::new();
    for lap in 0..2u64 {
        let mut m = (*model).clone();
        m.t0_ns = model.t0_ns + lap * lap_ns;
        for msg in World::from_model(Arc::new(m)) {
            if msg.sensor != SimSensor::Odometer {
                continue;
            }
            let r = reading::decode(&msg.bytes).expect("every odometer frame decodes");
            let t_s = (msg.t_ns - model.t0_ns - lap * lap_ns) as f64 * 1e-9;
            if r.source == OdometerSource::CounterLine {
                truth.push((
                    msg.t_ns,
                    lap as f64 * route_m + model.trajectory.at(t_s).distance_m,
                ));
            }
            readings.push((msg.t_ns, r));
        }
    }
    let tpm = settings.odometer.ticks_per_m;
    let line = chainage::track(&readings, tpm, 0.0).unwrap();
    let ubx_only: Vec<_> = readings
        .iter()
        .copied()
        .filter(|r| r.1.source == OdometerSource::UbxSingleTick)
        .collect();
    let ubx = chainage::track(&ubx_only, tpm, 0.0).unwrap();
    assert_eq!(line.source, Some(OdometerSource::CounterLine));
    assert_eq!(ubx.source, Some(OdometerSource::UbxSingleTick));
    // One reset each, at the loop, and nothing else.
    for t in [&line, &ubx] {
        assert_eq!(t.breaks.len(), 1, "{:?}", t.breaks);
        assert!(matches!(t.breaks[0].step, Step::Reset { .. }));
        assert!(((t.breaks[0].t_ns - model.t0_ns) as f64 * 1e-9 - lap_s).abs() < 0.1);
    }
    assert_eq!(line.points.len(), ubx.points.len());
    assert_eq!(line.points.len(), truth.len());
    // The emulated odometer counts 0.3 % long (its scale error); the chainage loses at most
    // one line period at the loop (the distance from the route's start to the first line).
    let scale = 1.0 + settings.odometer.scale_error * settings.noise_scale;
    let period_m = 25.0 / settings.odometer.line_rate_hz;
    for ((a, b), (t, d)) in line.points.iter().zip(&ubx.points).zip(&truth) {
        assert_eq!(a, b, "counter line and UBX ticks differ");
        assert_eq!(a.0, *t);
        let want = d * scale;
        assert!(
            a.1 <= want + 1.0 / tpm && a.1 >= want - period_m - 2.0 / tpm,
            "chainage {} m, true {want} m",
            a.1
        );
    }
    let end = line.points.last().unwrap().1;
    assert!(
        end > 1.9 * route_m,
        "continuous across the loop: {end} m of {route_m} m a lap"
    );
}
