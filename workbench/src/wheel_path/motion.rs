//! Vertical motion of the sensor frame from the IMU: roll from a complementary filter of the
//! rate gyro and the orientation output, height by double integration of the vertical
//! acceleration.
//!
//! Method (an inertial profiler's): `a_up = (world_from_vehicle · f)_z − g` from the specific
//! force `f` and the attitude; its mean over the run is taken as the accelerometer bias
//! (a vehicle ends a run at a vertical speed close to the one it started with), then it is
//! integrated twice (trapezoid). The unknown initial vertical speed leaves a linear trend,
//! which IRI's slope input ignores; the remaining drift is the double integral of the
//! accelerometer noise. Limits: the IMU samples at 100–400 Hz, so any body acceleration above
//! its Nyquist frequency that it does not filter out before sampling aliases into the band and
//! is integrated as a random walk of the vertical speed.

use super::input::ImuSample;

/// Standard gravity, m/s² (CGPM 1901).
pub const GRAVITY_MPS2: f64 = 9.806_65;

/// Sensor-frame motion on the IMU's time grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodyMotion {
    pub t_ns: Vec<u64>,
    /// Roll (left side up positive), rad.
    pub roll_rad: Vec<f64>,
    /// Height of the vehicle reference point, m, up to a constant and a linear trend.
    pub height_m: Vec<f64>,
}

impl BodyMotion {
    /// Roll and height at `t_ns` (linear between samples); `None` outside the samples.
    pub fn at(&self, t_ns: u64) -> Option<(f64, f64)> {
        let i = self.t_ns.partition_point(|&t| t <= t_ns);
        let (a, b) = (i.checked_sub(1)?, i);
        let ta = *self.t_ns.get(a)?;
        let tb = match self.t_ns.get(b) {
            Some(&t) => t,
            None if t_ns == ta => ta,
            None => return None,
        };
        let f = if tb > ta {
            (t_ns - ta) as f64 / (tb - ta) as f64
        } else {
            0.0
        };
        if f > 1.0 {
            return None;
        }
        let l = |v: &[f64]| -> Option<f64> {
            let (x, y) = (*v.get(a)?, *v.get(b).or(v.get(a))?);
            Some(x + f * (y - x))
        };
        Some((l(&self.roll_rad)?, l(&self.height_m)?))
    }
}

/// Roll from the gyro's roll rate (Euler kinematics) pulled towards the IMU's own roll with
/// time constant `roll_tau_s`; height from the vertical acceleration (see the module doc).
pub fn body_motion(imu: &[ImuSample], roll_tau_s: f64) -> BodyMotion {
    let n = imu.len();
    let mut out = BodyMotion {
        t_ns: imu.iter().map(|s| s.t_ns).collect(),
        roll_rad: Vec::with_capacity(n),
        height_m: Vec::with_capacity(n),
    };
    let Some(first) = imu.first() else {
        return out;
    };
    // Roll: complementary filter.
    let mut roll = first.euler_rad[0];
    let mut prev_t = first.t_ns;
    for s in imu {
        let dt = s.t_ns.saturating_sub(prev_t) as f64 * 1e-9;
        prev_t = s.t_ns;
        let pitch = s.euler_rad[1];
        let [wx, wy, wz] = s.rate_rad_s;
        let roll_rate = wx + (wy * roll.sin() + wz * roll.cos()) * pitch.tan();
        roll += roll_rate * dt;
        let k = if roll_tau_s > 0.0 {
            (dt / roll_tau_s).min(1.0)
        } else {
            1.0
        };
        roll += k * (s.euler_rad[0] - roll);
        out.roll_rad.push(roll);
    }
    // Vertical acceleration in the world frame: third row of Rz·Ry·Rx times f.
    let a_up: Vec<f64> = imu
        .iter()
        .zip(&out.roll_rad)
        .map(|(s, &roll)| {
            let pitch = s.euler_rad[1];
            let [fx, fy, fz] = s.specific_force_mps2;
            -pitch.sin() * fx + pitch.cos() * roll.sin() * fy + pitch.cos() * roll.cos() * fz
                - GRAVITY_MPS2
        })
        .collect();
    let bias = a_up.iter().sum::<f64>() / n as f64;
    let (mut v, mut z) = (0.0, 0.0);
    out.height_m.push(0.0);
    for i in 1..n {
        let dt = out.t_ns[i].saturating_sub(out.t_ns[i - 1]) as f64 * 1e-9;
        let (a0, a1) = (a_up[i - 1] - bias, a_up[i] - bias);
        let v1 = v + 0.5 * (a0 + a1) * dt;
        z += 0.5 * (v + v1) * dt;
        v = v1;
        out.height_m.push(z);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, roll: f64, roll_rate: f64, a_up: f64) -> ImuSample {
        // Level in pitch; roll about x turns gravity into y and z.
        let g = GRAVITY_MPS2 + a_up;
        ImuSample {
            t_ns: (t_s * 1e9) as u64,
            euler_rad: [roll, 0.0, 0.0],
            specific_force_mps2: [0.0, g * roll.sin(), g * roll.cos()],
            rate_rad_s: [roll_rate, 0.0, 0.0],
        }
    }

    #[test]
    fn a_sine_heave_integrates_back_to_its_height() {
        // z = A sin(ωt): a = −Aω² sin(ωt); mean 0 over whole periods, start speed Aω.
        let (a, w, dt) = (0.01, std::f64::consts::TAU * 1.0, 0.0025);
        let imu: Vec<_> = (0..=4000)
            .map(|i| {
                let t = i as f64 * dt;
                sample(t, 0.0, 0.0, -a * w * w * (w * t).sin())
            })
            .collect();
        let m = body_motion(&imu, 0.5);
        // Remove the linear trend left by the unknown initial speed (A·ω·t).
        let worst = m
            .height_m
            .iter()
            .enumerate()
            .map(|(i, z)| {
                let t = i as f64 * dt;
                (z + a * w * t - a * (w * t).sin()).abs()
            })
            .fold(0.0, f64::max);
        // Integrated from rest, the height is A·sin(ωt) − A·ω·t; trapezoid error ∝ dt².
        assert!(worst < 2e-5, "worst {worst}");
    }

    #[test]
    fn roll_follows_the_gyro_and_settles_on_the_orientation() {
        let dt = 0.01;
        // Roll ramps 0 → 0.02 rad over 1 s then holds; the Euler output is offset by 1 mrad.
        let roll = |t: f64| 0.02 * t.min(1.0);
        let rate = |t: f64| if t < 1.0 { 0.02 } else { 0.0 };
        let imu: Vec<_> = (0..500)
            .map(|i| {
                let t = i as f64 * dt;
                let mut s = sample(t, roll(t), rate(t), 0.0);
                s.euler_rad[0] += 0.001;
                s
            })
            .collect();
        let m = body_motion(&imu, 0.5);
        let last = *m.roll_rad.last().unwrap();
        assert!((last - 0.021).abs() < 1e-5, "{last}");
        assert!(m.at(imu[100].t_ns).is_some() && m.at(u64::MAX).is_none());
    }
}
