//! The road inventory of every shipped scene against the emulator's truth (issue 6): lane
//! count exact, line positions within 5 cm with their type, curbs within 10 cm, every marking
//! found with its extent, mean remission, fade index within 0.05 and the below-threshold
//! flag; with the noise doubled, lane counts still right.
//!
//! What no scanner could see is decided from the truth side: [`observe`] ray-casts the
//! noise-free emulator (`cast_beam` into the scene's slices, the run's LMS111 mount) and
//! counts a feature as observable when enough beams reach it. Every exclusion is printed
//! with its reason; everything observable must meet the tolerances.

use crate::common;
mod observe;

use std::path::Path;

use observe::{observe, Observed};
use roadscan::monitor::fade::FadeConfig;
use roadscan::sim::{Scene, SimSettings, World};
use roadscan_workbench::inventory::{inventory_with, Inventory, InventoryConfig};
use serde_json::Value;

/// Tolerances of issue 6.
const LINE_TOL_M: f64 = 0.05;
const CURB_TOL_M: f64 = 0.10;
const FADE_TOL: f64 = 0.05;
/// Marking extent: along the road one scan spacing (≤ 0.45 m at 80 km/h and 50 Hz) plus
/// the odometer's scale error (the emulator's +0.3 % × noise scale, `samples/scenes/
/// README.md`; the ticks per metre are not recalibrated here) over the chainage; across,
/// the beam footprint.
const MARKING_ALONG_TOL_M: f64 = 0.5;
const ODOMETER_SCALE_ERROR: f64 = 0.003;
const MARKING_ACROSS_TOL_M: f64 = 0.15;
/// An unseen line is placed from the survey's lane count and the lane width seen: within a
/// lane width's uncertainty over the lanes it is carried across, and a median's far side
/// seen from its top (a beam spacing there, ≈ 0.2 m), m.
const UNSEEN_TOL_M: f64 = 0.25;
/// Mean remission (material reflectivity, 0…1): the fade tolerance times the paint's span.
const REMISSION_TOL: f64 = 0.035;

/// Emulates `scene_path` (LMS111 and odometer only: the inventory uses nothing else),
/// writes the run, reads it back; returns the inventory, the truth and what was observable.
fn run(scene_path: &Path, noise_scale: f64, seed: u64) -> (Inventory, Value, Observed) {
    let mut scene = Scene::load(scene_path).unwrap();
    // The inventory reads the scanners: the camera (seconds a frame in a debug build) stays off.
    scene.camera = None;
    let mut settings = SimSettings {
        noise_scale,
        ..SimSettings::default()
    };
    settings.lms400.enabled = false;
    settings.gps.enabled = false;
    let world = World::new(scene, &settings, seed).unwrap();
    let truth = serde_json::to_value(world.truth()).unwrap();
    let observed = observe(world.model(), &settings.lms111);
    // LMS400 and GPS off: a tag of its own.
    let survey = common::survey_of(world, scene_path, &format!("inv-{noise_scale}-{seed}"));
    // The survey's start point: where the emulated scan plane stood when the run began.
    let cfg = InventoryConfig {
        start_chainage_m: f(&truth["trajectory"][0], "chainage_m"),
        ..InventoryConfig::default()
    };
    (inventory_with(&survey, &cfg), truth, observed)
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or(f64::NAN)
}

/// Lane count per inventory section against the truth section it lies in.
fn check_lanes(name: &str, inv: &Inventory, truth: &Value, obs: &Observed, bad: &mut Vec<String>) {
    let sections = truth["sections"].as_array().cloned().unwrap_or_default();
    for st in &inv.sections {
        let mid = 0.5 * (st.from_m + st.to_m);
        let Some(k) = sections
            .iter()
            .position(|s| f(s, "from_m") <= mid && mid < f(s, "to_m"))
        else {
            continue;
        };
        let t = &sections[k];
        let n = t["lane_count"].as_u64().unwrap_or(0) as usize;
        let seen = obs.observable_lanes(k);
        println!(
            "{name} {:.0}–{:.0} m: {} lanes ({} predicted), {n} true, {seen} observable; lines at {:.2?}",
            st.from_m, st.to_m, st.lane_count, st.predicted_lanes, st.line_positions_m
        );
        // Lanes no scanner could delimit may be missing (reported as unobserved), never
        // invented beyond the truth.
        if seen < n && st.lane_count >= seen && st.lane_count <= n {
            if st.lane_count != n {
                println!(
                    "{name} {:.0}–{:.0} m: {} lanes not observable (their edges out of view)",
                    st.from_m,
                    st.to_m,
                    n - seen
                );
            }
            continue;
        }
        if st.lane_count != n {
            bad.push(format!(
                "{name} {:.0}–{:.0} m: {} lanes, {n} true",
                st.from_m, st.to_m, st.lane_count
            ));
        }
    }
}

/// An offset of the inventory in the truth's frame: as it is where the left border was in
/// view; else through the inventory's own vehicle offset and the vehicle's true one (the
/// scanner measures from the vehicle; a border it cannot see it can only predict).
fn in_truth_frame(
    inv: &Inventory,
    obs: &Observed,
    k: usize,
    offset_m: f64,
    at_m: f64,
) -> (f64, String) {
    if obs.left_border_excluded(k).is_none() {
        return (offset_m, "(from the border)".into());
    }
    let sec = inv
        .sections
        .iter()
        .find(|s| s.from_m <= at_m && at_m < s.to_m)
        .or(inv.sections.last());
    match sec {
        Some(s) => (
            offset_m - s.vehicle_offset_m + obs.vehicle_u(k),
            "(from the vehicle: left border out of view)".into(),
        ),
        None => (offset_m, "(from the border)".into()),
    }
}

/// Lines, curbs and markings against the truth, observable ones at the tolerances.
fn check_features(
    name: &str,
    inv: &Inventory,
    truth: &Value,
    obs: &Observed,
    noise_scale: f64,
) -> Vec<String> {
    let mut bad = Vec::new();
    let sections = truth["sections"].as_array().cloned().unwrap_or_default();
    for (k, t) in sections.iter().enumerate() {
        let (s0, s1) = (f(t, "from_m"), f(t, "to_m"));
        let ours: Vec<_> = inv
            .sections
            .iter()
            .filter(|st| st.from_m < s1 - 1.0 && st.to_m > s0 + 1.0)
            .collect();
        for (j, l) in t["lines"].as_array().into_iter().flatten().enumerate() {
            let c = f(l, "centre_m");
            let style = l["style"].as_str().unwrap_or("");
            if let Some(why) = obs.line_excluded(k, j) {
                println!("{name} line {c:.2} m ({style}): not observable: {why}");
                // Out of view, it is reported all the same (a far line seen now and then),
                // or listed as unseen where the survey's layout puts it (issue 12: the far
                // carriageway's lines beyond `divided-highway`'s median went unsaid).
                let reported = inv.lines.iter().any(|m| {
                    m.from_m < s1
                        && m.to_m > s0
                        && (in_truth_frame(inv, obs, k, m.centre_m, m.from_m.max(s0)).0 - c).abs()
                            < 0.3
                });
                let listed: Vec<f64> = inv
                    .unseen_lines
                    .iter()
                    .filter(|u| u.from_m < s1 && u.to_m > s0)
                    .map(|u| in_truth_frame(inv, obs, k, u.centre_m, u.from_m.max(s0)).0)
                    .filter(|u| (u - c).abs() < UNSEEN_TOL_M)
                    .collect();
                println!(
                    "{name} line {c:.2} m: reported {reported}, listed unseen at {listed:.2?}"
                );
                if !reported && listed.is_empty() {
                    bad.push(format!(
                        "{name} line {c:.2} m: out of view, and neither reported nor listed unseen"
                    ));
                }
                continue;
            }
            let found: Vec<_> = inv
                .lines
                .iter()
                .filter(|m| m.from_m < s1 && m.to_m > s0 && !m.predicted)
                .filter(|m| (m.centre_m - c).abs() < 0.5)
                .collect();
            let Some(m) = found
                .iter()
                .min_by(|a, b| (a.centre_m - c).abs().total_cmp(&(b.centre_m - c).abs()))
            else {
                bad.push(format!("{name} line {c:.2} m ({style}): not found"));
                continue;
            };
            let (pos, frame) = in_truth_frame(inv, obs, k, m.centre_m, m.from_m.max(s0));
            let e = pos - c;
            let e_vehicle = obs.vehicle_u(k) - m.y_m - c;
            let fade_truth = obs.line_fade(k);
            let fade_e = m.fade.map_or(f64::NAN, |x| x - fade_truth);
            println!(
                "{name} line {c:.2} m ({style}): {pos:.3} m {frame} (err {:+.1} cm; from the vehicle {:+.1} cm), {} continuity {:.2}, remission {:.3} vs {:.3}, fade {:?} vs {fade_truth:.2}",
                e * 100.0,
                e_vehicle * 100.0,
                m.style.name(),
                m.continuity,
                m.remission,
                f(l, "remission"),
                m.fade
            );
            if e.abs() > LINE_TOL_M {
                bad.push(format!("{name} line {c:.2} m: at {pos:.3} m {frame}"));
            }
            // A line seen along the section is one line, not pieces (issue 12: the edge line
            // beside `divided-highway`'s median came as six).
            let pieces = found
                .iter()
                .filter(|x| (x.centre_m - m.centre_m).abs() < 0.1)
                .count();
            if style == "solid" && pieces > 1 {
                bad.push(format!("{name} line {c:.2} m: reported as {pieces} pieces"));
            }
            if m.style.name() != style {
                bad.push(format!(
                    "{name} line {c:.2} m: {} not {style}",
                    m.style.name()
                ));
            }
            if fade_e.is_nan() || fade_e.abs() > FADE_TOL {
                bad.push(format!(
                    "{name} line {c:.2} m: fade {:?} vs {fade_truth:.2}",
                    m.fade
                ));
            }
        }
        for (j, cb) in t["curbs"].as_array().into_iter().flatten().enumerate() {
            let face = f(cb, "face_m");
            if let Some(why) = obs.curb_excluded(k, j) {
                println!("{name} curb {face:.2} m: not observable: {why}");
                continue;
            }
            let near = ours
                .iter()
                .flat_map(|st| st.curbs.iter())
                .filter(|c| (obs.vehicle_u(k) - c.y_m - face).abs() < 0.5)
                .min_by(|a, b| {
                    let e = |c: &&roadscan_workbench::inventory::CurbFace| {
                        (obs.vehicle_u(k) - c.y_m - face).abs()
                    };
                    e(a).total_cmp(&e(b))
                });
            match near {
                Some(c) => {
                    // Always from the vehicle: a kerb at the left border is the border.
                    let pos = obs.vehicle_u(k) - c.y_m;
                    println!(
                        "{name} curb {face:.2} m: {pos:.3} m (from the vehicle; err {:+.1} cm), height {:.3} vs {:.3}",
                        (pos - face) * 100.0,
                        c.height_m,
                        f(cb, "height_m")
                    );
                    if (pos - face).abs() > CURB_TOL_M {
                        bad.push(format!("{name} curb {face:.2} m: at {pos:.3} m"));
                    }
                }
                None => bad.push(format!("{name} curb {face:.2} m: not found")),
            }
        }
    }
    // Nothing found that is not there: every line within the tolerance of a true line of
    // its section, every marking overlapping a true one (the bounds of the acceptance check
    // `inventory-truth`; issue 12: a "cover" found beside the median kerb).
    for l in inv.lines.iter().filter(|l| !l.predicted) {
        let k = sections
            .iter()
            .position(|s| f(s, "from_m") <= l.from_m.max(0.0) && l.from_m.max(0.0) < f(s, "to_m"))
            .unwrap_or(0);
        let (pos, frame) = in_truth_frame(inv, obs, k, l.centre_m, l.from_m);
        // A line no scanner could follow is there when near a true one (its position is
        // held to the tolerance only where observable, above).
        let near = sections[k]["lines"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
            .any(|(j, t)| {
                let tol = if obs.line_excluded(k, j).is_some() {
                    0.3
                } else {
                    LINE_TOL_M + 0.005
                };
                (f(t, "centre_m") - pos).abs() <= tol
            });
        if !near {
            bad.push(format!(
                "{name} a line at {pos:.3} m {frame} ({:.0}–{:.0} m) that is not there",
                l.from_m, l.to_m
            ));
        }
    }
    for m in &inv.markings {
        let there = truth["markings"].as_array().into_iter().flatten().any(|t| {
            let tol = 1.5 + 0.01 * f(t, "from_m");
            m.to_m >= f(t, "from_m") - tol
                && m.from_m <= f(t, "to_m") + tol
                && m.offset_to_m >= f(t, "offset_from_m") - 0.2
                && m.offset_from_m <= f(t, "offset_to_m") + 0.2
        });
        if !there {
            bad.push(format!(
                "{name} a {} at {:.1}–{:.1} m × {:.2}–{:.2} m that is not there",
                m.kind, m.from_m, m.to_m, m.offset_from_m, m.offset_to_m
            ));
        }
    }
    for (j, t) in truth["markings"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let tname = t["name"].as_str().unwrap_or("");
        let Some(ext) = obs.marking_extent(j) else {
            println!(
                "{name} marking {tname}: not observable: {}",
                obs.marking_why(j)
            );
            continue;
        };
        let along_tol = MARKING_ALONG_TOL_M + ODOMETER_SCALE_ERROR * noise_scale * ext.1;
        let found = inv.markings.iter().find(|m| {
            m.from_m < ext.1 + along_tol
                && m.to_m > ext.0 - along_tol
                && m.offset_from_m < ext.3 + 0.3
                && m.offset_to_m > ext.2 - 0.3
        });
        let Some(m) = found else {
            bad.push(format!(
                "{name} marking {tname}: not found (seen {ext:.2?})"
            ));
            continue;
        };
        let fade = f(t, "fade");
        let ks = sections
            .iter()
            .position(|s| f(s, "from_m") <= ext.0 && ext.0 < f(s, "to_m"))
            .unwrap_or(0);
        let (u0, frame) = in_truth_frame(inv, obs, ks, m.offset_from_m, m.from_m);
        let (u1, _) = in_truth_frame(inv, obs, ks, m.offset_to_m, m.from_m);
        let errs = [m.from_m - ext.0, m.to_m - ext.1, u0 - ext.2, u1 - ext.3];
        println!(
            "{name} marking {tname} ({}): {:.2}–{:.2} m × {u0:.2}–{u1:.2} m {frame} (seen {ext:.2?}), remission {:.3} vs {:.3}, fade {:?} vs {fade:.2}, flagged {}",
            m.kind,
            m.from_m,
            m.to_m,
            m.remission,
            f(t, "remission"),
            m.fade,
            m.below_threshold
        );
        if errs[0].abs().max(errs[1].abs()) > along_tol
            || errs[2].abs().max(errs[3].abs()) > MARKING_ACROSS_TOL_M
        {
            bad.push(format!("{name} marking {tname}: extent off by {errs:.2?}"));
        }
        if !(m.fade.is_some_and(|x| (x - fade).abs() <= FADE_TOL)) {
            bad.push(format!(
                "{name} marking {tname}: fade {:?} vs {fade}",
                m.fade
            ));
        }
        if (m.remission - f(t, "remission")).abs() > REMISSION_TOL {
            bad.push(format!(
                "{name} marking {tname}: remission {:.3} vs {:.3}",
                m.remission,
                f(t, "remission")
            ));
        }
        if m.below_threshold != (fade > FadeConfig::default().flag_above) {
            bad.push(format!(
                "{name} marking {tname}: below-threshold flag wrong"
            ));
        }
    }
    bad
}

fn scenes() -> Vec<std::path::PathBuf> {
    let dir = common::scenes_dir();
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    assert_eq!(v.len(), 8, "shipped scenes in {}", dir.display());
    v
}

fn check_scene(path: &Path, noise_scale: f64, seed: u64, all: bool) -> Vec<String> {
    let name = format!(
        "{} ×{noise_scale}",
        path.file_stem().unwrap().to_string_lossy()
    );
    let (inv, truth, obs) = run(path, noise_scale, seed);
    let mut bad = Vec::new();
    check_lanes(&name, &inv, &truth, &obs, &mut bad);
    // With the noise doubled the features are printed (for the record), lanes checked.
    let features = check_features(&name, &inv, &truth, &obs, noise_scale);
    if all {
        bad.extend(features);
    } else {
        for f in features {
            println!("{name} (noise ×{noise_scale}): outside tolerance: {f}");
        }
    }
    bad
}

macro_rules! scene_tests {
    ($($test:ident, $noisy:ident: $file:literal;)*) => {$(
        #[test]
        fn $test() {
            let path = common::scenes_dir().join($file);
            assert!(scenes().contains(&path));
            let bad = check_scene(&path, 1.0, 1, true);
            assert!(bad.is_empty(), "{}", bad.join("\n"));
        }
        #[test]
        fn $noisy() {
            let path = common::scenes_dir().join($file);
            let bad = check_scene(&path, 2.0, 2, false);
            assert!(bad.is_empty(), "{}", bad.join("\n"));
        }
    )*};
}

scene_tests! {
    concrete_car_park, concrete_car_park_noise_doubled: "concrete-car-park.toml";
    divided_highway, divided_highway_noise_doubled: "divided-highway.toml";
    gravel_track, gravel_track_noise_doubled: "gravel-track.toml";
    moore_park_tunnel, moore_park_tunnel_noise_doubled: "moore-park-tunnel.toml";
    pedestrian_bridge, pedestrian_bridge_noise_doubled: "pedestrian-bridge.toml";
    residential_loop, residential_loop_noise_doubled: "residential-loop.toml";
    steel_bridge, steel_bridge_noise_doubled: "steel-bridge.toml";
    urban_street, urban_street_noise_doubled: "urban-street.toml";
}
