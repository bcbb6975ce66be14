//! Initial attitude, velocity and gyro bias: alignment in motion from the GNSS course.
//!
//! Roll and pitch come from the accelerometers, with the kinematic part (the change of the
//! GNSS speed along the body x axis, the centripetal `v·ω_z` along y) taken out; heading from
//! the GNSS course over ground at speed (a road vehicle moves along its x axis). A MEMS gyro
//! cannot find north at rest, so a vehicle that starts stopped is aligned later, at its first
//! fix at speed, and — the office has the whole run — that heading is carried back to the
//! first fix through the gyros: the body's rotation from the start to that fix is integrated
//! with the heading left free, and the one yaw that makes it end on the course is the start's.
//! At rest the gyros' mean is their bias (the Earth's 15 °/h is below a MEMS bias).

use nalgebra::{UnitQuaternion, Vector3};
use thiserror::Error;

use super::earth::{self, wrap_pi};
use super::gnss::GnssFix;
use super::mechanisation::NavState;
use super::ImuFrd;

/// Speed above which the course gives the heading, m/s: at 0.1 m/s velocity noise, 2 m/s
/// gives ≈ 3° per epoch, averaged over the epochs of [`COURSE_WINDOW_S`].
pub const MOVING_MPS: f64 = 2.0;
/// Speed preferred for the late alignment of a vehicle that started stopped, m/s.
pub const LATE_ALIGN_MPS: f64 = 5.0;
/// GNSS epochs averaged for the course and the speed change, s.
pub const COURSE_WINDOW_S: f64 = 1.0;
/// Longest stop averaged for roll, pitch and gyro bias, s.
pub const MAX_STILL_S: f64 = 20.0;
/// Below this speed the vehicle counts as stopped at the first fix, m/s.
pub const STOPPED_MPS: f64 = 0.3;

#[derive(Debug, Error, PartialEq)]
pub enum AlignError {
    #[error("no GNSS fix to start from (none in the input, or all inside --outage windows)")]
    NoFix,
    #[error("no IMU samples after the first GNSS fix at {t_s:.3} s")]
    NoImu { t_s: f64 },
    #[error("the vehicle never moves at {MOVING_MPS} m/s or more with GNSS: no course to align the heading to")]
    NeverMoves,
}

/// Where the filter starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Index of the first IMU sample the filter mechanises.
    pub start_index: usize,
    pub nav: NavState,
    pub gyro_bias: Vector3<f64>,
    /// 1σ roll, pitch, heading, rad.
    pub sigma_att_rad: Vector3<f64>,
    /// 1σ of each velocity axis, m/s.
    pub sigma_vel_mps: f64,
    /// Whether the start was at rest (gyro bias from the stop).
    pub started_at_rest: bool,
}

/// Baseline of a velocity from positions: the fixes about this far before and after, s.
pub const VELOCITY_BASELINE_S: f64 = 1.0;

/// Horizontal velocity (north, east) at fix `i` with its 1σ per axis: the receiver's, else
/// from the positions about [`VELOCITY_BASELINE_S`] before and after it.
pub fn velocity_at(gnss: &[GnssFix], i: usize) -> Option<([f64; 2], f64)> {
    let f = gnss.get(i)?;
    if let Some(v) = f.vel_ne {
        return Some(v);
    }
    let before = gnss[..i]
        .iter()
        .rev()
        .find(|g| f.t_s - g.t_s >= VELOCITY_BASELINE_S);
    let after = gnss
        .get(i + 1..)?
        .iter()
        .find(|g| g.t_s - f.t_s >= VELOCITY_BASELINE_S);
    let (a, b) = match (before, after) {
        (Some(a), Some(b)) => (a, b),
        (None, Some(b)) => (f, b),
        (Some(a), None) => (a, f),
        (None, None) => return None,
    };
    let dt = b.t_s - a.t_s;
    if !(dt > 0.0 && dt <= 4.0 * VELOCITY_BASELINE_S) {
        return None;
    }
    let d = earth::ned_between_m(&a.pos, &b.pos);
    let sigma = (a.sigma_m.x.hypot(a.sigma_m.y) / 2f64.sqrt())
        .hypot(b.sigma_m.x.hypot(b.sigma_m.y) / 2f64.sqrt())
        / dt;
    Some(([d.x / dt, d.y / dt], sigma))
}

/// The fix's horizontal speed if it is clearly above `min_mps` (four σ above zero too).
fn speed_above(gnss: &[GnssFix], i: usize, min_mps: f64) -> bool {
    velocity_at(gnss, i).is_some_and(|(v, s)| {
        let sp = v[0].hypot(v[1]);
        sp >= min_mps && sp >= 4.0 * s
    })
}

/// Mean course (rad) and speed over the fixes of `COURSE_WINDOW_S` from fix `i`.
fn course_from(gnss: &[GnssFix], i: usize) -> Option<(f64, f64)> {
    let t0 = gnss.get(i)?.t_s;
    let mut s = [0.0; 2];
    let mut n = 0.0;
    for (j, f) in gnss.iter().enumerate().skip(i) {
        if f.t_s > t0 + COURSE_WINDOW_S {
            break;
        }
        if let Some((v, _)) = velocity_at(gnss, j) {
            s[0] += v[0];
            s[1] += v[1];
            n += 1.0;
        }
    }
    (n > 0.0).then(|| (s[1].atan2(s[0]), s[0].hypot(s[1]) / n))
}

fn mean<'a>(it: impl Iterator<Item = &'a Vector3<f64>>) -> Option<Vector3<f64>> {
    let (s, n) = it.fold((Vector3::zeros(), 0.0), |(s, n), v| (s + v, n + 1.0));
    (n > 0.0).then(|| s / n)
}

/// Mean specific force over `window`, each sample turned into the body frame of the first
/// through the gyros (the first-order rotation of each interval, as the mechanisation takes
/// it). A moving body rocks on its suspension: over a one-second window its roll swings by
/// tenths of a degree (0.2° RMS on the emulated roads), so the plain mean levels the window's
/// mean attitude, not the first sample's where the filter starts — and on a straight road
/// nothing later tells that tilt error from an accelerometer bias. The frame's own rotation
/// (Earth and transport rate, < 10⁻⁴ rad over the window) is left in.
fn mean_in_first_body(window: &[&ImuFrd]) -> Option<Vector3<f64>> {
    let first = window.first()?;
    let mut q = UnitQuaternion::identity();
    let mut sum = first.accel;
    for w in window.windows(2) {
        q *= UnitQuaternion::from_scaled_axis(w[0].gyro * (w[1].t_s - w[0].t_s));
        sum += q * w[1].accel;
    }
    Some(sum / window.len() as f64)
}

/// Roll and pitch from a mean specific force in the body frame (FRD) at rest:
/// `f_b = Cᵀ(0, 0, −g)`.
pub fn level_from_specific_force(f: &Vector3<f64>) -> (f64, f64) {
    let pitch = f.x.atan2(f.y.hypot(f.z));
    let roll = (-f.y).atan2(-f.z);
    (roll, pitch)
}

/// Aligns on the first fix of `gnss` (sorted by time); `still` marks IMU samples at rest.
pub fn align(imu: &[ImuFrd], gnss: &[GnssFix], still: &[bool]) -> Result<Alignment, AlignError> {
    let first = gnss.first().ok_or(AlignError::NoFix)?;
    let t0 = first.t_s;
    let start = imu.partition_point(|s| s.t_s < t0);
    if start >= imu.len() {
        return Err(AlignError::NoImu { t_s: t0 });
    }
    let pos = first.pos;
    if speed_above(gnss, 0, MOVING_MPS) {
        return Ok(align_moving(imu, gnss, start));
    }
    // At rest: level and gyro bias from the stop, heading from the first fix at speed.
    let rest: Vec<&ImuFrd> = imu[start..]
        .iter()
        .zip(&still[start..])
        .take_while(|(s, &st)| st && s.t_s < t0 + MAX_STILL_S)
        .map(|(s, _)| s)
        .collect();
    let window: Vec<&ImuFrd> = if rest.len() >= 10 {
        rest
    } else {
        imu[start..]
            .iter()
            .take_while(|s| s.t_s < t0 + 1.0)
            .collect()
    };
    let f = mean(window.iter().map(|s| &s.accel)).unwrap_or(Vector3::new(0.0, 0.0, -9.8));
    let gyro_bias = if window.len() >= 10 && still.get(start) == Some(&true) {
        mean(window.iter().map(|s| &s.gyro)).unwrap_or_default()
    } else {
        Vector3::zeros()
    };
    let (roll, pitch) = level_from_specific_force(&f);
    let late = (0..gnss.len())
        .find(|&i| speed_above(gnss, i, LATE_ALIGN_MPS))
        .or_else(|| (0..gnss.len()).find(|&i| speed_above(gnss, i, MOVING_MPS)))
        .ok_or(AlignError::NeverMoves)?;
    let (course, speed) = course_from(gnss, late).ok_or(AlignError::NeverMoves)?;
    // The body's rotation from the start to the late fix, heading free (Earth rate left out:
    // 15 °/h over a stop is below the gyro bias it is compared with).
    let t_late = gnss[late].t_s;
    let mut q = UnitQuaternion::from_euler_angles(roll, pitch, 0.0);
    for w in imu[start..].windows(2) {
        if w[1].t_s > t_late {
            break;
        }
        q *= UnitQuaternion::from_scaled_axis((w[0].gyro - gyro_bias) * (w[1].t_s - w[0].t_s));
    }
    let (_, _, yaw_late) = q.euler_angles();
    let yaw0 = wrap_pi(course - yaw_late);
    let span = t_late - t0;
    Ok(Alignment {
        start_index: start,
        nav: NavState {
            pos,
            vel_ned: Vector3::zeros(),
            att: UnitQuaternion::from_euler_angles(roll, pitch, yaw0),
        },
        gyro_bias,
        // Course noise at speed plus a 0.02 °/s residual bias over the span, 1σ.
        sigma_att_rad: Vector3::new(
            1.0_f64.to_radians(),
            1.0_f64.to_radians(),
            (0.1 / speed).hypot((0.02_f64 * span).to_radians()) + 0.5_f64.to_radians(),
        ),
        sigma_vel_mps: 0.1,
        started_at_rest: true,
    })
}

fn align_moving(imu: &[ImuFrd], gnss: &[GnssFix], start: usize) -> Alignment {
    let first = &gnss[0];
    let t0 = first.t_s;
    let (course, speed) = course_from(gnss, 0).unwrap_or((0.0, 0.0));
    // Speed change over the course window: the forward acceleration to take out.
    let t1 = t0 + COURSE_WINDOW_S;
    let last = gnss.iter().rposition(|f| f.t_s <= t1).unwrap_or(0);
    let dv = match (velocity_at(gnss, 0), velocity_at(gnss, last)) {
        (Some((a, _)), Some((b, _))) if gnss[last].t_s > t0 => {
            (b[0].hypot(b[1]) - a[0].hypot(a[1])) / (gnss[last].t_s - t0)
        }
        _ => 0.0,
    };
    let window: Vec<&ImuFrd> = imu[start..].iter().take_while(|s| s.t_s <= t1).collect();
    let f = mean_in_first_body(&window).unwrap_or(Vector3::new(0.0, 0.0, -9.8));
    let w = mean(window.iter().map(|s| &s.gyro)).unwrap_or_default();
    // FRD: forward acceleration on x; a right turn (ω_z > 0) pushes the car's centre to the
    // right: centripetal +v·ω_z on y.
    let kinematic = Vector3::new(dv, speed * w.z, 0.0);
    let (roll, pitch) = level_from_specific_force(&(f - kinematic));
    let v = velocity_at(gnss, 0).map_or([0.0, 0.0], |(v, _)| v);
    Alignment {
        start_index: start,
        nav: NavState {
            pos: first.pos,
            vel_ned: Vector3::new(v[0], v[1], 0.0),
            att: UnitQuaternion::from_euler_angles(roll, pitch, course),
        },
        gyro_bias: Vector3::zeros(),
        sigma_att_rad: Vector3::new(
            1.0_f64.to_radians(),
            1.0_f64.to_radians(),
            (0.2 / speed.max(MOVING_MPS)).max(0.5_f64.to_radians()),
        ),
        sigma_vel_mps: 0.3,
        started_at_rest: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rocking_body_is_levelled_at_its_first_sample() {
        // The body rolls 1° · sin(2π · 1.2 Hz · t) at rest over one second, 100 Hz: the
        // plain mean of the specific force levels the window's mean roll, the rotated mean
        // the first sample's (zero).
        let g = Vector3::new(0.0, 0.0, -9.8);
        let amp = 1.0_f64.to_radians();
        let om = 2.0 * std::f64::consts::PI * 1.2;
        let window: Vec<ImuFrd> = (0..=100)
            .map(|i| {
                let t = f64::from(i) * 0.01;
                // The rate at the middle of the interval that starts here (the mechanisation's
                // first-order step takes each interval's rate as constant).
                let tm = t + 0.005;
                let att = UnitQuaternion::from_euler_angles(amp * (om * t).sin(), 0.0, 0.0);
                ImuFrd {
                    t_s: t,
                    gyro: Vector3::new(amp * om * (om * tm).cos(), 0.0, 0.0),
                    accel: att.inverse() * g,
                }
            })
            .collect();
        let refs: Vec<&ImuFrd> = window.iter().collect();
        let (plain, _) = level_from_specific_force(&mean(refs.iter().map(|s| &s.accel)).unwrap());
        let (rotated, _) = level_from_specific_force(&mean_in_first_body(&refs).unwrap());
        assert!(
            plain.abs() > 0.05_f64.to_radians(),
            "{}",
            plain.to_degrees()
        );
        assert!(
            rotated.abs() < 0.005_f64.to_radians(),
            "{}",
            rotated.to_degrees()
        );
    }

    #[test]
    fn level_of_a_tilted_body_at_rest() {
        let att = UnitQuaternion::from_euler_angles(0.05, -0.03, 2.0);
        let f = att.inverse() * Vector3::new(0.0, 0.0, -9.8);
        let (r, p) = level_from_specific_force(&f);
        assert!((r - 0.05).abs() < 1e-12 && (p + 0.03).abs() < 1e-12);
    }
}
