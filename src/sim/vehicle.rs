//! The survey vehicle: speed profile along the route, a simple suspension, and the true
//! trajectory (position, velocity, acceleration, attitude, body rates) on a fine time grid.
//!
//! Frames: world = local ENU around the scene origin; vehicle x forward, y left, z up.
//! Attitude is `world_from_vehicle = Rz(yaw)·Ry(pitch)·Rx(roll)`, angles right-handed about
//! the vehicle axes (so an uphill road gives a negative pitch, a right-hand-low roll is
//! positive), yaw counter-clockwise from east: the Xsens ENU convention.
//!
//! Suspension: the body follows the road's roll (left − right wheel path over the track),
//! pitch (grade and front − rear heights over the wheelbase) and heave (mean height) through a
//! first-order lag of [`SUSPENSION_TAU_S`]: a well-damped quarter-car reduced to its time constant.
//! The vehicle keeps to its lane centre; its yaw follows the road's curvature.

use super::scene::route::Route;
use super::scene::slicing::{lane_centre, Ground};
use super::scene::surface::WheelPaths;
use super::scene::Scene;

/// Time step of the trajectory table, s (500 Hz: above every sensor rate but the LMS400's,
/// which interpolates linearly).
pub const STEP_S: f64 = 0.002;
/// Suspension lag, s (body modes of a van at 1–1.5 Hz, critically damped: τ ≈ 1/(2π·1.2 Hz)).
pub const SUSPENSION_TAU_S: f64 = 0.13;
/// Standard gravity, m/s² (CGPM 1901).
pub const GRAVITY_MPS2: f64 = 9.806_65;

/// Vehicle state at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    /// Since the start of the survey, s.
    pub t_s: f64,
    /// Chainage of the vehicle (along the left border), m.
    pub s_m: f64,
    /// Offset of the vehicle centre from the left border, m.
    pub u_m: f64,
    /// Reference point (road surface under the frame centre, lifted by heave), ENU, m.
    pub position_enu_m: [f64; 3],
    pub velocity_enu_mps: [f64; 3],
    pub acceleration_enu_mps2: [f64; 3],
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    /// Angular rate in the vehicle frame, rad/s.
    pub rate_vehicle_rad_s: [f64; 3],
    /// Body height above the road under it relative to rest, m.
    pub heave_m: f64,
    /// Distance the reference point has travelled, m.
    pub distance_m: f64,
}

impl VehicleState {
    /// `world_from_vehicle` rotation (row-major).
    pub fn world_from_vehicle(&self) -> [[f64; 3]; 3] {
        rotation(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// Specific force the accelerometers feel, vehicle frame, m/s².
    pub fn specific_force_vehicle_mps2(&self) -> [f64; 3] {
        let r = self.world_from_vehicle();
        let a = self.acceleration_enu_mps2;
        let f = [a[0], a[1], a[2] + GRAVITY_MPS2];
        // vehicle_from_world = transpose.
        [0, 1, 2].map(|i| r[0][i] * f[0] + r[1][i] * f[1] + r[2][i] * f[2])
    }

    pub fn speed_mps(&self) -> f64 {
        let v = self.velocity_enu_mps;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn rotation(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Speed at chainage `s` from `[chainage, km/h]` points, m/s.
pub fn speed_at_mps(profile: &[[f64; 2]], s_m: f64) -> f64 {
    let kmh = crate::sim::scene::structures::polyline(profile, s_m).unwrap_or(30.0);
    kmh / 3.6
}

/// The true trajectory on a [`STEP_S`] grid from the start of the route to its end.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub states: Vec<VehicleState>,
}

impl Trajectory {
    pub fn build(scene: &Scene, route: &Route, ground: &Ground) -> Self {
        let v = &scene.vehicle;
        let end = route.length_m() - v.wheelbase_m / 2.0 - 0.01;
        let alpha = 1.0 - (-STEP_S / SUSPENSION_TAU_S).exp();
        let mut raw = Vec::new();
        let (mut s, mut t) = (v.wheelbase_m / 2.0, 0.0);
        let (mut roll, mut pitch, mut heave) = (None::<f64>, None::<f64>, None::<f64>);
        let z_paths = |s: f64| {
            (
                WheelPaths::height_mm(&ground.paths.left_mm, s) / 1000.0,
                WheelPaths::height_mm(&ground.paths.right_mm, s) / 1000.0,
            )
        };
        while s <= end {
            let pose = route.pose(s);
            let u = lane_centre(scene, v.lane, s);
            let (zl, zr) = z_paths(s);
            let (fl, fr) = z_paths(s + v.wheelbase_m / 2.0);
            let (rl, rr) = z_paths(s - v.wheelbase_m / 2.0);
            let roll_target = ((zl - zr) / v.track_m).atan();
            let pitch_target = -(pose.grade + ((fl + fr) - (rl + rr)) / 2.0 / v.wheelbase_m).atan();
            let heave_target = (zl + zr) / 2.0;
            let lag = |x: &mut Option<f64>, target: f64| {
                let y = x.map_or(target, |y| y + alpha * (target - y));
                *x = Some(y);
                y
            };
            let (r, p, h) = (
                lag(&mut roll, roll_target),
                lag(&mut pitch, pitch_target),
                lag(&mut heave, heave_target),
            );
            let (sy, cy) = pose.yaw_rad.sin_cos();
            let position = [pose.east_m + u * sy, pose.north_m - u * cy, pose.up_m + h];
            raw.push(VehicleState {
                t_s: t,
                s_m: s,
                u_m: u,
                position_enu_m: position,
                roll_rad: r,
                pitch_rad: p,
                yaw_rad: pose.yaw_rad,
                heave_m: h - heave_target,
                ..Default::default()
            });
            // Midpoint step of ds/dt = v(s).
            let half = s + speed_at_mps(&v.speed_kmh, s) * STEP_S / 2.0;
            s += speed_at_mps(&v.speed_kmh, half) * STEP_S;
            t += STEP_S;
        }
        differentiate(&mut raw);
        Self { states: raw }
    }

    pub fn duration_s(&self) -> f64 {
        self.states.last().map_or(0.0, |s| s.t_s)
    }

    /// State at `t_s` (linear between grid points; clamped to the ends).
    pub fn at(&self, t_s: f64) -> VehicleState {
        let x = (t_s / STEP_S).max(0.0);
        let i = x.floor() as usize;
        let f = x - i as f64;
        match (self.states.get(i), self.states.get(i + 1)) {
            (Some(a), Some(b)) => lerp(a, b, f),
            (Some(a), None) => *a,
            _ => self.states.last().copied().unwrap_or_default(),
        }
    }
}

fn lerp(a: &VehicleState, b: &VehicleState, f: f64) -> VehicleState {
    let l = |x: f64, y: f64| x + f * (y - x);
    let l3 = |x: [f64; 3], y: [f64; 3]| [l(x[0], y[0]), l(x[1], y[1]), l(x[2], y[2])];
    VehicleState {
        t_s: l(a.t_s, b.t_s),
        s_m: l(a.s_m, b.s_m),
        u_m: l(a.u_m, b.u_m),
        position_enu_m: l3(a.position_enu_m, b.position_enu_m),
        velocity_enu_mps: l3(a.velocity_enu_mps, b.velocity_enu_mps),
        acceleration_enu_mps2: l3(a.acceleration_enu_mps2, b.acceleration_enu_mps2),
        roll_rad: l(a.roll_rad, b.roll_rad),
        pitch_rad: l(a.pitch_rad, b.pitch_rad),
        yaw_rad: a.yaw_rad + f * wrap(b.yaw_rad - a.yaw_rad),
        rate_vehicle_rad_s: l3(a.rate_vehicle_rad_s, b.rate_vehicle_rad_s),
        heave_m: l(a.heave_m, b.heave_m),
        distance_m: l(a.distance_m, b.distance_m),
    }
}

/// Angle difference into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// Central differences for velocity, acceleration, Euler rates → body rates; path length.
fn differentiate(states: &mut [VehicleState]) {
    let n = states.len();
    if n < 3 {
        return;
    }
    let d = |a: &VehicleState, b: &VehicleState, dt: f64| {
        [0, 1, 2].map(|k| (b.position_enu_m[k] - a.position_enu_m[k]) / dt)
    };
    let vel: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            d(&states[a], &states[b], (b - a) as f64 * STEP_S)
        })
        .collect();
    let mut distance = 0.0;
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let dt = (b - a) as f64 * STEP_S;
        let acc = [0, 1, 2].map(|k| (vel[b][k] - vel[a][k]) / dt);
        let (sa, sb) = (&states[a], &states[b]);
        let droll = (sb.roll_rad - sa.roll_rad) / dt;
        let dpitch = (sb.pitch_rad - sa.pitch_rad) / dt;
        let dyaw = wrap(sb.yaw_rad - sa.yaw_rad) / dt;
        let st = &mut states[i];
        let (sr, cr) = st.roll_rad.sin_cos();
        let (sp, cp) = st.pitch_rad.sin_cos();
        st.velocity_enu_mps = vel[i];
        st.acceleration_enu_mps2 = acc;
        st.rate_vehicle_rad_s = [
            droll - dyaw * sp,
            dpitch * cr + dyaw * sr * cp,
            -dpitch * sr + dyaw * cr * cp,
        ];
        if i > 0 {
            let p = vel[i];
            distance += (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() * STEP_S;
        }
        st.distance_m = distance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthonormal_and_uphill_pitches_negative() {
        let r = rotation(0.1, -0.05, 1.0);
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                assert!((dot - f64::from(u8::from(i == j))).abs() < 1e-12);
            }
        }
        // Negative pitch tips the nose (x) up: world z of the x axis = −sin(pitch) > 0.
        assert!(rotation(0.0, -0.05, 0.0)[2][0] > 0.0);
    }

    #[test]
    fn at_rest_level_the_accelerometer_reads_plus_g_up() {
        let s = VehicleState::default();
        let f = s.specific_force_vehicle_mps2();
        assert!((f[2] - GRAVITY_MPS2).abs() < 1e-12 && f[0].abs() < 1e-12);
    }
}
