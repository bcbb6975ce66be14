//! Monocular visual odometry from consecutive frames: the relative pose of each frame pair
//! (robust F → E = KᵀFK → cheirality → refinement, [`super::pose`]) chained into a
//! trajectory. Two views fix the direction of travel, not its length, so each step has unit
//! length here (issue 14: "unit steps (folders)"); a run scales them by the odometer.
//!
//! Frames: camera coordinates are x right, y down, z forward (the pinhole convention of
//! [`super::pose`], HZ §6.1). The trajectory is in the frame of the first camera:
//! east = x₀, north = z₀ (the first view direction), up = −y₀. Heading is the view direction
//! of a frame, clockwise from north (so the first frame's heading is 0°), in [0°, 360°), as a
//! GNSS course reads.

use nalgebra::{Matrix3, Vector3};

use super::consensus::{Config, ConsensusError, Model};
use super::fundamental::{sampson_sq, Correspondence};
use super::methods::{estimate_model, Method};
use super::pose::{
    essential_from_fundamental, fundamental_of_pose, recover_pose, refine_pose, Pose,
};

/// Pinhole intrinsics, pixels (zero skew).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// K (HZ eq. 6.10 with zero skew).
    #[must_use]
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }
}

/// The minimal solver of the relative pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// 5-point essential matrix on K-normalised points (Nistér 2004): uses the known K in
    /// every hypothesis.
    FivePoint,
    /// 7-point fundamental matrix, then E = KᵀFK.
    SevenPoint,
}

/// Why a frame pair gave no pose.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum OdometryError {
    #[error(transparent)]
    Consensus(#[from] ConsensusError),
    #[error("the essential matrix of F is degenerate (singular K or F)")]
    Degenerate,
}

/// The relative pose of one frame pair and the evidence behind it.
#[derive(Debug, Clone)]
pub struct Step {
    /// X₂ = R X₁ + t (camera coordinates of the two frames), |t| = 1.
    pub pose: Pose,
    /// Correspondences offered.
    pub matches: usize,
    /// Inliers of the robust F.
    pub inliers: usize,
    /// Inliers triangulated in front of both cameras by the chosen decomposition.
    pub in_front: usize,
    /// Correspondences within the threshold of the F of the refined pose.
    pub support: usize,
}

/// Robust F estimates tried per frame pair (seeds `seed`, `seed` + 1, …). F has 7 degrees of
/// freedom, E 5: on weak pairs (≈ 100 matches) the F with the most inliers can be one that no
/// rotation and translation explain (temple ring 10→11: 74 F-inliers at a 4° rotation against
/// 77 at the true 23°). Each estimate's refined pose is therefore scored on all matches by the
/// F it implies, and the best kept (the known-K verification of Nistér's 5-point RANSAC,
/// PAMI 26(6) 2004 §3.4); five attempts cost five F estimates, a few ms each.
pub const ATTEMPTS: u64 = 5;

/// The relative pose of two frames from their correspondences `pts` (pixels) and `scores`
/// (higher = better), both frames with intrinsics `k`: of [`ATTEMPTS`] robust estimates (E
/// or F by `solver`), the refined pose with the most correspondences within
/// `cfg.threshold_px` of its own F.
pub fn relative_pose(
    pts: &[Correspondence],
    scores: Option<&[f64]>,
    k: &Matrix3<f64>,
    solver: Solver,
    method: Method,
    cfg: &Config,
    seed: u64,
) -> Result<Step, OdometryError> {
    let thr_sq = cfg.threshold_px * cfg.threshold_px;
    let mut best: Option<Step> = None;
    let mut last_err = OdometryError::Degenerate;
    for a in 0..ATTEMPTS {
        let step = match one_pose(pts, scores, k, solver, method, cfg, seed.wrapping_add(a)) {
            Ok(s) => s,
            Err(e) => {
                last_err = e;
                continue;
            }
        };
        let Some(f) = fundamental_of_pose(&step.pose, k, k) else {
            continue;
        };
        let support = pts.iter().filter(|p| sampson_sq(&f, p) <= thr_sq).count();
        if best.as_ref().is_none_or(|b| support > b.support) {
            best = Some(Step { support, ..step });
        }
    }
    best.ok_or(last_err)
}

fn one_pose(
    pts: &[Correspondence],
    scores: Option<&[f64]>,
    k: &Matrix3<f64>,
    solver: Solver,
    method: Method,
    cfg: &Config,
    seed: u64,
) -> Result<Step, OdometryError> {
    let model = match solver {
        Solver::FivePoint => Model::essential(k, k).ok_or(OdometryError::Degenerate)?,
        Solver::SevenPoint => Model::Fundamental,
    };
    let est = estimate_model(pts, scores, &model, method, cfg, seed)?;
    let e = essential_from_fundamental(&est.f, k, k).ok_or(OdometryError::Degenerate)?;
    let (pose, in_front) =
        recover_pose(&e, k, k, pts, &est.inliers).ok_or(OdometryError::Degenerate)?;
    let pose = refine_pose(&pose, k, k, pts, &est.inliers);
    Ok(Step {
        pose,
        matches: pts.len(),
        inliers: est.inliers.len(),
        in_front,
        support: 0,
    })
}

/// Position and heading of one frame in the first camera's east/north/up frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    pub east_m: f64,
    pub north_m: f64,
    pub up_m: f64,
    /// View direction clockwise from north, degrees in [0, 360).
    pub heading_deg: f64,
}

/// The places of frames 0..=n from the n relative poses of consecutive frames, each step
/// scaled to `step_m` metres (1 for unit steps).
///
/// With world = first camera, X_k = R_k X_w + t_k: R_{k+1} = R R_k, t_{k+1} = R t_k + t, the
/// centre is c_k = −R_kᵀ t_k and the view direction R_kᵀ (0, 0, 1).
#[must_use]
pub fn chain(steps: &[Pose], step_m: f64) -> Vec<Place> {
    let mut r = Matrix3::identity();
    let mut t = Vector3::zeros();
    let mut out = Vec::with_capacity(steps.len() + 1);
    out.push(place(&r, &t));
    for s in steps {
        r = s.r * r;
        t = s.r * t + s.t.normalize() * step_m;
        out.push(place(&r, &t));
    }
    out
}

fn place(r: &Matrix3<f64>, t: &Vector3<f64>) -> Place {
    let c = -r.tr_mul(t);
    let view = r.tr_mul(&Vector3::z());
    // `+ 0.0` turns −0 into 0 (IEEE 754 §6.3), so the first row does not print "-0".
    Place {
        east_m: c.x + 0.0,
        north_m: c.z + 0.0,
        up_m: -c.y + 0.0,
        heading_deg: view.x.atan2(view.z).to_degrees().rem_euclid(360.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn straight_ahead_then_a_right_turn() {
        // Forward one step: the scene comes closer, X₂ = X₁ − (0, 0, 1).
        let ahead = Pose {
            r: Matrix3::identity(),
            t: Vector3::new(0.0, 0.0, -1.0),
        };
        // Turn right 90° in place (about the camera's down axis y): a point ahead (z) ends up
        // to the left (−x) of the turned camera.
        let turn = Pose {
            r: *Rotation3::from_axis_angle(&Vector3::y_axis(), -90f64.to_radians()).matrix(),
            t: Vector3::new(0.0, 0.0, -1.0),
        };
        let p = chain(&[ahead, turn], 2.0);
        assert_eq!(p.len(), 3);
        assert!(p[0].east_m.abs() < 1e-12 && p[0].heading_deg.abs() < 1e-12);
        assert!((p[1].north_m - 2.0).abs() < 1e-12 && p[1].east_m.abs() < 1e-12);
        // After the turn the camera looks east and its step goes east.
        assert!((p[2].heading_deg - 90.0).abs() < 1e-9, "{:?}", p[2]);
        assert!((p[2].east_m - 2.0).abs() < 1e-9 && (p[2].north_m - 2.0).abs() < 1e-9);
        assert!(p.iter().all(|q| q.up_m.abs() < 1e-12));
    }

    #[test]
    fn camera_rising_goes_up() {
        let up = Pose {
            r: Matrix3::identity(),
            t: Vector3::new(0.0, 1.0, 0.0), // scene moves down (+y) in the image: camera up
        };
        let p = chain(&[up], 1.0);
        assert!((p[1].up_m - 1.0).abs() < 1e-12);
    }
}
