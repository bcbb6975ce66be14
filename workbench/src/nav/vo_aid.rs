//! Visual odometry as an aid during GNSS outages (issue 14 part 5): the camera's rotation
//! between two exposures is a rate of turn measured by something other than the gyro, so
//! the gyro's reading over the same interval, less the VO's, is the gyro's bias (plus the
//! Earth's rate): a "visual ZARU" that works while driving.
//!
//! Only the rotation is used. VO's translation has no scale of its own — a run's VO is
//! scaled by the odometer, whose speed the filter already takes — and its direction is the
//! non-holonomic constraint's (no sideways or vertical motion) with a noisier σ (the 5-point
//! direction of a forward-moving camera is good to 1–3°, docs/visual-odometry.md; the NHC's
//! 0.1 m/s at 15 m/s is 0.4°). Feeding either would count the same information twice.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

use super::earth;
use super::eskf::{Filter, Update, BG, N};
use super::ImuFrd;
use crate::vision::run_steps::StepRecord;

/// σ of one pair's rotation, rad, per axis: the emulated urban street's 5-point poses
/// against the truth's camera poses (`workbench/tests/nav_vo.rs`) give an RMS of 0.02–0.03°
/// per axis over 0.1 s pairs; 0.05° covers textured road that gives fewer inliers.
pub const VO_ROTATION_SIGMA_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;
/// χ² gate (99.99 %) for three degrees of freedom: a wrong pose is refused, not fused.
pub const GATE_3DOF: f64 = 21.1;
/// Pairs longer than this are not used, s: the gyro bias must hold still over the pair and
/// the small-angle rate is meant for consecutive frames.
pub const MAX_PAIR_S: f64 = 1.0;

/// The vehicle's rotation between two exposures as visual odometry measured it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoTurn {
    /// Exposure times, the filter's time scale (UTC s for runs).
    pub t0_s: f64,
    pub t1_s: f64,
    /// Rotation vector of the vehicle's attitude at `t1` relative to `t0`, body FRD, rad.
    pub rotation_frd_rad: [f64; 3],
    /// σ of each component, rad.
    pub sigma_rad: f64,
}

/// Time around a GNSS outage in which the camera is used as well, s: the first pairs of an
/// outage then start from frames taken while GNSS still held.
pub const OUTAGE_MARGIN_S: f64 = 1.0;

/// The stretches of `[start, end]` without a GNSS fix for more than `gap_s` (fix times in
/// time order), each widened by [`OUTAGE_MARGIN_S`]: where the VO aid is wanted.
#[must_use]
pub fn gnss_gaps(fix_times: &[f64], start_s: f64, end_s: f64, gap_s: f64) -> Vec<(f64, f64)> {
    let mut edges = Vec::with_capacity(fix_times.len() + 2);
    edges.push(start_s);
    edges.extend(
        fix_times
            .iter()
            .copied()
            .filter(|t| *t > start_s && *t < end_s),
    );
    edges.push(end_s);
    edges
        .windows(2)
        .filter(|w| w[1] - w[0] > gap_s)
        .map(|w| (w[0] - OUTAGE_MARGIN_S, w[1] + OUTAGE_MARGIN_S))
        .collect()
}

/// The turns of the posed pairs of a run's camera: `R_b0_b1 = R_vc · Rᵀ · R_vcᵀ` for a pair
/// `X₁ = R X₀ + t` in camera coordinates and `R_vc` the camera's mount (vehicle from camera;
/// vehicle x forward, y left, z up), as a rotation vector, turned into FRD.
#[must_use]
pub fn turns_of_steps(records: &[StepRecord], r_vc: &Matrix3<f64>) -> Vec<VoTurn> {
    records
        .iter()
        .filter(|r| r.t1_s > r.t0_s && r.t1_s - r.t0_s <= MAX_PAIR_S)
        .filter_map(|r| {
            let pose = r.step.pose.ok()?;
            let r_b = r_vc * pose.r.transpose() * r_vc.transpose();
            let v = Rotation3::from_matrix(&r_b).scaled_axis();
            Some(VoTurn {
                t0_s: r.t0_s,
                t1_s: r.t1_s,
                rotation_frd_rad: [v.x, -v.y, -v.z],
                sigma_rad: VO_ROTATION_SIGMA_RAD,
            })
        })
        .collect()
}

/// The raw gyro's mean over `[t0, t1]` as the mechanisation integrates it (each sample's
/// rate held until the next one), or `None` where the IMU does not cover the interval.
#[must_use]
pub fn mean_raw_rate(imu: &[ImuFrd], t0_s: f64, t1_s: f64) -> Option<Vector3<f64>> {
    let first = imu.partition_point(|s| s.t_s <= t0_s).checked_sub(1)?;
    if imu.last().is_none_or(|s| s.t_s < t1_s) || t1_s <= t0_s {
        return None;
    }
    let mut sum = Vector3::zeros();
    for k in first..imu.len() - 1 {
        let (a, b) = (&imu[k], &imu[k + 1]);
        if a.t_s >= t1_s {
            break;
        }
        let dt = b.t_s.min(t1_s) - a.t_s.max(t0_s);
        if dt > 0.0 {
            sum += a.gyro * dt;
        }
    }
    Some(sum / (t1_s - t0_s))
}

/// The turn's update: the gyro's mean reading over the pair less the VO rate is the bias
/// plus the Earth's rate (the scene is fixed to the Earth; the transport rate, v/R ≈ 3e-6
/// rad/s, is below the VO's noise). As for a ZARU, δ(predicted) = δb_g.
pub fn turn_update(f: &mut Filter, mean_raw_gyro: &Vector3<f64>, turn: &VoTurn) -> Update {
    let dt = turn.t1_s - turn.t0_s;
    let [x, y, z] = turn.rotation_frd_rad;
    let vo_rate = Vector3::new(x, y, z) / dt;
    let w_ie_b = f.nav.att.inverse() * earth::earth_rate_ned(f.nav.pos.lat_rad);
    let r = f.gyro_bias + w_ie_b - (mean_raw_gyro - vo_rate);
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, BG)
        .copy_from(&SMatrix::<f64, 3, 3>::identity());
    let sigma = turn.sigma_rad / dt;
    let rm = SMatrix::<f64, 3, 3>::identity() * sigma * sigma;
    f.update(&h, &SVector::<f64, 3>::new(r.x, r.y, r.z), &rm, GATE_3DOF)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu(rate: [f64; 3], hz: f64, n: usize) -> Vec<ImuFrd> {
        (0..n)
            .map(|k| ImuFrd {
                t_s: k as f64 / hz,
                gyro: Vector3::new(rate[0], rate[1], rate[2]) * (1.0 + 0.01 * (k % 3) as f64),
                accel: Vector3::zeros(),
            })
            .collect()
    }

    #[test]
    fn gaps_are_the_stretches_between_fixes_longer_than_the_gap() {
        let fixes: Vec<f64> = (0..=10)
            .map(f64::from)
            .chain((30..=40).map(f64::from))
            .collect();
        assert_eq!(gnss_gaps(&fixes, 0.0, 40.0, 1.5), vec![(9.0, 31.0)]);
        // Before the first fix and after the last.
        assert_eq!(
            gnss_gaps(&[5.0, 6.0], 0.0, 20.0, 1.5),
            vec![(-1.0, 6.0), (5.0, 21.0)]
        );
        assert_eq!(gnss_gaps(&[], 0.0, 1.0, 1.5), vec![]);
    }

    #[test]
    fn the_mean_rate_weights_each_sample_by_the_time_it_holds() {
        let s = imu([0.1, -0.2, 0.3], 100.0, 300);
        // 0.105…0.205 s: samples 10 (0.005 s), 11…19 (0.01 s each), 20 (0.005 s).
        let m = mean_raw_rate(&s, 0.105, 0.205).expect("covered");
        let w: f64 = (10..=20)
            .map(|k| {
                let held = if k == 10 || k == 20 { 0.005 } else { 0.01 };
                held * (1.0 + 0.01 * (k % 3) as f64)
            })
            .sum::<f64>()
            / 0.1;
        assert!((m.x - 0.1 * w).abs() < 1e-12 && (m.z - 0.3 * w).abs() < 1e-12);
        assert!(mean_raw_rate(&s, -1.0, 0.5).is_none());
        assert!(mean_raw_rate(&s, 2.9, 3.5).is_none());
    }

    #[test]
    fn a_yaw_of_the_camera_is_the_vehicles_yaw_in_frd() {
        use crate::vision::pose::Pose;
        use crate::vision::track::TrackStep;
        // A forward camera: vehicle x = camera z, vehicle y (left) = −camera x, vehicle z
        // (up) = −camera y.
        let r_vc = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
        // The vehicle turns left by 2° (yaw +2° about its up axis, FRD yaw −2°).
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 2.0_f64.to_radians());
        // The camera's own rotation Q (camera-1 from camera-2 axes) and X₁ = Qᵀ X₀ + t.
        let q = r_vc.transpose() * turn.matrix() * r_vc;
        let rec = StepRecord {
            t0_s: 1.0,
            t1_s: 1.1,
            matches: 100,
            inliers: 90,
            in_front: 90,
            step: TrackStep {
                pose: Ok(Pose {
                    r: q.transpose(),
                    t: Vector3::new(0.0, 0.0, -1.0),
                }),
                rotation: None,
                distance_m: 1.0,
            },
        };
        let t = turns_of_steps(&[rec], &r_vc);
        assert_eq!(t.len(), 1);
        let [x, y, z] = t[0].rotation_frd_rad;
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12, "{x} {y}");
        assert!((z + 2.0_f64.to_radians()).abs() < 1e-12, "{z}");
    }
}
