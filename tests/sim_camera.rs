//! The emulated camera: rays against analytic geometry (the horizon of a pitched pinhole, the
//! range to a flat road), a painted line where the pinhole projection of its scene position
//! puts it, deterministic frames, and `sim --out` recording one JPEG per frame with the
//! truth's poses. Small images: the renderer is unoptimised in debug builds.

use crate::record_support::{channel, info_json, tmp, BIN};

use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use roadscan::run::reader::{read_run_quiet, RunItem};
use roadscan::sim::camera::{CameraRig, Surface};
use roadscan::sim::{Scene, SimSettings, WorldModel};

/// A flat, straight road heading north without roughness: the camera's pose is analytic.
const FLAT: &str = r#"
name = "flat-camera"
[origin]
lat_deg = -33.87
lon_deg = 151.21
height_m = 10.0
heading_deg = 0.0
[[route]]
kind = "straight"
length_m = 30
[[cross_section]]
from_m = 0
lanes = 2
left_shoulder_m = 0.5
lines = { edge = "solid", separator = "dashed", width_m = 0.15 }
[vehicle]
lane = 1
speed_kmh = [[0, 36], [30, 36]]
[camera]
width_px = 160
height_px = 120
rate_hz = 10
fx_px = 100
fy_px = 100
pitch_deg = 10
"#;

const PITCH_DEG: f64 = 10.0;
const F_PX: f64 = 100.0;
const CAMERA_Z_M: f64 = 1.5;

fn rig(text: &str) -> CameraRig {
    let scene = Scene::parse(text, Path::new("flat-camera.toml")).unwrap();
    let model = Arc::new(WorldModel::new(scene, &SimSettings::default(), 1).unwrap());
    CameraRig::of_scene(&model).unwrap()
}

#[test]
fn the_horizon_of_a_level_camera_pitched_down_lies_at_cy_minus_fy_tan_pitch() {
    let rig = rig(FLAT);
    let (cx, cy) = (rig.spec().cx(), rig.spec().cy());
    let horizon = cy - F_PX * PITCH_DEG.to_radians().tan();
    // One pixel below: a ray 0.57° down meets the road 150 m ahead; half a pixel above: sky.
    let below = rig.pixel_hit(1.0, cx, horizon + 1.0).unwrap();
    assert_ne!(below.surface, Surface::Sky, "{below:?}");
    let above = rig.pixel_hit(1.0, cx, horizon - 0.5).unwrap();
    assert_eq!(above.surface, Surface::Sky, "{above:?}");
}

#[test]
fn a_ray_to_the_flat_road_meets_it_at_height_over_sine_of_its_depression() {
    let rig = rig(FLAT);
    let (cx, cy) = (rig.spec().cx(), rig.spec().cy());
    for dy in [5.0, 20.0, 55.0] {
        let depression = PITCH_DEG.to_radians() + (dy / F_PX).atan();
        let hit = rig.pixel_hit(1.0, cx, cy + dy).unwrap();
        let want = CAMERA_Z_M / depression.sin();
        assert!(
            (hit.range_m - want).abs() < 1e-3,
            "row +{dy}: {} m, want {want} m",
            hit.range_m
        );
        assert!(matches!(hit.surface, Surface::Road | Surface::Paint));
    }
}

#[test]
fn the_left_edge_line_appears_where_the_pinhole_projection_of_its_position_puts_it() {
    let rig = rig(FLAT);
    let truth = rig.truth();
    let frame = &truth.frames[10];
    let t_s = (frame.t_ns - truth.frames[0].t_ns) as f64 * 1e-9;
    // The line's centre 7 m ahead: the road's left border is the line east = 0 (heading
    // north), the edge line is centred 0.5 m (the left shoulder) to its right.
    let (east, north, up) = (0.5, frame.north_m + 7.0, 0.0);
    // Camera axes in ENU for heading north, level, pitched down: x = east, y and z in the
    // north–up plane.
    let p = frame.pitch_deg.to_radians();
    let h = frame.heading_deg;
    assert!(
        frame.roll_deg.abs() < 1e-9 && h.min(360.0 - h) < 1e-9,
        "{frame:?}"
    );
    let rel = [east - frame.east_m, north - frame.north_m, up - frame.up_m];
    let x_cam = rel[0];
    let y_cam = -rel[1] * p.sin() - rel[2] * p.cos();
    let z_cam = rel[1] * p.cos() - rel[2] * p.sin();
    let col = truth.cx_px + truth.fx_px * x_cam / z_cam;
    let row = (truth.cy_px + truth.fy_px * y_cam / z_cam).round() as usize;
    let rgb = rig.frame_rgb(t_s).unwrap();
    let w = truth.width_px as usize;
    let luma: Vec<f64> = (0..w)
        .map(|x| f64::from(rgb[(row * w + x) * 3 + 1]))
        .collect();
    // Brightness-weighted centre of the paint near the prediction (asphalt as the floor).
    let lo = (col - 12.0).max(0.0) as usize;
    let hi = ((col + 12.0) as usize).min(w - 1);
    let floor = luma[lo..=hi].iter().cloned().fold(f64::MAX, f64::min);
    let peak = luma[lo..=hi].iter().cloned().fold(f64::MIN, f64::max);
    assert!(peak - floor > 60.0, "no line near column {col}: {luma:?}");
    let (mut sum, mut wsum) = (0.0, 0.0);
    for (x, &l) in luma.iter().enumerate().take(hi + 1).skip(lo) {
        let wgt = (l - floor - 0.5 * (peak - floor)).max(0.0);
        sum += wgt * x as f64;
        wsum += wgt;
    }
    let seen = sum / wsum;
    assert!(
        (seen - col).abs() < 1.0,
        "line at column {seen}, projection {col}"
    );
}

#[test]
fn frames_of_the_same_time_are_identical_and_consecutive_frames_differ() {
    let rig = rig(FLAT);
    let a = rig.frame_jpeg(1.0).unwrap();
    assert_eq!(a, rig.frame_jpeg(1.0).unwrap());
    assert_eq!(&a[..2], &[0xFF, 0xD8]);
    assert_eq!(&a[a.len() - 2..], &[0xFF, 0xD9]);
    let b = rig.frame_jpeg(1.1).unwrap();
    assert_ne!(a, b);
    // A rig built anew renders the same bytes (nothing depends on state or threads).
    assert_eq!(a, self::rig(FLAT).frame_jpeg(1.0).unwrap());
}

#[test]
fn an_unknown_camera_key_is_refused_by_name_and_a_bad_rate_too() {
    let err = Scene::parse(
        &FLAT.replace("pitch_deg = 10", "pitch_deg = 10\nexposure_ms = 3"),
        Path::new("cam.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("exposure_ms") && err.contains("cam.toml"),
        "{err}"
    );
    let err = Scene::parse(
        &FLAT.replace("rate_hz = 10", "rate_hz = 30"),
        Path::new("cam.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("camera.rate_hz"), "{err}");
    // An empty table is the default camera.
    let text = FLAT.split("[camera]").next().unwrap().to_owned() + "[camera]\n";
    let scene = Scene::parse(&text, Path::new("cam.toml")).unwrap();
    let c = scene.camera.unwrap();
    assert_eq!((c.width_px, c.height_px, c.rate_hz), (800, 600, 10.0));
}

#[test]
fn sim_out_records_every_frame_as_a_jpeg_with_the_truths_exposure_times() {
    let dir = tmp("simcamera");
    let scene = dir.join("flat-camera.toml");
    std::fs::write(&scene, FLAT).unwrap();
    let (out, truth_path) = (dir.join("run.mcap"), dir.join("truth.json"));
    let r = Command::new(BIN)
        .args(["sim", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .arg("--truth")
        .arg(&truth_path)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&truth_path).unwrap()).unwrap();
    let duration_s = truth["duration_s"].as_f64().unwrap();
    let want = (duration_s * 10.0).floor() as usize + 1;
    let frames = truth["camera"]["frames"].as_array().unwrap();
    assert_eq!(frames.len(), want);
    let mut seen = Vec::new();
    read_run_quiet(&out, |item| {
        if let RunItem::Message {
            channel,
            publish_time_ns,
            log_time_ns,
            data,
            ..
        } = item
        {
            if channel.topic == "/camera" {
                assert_eq!(channel.encoding, "jpeg");
                assert_eq!(channel.metadata["width_px"], "160");
                let img = image::load_from_memory_with_format(data, image::ImageFormat::Jpeg)
                    .expect("a JPEG");
                assert_eq!((img.width(), img.height()), (160, 120));
                assert!(log_time_ns > publish_time_ns);
                seen.push(publish_time_ns);
            }
        }
    })
    .unwrap();
    assert_eq!(seen.len(), want);
    assert!(seen.windows(2).all(|w| w[1] > w[0]));
    for (t, f) in seen.iter().zip(frames) {
        assert_eq!(Some(*t), f["t_ns"].as_u64());
    }
    let info = info_json(&out);
    let cam = channel(&info, "/camera");
    assert_eq!(cam["messages"], want);
    assert_eq!(cam["lost"], 0);
    assert_eq!(cam["kind"], "camera");
    let cal: serde_json::Value = serde_json::from_str(
        info["metadata"]["roadscan.calibration"]["json"]
            .as_str()
            .unwrap(),
    )
    .unwrap();
    assert_eq!(cal["cameras"]["camera"]["fx_px"], 100.0);
    assert_eq!(cal["cameras"]["camera"]["mount"]["pitch_deg"], 10.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same seed gives the same bytes with a camera, too (the frames are rendered on other
/// threads; their order in the file and the chunks must not depend on them; the writer's part:
/// `run_file::without_clock_chunks_the_bytes_do_not_depend_on_the_wall_clock`).
#[test]
fn the_same_scene_twice_gives_the_same_file() {
    let dir = tmp("simcamera-twice");
    let scene = dir.join("flat-camera.toml");
    std::fs::write(&scene, FLAT).unwrap();
    let run = |name: &str| {
        let out = dir.join(name);
        let started = std::time::Instant::now();
        let r = Command::new(BIN)
            .args(["sim", "--scene"])
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        (std::fs::read(&out).unwrap(), started.elapsed())
    };
    let (a, took) = run("a.mcap");
    let (b, _) = run("b.mcap");
    assert!(
        a == b,
        "two runs of one scene differ ({} and {} bytes; the first took {took:?})",
        a.len(),
        b.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// [`FLAT`] 200 m long with a flat-roofed tunnel (5 m) from 60 to 140 m.
fn tunnel() -> String {
    FLAT.replace("length_m = 30", "length_m = 200")
        .replace("[[0, 36], [30, 36]]", "[[0, 36], [200, 36]]")
        .replace(
            "[vehicle]",
            "[[structures]]\nname = \"t\"\nkind = \"tunnel\"\nfrom_m = 60\nlength_m = 80\nwalls = \"both\"\n\
             underside = { shape = \"flat\", height_m = 5.0 }\n[vehicle]",
        )
}

#[test]
fn inside_a_tunnel_the_roof_is_met_where_its_height_says_and_the_road_is_darker() {
    let rig = rig(&tunnel());
    // 10 m/s from s = 1.5 m: at 9.85 s the vehicle is at 100 m, the camera 1.8 m further on.
    let (cx, cy) = (rig.spec().cx(), rig.spec().cy());
    let inside_t = 9.85;
    let top = rig.pixel_hit(inside_t, cx, 0.0).unwrap();
    let elevation = (cy / F_PX).atan() - PITCH_DEG.to_radians();
    let want = (5.0 - CAMERA_Z_M) / elevation.sin();
    assert_eq!(top.surface, Surface::Structure, "{top:?}");
    assert!(
        (top.range_m - want).abs() < 0.02,
        "roof at {} m, want {want} m",
        top.range_m
    );
    // The walls stand at the road's edges: a ray level and to the left meets the left one.
    let level_row = cy - F_PX * PITCH_DEG.to_radians().tan();
    let left = rig.pixel_hit(inside_t, 0.0, level_row).unwrap();
    assert_eq!(left.surface, Surface::Wall);
    // Its bearing: cx px left over the pitched axis' forward length; the camera sits in the
    // middle of lane 1, 0.5 + 3.5 / 2 m from the wall at the road's left border.
    let forward = (((cy - level_row) / F_PX).powi(2) + 1.0).sqrt();
    let bearing = (cx / F_PX / forward).atan();
    let want = 2.25 / bearing.sin();
    assert!(
        (left.range_m - want).abs() < 0.01,
        "wall at {} m, want {want} m",
        left.range_m
    );
    // The road under the roof is darker than the same road in daylight (lower half).
    let mean_lower = |t: f64| {
        let rgb = rig.frame_rgb(t).unwrap();
        let half = rgb.len() / 2;
        rgb[half..].iter().map(|&b| f64::from(b)).sum::<f64>() / (rgb.len() - half) as f64
    };
    let (inside, outside) = (mean_lower(inside_t), mean_lower(1.0));
    assert!(inside < 0.8 * outside, "inside {inside}, outside {outside}");
}
