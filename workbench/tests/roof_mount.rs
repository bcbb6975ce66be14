//! A run recorded on another vehicle: its cross-section scanner named `roof`, mounted higher,
//! further left and rolled otherwise than the emulator's default, its LMS400 named `deck`.
//! `clearance` and `road` read it with no flags (the scanners found by model in the run's
//! calibration) and match the emulator's truth; read with the default sample survey's mount
//! instead, the same run gives visibly wrong clearances (so the test can fail).

use std::path::Path;

use roadscan::monitor::fade::FadeConfig;
use roadscan::sim::{Scene, SimSettings, World};
use roadscan::survey::SurveyFile;
use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::clearance::{clearance, StructureClearance};
use roadscan_workbench::inventory::inventory;
use roadscan_workbench::survey::collect_run;
use serde_json::Value;

/// The other vehicle's LMS111: y, z, roll.
const ROOF: (f64, f64, f64) = (0.45, 2.55, 101.0);
/// Its LMS400: y, z (upright).
const DECK: (f64, f64) = (-0.25, 2.50);
/// Clearance tolerance in the vehicle's lane and in the others, m (as clearance_truth.rs).
const VEHICLE_LANE_M: f64 = 0.010;
const OTHER_LANES_M: f64 = 0.030;

fn survey_text() -> String {
    let (y, z, roll) = ROOF;
    let (dy, dz) = DECK;
    format!(
        r#"
[[lms]]
name = "roof"
model = "lms111"
address = "sim"
[[lms]]
name = "deck"
model = "lms400"
address = "sim"
[[serial]]
name = "wheel"
kind = "odometer"
protocol = "counter-line"
device = "sim"
[calibration.roof]
y_m = {y}
z_m = {z}
roll_deg = {roll}
[calibration.deck]
y_m = {dy}
z_m = {dz}
roll_deg = 0
[calibration.wheel]
ticks_per_m = 50
"#
    )
}

/// Worst clearance error over the lanes whose minimum was seen, m, and the failures.
fn errors(result: &[StructureClearance], truth: &Value) -> (f64, Vec<String>) {
    let mut bad = Vec::new();
    let mut worst = 0.0_f64;
    let ts = truth["structures"].as_array().cloned().unwrap_or_default();
    if result.len() != ts.len() {
        bad.push(format!("{} structures, {} true", result.len(), ts.len()));
    }
    for t in &ts {
        let kind = t["kind"].as_str().unwrap_or("");
        let Some(r) = result.iter().find(|r| r.kind.name() == kind) else {
            bad.push(format!("no {kind}"));
            continue;
        };
        let tl = t["lanes"].as_array().cloned().unwrap_or_default();
        if r.lane_count != tl.len() {
            bad.push(format!("{kind}: {} lanes, {} true", r.lane_count, tl.len()));
        }
        for l in &tl {
            let lane = l["lane"].as_u64().unwrap_or(0) as u32;
            let Some(m) = r.lanes.iter().find(|m| m.lane == lane) else {
                bad.push(format!("{kind} lane {lane} missing"));
                continue;
            };
            let e = m.min_clearance_m - l["min_clearance_m"].as_f64().unwrap_or(f64::NAN);
            let tol = if l["vehicle_lane"].as_bool() == Some(true) {
                VEHICLE_LANE_M
            } else {
                OTHER_LANES_M
            };
            println!(
                "{kind} lane {lane}: {:.4} m, error {:+.1} mm ({})",
                m.min_clearance_m,
                e * 1000.0,
                m.scanner.name()
            );
            if !m.complete {
                continue;
            }
            worst = worst.max(e.abs());
            if e.abs() > tol {
                bad.push(format!("{kind} lane {lane}: error {:+.1} mm", e * 1000.0));
            }
        }
    }
    (worst, bad)
}

#[test]
fn a_run_with_a_scanner_named_roof_elsewhere_is_processed_right_without_flags() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scene_path = root.join("samples/scenes/pedestrian-bridge.toml");
    let scene = Scene::load(&scene_path).unwrap();
    let mut settings = SimSettings::default();
    (
        settings.lms111.y_m,
        settings.lms111.z_m,
        settings.lms111.roll_deg,
    ) = ROOF;
    (settings.lms400.y_m, settings.lms400.z_m) = DECK;
    let world = World::new(scene, &settings, 1).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let survey = SurveyFile::from_text("vehicle.toml".into(), survey_text()).unwrap();
    let out = std::env::temp_dir().join(format!("roadscan-wb-roof-{}.mcap", std::process::id()));
    let _ = std::fs::remove_file(&out);
    roadscan::sim::run_file::write_world_with_survey(world, &out, &scene_path, &survey).unwrap();

    let run = collect_run(&out, &CalibrationChoice::default()).unwrap();
    assert_eq!(run.calibration.lms111.height_m, ROOF.1);
    let (worst, bad) = errors(&clearance(&run, None), &truth);
    assert!(bad.is_empty(), "{bad:#?}");
    println!("worst clearance error {:.1} mm", worst * 1000.0);
    // `road`: the lane count of every stretch is the truth's there.
    let inv = inventory(&run, &FadeConfig::default());
    assert!(!inv.sections.is_empty());
    for st in &inv.sections {
        let mid = 0.5 * (st.from_m + st.to_m);
        let sec = truth["sections"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|s| {
                s["from_m"].as_f64().unwrap_or(f64::MAX) <= mid
                    && mid < s["to_m"].as_f64().unwrap_or(f64::MIN)
            });
        if let Some(sec) = sec {
            assert_eq!(
                sec["lane_count"].as_u64(),
                Some(st.lane_count as u64),
                "{:.0}–{:.0} m",
                st.from_m,
                st.to_m
            );
        }
    }

    // The same run with the emulator's default mount (the sample survey): wrong by far more.
    let sample = CalibrationChoice::from_survey_file(&root.join("samples/survey.toml")).unwrap();
    let wrong = collect_run(&out, &sample).unwrap();
    let (_, bad_wrong) = errors(&clearance(&wrong, None), &truth);
    let _ = std::fs::remove_file(&out);
    assert!(
        !bad_wrong.is_empty(),
        "the default mount gave the truth too"
    );
}
