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
use roadscan_workbench::nav::run_source::read_track;
use roadscan_workbench::vision::camera_run::{setup_of, CameraRunError};
use roadscan_workbench::vision::odometry::Solver;
use roadscan_workbench::vision::pose::rotation_angle_deg;
use roadscan_workbench::vision::run_steps::{camera_steps, RunSteps, StepOptions};
use roadscan_workbench::vision::track::{
    first_course, heading_of_view_north, vehicle_track, Fallback, TrackStep,
};

use super::vo::Args;

fn fallback_name(f: Fallback) -> &'static str {
    match f {
        Fallback::Stationary => "stationary",
        Fallback::TooFewInliers => "too-few-inliers",
        Fallback::PureRotation => "pure-rotation",
        Fallback::Implausible => "implausible-direction",
        Fallback::NoOdometer => "no-odometer",
    }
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
    let r_vc = setup.r_vehicle_from_camera;
    let solver = args.solver.unwrap_or(Solver::FivePoint);
    let opts = StepOptions {
        method: args.method,
        solver,
        threshold_px: args.threshold,
        features: args.features,
        seed: args.seed,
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
    let topic = setup.topic();
    let run = camera_steps(
        path,
        &setup,
        &track.odometer_m,
        &opts,
        |_| true,
        || bar.inc(1),
    )?;
    bar.finish_and_clear();
    let RunSteps {
        times,
        records,
        frames,
        undecodable,
        out_of_order,
        first_bad,
    } = run;
    if times.len() < 2 {
        let why = first_bad.map_or_else(String::new, |e| format!(" (first undecodable: {e})"));
        bail!(
            "{}: {} usable frame(s) on {topic} of {frames} messages; visual odometry needs at least 2{why}",
            path.display(),
            times.len(),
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
