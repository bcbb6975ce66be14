//! `roadscan-workbench nav RUN` and `nav --imu IMU.csv --gnss GNSS.csv [--odometer ODO.csv]`:
//! the fused trajectory (filter + smoother) as CSV, Parquet, GeoJSON and a JSON summary.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use roadscan::output;
use roadscan_workbench::nav::{self, logs, run_source, NavConfig, NavInput};
use roadscan_workbench::table;

const EXIT_CODES: &str = "\
Exit codes:
  0  trajectory computed (and written)
  1  bad input: run or log missing, unreadable or malformed; no alignment possible
  2  usage error
  4  --csv/--parquet/--geojson not written: the file exists (use --force) or cannot be created";

/// Log columns, for --help.
const LOG_COLUMNS: &str = "\
Log columns (CSV with a header; see docs/navigation.md):
  IMU       time_s, gyro_x_rad_s, gyro_y_rad_s, gyro_z_rad_s, accel_x_m_s2, accel_y_m_s2, accel_z_m_s2
            (vehicle frame: x forward, y left, z up)
  GNSS      time_s, lat_deg, lon_deg, height_m, sigma_n_m, sigma_e_m, sigma_u_m
  odometer  time_s, speed_m_s";

#[derive(Debug, clap::Args)]
#[command(after_help = format!("{LOG_COLUMNS}\n\n{EXIT_CODES}"))]
pub struct Args {
    /// Run file (.mcap): IMU, GNSS and odometer channels, its clock alignment and calibration.
    #[arg(required_unless_present = "imu", conflicts_with_all = ["imu", "gnss", "odometer"])]
    pub run: Option<PathBuf>,
    /// IMU log (CSV), instead of a run.
    #[arg(long, value_name = "FILE", requires = "gnss")]
    pub imu: Option<PathBuf>,
    /// GNSS log (CSV).
    #[arg(long, value_name = "FILE", requires = "imu")]
    pub gnss: Option<PathBuf>,
    /// Odometer log (CSV).
    #[arg(long, value_name = "FILE", requires = "imu")]
    pub odometer: Option<PathBuf>,
    /// GNSS antenna from the IMU, vehicle frame x,y,z (forward, left, up), m (logs; a run
    /// takes it from its calibration).
    #[arg(long, value_name = "X,Y,Z", value_delimiter = ',', num_args = 3)]
    pub antenna: Option<Vec<f64>>,
    /// Drop GNSS from FROM_S to TO_S (repeatable): the logs' time_s, or for a run seconds since
    /// its first GNSS fix.
    #[arg(long, value_name = "FROM_S:TO_S")]
    pub outage: Vec<String>,
    /// The forward filter alone, without the smoother.
    #[arg(long)]
    pub forward_only: bool,
    /// Output rate, Hz (default: every IMU sample).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Write the trajectory as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the trajectory as Parquet.
    #[arg(long, value_name = "FILE")]
    pub parquet: Option<PathBuf>,
    /// Write the trajectory as GeoJSON (a LineString; outages as properties).
    #[arg(long, value_name = "FILE")]
    pub geojson: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// IMU gyro noise density, °/s/√Hz (default 0.05: MEMS with a car's vibration).
    #[arg(long, value_name = "DEG_S_RTHZ")]
    pub gyro_noise: Option<f64>,
    /// IMU accelerometer noise density, m/s²/√Hz (default 0.02: MEMS with a car's vibration).
    #[arg(long, value_name = "M_S2_RTHZ")]
    pub accel_noise: Option<f64>,
    /// Gyro turn-on bias, 1σ, °/s (default 0.2).
    #[arg(long, value_name = "DEG_S")]
    pub gyro_bias: Option<f64>,
    /// Correlation time of the GNSS position error, s (default 60: the filter models the
    /// receiver's error as a Gauss–Markov process so correlated fixes are not averaged).
    #[arg(long, value_name = "S")]
    pub gnss_correlation: Option<f64>,
    /// Aid the filter with the run's camera during GNSS outages: visual odometry's turn
    /// between consecutive frames measures the gyro's bias (docs/navigation.md, "Visual
    /// odometry"). Runs only; the camera's calibration comes from the run.
    #[arg(long, conflicts_with = "imu")]
    pub vo: bool,
    /// The camera for --vo, where the run has several.
    #[arg(long, value_name = "NAME", requires = "vo")]
    pub camera: Option<String>,
    /// Overwrite output files that exist already.
    #[arg(long)]
    pub force: bool,
}

/// Visual odometry's turns over the run's GNSS outages (those of the run and of
/// `--outage`): the camera's consecutive pairs there, as `vo RUN` estimates them.
fn vo_turns(
    run: &std::path::Path,
    input: &NavInput,
    cfg: &NavConfig,
    camera: Option<&str>,
) -> anyhow::Result<Vec<nav::vo_aid::VoTurn>> {
    use roadscan_workbench::vision::camera_run::{setup_of, CameraRunError};
    use roadscan_workbench::vision::methods::Method;
    use roadscan_workbench::vision::odometry::Solver;
    use roadscan_workbench::vision::run_steps::{camera_steps, StepOptions};
    let track = run_source::read_track(run)?;
    let cal = track
        .calibration
        .as_ref()
        .ok_or_else(|| CameraRunError::NoCalibration { path: run.into() })?;
    let setup = setup_of(cal, camera, run)?;
    let fixes: Vec<f64> = input
        .gnss
        .iter()
        .map(|g| g.t_s)
        .filter(|t| !cfg.outages.iter().any(|&(a, b)| *t >= a && *t <= b))
        .collect();
    let (Some(first), Some(last)) = (input.imu.first(), input.imu.last()) else {
        return Ok(Vec::new());
    };
    let gaps = nav::vo_aid::gnss_gaps(&fixes, first.t_s, last.t_s, cfg.gnss_gap_s);
    let opts = StepOptions {
        method: Method::Pursac,
        solver: Solver::FivePoint,
        threshold_px: 1.0,
        features: roadscan_workbench::vision::features::DEFAULT_FEATURES,
        seed: 0,
    };
    let steps = camera_steps(
        run,
        &setup,
        &track.odometer_m,
        &opts,
        |t| gaps.iter().any(|&(a, b)| t >= a && t <= b),
        || {},
    )?;
    let turns = nav::vo_aid::turns_of_steps(&steps.records, &setup.r_vehicle_from_camera);
    tracing::info!(
        "{}: camera {}: {} pairs in {} GNSS outage(s), {} with a pose",
        run.display(),
        setup.name,
        steps.records.len(),
        gaps.len(),
        turns.len()
    );
    Ok(turns)
}

/// `FROM_S:TO_S` → (from, to).
fn parse_outage(s: &str) -> anyhow::Result<(f64, f64)> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("--outage {s}: expected FROM_S:TO_S"))?;
    let (a, b): (f64, f64) = (
        a.trim()
            .parse()
            .with_context(|| format!("--outage {s}: FROM_S is not a number"))?,
        b.trim()
            .parse()
            .with_context(|| format!("--outage {s}: TO_S is not a number"))?,
    );
    if !(a.is_finite() && b.is_finite() && b > a) {
        anyhow::bail!("--outage {s}: expected FROM_S < TO_S");
    }
    Ok((a, b))
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.rate.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
        anyhow::bail!("--rate must be a positive rate in Hz");
    }
    let windows: Vec<(f64, f64)> = args
        .outage
        .iter()
        .map(|s| parse_outage(s))
        .collect::<Result<_, _>>()?;
    output::ensure_free(
        args.csv
            .iter()
            .chain(&args.parquet)
            .chain(&args.geojson)
            .map(PathBuf::as_path),
        args.force,
    )?;
    let (mut input, time_column, shift, source) = match (&args.run, &args.imu, &args.gnss) {
        (Some(run), _, _) => {
            let (input, notes) = run_source::read(run)?;
            for s in &notes.host_timed {
                tracing::warn!(
                    "{}: no clock alignment for `{s}`: its receive times are used",
                    run.display()
                );
            }
            if !notes.calibration_defaults.is_empty() {
                tracing::warn!(
                    "{}: the calibration has no {} record: the IMU is taken as aligned with the vehicle and the antenna at the IMU",
                    run.display(),
                    notes.calibration_defaults.join(" or ")
                );
            }
            if notes.decode_failures > 0 {
                tracing::warn!(
                    "{}: {} messages did not decode",
                    run.display(),
                    notes.decode_failures
                );
            }
            let shift = notes.first_fix_utc_s.unwrap_or(0.0);
            (input, "time_utc_s", shift, run.display().to_string())
        }
        (None, Some(imu), Some(gnss)) => {
            let mut input = NavInput {
                imu: logs::read_imu(imu)?,
                gnss: logs::read_gnss(gnss)?,
                ..NavInput::default()
            };
            if let Some(o) = &args.odometer {
                input.odometer = logs::read_odometer(o)?;
            }
            if let Some(a) = &args.antenna {
                input.antenna_lever_m = [a[0], a[1], a[2]];
            }
            (input, "time_s", 0.0, imu.display().to_string())
        }
        _ => anyhow::bail!("give a run, or --imu and --gnss"),
    };
    let outages: Vec<(f64, f64)> = windows
        .iter()
        .map(|&(a, b)| (a + shift, b + shift))
        .collect();
    let dropped: Vec<nav::GnssFix> = input
        .gnss
        .iter()
        .filter(|g| outages.iter().any(|&(a, b)| g.t_s >= a && g.t_s <= b))
        .copied()
        .collect();
    let mut cfg = NavConfig {
        outages,
        smooth: !args.forward_only,
        ..NavConfig::default()
    };
    for (v, what) in [
        (args.gyro_noise, "--gyro-noise"),
        (args.accel_noise, "--accel-noise"),
        (args.gyro_bias, "--gyro-bias"),
        (args.gnss_correlation, "--gnss-correlation"),
    ] {
        if v.is_some_and(|x| !(x.is_finite() && x > 0.0)) {
            anyhow::bail!("{what} must be positive");
        }
    }
    if let Some(v) = args.gyro_noise {
        cfg.noise.gyro_arw = v.to_radians();
    }
    if let Some(v) = args.accel_noise {
        cfg.noise.accel_vrw = v;
    }
    if let Some(v) = args.gyro_bias {
        cfg.gyro_bias_sigma_rad_s = v.to_radians();
    }
    if let Some(v) = args.gnss_correlation {
        cfg.gnss_correlation_s = v;
    }
    if let (true, Some(run)) = (args.vo, &args.run) {
        input.vo_turns = vo_turns(run, &input, &cfg, args.camera.as_deref())?;
    }
    let traj = nav::navigate(&input, &cfg).with_context(|| format!("{source}: navigation"))?;
    let epochs = match args.rate {
        Some(r) => nav::resample(&traj.epochs, r),
        None => traj.epochs.clone(),
    };
    let outs = nav::output::outages(&traj.epochs, &dropped);
    if args.csv.is_some() || args.parquet.is_some() {
        let mut df = nav::output::frame(&epochs, time_column)?;
        if let Some(path) = &args.csv {
            table::write_csv(&mut df, path, args.force)?;
        }
        if let Some(path) = &args.parquet {
            table::write_parquet(&mut df, path, args.force)?;
        }
    }
    if let Some(path) = &args.geojson {
        let v = nav::output::geojson(&epochs, &outs);
        output::write(path, serde_json::to_string(&v)?.as_bytes(), args.force)?;
    }
    let summary = nav::output::summary(&traj, &epochs, &outs);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let f = |k: &str| {
            summary
                .get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(0.0)
        };
        println!(
            "{source}: {:.1} s, {:.0} m, {} epochs, {} GNSS outage(s){}",
            f("duration_s"),
            f("distance_m"),
            epochs.len(),
            outs.len(),
            if traj.smoothed {
                ", smoothed"
            } else {
                ", forward filter only"
            }
        );
        for o in &outs {
            let err = o.max_horizontal_error_m.map_or(String::new(), |e| {
                format!(", largest difference from the dropped GNSS {e:.2} m")
            });
            println!(
                "  outage {:.1}–{:.1} s: {:.1} s, {:.0} m{err}",
                o.from_s - shift,
                o.to_s - shift,
                o.duration_s,
                o.length_m
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
