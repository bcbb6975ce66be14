//! `roadscan-workbench vo RUN`: visual odometry of a run's camera. Frames stream from the
//! camera channel (JPEG, exposure times), consecutive ones give a relative pose (5-point E by
//! default), scaled by the odometer's distance between the exposures, turned into the vehicle
//! frame by the mount and into east/north/up by the initial GNSS course
//! (`vision::track`; docs/visual-odometry.md).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::process::ExitCode;

use anyhow::{bail, Context};
use nalgebra::Matrix3;
use roadscan::output;
use roadscan_workbench::nav::run_source::{distance_at, read_track};
use roadscan_workbench::vision::camera_run::{read_camera, setup_of, CameraRunError};
use roadscan_workbench::vision::consensus::Config;
use roadscan_workbench::vision::features::{jpeg_gray, orb, Features};
use roadscan_workbench::vision::matching::{
    correspondences, match_descriptors, MatchConfig, LOWE_RATIO,
};
use roadscan_workbench::vision::odometry::{relative_pose, Solver, ATTEMPTS};
use roadscan_workbench::vision::pose::rotation_angle_deg;
use roadscan_workbench::vision::track::{
    assess, first_course, heading_of_view_north, vehicle_track, Fallback, TrackStep, STATIONARY_M,
};

use super::vo::Args;

/// One step's record for the JSON.
struct StepRecord {
    t0_s: f64,
    t1_s: f64,
    matches: usize,
    inliers: usize,
    in_front: usize,
    step: TrackStep,
}

fn fallback_name(f: Fallback) -> &'static str {
    match f {
        Fallback::Stationary => "stationary",
        Fallback::TooFewInliers => "too-few-inliers",
        Fallback::PureRotation => "pure-rotation",
        Fallback::Implausible => "implausible-direction",
        Fallback::NoOdometer => "no-odometer",
    }
}

fn features(bytes: &[u8], n: usize) -> Result<Features, String> {
    let g = jpeg_gray(bytes).map_err(|e| e.to_string())?;
    orb(&g, n).map_err(|e| e.to_string())
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let path = &args.frames;
    if args.calib.is_some() {
        bail!(
            "{}: --calib is for folders of frames; a run's camera is calibrated by its \
             calibration record (cameras.<name>)",
            path.display()
        );
    }
    output::ensure_free(args.csv.as_deref(), args.force)?;
    let track = read_track(path).with_context(|| format!("cannot read {}", path.display()))?;
    let cal = track
        .calibration
        .as_ref()
        .ok_or_else(|| CameraRunError::NoCalibration { path: path.clone() })?;
    let setup = setup_of(cal, args.camera.as_deref(), path)?;
    if track.odometer_m.len() < 2 {
        bail!(
            "{}: no odometer distance (an odometer channel and calibration \
             `odometer.ticks_per_m` are needed for the scale; {} readings)",
            path.display(),
            track.odometer_m.len()
        );
    }
    let k = setup.intrinsics.k();
    let r_vc = setup.r_vehicle_from_camera;
    let solver = args.solver.unwrap_or(Solver::FivePoint);
    let cfg = Config {
        threshold_px: args.threshold,
        ..Config::default()
    };
    let match_cfg = MatchConfig {
        cross_check: true,
        max_ratio: Some(LOWE_RATIO),
    };
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {msg}: {pos} frames ({per_sec})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        b.set_message(format!("vo {}", path.display()));
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut times: Vec<f64> = Vec::new();
    let mut records: Vec<StepRecord> = Vec::new();
    let mut prev: Option<(f64, Features)> = None;
    let mut undecodable = 0u64;
    let mut first_bad: Option<String> = None;
    let mut out_of_order = 0u64;
    // The rotation of the last posed step: a pair without a pose keeps turning at that rate
    // (in a curve a zero rotation would lose the turn of every such pair).
    let mut last_rotation: Option<Matrix3<f64>> = None;
    let topic = setup.topic();
    let summary = read_camera(path, &topic, |frame| {
        bar.inc(1);
        let t = frame.exposure_ns as f64 * 1e-9;
        if prev.as_ref().is_some_and(|(t0, _)| t <= *t0) {
            out_of_order += 1;
            return;
        }
        let feats = match features(frame.jpeg, args.features) {
            Ok(f) => f,
            Err(e) => {
                undecodable += 1;
                first_bad.get_or_insert_with(|| format!("{topic} message {}: {e}", frame.sequence));
                return;
            }
        };
        let Some((t0, f0)) = prev.replace((t, feats)) else {
            times.push(t);
            return;
        };
        let Some((_, f1)) = prev.as_ref() else { return };
        let index = records.len() as u64;
        let d = distance_at(&track.odometer_m, t)
            .zip(distance_at(&track.odometer_m, t0))
            .map(|(b, a)| b - a);
        let mut rec = StepRecord {
            t0_s: t0,
            t1_s: t,
            matches: 0,
            inliers: 0,
            in_front: 0,
            step: TrackStep {
                pose: Err(Fallback::NoOdometer),
                rotation: None,
                distance_m: d.unwrap_or(0.0),
            },
        };
        match d {
            None => {}
            Some(d) if d.abs() < STATIONARY_M => rec.step.pose = Err(Fallback::Stationary),
            Some(d) => {
                let matches = match_descriptors(&f0.descriptors, &f1.descriptors, match_cfg);
                let (pts, scores) = correspondences(&f0, f1, &matches);
                rec.matches = pts.len();
                let seed = args.seed.wrapping_add(index * ATTEMPTS);
                rec.step.pose =
                    match relative_pose(&pts, Some(&scores), &k, solver, args.method, &cfg, seed) {
                        Ok(s) => {
                            rec.inliers = s.inliers;
                            rec.in_front = s.in_front;
                            let verdict = assess(
                                &s.pose,
                                s.inliers,
                                &k,
                                &r_vc,
                                d < 0.0,
                                &pts,
                                cfg.threshold_px,
                            );
                            if verdict == Err(Fallback::PureRotation) {
                                rec.step.rotation = Some(s.pose.r);
                            }
                            verdict.map(|()| s.pose)
                        }
                        Err(_) => Err(Fallback::TooFewInliers),
                    };
                match rec.step.pose {
                    Ok(p) => last_rotation = Some(p.r),
                    Err(Fallback::TooFewInliers | Fallback::Implausible) => {
                        rec.step.rotation = last_rotation;
                    }
                    Err(_) => {}
                }
            }
        }
        tracing::debug!(t0, t1 = t, pose = ?rec.step.pose.err(), inliers = rec.inliers, "step");
        times.push(t);
        records.push(rec);
    })?;
    bar.finish_and_clear();
    if times.len() < 2 {
        let why = first_bad.map_or_else(String::new, |e| format!(" (first undecodable: {e})"));
        bail!(
            "{}: {} usable frame(s) on {topic} of {} messages; visual odometry needs at least 2{why}",
            path.display(),
            times.len(),
            summary.frames
        );
    }
    let steps: Vec<TrackStep> = records.iter().map(|r| r.step).collect();
    // Initial heading: the first GNSS course at speed, less the VO's turn until then.
    let (heading0, heading_source) = match first_course(&track.gnss_velocity, times[0]) {
        Some((t_course, course)) => {
            let zero = vehicle_track(&steps, &r_vc, &setup.position_m, 0.0);
            let i = times
                .partition_point(|&t| t < t_course)
                .min(times.len() - 1);
            (course - zero[i].heading_deg, "gnss-course")
        }
        None => (heading_of_view_north(&r_vc), "first-view-north"),
    };
    let places = vehicle_track(&steps, &r_vc, &setup.position_m, heading0);
    let mut fallbacks: BTreeMap<&'static str, usize> = BTreeMap::new();
    for r in &records {
        if let Err(f) = r.step.pose {
            *fallbacks.entry(fallback_name(f)).or_default() += 1;
        }
    }
    let n_fallback: usize = fallbacks.values().sum();
    let distance: f64 = records.iter().map(|r| r.step.distance_m.abs()).sum();
    if let Some(csv_path) = &args.csv {
        let mut csv = String::from("time_utc_s,east_m,north_m,up_m,heading_deg\n");
        for (t, p) in times.iter().zip(&places) {
            let _ = writeln!(
                csv,
                "{t:.6},{:.4},{:.4},{:.4},{:.3}",
                p.east_m, p.north_m, p.up_m, p.heading_deg
            );
        }
        output::write(csv_path, csv.as_bytes(), args.force)?;
    }
    let end = places.last().copied().unwrap_or(places[0]);
    if args.json {
        let per_step: Vec<_> = records
            .iter()
            .map(|r| {
                let (rot, tdir) = match r.step.pose {
                    Ok(p) => (Some(p.r), Some([p.t.x, p.t.y, p.t.z])),
                    Err(_) => (r.step.rotation, None),
                };
                let rot = rot.unwrap_or_else(Matrix3::identity);
                serde_json::json!({
                    "t0_utc_s": r.t0_s,
                    "t1_utc_s": r.t1_s,
                    "matches": r.matches,
                    "inliers": r.inliers,
                    "in_front": r.in_front,
                    "fallback": r.step.pose.err().map(fallback_name),
                    "rotation_deg": rotation_angle_deg(&rot),
                    "R": (0..9).map(|k| rot[(k / 3, k % 3)]).collect::<Vec<_>>(),
                    "t": tdir,
                    "scale_m": r.step.distance_m,
                })
            })
            .collect();
        let out = serde_json::json!({
            "run": path.display().to_string(),
            "camera": setup.name,
            "method": args.method,
            "solver": solver,
            "seed": args.seed,
            "heading_source": heading_source,
            "initial_heading_deg": heading0.rem_euclid(360.0),
            "frames": times.len(),
            "undecodable_frames": undecodable,
            "out_of_order_frames": out_of_order,
            "steps": per_step,
            "totals": {
                "steps": records.len(),
                "posed": records.len() - n_fallback,
                "fallbacks": n_fallback,
                "fallbacks_by_reason": fallbacks,
                "inliers": records.iter().map(|r| r.inliers).sum::<usize>(),
                "distance_m": distance,
                "end": {
                    "east_m": end.east_m,
                    "north_m": end.north_m,
                    "up_m": end.up_m,
                    "heading_deg": end.heading_deg,
                },
            },
        });
        println!("{}", serde_json::to_string(&out)?);
    } else {
        let reasons: Vec<String> = fallbacks.iter().map(|(k, v)| format!("{v} {k}")).collect();
        println!(
            "{}: camera {}, {} frames, {} steps ({} {}), {} without a pose{}; {:.1} m by the odometer",
            path.display(),
            setup.name,
            times.len(),
            records.len(),
            args.method.name(),
            match solver {
                Solver::FivePoint => "five-point",
                Solver::SevenPoint => "seven-point",
            },
            n_fallback,
            if reasons.is_empty() {
                String::new()
            } else {
                format!(" ({})", reasons.join(", "))
            },
            distance
        );
        println!(
            "end: east {:.2} m, north {:.2} m, up {:.2} m, heading {:.1}° (initial heading from {})",
            end.east_m, end.north_m, end.up_m, end.heading_deg, heading_source
        );
        if undecodable > 0 || out_of_order > 0 {
            println!("skipped: {undecodable} undecodable, {out_of_order} out-of-order frames");
        }
    }
    Ok(ExitCode::SUCCESS)
}
