//! The 5-point E in the consensus loop and the odometer-scaled track, against analytic truth:
//! a vehicle driving a known S-curve past random 3D points, seen by a pitched, yawed camera
//! on a lever arm (the camera contract's mount), projected with 0.5-px Gaussian noise and 20 %
//! outliers. Per step the rotation and direction of travel of every estimator; over the drive
//! the track's worst position error after a rigid 2D fit (as /work/shared/checks/camera-vo
//! does) against the distance driven.

use nalgebra::{Matrix3, Vector3};
use roadscan::calibration::Mount;
use roadscan_workbench::vision::camera_run::r_vehicle_from_camera;
use roadscan_workbench::vision::consensus::Config;
use roadscan_workbench::vision::fundamental::Correspondence;
use roadscan_workbench::vision::methods::Method;
use roadscan_workbench::vision::odometry::{relative_pose, Solver};
use roadscan_workbench::vision::rng::Rng;
use roadscan_workbench::vision::track::{assess, level_vehicle, vehicle_track, TrackStep};

const FX: f64 = 600.0;
const W: f64 = 800.0;
const H: f64 = 600.0;

fn k() -> Matrix3<f64> {
    Matrix3::new(FX, 0.0, W / 2.0, 0.0, FX, H / 2.0, 0.0, 0.0, 1.0)
}

/// The vehicle at arc length s (m) of an S-curve: 60 m of a 40-m-radius right-hand arc from
/// heading 20°, then a left-hand arc of the same radius; heading (degrees clockwise from
/// north) and ENU position in closed form: on an arc of curvature κ, dp/du = (sin ψ, cos ψ)
/// with ψ = ψa + κ(u − ua), so p = pa + (cos ψa − cos ψ, sin ψ − sin ψa)/κ.
fn vehicle_at(s: f64) -> (f64, Vector3<f64>) {
    const KAPPA: f64 = 1.0 / 40.0;
    const BEND_M: f64 = 60.0;
    let arc = |pa: Vector3<f64>, psi_a: f64, kappa: f64, u: f64| {
        let psi = psi_a + kappa * u;
        let p = pa + Vector3::new(psi_a.cos() - psi.cos(), psi.sin() - psi_a.sin(), 0.0) / kappa;
        (psi, p)
    };
    let psi0 = 20f64.to_radians();
    let (psi, p) = if s < BEND_M {
        arc(Vector3::zeros(), psi0, KAPPA, s)
    } else {
        let (psi_b, pb) = arc(Vector3::zeros(), psi0, KAPPA, BEND_M);
        arc(pb, psi_b, -KAPPA, s - BEND_M)
    };
    (psi.to_degrees(), p)
}

/// `n` random points along the road: 2–25 m to the sides of the path, 0–6 m up.
fn world(rng: &mut Rng, length: f64, n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|_| {
            let s = rng.uniform() * (length + 30.0);
            let (h, p) = vehicle_at(s);
            let side = (2.0 + 23.0 * rng.uniform()) * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            let left = level_vehicle(h) * Vector3::y();
            p + left * side + Vector3::new(0.0, 0.0, 6.0 * rng.uniform() - 1.2)
        })
        .collect()
}

struct Camera {
    r_vc: Matrix3<f64>,
    lever: Vector3<f64>,
}

impl Camera {
    /// (R_enu_cam, centre) at arc length s.
    fn at(&self, s: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let (h, p) = vehicle_at(s);
        let r = level_vehicle(h);
        (r * self.r_vc, p + r * self.lever)
    }

    fn pixel(&self, s: f64, x: &Vector3<f64>) -> Option<[f64; 2]> {
        let (r, c) = self.at(s);
        let q = r.tr_mul(&(x - c));
        if q.z < 1.0 {
            return None;
        }
        let u = FX * q.x / q.z + W / 2.0;
        let v = FX * q.y / q.z + H / 2.0;
        (0.0..W).contains(&u).then_some(())?;
        (0.0..H).contains(&v).then_some([u, v])
    }
}

/// Correspondences of the frames at s0 and s1, noisy, with a share of outliers.
fn pairs(
    cam: &Camera,
    pts: &[Vector3<f64>],
    s0: f64,
    s1: f64,
    rng: &mut Rng,
) -> Vec<Correspondence> {
    let mut out = Vec::new();
    for x in pts {
        let (Some(a), Some(b)) = (cam.pixel(s0, x), cam.pixel(s1, x)) else {
            continue;
        };
        if rng.uniform() < 0.2 {
            out.push([a[0], a[1], rng.uniform() * W, rng.uniform() * H]);
        } else {
            out.push([
                a[0] + 0.5 * rng.normal(),
                a[1] + 0.5 * rng.normal(),
                b[0] + 0.5 * rng.normal(),
                b[1] + 0.5 * rng.normal(),
            ]);
        }
    }
    out
}

fn camera() -> Camera {
    Camera {
        r_vc: r_vehicle_from_camera(&Mount {
            x_m: 1.8,
            y_m: 0.2,
            z_m: 1.6,
            roll_deg: 1.0,
            pitch_deg: 6.0,
            yaw_deg: -3.0,
        }),
        lever: Vector3::new(1.8, 0.2, 1.6),
    }
}

#[test]
fn five_point_pose_of_every_estimator() {
    let cam = camera();
    let mut rng = Rng::seeded(3);
    let pts = world(&mut rng, 60.0, 4000);
    for method in Method::ALL {
        for (s0, s1) in [(10.0, 11.0), (55.0, 56.5), (70.0, 70.8)] {
            let c = pairs(&cam, &pts, s0, s1, &mut rng);
            let step = relative_pose(
                &c,
                None,
                &k(),
                Solver::FivePoint,
                method,
                &Config::default(),
                1,
            )
            .expect("pose");
            let (ra, ca) = cam.at(s0);
            let (rb, cb) = cam.at(s1);
            let r_true = rb.transpose() * ra;
            let t_true = (rb.transpose() * (ca - cb)).normalize();
            let r_err = roadscan_workbench::vision::pose::rotation_angle_deg(
                &(step.pose.r * r_true.transpose()),
            );
            let t_err = step
                .pose
                .t
                .dot(&t_true)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            eprintln!("{method:?} {s0}→{s1}: rotation {r_err:.3}°, direction {t_err:.2}°");
            assert!(
                r_err < 0.3 && t_err < 5.0,
                "{method:?} {s0}→{s1}: rotation {r_err:.3}°, direction {t_err:.2}° ({} of {})",
                step.inliers,
                c.len()
            );
            assert_eq!(
                assess(&step.pose, step.inliers, &k(), &cam.r_vc, false, &c, 1.0),
                Ok(())
            );
        }
    }
}

#[test]
fn odometer_scaled_track_drifts_under_two_percent() {
    let cam = camera();
    let mut rng = Rng::seeded(11);
    let pts = world(&mut rng, 80.0, 1200);
    // 1.5 m a frame (15 m/s at 10 Hz), through the change of bend at 60 m.
    let stations: Vec<f64> = (0..=20).map(|i| 40.0 + i as f64 * 1.5).collect();
    let mut steps = Vec::new();
    let mut fallbacks = 0;
    for (i, w) in stations.windows(2).enumerate() {
        let c = pairs(&cam, &pts, w[0], w[1], &mut rng);
        let pose = relative_pose(
            &c,
            None,
            &k(),
            Solver::FivePoint,
            Method::Pursac,
            &Config::default(),
            i as u64 * 5,
        )
        .expect("pose");
        // As `vo RUN` does: a pair that fails the checks goes straight on by the odometer.
        let verdict = assess(&pose.pose, pose.inliers, &k(), &cam.r_vc, false, &c, 1.0);
        fallbacks += usize::from(verdict.is_err());
        steps.push(TrackStep {
            pose: verdict.map(|()| pose.pose),
            rotation: None,
            distance_m: w[1] - w[0],
        });
    }
    let (h0, p0) = vehicle_at(stations[0]);
    let track = vehicle_track(&steps, &cam.r_vc, &cam.lever, h0);
    let mut worst: f64 = 0.0;
    let mut worst_heading: f64 = 0.0;
    for (s, place) in stations.iter().zip(&track) {
        let (h, p) = vehicle_at(*s);
        let truth = p - p0;
        worst = worst.max((place.east_m - truth.x).hypot(place.north_m - truth.y));
        let dh = (place.heading_deg - h + 540.0).rem_euclid(360.0) - 180.0;
        worst_heading = worst_heading.max(dh.abs());
    }
    let driven = stations[stations.len() - 1] - stations[0];
    eprintln!(
        "synthetic drive: worst {worst:.3} m over {driven:.0} m ({:.2} %), heading \
         {worst_heading:.2}°, {fallbacks} fallbacks",
        100.0 * worst / driven
    );
    assert!(
        fallbacks <= 2,
        "{fallbacks} of {} pairs without a pose",
        steps.len()
    );
    // Without the rigid fit of the check (the initial heading is the truth's): a stricter bound.
    assert!(worst / driven < 0.02, "{worst} m over {driven} m");
    assert!(worst_heading < 2.0, "{worst_heading}°");
}
