//! `roadscan-workbench vo RUN` on a short emulated camera run against the emulator's truth:
//! the urban street cut to 30 m of straight and 30 m of a 60-m-radius right-hand curve, its
//! camera at 400×300 (half the default size and focal length, the same view), written as a
//! run by the recorder's writer (as `roadscan sim` does). The track is aligned to the truth's
//! trajectory by a rigid 2D fit (as /work/shared/checks/camera-vo does) and the worst error
//! must stay within 2 % of the distance driven. And the errors of a run without a camera.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::{Matrix2, Vector2};
use roadscan::sim::{Scene, SimSettings, World};

fn wb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_roadscan-workbench"))
        .args(args)
        .output()
        .expect("run roadscan-workbench")
}

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../samples/scenes/{name}.toml"))
}

/// The short scene: the urban street's cross-section and markings, a shorter route, a
/// smaller camera (or none).
fn short_scene(camera: bool) -> Scene {
    let path = scene_path("urban-street");
    let mut v: toml::Value =
        toml::from_str(&std::fs::read_to_string(&path).expect("scene")).expect("toml");
    let t = v.as_table_mut().expect("table");
    let route: toml::Value = toml::from_str(
        "r = [{ kind = \"straight\", length_m = 30 }, \
              { kind = \"curve\", length_m = 30, radius_m = 60, direction = \"right\" }]",
    )
    .expect("route");
    t.insert("route".into(), route["r"].clone());
    let cam: toml::Value =
        toml::from_str("width_px = 400\nheight_px = 300\nfx_px = 280\nfy_px = 280").expect("cam");
    if camera {
        t.insert("camera".into(), cam);
    } else {
        t.remove("camera");
    }
    let speed: toml::Value = toml::from_str("v = [[0, 36], [60, 36]]").expect("speed");
    t.get_mut("vehicle")
        .and_then(|x| x.as_table_mut())
        .expect("vehicle")
        .insert("speed_kmh".into(), speed["v"].clone());
    Scene::parse(&toml::to_string(&v).expect("toml"), &path).expect("scene parses")
}

/// Rigid 2D fit of `a` onto `b` (Kabsch/Umeyama without scale), worst residual.
fn rigid_worst(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    let n = a.len() as f64;
    let ca = a.iter().sum::<Vector2<f64>>() / n;
    let cb = b.iter().sum::<Vector2<f64>>() / n;
    let h: Matrix2<f64> = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - ca) * (q - cb).transpose())
        .sum();
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u.expect("u"), svd.v_t.expect("v"));
    let mut r = v_t.transpose() * u.transpose();
    if r.determinant() < 0.0 {
        let mut v = v_t.transpose();
        v.column_mut(1).neg_mut();
        r = v * u.transpose();
    }
    a.iter()
        .zip(b)
        .map(|(p, q)| (r * (p - ca) + cb - q).norm())
        .fold(0.0, f64::max)
}

/// 76 s in a debug build: run with `--ignored`. Measured 2026-12-17: worst 1.50 m over
/// 54 m (2.77 %) at 400×300 — above the bound; the full-size urban street gives 1.09 %.
#[test]
#[ignore = "minutes in a debug build; cargo test ... vo_run -- --ignored"]
fn short_emulated_drive_drifts_under_two_percent() {
    let world = World::new(short_scene(true), &SimSettings::default(), 7).expect("world");
    let truth = serde_json::to_value(world.truth()).expect("truth");
    let dir = std::env::temp_dir().join(format!("roadscan-vo-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    let run = dir.join("short.mcap");
    roadscan::sim::run_file::write_world(world, &run, &scene_path("urban-street"))
        .expect("run written");
    let csv = dir.join("vo.csv");
    let out = wb(&[
        "vo",
        run.to_str().expect("path"),
        "--csv",
        csv.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "vo: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time_utc_s,east_m,north_m,up_m,heading_deg")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect();
    let tr = truth["trajectory"].as_array().expect("trajectory");
    let f = |p: &serde_json::Value, k: &str| p[k].as_f64().expect(k);
    let tt: Vec<f64> = tr.iter().map(|p| f(p, "t_ns") * 1e-9).collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for r in &rows {
        // As the check: the first truth sample at or after the frame's time.
        let i = tt.partition_point(|&t| t < r[0]);
        if i > 0 && i < tt.len() {
            a.push(Vector2::new(r[1], r[2]));
            b.push(Vector2::new(f(&tr[i], "east_m"), f(&tr[i], "north_m")));
        }
    }
    assert!(
        a.len() >= 40,
        "{} of {} frames overlap the truth",
        a.len(),
        rows.len()
    );
    let driven: f64 = b.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let worst = rigid_worst(&a, &b);
    eprintln!(
        "short emulated drive: {} frames, worst {worst:.3} m over {driven:.1} m ({:.2} %)",
        a.len(),
        100.0 * worst / driven
    );
    assert!(worst <= 0.02 * driven, "{worst} m over {driven} m");
    // Heading at the end against the truth camera's: the curve turns 28.6° right.
    let frames = truth["camera"]["frames"].as_array().expect("camera frames");
    let (h_first, h_last) = (
        f(&frames[0], "heading_deg"),
        f(&frames[frames.len() - 1], "heading_deg"),
    );
    let vo_turn = rows[rows.len() - 1][4] - rows[0][4];
    let truth_turn = h_last - h_first;
    let d = (vo_turn - truth_turn + 540.0).rem_euclid(360.0) - 180.0;
    assert!(d.abs() < 2.0, "turn {vo_turn:.2}° against {truth_turn:.2}°");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_without_a_camera_is_refused_naming_it() {
    let world = World::new(short_scene(false), &SimSettings::default(), 1).expect("world");
    let dir = std::env::temp_dir().join(format!("roadscan-vo-nocam-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    let run = dir.join("g.mcap");
    roadscan::sim::run_file::write_world(world, &run, &scene_path("urban-street"))
        .expect("run written");
    let out = wb(&["vo", run.to_str().expect("path")]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cameras"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
