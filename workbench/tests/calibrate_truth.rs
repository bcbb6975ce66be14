//! The range-bias calibration on an emulated tunnel run recovers the emulator's true LMS111
//! range error (the truth file's `sensors.lms111.range_bias`) over the span both scanners see.

use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::calibration::echoes::collect_echoes;
use roadscan_workbench::calibration::range_bias::{estimate, EstimateConfig};
use roadscan_workbench::calibration::CalibrationChoice;

/// The reference's own systematic bound, mm (LMS400 datasheet ±4 mm [thesis §3.7]): the
/// calibration inherits it.
const REFERENCE_SYSTEMATIC_MM: f64 = 4.0;

#[test]
fn calibrating_on_the_tunnel_recovers_the_true_range_bias() {
    let scene_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../samples/scenes/moore-park-tunnel.toml");
    let scene = Scene::load(&scene_path).unwrap();
    let world = World::new(scene, &SimSettings::default(), 3).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let out =
        std::env::temp_dir().join(format!("roadscan-wb-calibrate-{}.mcap", std::process::id()));
    let _ = std::fs::remove_file(&out);
    roadscan::sim::run_file::write_world(world, &out, &scene_path).unwrap();
    // The mount the run carries, as `roadscan-workbench calibrate RUN` takes it.
    let echoes = collect_echoes(&out, &CalibrationChoice::default()).unwrap();
    let _ = std::fs::remove_file(&out);
    let est = estimate(&echoes.beams, &echoes.refs, &EstimateConfig::default());

    let rb = &truth["sensors"]["lms111"]["range_bias"];
    assert_eq!(rb["model"], "a_sin_2theta_plus_phi");
    let (a_mm, phase) = (
        rb["amplitude_mm"].as_f64().unwrap(),
        rb["phase_rad"].as_f64().unwrap(),
    );
    let true_mm = |deg: f64| a_mm * (2.0 * deg.to_radians() + phase).sin();
    let span = est.bins.last().unwrap().angle_deg - est.bins.first().unwrap().angle_deg;
    assert!(span >= 30.0, "span {span}° only");
    let mut sq = 0.0;
    for b in &est.bins {
        let e = b.bias_mm - true_mm(b.angle_deg);
        println!(
            "{:6.1}° {:+6.2} mm vs {:+6.2} (n {}, se {:.2})",
            b.angle_deg,
            b.bias_mm,
            true_mm(b.angle_deg),
            b.count,
            b.std_error_mm
        );
        assert!(
            e.abs() <= REFERENCE_SYSTEMATIC_MM + 3.0 * b.std_error_mm,
            "{}°: {:.2} vs {:.2} mm",
            b.angle_deg,
            b.bias_mm,
            true_mm(b.angle_deg)
        );
        sq += e * e;
    }
    let rms = (sq / est.bins.len() as f64).sqrt();
    println!(
        "{} bins, RMS error {rms:.2} mm, single-beam σ {:.1} mm",
        est.bins.len(),
        est.residual_sigma_mm
    );
    // Half the reference's bound: the LMS400's ripple is 25…50 % of it.
    assert!(
        rms <= REFERENCE_SYSTEMATIC_MM / 2.0 + 0.5,
        "RMS {rms:.2} mm"
    );
    // The single-beam scatter is the LMS111's 12 mm σ (datasheet) and a little of the reference.
    assert!(
        (11.0..14.0).contains(&est.residual_sigma_mm),
        "{}",
        est.residual_sigma_mm
    );
}
