//! The forward pass: mechanisation at every IMU sample, the filter's covariance and updates
//! at filter epochs (every [`super::NavConfig::filter_interval_s`] and at every GNSS fix), and
//! everything the smoother needs kept per epoch.

use nalgebra::Vector3;

use super::align::Alignment;
use super::constraints;
use super::eskf::{
    self, Filter, GnssErrorModel, Mat, Update, VecN, ATT, BA, BG, GNSS, POS, SCALE, VEL,
};
use super::gnss::{self, GnssFix};
use super::mechanisation::{self, NavState};
use super::vo_aid::{self, VoTurn};
use super::{ImuFrd, NavConfig, OdometerSpeed, Quiet, STOPPED_HORIZONTAL_FORCE_MPS2};

/// Consecutive GNSS fixes refused before one is forced in.
pub const MAX_REFUSED_IN_ROW: usize = 10;

/// One filter epoch, as the smoother needs it.
#[derive(Debug, Clone)]
pub struct Epoch {
    /// IMU sample index of the epoch.
    pub index: usize,
    /// Covariance before and after the epoch's updates.
    pub p_prior: Mat,
    pub p_post: Mat,
    /// Sum of the corrections the updates took out at this epoch.
    pub correction: VecN,
    /// Transition from the previous epoch's posterior to this epoch's prior.
    pub phi: Mat,
}

/// The mechanised solution at one IMU sample (after the updates if it is an epoch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub nav: NavState,
}

/// What the forward pass produced.
#[derive(Debug, Clone, Default)]
pub struct ForwardRun {
    pub samples: Vec<Sample>,
    pub epochs: Vec<Epoch>,
    /// Number of updates applied and refused by their gates, per kind.
    pub counts: UpdateCounts,
    /// Final sensor error estimates.
    pub gyro_bias: Vector3<f64>,
    pub accel_bias: Vector3<f64>,
    pub odo_scale: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct UpdateCounts {
    pub gnss_position: u64,
    pub gnss_velocity: u64,
    pub gnss_refused: u64,
    pub odometer: u64,
    pub nhc: u64,
    pub zupt: u64,
    /// Visual-odometry turns fused, and refused by their gate.
    pub vo_turn: u64,
    pub vo_refused: u64,
}

/// The alignment's covariance. The position comes from the first fix, so its error is that
/// fix's: the correlated part shared with the GNSS error states (estimate minus truth: the
/// position's error is `+b`, the zero bias estimate's `−b`), plus the white part.
fn initial_covariance(
    a: &Alignment,
    white: &Vector3<f64>,
    correlated: &Vector3<f64>,
    cfg: &NavConfig,
) -> Mat {
    let mut p = Mat::zeros();
    for i in 0..3 {
        let b2 = correlated[i].powi(2);
        p[(POS + i, POS + i)] = white[i].powi(2) + b2;
        p[(GNSS + i, GNSS + i)] = b2;
        p[(POS + i, GNSS + i)] = -b2;
        p[(GNSS + i, POS + i)] = -b2;
        p[(VEL + i, VEL + i)] = a.sigma_vel_mps.powi(2);
        p[(ATT + i, ATT + i)] = a.sigma_att_rad[i].powi(2);
        let bg = if a.started_at_rest {
            cfg.gyro_bias_sigma_rad_s.min(2e-3)
        } else {
            cfg.gyro_bias_sigma_rad_s
        };
        p[(BG + i, BG + i)] = bg.powi(2);
        p[(BA + i, BA + i)] = cfg.accel_bias_sigma_mps2.powi(2);
    }
    p[(SCALE, SCALE)] = cfg.odo_scale_sigma.powi(2);
    p
}

/// Odometer speed at `t_s` by linear interpolation; `None` off the data or across a gap.
fn odometer_at(odo: &[OdometerSpeed], t_s: f64) -> Option<f64> {
    let i = odo.partition_point(|o| o.t_s < t_s);
    let (a, b) = (odo.get(i.checked_sub(1)?)?, odo.get(i)?);
    if b.t_s - a.t_s > 0.5 || b.t_s <= a.t_s {
        return None;
    }
    let f = (t_s - a.t_s) / (b.t_s - a.t_s);
    Some(a.speed_mps + f * (b.speed_mps - a.speed_mps))
}

/// Runs the filter from the alignment over all IMU samples.
pub fn run(
    imu: &[ImuFrd],
    gnss: &[GnssFix],
    odo: &[OdometerSpeed],
    turns: &[VoTurn],
    still: &[Quiet],
    align: &Alignment,
    cfg: &NavConfig,
) -> ForwardRun {
    let (white0, sigma0) = gnss
        .first()
        .map_or((Vector3::zeros(), Vector3::new(1.0, 1.0, 2.0)), |g| {
            gnss::split_sigma(g, cfg.gnss_sigma_scale)
        });
    let mut f = Filter {
        nav: align.nav,
        gyro_bias: align.gyro_bias,
        accel_bias: Vector3::zeros(),
        odo_scale: 0.0,
        gnss_bias: Vector3::zeros(),
        gnss_model: GnssErrorModel {
            tau_s: cfg.gnss_correlation_s,
            sigma_m: sigma0,
        },
        p: initial_covariance(align, &white0, &sigma0, cfg),
    };
    let lever = cfg.antenna_lever_frd_m;
    let mut out = ForwardRun::default();
    let start = align.start_index;
    let mut next_fix = gnss.partition_point(|g| g.t_s < imu[start].t_s - 1e-9);
    let mut phi = Mat::identity();
    let mut accel_sum = Vector3::zeros();
    let mut span = 0.0;
    let mut last_epoch_t = f64::NEG_INFINITY;
    let mut last_zaru_t = f64::NEG_INFINITY;
    let mut next_turn = 0;
    let mut refused_in_row = 0usize;
    let mut still_gyro = Vector3::zeros();
    let mut still_n = 0.0;
    for i in start..imu.len() {
        let s = &imu[i];
        if i > start {
            let prev = &imu[i - 1];
            let dt = s.t_s - prev.t_s;
            if dt > 0.0 {
                let gyro = prev.gyro - f.gyro_bias;
                let accel = prev.accel - f.accel_bias;
                f.nav = mechanisation::propagate(&f.nav, &gyro, &accel, dt);
                accel_sum += accel * dt;
                span += dt;
            }
        }
        let quiet = still.get(i).is_some_and(|q| q.quiet);
        if quiet {
            still_gyro += s.gyro;
            still_n += 1.0;
        } else {
            still_gyro = Vector3::zeros();
            still_n = 0.0;
        }
        let fix_due = gnss.get(next_fix).is_some_and(|g| g.t_s <= s.t_s);
        let turn_due = turns.get(next_turn).is_some_and(|v| v.t1_s <= s.t_s);
        let first = i == start;
        if !(first || fix_due || turn_due || s.t_s - last_epoch_t >= cfg.filter_interval_s) {
            out.samples.push(Sample {
                t_s: s.t_s,
                nav: f.nav,
            });
            continue;
        }
        // Covariance to this epoch: F at the epoch's state with the interval's mean specific
        // force, Φ to second order (the interval is ≤ 0.1 s, the error dynamics' fastest
        // time constant is Schuler's 84 min).
        if !first && span > 0.0 {
            let fm = eskf::dynamics(&f.nav, &(accel_sum / span), cfg.gnss_correlation_s) * span;
            phi = Mat::identity() + fm + 0.5 * fm * fm;
            let q = eskf::process_noise(&cfg.noise, &f.gnss_model, span);
            f.p = phi * f.p * phi.transpose() + q;
            f.decay_gnss_bias(span);
        }
        accel_sum = Vector3::zeros();
        span = 0.0;
        // The receiver's σ for this epoch's fix scales the GNSS error states (part of the
        // transition, for the smoother).
        if let Some(g) = gnss[next_fix..]
            .iter()
            .take_while(|g| g.t_s <= s.t_s)
            .last()
        {
            let (_, correlated) = gnss::split_sigma(g, cfg.gnss_sigma_scale);
            phi = f.rescale_gnss(&correlated) * phi;
        }
        let p_prior = f.p;
        let mut correction = VecN::zeros();
        let rate = s.gyro - f.gyro_bias;
        while let Some(g) = gnss.get(next_fix).filter(|g| g.t_s <= s.t_s) {
            next_fix += 1;
            let lag = s.t_s - g.t_s;
            if lag > cfg.filter_interval_s * 2.0 {
                continue;
            }
            // A filter that refused every fix for a while has lost itself, not the receiver:
            // the next fix is taken whatever its innovation.
            let gate = if refused_in_row >= MAX_REFUSED_IN_ROW {
                f64::INFINITY
            } else {
                gnss::GATE_3DOF
            };
            let u = gnss::position_update(&mut f, g, &lever, lag, cfg.gnss_sigma_scale, gate);
            refused_in_row = if matches!(u, Update::Applied(_)) {
                0
            } else {
                refused_in_row + 1
            };
            tally(
                u,
                &mut correction,
                &mut out.counts.gnss_position,
                Some(&mut out.counts.gnss_refused),
            );
            if let Some(u) = gnss::velocity_update(&mut f, g, &lever, &rate) {
                tally(
                    u,
                    &mut correction,
                    &mut out.counts.gnss_velocity,
                    Some(&mut out.counts.gnss_refused),
                );
            }
        }
        let odo_speed = if odo.is_empty() {
            None
        } else {
            odometer_at(odo, s.t_s)
        };
        let speed_est = f.nav.vel_ned.norm();
        let level = still.get(i).is_some_and(|q| {
            let f_n = f.nav.att * (q.mean_accel - f.accel_bias);
            f_n.x.hypot(f_n.y) < STOPPED_HORIZONTAL_FORCE_MPS2
        });
        let stopped = match odo_speed {
            Some(v) => v.abs() < 0.01 && speed_est < 1.0,
            None => quiet && level && speed_est < cfg.zupt_max_speed_mps,
        };
        if stopped {
            tally(
                constraints::zupt_update(&mut f),
                &mut correction,
                &mut out.counts.zupt,
                None,
            );
            if still_n >= 20.0 && s.t_s - last_zaru_t >= 0.5 {
                last_zaru_t = s.t_s;
                let m = still_gyro / still_n;
                let _ = constraints::zaru_update(&mut f, &m).is_applied_into(&mut correction);
            }
        } else {
            if let Some(v) = odo_speed {
                let sigma = cfg.odometer_sigma_mps + cfg.odometer_sigma_rel * v.abs();
                tally(
                    constraints::odometer_update(&mut f, v, sigma),
                    &mut correction,
                    &mut out.counts.odometer,
                    None,
                );
            }
            if speed_est > 0.5 || odo_speed.is_some_and(|v| v.abs() > 0.1) {
                let along = f.nav.att * (s.accel - f.accel_bias)
                    + Vector3::new(
                        0.0,
                        0.0,
                        super::earth::normal_gravity_mps2(f.nav.pos.lat_rad, f.nav.pos.h_m),
                    );
                let a_x = (f.nav.att.inverse() * along).x;
                tally(
                    constraints::nhc_update(&mut f, &rate, a_x),
                    &mut correction,
                    &mut out.counts.nhc,
                    None,
                );
            }
        }
        while let Some(v) = turns.get(next_turn).filter(|v| v.t1_s <= s.t_s) {
            next_turn += 1;
            if let Some(m) = vo_aid::mean_raw_rate(imu, v.t0_s, v.t1_s) {
                tally(
                    vo_aid::turn_update(&mut f, &m, v),
                    &mut correction,
                    &mut out.counts.vo_turn,
                    Some(&mut out.counts.vo_refused),
                );
            }
        }
        last_epoch_t = s.t_s;
        out.epochs.push(Epoch {
            index: out.samples.len(),
            p_prior,
            p_post: f.p,
            correction,
            phi,
        });
        phi = Mat::identity();
        out.samples.push(Sample {
            t_s: s.t_s,
            nav: f.nav,
        });
    }
    out.gyro_bias = f.gyro_bias;
    out.accel_bias = f.accel_bias;
    out.odo_scale = f.odo_scale;
    out
}

/// Adds an applied update's correction to `sum` and counts it (or its refusal).
fn tally(u: Update, sum: &mut VecN, n: &mut u64, refused: Option<&mut u64>) {
    match u {
        Update::Applied(dx) => {
            *sum += dx;
            *n += 1;
        }
        _ => {
            if let Some(r) = refused {
                *r += 1;
            }
        }
    }
}

impl Update {
    /// Adds an applied correction to `sum`; whether it was applied.
    pub fn is_applied_into(self, sum: &mut VecN) -> bool {
        if let Update::Applied(dx) = self {
            *sum += dx;
            true
        } else {
            false
        }
    }
}
