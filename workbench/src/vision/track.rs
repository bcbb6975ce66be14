//! A run's visual-odometry track in east/north/up: the relative camera poses of consecutive
//! frames, each scaled by the odometer's distance between the two exposures, chained, turned
//! into the vehicle frame by the camera's mount and into east/north/up by the initial heading.
//!
//! Approximation: the translation of one step is taken as the odometer's distance along the
//! camera's direction of motion. On a rigid mount camera and vehicle translate alike while the
//! vehicle drives straight; in a turn of Δψ the camera at lever arm l ahead of the wheel
//! travels ≈ √(s² + (l Δψ)²) instead of s (≈ 0.1 % for l = 2 m, s = 1 m, Δψ = 3°). The
//! vehicle is taken as level at the first frame (its pitch and roll are not estimated).

use nalgebra::{Matrix3, Vector3};

use super::fundamental::{sampson_sq, Correspondence};
use super::pose::{fundamental_of_pose, Pose};

/// Why a step did not use its frames' relative pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fallback {
    /// The odometer moved less than [`STATIONARY_M`]: the images carry no baseline.
    Stationary,
    /// No pose, or fewer inliers than [`MIN_INLIERS`].
    TooFewInliers,
    /// The inliers' parallax after removing the rotation is below [`MIN_PARALLAX_PX`]: the
    /// rotation is kept, the direction of translation is not observable.
    PureRotation,
    /// The direction of motion is more than [`MAX_SIDESLIP_DEG`] off the vehicle's axis.
    Implausible,
    /// The odometer has no reading around one of the exposures.
    NoOdometer,
}

/// Odometer distance below which the vehicle counts as stationary between two frames, m:
/// one tick of a 50 ticks/m wheel encoder (the emulator's and the samples' resolution).
pub const STATIONARY_M: f64 = 0.02;

/// Inliers a pose needs: the 5-point E has 5 degrees of freedom, and below a few tens of
/// inliers a wrong pose wins on chance agreement (Nistér 2004 §4 uses hundreds).
pub const MIN_INLIERS: usize = 30;

/// Median rotation-compensated image motion of the inliers below which the translation is not
/// observable, px (the threshold of a 1-px Sampson inlier band).
pub const MIN_PARALLAX_PX: f64 = 1.0;

/// Largest angle between the camera's direction of motion and the vehicle's forward axis:
/// a road vehicle does not move sideways (non-holonomic, side-slip of a few degrees, plus
/// half the heading change of one step).
pub const MAX_SIDESLIP_DEG: f64 = 25.0;

/// One step between consecutive frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackStep {
    /// The relative pose X₂ = R X₁ + t (camera frames, |t| = 1), or why none is used.
    pub pose: Result<Pose, Fallback>,
    /// For [`Fallback::PureRotation`]: the rotation that is kept.
    pub rotation: Option<Matrix3<f64>>,
    /// Odometer distance between the two exposures, m.
    pub distance_m: f64,
}

/// The vehicle's place at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehiclePlace {
    /// Of the vehicle origin, relative to its place at the first frame, m.
    pub east_m: f64,
    pub north_m: f64,
    pub up_m: f64,
    /// The vehicle's x axis clockwise from north, degrees in [0, 360).
    pub heading_deg: f64,
}

/// R_enu_vehicle of a level vehicle with heading ψ (clockwise from north): x forward =
/// (sin ψ, cos ψ, 0), y left = (−cos ψ, sin ψ, 0), z up.
#[must_use]
pub fn level_vehicle(heading_deg: f64) -> Matrix3<f64> {
    let (s, c) = heading_deg.to_radians().sin_cos();
    Matrix3::new(s, -c, 0.0, c, s, 0.0, 0.0, 0.0, 1.0)
}

/// The vehicle heading that makes the first camera's view direction point north (used when
/// no GNSS course is known).
#[must_use]
pub fn heading_of_view_north(r_vc: &Matrix3<f64>) -> f64 {
    let a = r_vc * Vector3::z();
    // The view's azimuth in the vehicle frame, clockwise from forward, is atan2(−y, x).
    -(-a.y).atan2(a.x).to_degrees()
}

/// The vehicle's places at frames 0..=n of `steps`, for a camera mounted by `r_vc`
/// (R_vehicle_from_camera) at `lever_m` (vehicle frame), the vehicle level with heading
/// `heading0_deg` at frame 0.
///
/// Chained in the first camera's frame: R_k maps it to camera k, c_k is camera k's centre.
/// A step with a pose moves the centre by d·(−Rᵀt) in camera-k coordinates and turns by R; a
/// fallback keeps the orientation (or the kept rotation) and moves d along the vehicle's
/// forward axis seen from the camera, r_vcᵀ x̂.
#[must_use]
pub fn vehicle_track(
    steps: &[TrackStep],
    r_vc: &Matrix3<f64>,
    lever_m: &Vector3<f64>,
    heading0_deg: f64,
) -> Vec<VehiclePlace> {
    let r_enu_cam0 = level_vehicle(heading0_deg) * r_vc;
    let forward_cam = r_vc.tr_mul(&Vector3::x());
    let mut r = Matrix3::identity();
    let mut c = Vector3::zeros();
    let mut out = Vec::with_capacity(steps.len() + 1);
    let place = |r: &Matrix3<f64>, c: &Vector3<f64>| {
        let r_enu_vehicle = r_enu_cam0 * r.transpose() * r_vc.transpose();
        let p = r_enu_cam0 * c - r_enu_vehicle * lever_m;
        let f = r_enu_vehicle * Vector3::x();
        (p, f.x.atan2(f.y).to_degrees().rem_euclid(360.0))
    };
    let (p0, h0) = place(&r, &c);
    out.push(VehiclePlace {
        east_m: 0.0,
        north_m: 0.0,
        up_m: 0.0,
        heading_deg: h0,
    });
    for s in steps {
        match s.pose {
            Ok(p) => {
                // The pose's direction of motion already points backwards when reversing.
                let motion = -p.r.tr_mul(&p.t.normalize());
                c += r.tr_mul(&motion) * s.distance_m.abs();
                r = p.r * r;
            }
            Err(_) => {
                c += r.tr_mul(&forward_cam) * s.distance_m;
                if let Some(rot) = s.rotation {
                    r = rot * r;
                }
            }
        }
        let (p, h) = place(&r, &c);
        let d = p - p0;
        out.push(VehiclePlace {
            east_m: d.x + 0.0,
            north_m: d.y + 0.0,
            up_m: d.z + 0.0,
            heading_deg: h,
        });
    }
    out
}

/// The checks of one estimated pose: the parallax of its support (rotation removed) and the
/// direction of motion against the vehicle's axis (its rear when `reverse`). `Ok` keeps the
/// pose.
pub fn assess(
    pose: &Pose,
    inliers: usize,
    k: &Matrix3<f64>,
    r_vc: &Matrix3<f64>,
    reverse: bool,
    pts: &[Correspondence],
    threshold_px: f64,
) -> Result<(), Fallback> {
    if inliers < MIN_INLIERS {
        return Err(Fallback::TooFewInliers);
    }
    let (Some(f), Some(k_inv)) = (fundamental_of_pose(pose, k, k), k.try_inverse()) else {
        return Err(Fallback::TooFewInliers);
    };
    let thr_sq = threshold_px * threshold_px;
    let mut parallax: Vec<f64> = pts
        .iter()
        .filter(|p| sampson_sq(&f, p) <= thr_sq)
        .filter_map(|p| {
            let ray = pose.r * (k_inv * Vector3::new(p[0], p[1], 1.0));
            let q = k * ray;
            (q.z > 0.0).then(|| (q.x / q.z - p[2]).hypot(q.y / q.z - p[3]))
        })
        .collect();
    if parallax.len() < MIN_INLIERS {
        return Err(Fallback::TooFewInliers);
    }
    parallax.sort_by(f64::total_cmp);
    if parallax[parallax.len() / 2] < MIN_PARALLAX_PX {
        return Err(Fallback::PureRotation);
    }
    let motion = -pose.r.tr_mul(&pose.t.normalize());
    let forward = r_vc.tr_mul(&Vector3::x()) * if reverse { -1.0 } else { 1.0 };
    let angle = motion.dot(&forward).clamp(-1.0, 1.0).acos().to_degrees();
    if angle > MAX_SIDESLIP_DEG {
        return Err(Fallback::Implausible);
    }
    Ok(())
}

/// Minimum speed over ground for a GNSS course to be taken as the heading, m/s: below ≈ 1 m/s
/// a receiver's course is dominated by position noise (u-blox M8 protocol spec: heading of
/// motion is frozen below the static-hold threshold, typically 0.5–1 m/s).
pub const MIN_COURSE_SPEED_MPS: f64 = 1.0;

/// Window after the first exposure within which a GNSS course is sought, s.
pub const COURSE_WINDOW_S: f64 = 30.0;

/// The first GNSS course over ground (degrees clockwise from north) at speed ≥
/// [`MIN_COURSE_SPEED_MPS`] from `t0_s` − 1 s to `t0_s` + [`COURSE_WINDOW_S`], with its time;
/// `velocity` are (UTC s, [north, east] m/s).
#[must_use]
pub fn first_course(velocity: &[(f64, [f64; 2])], t0_s: f64) -> Option<(f64, f64)> {
    velocity
        .iter()
        .filter(|(t, _)| *t >= t0_s - 1.0 && *t <= t0_s + COURSE_WINDOW_S)
        .find(|(_, v)| v[0].hypot(v[1]) >= MIN_COURSE_SPEED_MPS)
        .map(|&(t, v)| (t, v[1].atan2(v[0]).to_degrees().rem_euclid(360.0)))
}

#[cfg(test)]
mod tests {
    use super::super::camera_run::{r_vehicle_from_camera, zero_mount};
    use super::*;
    use nalgebra::Rotation3;
    use roadscan::calibration::Mount;

    fn camera(pitch: f64, yaw: f64) -> Matrix3<f64> {
        r_vehicle_from_camera(&Mount {
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.0,
            roll_deg: 0.0,
            pitch_deg: pitch,
            yaw_deg: yaw,
        })
    }

    /// The relative camera pose of a vehicle moving from (R_a, p_a) to (R_b, p_b) (ENU),
    /// camera mounted by `r_vc` at `lever`.
    fn relative(
        a: (&Matrix3<f64>, Vector3<f64>),
        b: (&Matrix3<f64>, Vector3<f64>),
        r_vc: &Matrix3<f64>,
        lever: &Vector3<f64>,
    ) -> (Pose, f64) {
        let cam = |(r, p): (&Matrix3<f64>, Vector3<f64>)| (r * r_vc, p + r * lever);
        let (ra, ca) = cam(a);
        let (rb, cb) = cam(b);
        // X_b = Rbᵀ (X − cb), X_a = Raᵀ (X − ca) ⇒ X_b = Rbᵀ Ra X_a + Rbᵀ (ca − cb).
        let r = rb.transpose() * ra;
        let t = rb.transpose() * (ca - cb);
        let d = t.norm();
        (Pose { r, t: t / d }, d)
    }

    #[test]
    fn a_quarter_circle_of_a_pitched_yawed_camera() {
        let r_vc = camera(8.0, 5.0);
        let lever = Vector3::new(1.5, 0.3, 1.8);
        let heading0 = 30.0;
        // A circle of radius 20 m turning right (heading increases), 18 steps of 5°.
        let pose_at = |k: usize| {
            let h = heading0 + 5.0 * k as f64;
            let a = (5.0 * k as f64).to_radians();
            let h0 = heading0.to_radians();
            // Centre of the circle to the right of the start.
            let centre = Vector3::new(20.0 * h0.cos(), -20.0 * h0.sin(), 0.0);
            let p = centre + Vector3::new(-20.0 * (h0 + a).cos(), 20.0 * (h0 + a).sin(), 0.0);
            (level_vehicle(h), p)
        };
        let mut steps = Vec::new();
        for k in 0..18 {
            let (ra, pa) = pose_at(k);
            let (rb, pb) = pose_at(k + 1);
            let (pose, d) = relative((&ra, pa), (&rb, pb), &r_vc, &lever);
            steps.push(TrackStep {
                pose: Ok(pose),
                rotation: None,
                distance_m: d,
            });
        }
        let track = vehicle_track(&steps, &r_vc, &lever, heading0);
        let p0 = pose_at(0).1;
        for (k, place) in track.iter().enumerate() {
            let truth = pose_at(k).1 - p0;
            let err = (Vector3::new(place.east_m, place.north_m, place.up_m) - truth).norm();
            assert!(err < 1e-9, "frame {k}: {place:?} vs {truth:?}");
            let h = (heading0 + 5.0 * k as f64).rem_euclid(360.0);
            assert!(
                (place.heading_deg - h).abs() < 1e-9,
                "{k}: {}",
                place.heading_deg
            );
        }
    }

    #[test]
    fn fallbacks_go_straight_on() {
        let r_vc = zero_mount();
        let steps = [TrackStep {
            pose: Err(Fallback::TooFewInliers),
            rotation: None,
            distance_m: 2.0,
        }];
        let t = vehicle_track(&steps, &r_vc, &Vector3::new(2.0, 0.0, 1.0), 90.0);
        assert!((t[1].east_m - 2.0).abs() < 1e-12 && t[1].north_m.abs() < 1e-12);
        assert!((t[1].heading_deg - 90.0).abs() < 1e-12);
    }

    #[test]
    fn view_north_and_courses() {
        let r_vc = camera(10.0, 20.0);
        let h = heading_of_view_north(&r_vc);
        let view = level_vehicle(h) * r_vc * Vector3::z();
        assert!(view.x.abs() < 1e-12 && view.y > 0.0, "{view:?}");
        let v = [(9.0, [0.1, 0.0]), (10.0, [0.0, 0.5]), (11.0, [-3.0, -3.0])];
        let (t, c) = first_course(&v, 10.0).unwrap();
        assert_eq!(t, 11.0);
        assert!((c - 225.0).abs() < 1e-9);
        assert!(first_course(&v, 100.0).is_none());
    }

    #[test]
    fn sideways_motion_and_pure_rotation_are_refused() {
        let k = Matrix3::new(500.0, 0.0, 400.0, 0.0, 500.0, 300.0, 0.0, 0.0, 1.0);
        let r_vc = zero_mount();
        let scene: Vec<Vector3<f64>> = (0..100)
            .map(|i| {
                let (a, b) = ((i % 10) as f64, (i / 10) as f64);
                Vector3::new(a - 4.5, b - 4.5, 8.0 + (i % 7) as f64)
            })
            .collect();
        let project = |x: &Vector3<f64>| {
            let q = k * x;
            [q.x / q.z, q.y / q.z]
        };
        let pts_of = |r: &Matrix3<f64>, t: &Vector3<f64>| -> Vec<Correspondence> {
            scene
                .iter()
                .map(|x| {
                    let a = project(x);
                    let b = project(&(r * x + t));
                    [a[0], a[1], b[0], b[1]]
                })
                .collect()
        };
        let small = *Rotation3::from_euler_angles(0.0, 0.02, 0.0).matrix();
        // Forward along the camera's z (the vehicle's x): accepted.
        let fwd = Pose {
            r: small,
            t: Vector3::new(0.0, 0.0, -1.0),
        };
        let pts = pts_of(&fwd.r, &fwd.t);
        assert_eq!(assess(&fwd, 100, &k, &r_vc, false, &pts, 1.0), Ok(()));
        // Sideways (camera x): refused.
        let side = Pose {
            r: small,
            t: Vector3::new(-1.0, 0.0, 0.0),
        };
        let pts = pts_of(&side.r, &side.t);
        assert_eq!(
            assess(&side, 100, &k, &r_vc, false, &pts, 1.0),
            Err(Fallback::Implausible)
        );
        // A rotation with a negligible baseline.
        let pts = pts_of(&small, &Vector3::new(0.0, 0.0, -1e-4));
        assert_eq!(
            assess(&fwd, 100, &k, &r_vc, false, &pts, 1.0),
            Err(Fallback::PureRotation)
        );
        assert_eq!(
            assess(&fwd, 10, &k, &r_vc, false, &pts, 1.0),
            Err(Fallback::TooFewInliers)
        );
    }
}
