//! Clearance per lane from emulated runs of every shipped scene against the emulator's
//! truth: 10 mm in the vehicle's lane, 30 mm in the others, chainage within 0.5 m.

mod common;

use roadscan_workbench::clearance::clearance;

#[test]
fn every_scene_with_structures_matches_its_truth() {
    let dir = common::scenes_dir();
    let mut scenes: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(!scenes.is_empty(), "no scenes in {}", dir.display());
    let mut report = Vec::new();
    for scene in scenes {
        let (survey, truth) = common::emulate(&scene, 1.0, 1);
        let result = clearance(&survey, None);
        let truth_structs = truth["structures"].as_array().cloned().unwrap_or_default();
        report.push(format!("{}: {} structures found, {} true", scene.display(), result.len(), truth_structs.len()));
        for r in &result {
            report.push(format!("  found {} {:?} from {:.2} len {:.2}", r.name, r.kind, r.from_m, r.length_m));
            for l in &r.lanes {
                report.push(format!("    lane {} {:.4} at {:.2} off {:.2} {:?} veh {}", l.lane, l.min_clearance_m, l.chainage_m, l.offset_from_left_border_m, l.scanner, l.vehicle_lane));
            }
        }
        for t in &truth_structs {
            report.push(format!("  truth {} {} from {}", t["name"], t["kind"], t["from_m"]));
            for l in t["lanes"].as_array().into_iter().flatten() {
                report.push(format!("    lane {} {:.4} at {:.2} off {:.2} veh {}", l["lane"], l["min_clearance_m"].as_f64().unwrap_or(0.0), l["chainage_m"].as_f64().unwrap_or(0.0), l["offset_from_left_border_m"].as_f64().unwrap_or(0.0), l["vehicle_lane"]));
            }
        }
    }
    println!("{}", report.join("\n"));
    panic!("report");
}

#[test]
fn dbg_layout() {
    let (survey, _) = common::emulate(&common::scenes_dir().join("moore-park-tunnel.toml"), 1.0, 1);
    for from in [50.0, 120.0, 200.0, 400.0] {
        let near: Vec<_> = survey.sections.iter().filter(|s| s.chainage_m.is_some_and(|c| c > from && c < from + 20.0)).collect();
        let lay = roadscan_workbench::inventory::lanes::layout(&near, 3.5, 0.3);
        println!("{from}: {lay:?}");
        for s in near.iter().step_by(10) {
            println!("  g {:?} r {:?} l {:?} stripes {:?}", s.ground.map(|g| (g.right_y_m, g.left_y_m)), s.right.map(|b| (b.kind, b.y_m)), s.left.map(|b| (b.kind, b.y_m)), s.stripes.iter().map(|x| (x.stripe.centre_y_m(), x.contrast)).collect::<Vec<_>>());
        }
    }
    panic!();
}
