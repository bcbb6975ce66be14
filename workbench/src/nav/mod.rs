//! Navigation: position, velocity and attitude from GNSS, IMU and odometer.
//!
//! A loosely coupled error-state Kalman filter ([`eskf`]) about a strapdown mechanisation in
//! the local-level NED frame ([`mechanisation`], [`earth`]), aided by GNSS position and
//! velocity ([`gnss`]), odometer speed, the non-holonomic constraint and zero-velocity
//! updates ([`constraints`]), started by an alignment in motion ([`align`]), run forward
//! ([`forward`]) and then smoothed backwards over the whole run ([`smoother`]). Inputs come
//! from a run ([`run_source`]) or from other systems' CSV logs ([`logs`]); [`output`] writes
//! the trajectory. Frames: the vehicle frame of the inputs is x forward, y left, z up; inside,
//! body FRD and navigation NED (reference gnss-imu-odometer §6).

pub mod align;
pub mod constraints;
pub mod earth;
pub mod eskf;
pub mod forward;
pub mod gnss;
pub mod logs;
pub mod mechanisation;
pub mod output;
pub mod run_source;
pub mod smoother;
pub mod vo_aid;

use nalgebra::Vector3;

use self::earth::Geodetic;
use self::eskf::{ProcessNoise, ATT, POS};
pub use self::gnss::GnssFix;

/// One IMU sample in the vehicle frame (x forward, y left, z up), as inputs give it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    pub t_s: f64,
    pub gyro_rad_s: [f64; 3],
    pub accel_mps2: [f64; 3],
}

/// One IMU sample in the body frame (FRD) the filter works in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuFrd {
    pub t_s: f64,
    pub gyro: Vector3<f64>,
    pub accel: Vector3<f64>,
}

impl From<&ImuSample> for ImuFrd {
    fn from(s: &ImuSample) -> Self {
        let [gx, gy, gz] = s.gyro_rad_s;
        let [ax, ay, az] = s.accel_mps2;
        Self {
            t_s: s.t_s,
            gyro: Vector3::new(gx, -gy, -gz),
            accel: Vector3::new(ax, -ay, -az),
        }
    }
}

/// Odometer speed along the vehicle's x axis, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometerSpeed {
    pub t_s: f64,
    pub speed_mps: f64,
}

/// Everything the filter reads, on one time scale.
#[derive(Debug, Clone, Default)]
pub struct NavInput {
    pub imu: Vec<ImuSample>,
    pub gnss: Vec<GnssFix>,
    pub odometer: Vec<OdometerSpeed>,
    /// GNSS antenna relative to the IMU, vehicle frame (x forward, y left, z up), m.
    pub antenna_lever_m: [f64; 3],
    /// Visual odometry's turns between camera exposures (`nav RUN --vo`), time order of
    /// their end.
    pub vo_turns: Vec<vo_aid::VoTurn>,
}

/// Filter settings. The defaults suit a MEMS IMU in a car (Xsens MTi class or a consumer
/// part: data-sheet gyro noise 0.004–0.01 °/s/√Hz, accelerometer 60–70 µg/√Hz, turn-on gyro
/// bias ≲ 0.2 °/s); the noise densities are raised to 0.05 °/s/√Hz and 0.02 m/s²/√Hz to
/// cover the vehicle's vibration and the unmodelled scale and misalignment errors (tuned on
/// the rtklibexplorer drive, docs/navigation.md).
#[derive(Debug, Clone, PartialEq)]
pub struct NavConfig {
    pub noise: ProcessNoise,
    pub gyro_bias_sigma_rad_s: f64,
    pub accel_bias_sigma_mps2: f64,
    pub odo_scale_sigma: f64,
    /// Odometer speed σ: constant part, m/s, and relative part.
    pub odometer_sigma_mps: f64,
    pub odometer_sigma_rel: f64,
    /// Covariance epochs at least this often, s.
    pub filter_interval_s: f64,
    /// Multiplies the receivers' σ.
    pub gnss_sigma_scale: f64,
    /// Correlation time of the GNSS position error (the Gauss–Markov error states), s.
    pub gnss_correlation_s: f64,
    /// GNSS gaps longer than this count as outages in the output, s.
    pub gnss_gap_s: f64,
    /// ZUPT without an odometer only below this estimated speed, m/s.
    pub zupt_max_speed_mps: f64,
    /// GNSS antenna from the IMU, body FRD, m (set from [`NavInput::antenna_lever_m`]).
    pub antenna_lever_frd_m: Vector3<f64>,
    /// GNSS dropped in these windows (the input's time scale, s).
    pub outages: Vec<(f64, f64)>,
    pub smooth: bool,
}

impl Default for NavConfig {
    fn default() -> Self {
        Self {
            noise: ProcessNoise {
                gyro_arw: 0.05_f64.to_radians(),
                accel_vrw: 0.02,
                gyro_bias_rw: 2e-5,
                accel_bias_rw: 2e-4,
                scale_rw: 1e-5,
            },
            gyro_bias_sigma_rad_s: 0.2_f64.to_radians(),
            accel_bias_sigma_mps2: 0.05,
            odo_scale_sigma: 0.01,
            odometer_sigma_mps: 0.05,
            odometer_sigma_rel: 0.005,
            filter_interval_s: 0.1,
            gnss_sigma_scale: 1.0,
            gnss_correlation_s: gnss::CORRELATION_S,
            gnss_gap_s: 1.5,
            zupt_max_speed_mps: 0.5,
            antenna_lever_frd_m: Vector3::zeros(),
            outages: Vec::new(),
            smooth: true,
        }
    }
}

/// One epoch of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Epoch {
    pub t_s: f64,
    pub pos: Geodetic,
    pub vel_ned_mps: [f64; 3],
    /// Roll, pitch, heading (clockwise from true north), degrees; heading in [0, 360).
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub heading_deg: f64,
    pub sigma_horizontal_m: f64,
    pub sigma_up_m: f64,
    pub sigma_heading_deg: f64,
    /// GNSS was available (not in an outage or a gap).
    pub gnss: bool,
}

/// The navigation result.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub epochs: Vec<Epoch>,
    pub counts: forward::UpdateCounts,
    pub gyro_bias_rad_s: [f64; 3],
    pub accel_bias_mps2: [f64; 3],
    pub odometer_scale_error: f64,
    pub smoothed: bool,
    pub started_at_rest: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum NavError {
    #[error("too few IMU samples ({0}); the filter needs a run of them")]
    TooFewImu(usize),
    #[error(transparent)]
    Align(#[from] align::AlignError),
}

/// Half-width of the stillness window, s, and its thresholds: the accelerometer norm's
/// standard deviation (a stopped car with its engine running: ≈ 0.1 m/s², measured on the
/// rtklibexplorer drive) and the largest gyro deviation from the window's mean.
pub const STILL_HALF_WINDOW_S: f64 = 0.25;
pub const STILL_ACCEL_STD_MPS2: f64 = 0.2;
pub const STILL_GYRO_DEV_RAD_S: f64 = 0.1;

/// The IMU around one sample: whether both sensors are quiet, and the window's mean specific
/// force (a vehicle pulling away is quiet too, but its specific force tilts off gravity).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quiet {
    pub quiet: bool,
    pub mean_accel: Vector3<f64>,
}

/// Largest horizontal specific force of a stopped vehicle (its tilt errors), m/s²: a car
/// pulling away accelerates at 0.5–2 m/s².
pub const STOPPED_HORIZONTAL_FORCE_MPS2: f64 = 0.15;

/// Which samples are at rest: the window around each is quiet in both sensors.
pub fn stillness(imu: &[ImuFrd]) -> Vec<Quiet> {
    let n = imu.len();
    let mut out = vec![Quiet::default(); n];
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let t = imu[i].t_s;
        while lo < i && imu[lo].t_s < t - STILL_HALF_WINDOW_S {
            lo += 1;
        }
        hi = hi.max(i);
        while hi + 1 < n && imu[hi + 1].t_s <= t + STILL_HALF_WINDOW_S {
            hi += 1;
        }
        let w = &imu[lo..=hi];
        if w.len() < 5 {
            continue;
        }
        let m = w.len() as f64;
        let norms: Vec<f64> = w.iter().map(|s| s.accel.norm()).collect();
        let mean = norms.iter().sum::<f64>() / m;
        let var = norms.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / m;
        let gm = w.iter().fold(Vector3::zeros(), |s, x| s + x.gyro) / m;
        let dev = w.iter().map(|x| (x.gyro - gm).norm()).fold(0.0, f64::max);
        let ma = w.iter().fold(Vector3::zeros(), |s, x| s + x.accel) / m;
        out[i] = Quiet {
            quiet: var.sqrt() < STILL_ACCEL_STD_MPS2 && dev < STILL_GYRO_DEV_RAD_S,
            mean_accel: ma,
        };
    }
    out
}

/// Whether GNSS covers `t_s`: fixes on both sides no more than `gap_s` apart.
fn covered(fixes: &[f64], t_s: f64, gap_s: f64) -> bool {
    let i = fixes.partition_point(|&t| t <= t_s);
    match (i.checked_sub(1).and_then(|k| fixes.get(k)), fixes.get(i)) {
        (Some(a), Some(b)) => b - a <= gap_s,
        (Some(a), None) => t_s - a <= gap_s / 2.0,
        (None, Some(b)) => b - t_s <= gap_s / 2.0,
        _ => false,
    }
}

/// Runs the filter (and the smoother unless `cfg.smooth` is off) over `input`.
pub fn navigate(input: &NavInput, cfg: &NavConfig) -> Result<Trajectory, NavError> {
    if input.imu.len() < 10 {
        return Err(NavError::TooFewImu(input.imu.len()));
    }
    let mut cfg = cfg.clone();
    let [lx, ly, lz] = input.antenna_lever_m;
    cfg.antenna_lever_frd_m = Vector3::new(lx, -ly, -lz);
    let imu: Vec<ImuFrd> = input.imu.iter().map(ImuFrd::from).collect();
    let gnss: Vec<GnssFix> = input
        .gnss
        .iter()
        .filter(|g| !cfg.outages.iter().any(|&(a, b)| g.t_s >= a && g.t_s <= b))
        .copied()
        .collect();
    let still = stillness(&imu);
    let quiet: Vec<bool> = still.iter().map(|q| q.quiet).collect();
    let alignment = align::align(&imu, &gnss, &quiet)?;
    let mut turns = input.vo_turns.clone();
    turns.sort_by(|a, b| a.t1_s.total_cmp(&b.t1_s));
    let run = forward::run(
        &imu,
        &gnss,
        &input.odometer,
        &turns,
        &still,
        &alignment,
        &cfg,
    );
    let smoothed = cfg.smooth.then(|| smoother::smooth(&run));
    let fix_times: Vec<f64> = gnss.iter().map(|g| g.t_s).collect();
    let epochs = run
        .samples
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let (dx, var) = smoother::at_sample(&run, smoothed.as_ref(), j);
            let nav = eskf::corrected(&s.nav, &dx);
            let (roll, pitch, yaw) = nav.euler_rad();
            Epoch {
                t_s: s.t_s,
                pos: nav.pos,
                vel_ned_mps: [nav.vel_ned.x, nav.vel_ned.y, nav.vel_ned.z],
                roll_deg: roll.to_degrees(),
                pitch_deg: pitch.to_degrees(),
                heading_deg: yaw.to_degrees().rem_euclid(360.0),
                sigma_horizontal_m: (var[POS] + var[POS + 1]).max(0.0).sqrt(),
                sigma_up_m: var[POS + 2].max(0.0).sqrt(),
                sigma_heading_deg: var[ATT + 2].max(0.0).sqrt().to_degrees(),
                gnss: covered(&fix_times, s.t_s, cfg.gnss_gap_s),
            }
        })
        .collect();
    Ok(Trajectory {
        epochs,
        counts: run.counts,
        gyro_bias_rad_s: [run.gyro_bias.x, -run.gyro_bias.y, -run.gyro_bias.z],
        accel_bias_mps2: [run.accel_bias.x, -run.accel_bias.y, -run.accel_bias.z],
        odometer_scale_error: run.odo_scale,
        smoothed: cfg.smooth,
        started_at_rest: alignment.started_at_rest,
    })
}

/// Every `rate_hz`-th of a second of `epochs` (the first epoch at or after each tick).
pub fn resample(epochs: &[Epoch], rate_hz: f64) -> Vec<Epoch> {
    let Some(first) = epochs.first() else {
        return Vec::new();
    };
    let step = 1.0 / rate_hz;
    let mut next = first.t_s;
    let mut out = Vec::new();
    for e in epochs {
        if e.t_s + 1e-9 >= next {
            out.push(*e);
            while next <= e.t_s + 1e-9 {
                next += step;
            }
        }
    }
    out
}
