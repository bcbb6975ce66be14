//! The relative poses of a run's consecutive camera frames, each with its odometer distance:
//! what `vo RUN` chains into a track and what `nav RUN --vo` feeds the filter as rates of
//! turn. ORB features, cross-checked ratio-test matches, the relative pose (5-point E by
//! default) in the consensus loop, and the checks of [`assess`]; a pair without a usable pose
//! says why ([`Fallback`]).

use std::path::Path;

use nalgebra::Matrix3;

use super::camera_run::{read_camera, CameraRunError, CameraSetup};
use super::consensus::Config;
use super::features::{jpeg_gray, orb, Features};
use super::matching::{correspondences, match_descriptors, MatchConfig, LOWE_RATIO};
use super::methods::Method;
use super::odometry::{relative_pose, Solver, ATTEMPTS};
use super::track::{assess, Fallback, TrackStep, STATIONARY_M};
use crate::nav::run_source::distance_at;

/// How the pairs are estimated.
#[derive(Debug, Clone, Copy)]
pub struct StepOptions {
    pub method: Method,
    pub solver: Solver,
    /// Sampson inlier threshold, px.
    pub threshold_px: f64,
    /// ORB features per frame.
    pub features: usize,
    /// Step k tries seeds `seed + ATTEMPTS·k …`: the output is reproducible.
    pub seed: u64,
}

/// One pair of consecutive frames.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord {
    /// Exposure times of the two frames, UTC s.
    pub t0_s: f64,
    pub t1_s: f64,
    pub matches: usize,
    pub inliers: usize,
    pub in_front: usize,
    pub step: TrackStep,
}

/// Every pair of a run's camera, and what was skipped.
#[derive(Debug, Clone, Default)]
pub struct RunSteps {
    /// Exposure times of the frames used, UTC s (one more than `records` when all are
    /// consecutive).
    pub times: Vec<f64>,
    pub records: Vec<StepRecord>,
    /// Frames on the channel.
    pub frames: u64,
    pub undecodable: u64,
    pub out_of_order: u64,
    /// The first undecodable frame and why.
    pub first_bad: Option<String>,
}

fn features(bytes: &[u8], n: usize) -> Result<Features, String> {
    let g = jpeg_gray(bytes).map_err(|e| e.to_string())?;
    orb(&g, n).map_err(|e| e.to_string())
}

/// The steps of the camera `setup` of `path`, scaled by `odometer_m` (UTC s, cumulative m).
/// Only pairs whose both exposures pass `wanted` are estimated (all frames are read; a frame
/// outside is decoded only where a wanted pair needs it). `tick` is called once a frame.
pub fn camera_steps(
    path: &Path,
    setup: &CameraSetup,
    odometer_m: &[(f64, f64)],
    opts: &StepOptions,
    wanted: impl Fn(f64) -> bool,
    mut tick: impl FnMut(),
) -> Result<RunSteps, CameraRunError> {
    let k = setup.intrinsics.k();
    let r_vc = setup.r_vehicle_from_camera;
    let cfg = Config {
        threshold_px: opts.threshold_px,
        ..Config::default()
    };
    let match_cfg = MatchConfig {
        cross_check: true,
        max_ratio: Some(LOWE_RATIO),
    };
    let mut out = RunSteps::default();
    let mut prev: Option<(f64, Features)> = None;
    // The rotation of the last posed step: a pair without a pose keeps turning at that rate
    // (in a curve a zero rotation would lose the turn of every such pair).
    let mut last_rotation: Option<Matrix3<f64>> = None;
    let topic = setup.topic();
    let summary = read_camera(path, &topic, |frame| {
        tick();
        let t = frame.exposure_ns as f64 * 1e-9;
        if prev.as_ref().is_some_and(|(t0, _)| t <= *t0) {
            out.out_of_order += 1;
            return;
        }
        if !wanted(t) {
            // A gap in the wanted pairs: the next wanted frame starts afresh.
            prev = None;
            last_rotation = None;
            return;
        }
        let feats = match features(frame.jpeg, opts.features) {
            Ok(f) => f,
            Err(e) => {
                out.undecodable += 1;
                out.first_bad
                    .get_or_insert_with(|| format!("{topic} message {}: {e}", frame.sequence));
                return;
            }
        };
        let Some((t0, f0)) = prev.replace((t, feats)) else {
            out.times.push(t);
            return;
        };
        let Some((_, f1)) = prev.as_ref() else { return };
        let index = out.records.len() as u64;
        let d = distance_at(odometer_m, t)
            .zip(distance_at(odometer_m, t0))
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
                let seed = opts.seed.wrapping_add(index * ATTEMPTS);
                let estimate = relative_pose(
                    &pts,
                    Some(&scores),
                    &k,
                    opts.solver,
                    opts.method,
                    &cfg,
                    seed,
                );
                rec.step.pose = match estimate {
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
        out.times.push(t);
        out.records.push(rec);
    })?;
    out.frames = summary.frames;
    Ok(out)
}
