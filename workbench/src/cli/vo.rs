//! `roadscan-workbench vo RUN | FRAMES_DIR`: monocular visual odometry — ORB matches of
//! consecutive frames, robust E (5-point) or F (7-point), relative pose (cheirality,
//! refinement), chained: of a run's camera scaled by its odometer into east/north/up
//! (`super::vo_run`), of a folder of frames with unit steps (docs/visual-odometry.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use roadscan::output;
use roadscan_workbench::vision::consensus::Config;
use roadscan_workbench::vision::features::{orb, read_gray, Features, DEFAULT_FEATURES};
use roadscan_workbench::vision::matching::{
    correspondences, match_descriptors, MatchConfig, LOWE_RATIO,
};
use roadscan_workbench::vision::methods::Method;
use roadscan_workbench::vision::odometry::{
    chain, relative_pose, Intrinsics, Solver, Step, ATTEMPTS,
};
use roadscan_workbench::vision::pose::rotation_angle_deg;

const AFTER_HELP: &str = "\
RUN (an .mcap run file): the camera channel /<name> (jpeg), intrinsics and mount from the
run's calibration cameras.<name>, each step scaled by the odometer's distance between the two
exposures; CSV time_utc_s,east_m,north_m,up_m,heading_deg of the vehicle origin, east/north
relative to the first frame, heading of the vehicle clockwise from north (initial heading from
the GNSS course, else the first view direction = north). Pairs without a usable pose
(stationary, too few inliers, pure rotation, sideways motion) keep the heading and move by the
odometer distance; they are counted, the run goes on. Default solver five-point.

FRAMES_DIR: the folder's .png files in name order, all taken with the one camera of --calib
(TOML, pixels: fx = 1520.4  fy = 1525.9  cx = 302.3  cy = 246.9). CSV frame,time_s,east_m,
north_m,up_m,heading_deg with east = x, north = z (view direction), up = −y of the first
camera (x right, y down, z forward), each step 1 unit long (scale is not observable from two
views); time_s = frame index / --rate. Default solver seven-point.

Exit codes:
  0  trajectory computed (and written)
  1  bad input: run, folder, frames or calibration missing or malformed (the message names
     the file and key); fewer than 2 frames; in a folder, a frame pair without pose
  2  usage error
  4  --csv not written: the file exists (use --force) or cannot be created";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// A run file (.mcap) with a camera channel, or a folder of frames (PNG, name order).
    #[arg(value_name = "RUN|FRAMES_DIR")]
    pub frames: PathBuf,
    /// Folders: camera intrinsics, a TOML file with fx, fy, cx, cy (pixels).
    #[arg(long, value_name = "FILE")]
    pub calib: Option<PathBuf>,
    /// Runs: the camera (calibration cameras.NAME, topic /NAME); default its only camera.
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
    /// Trajectory CSV: runs time_utc_s, east_m, north_m, up_m, heading_deg; folders frame,
    /// time_s, east_m, north_m, up_m, heading_deg.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Overwrite an existing --csv file.
    #[arg(long)]
    pub force: bool,
    /// Folders: frame rate for time_s = frame index / rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 10.0)]
    pub rate: f64,
    /// Robust estimator (consensus loop) of E or F.
    #[arg(long, value_enum, default_value_t = Method::Pursac)]
    pub method: Method,
    /// Minimal solver: five-point (E, calibrated) or seven-point (F, then E = KᵀFK).
    /// Default: five-point for runs, seven-point for folders.
    #[arg(long, value_enum)]
    pub solver: Option<Solver>,
    /// Inlier threshold on the Sampson distance, px.
    #[arg(long, value_name = "PX", default_value_t = 1.0)]
    pub threshold: f64,
    /// Seed of every random choice (step k tries seeds S + 5k … S + 5k + 4).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// ORB features per frame.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_FEATURES)]
    pub features: usize,
    /// JSON on stdout (per step: inliers, rotation, translation direction; totals) instead of
    /// the summary.
    #[arg(long)]
    pub json: bool,
}

/// Reads fx, fy, cx, cy from a TOML file; errors name the file and the key.
pub fn read_calib(path: &Path) -> anyhow::Result<Intrinsics> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read calibration {}", path.display()))?;
    let table: toml::Table = text
        .parse()
        .with_context(|| format!("calibration {}: not TOML", path.display()))?;
    let key = |k: &str| -> anyhow::Result<f64> {
        let v = table.get(k).with_context(|| {
            format!(
                "calibration {}: key `{k}` missing (expected fx, fy, cx, cy in pixels)",
                path.display()
            )
        })?;
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => bail!(
                "calibration {}: `{k}` is {}, expected a number of pixels",
                path.display(),
                other.type_str()
            ),
        };
        if !x.is_finite() {
            bail!("calibration {}: `{k}` = {x} is not finite", path.display());
        }
        Ok(x)
    };
    let c = Intrinsics {
        fx: key("fx")?,
        fy: key("fy")?,
        cx: key("cx")?,
        cy: key("cy")?,
    };
    for (k, v) in [("fx", c.fx), ("fy", c.fy)] {
        if v <= 0.0 {
            bail!(
                "calibration {}: `{k}` = {v}, expected a positive focal length in pixels",
                path.display()
            );
        }
    }
    Ok(c)
}

/// The folder's PNG files in name order.
fn frames(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let rd =
        std::fs::read_dir(dir).with_context(|| format!("cannot read folder {}", dir.display()))?;
    let mut out = Vec::new();
    for entry in rd {
        let p = entry
            .with_context(|| format!("cannot list {}", dir.display()))?
            .path();
        let png = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        if png && p.is_file() {
            out.push(p);
        }
    }
    out.sort();
    if out.len() < 2 {
        bail!(
            "{}: {} PNG frame(s); visual odometry needs at least 2",
            dir.display(),
            out.len()
        );
    }
    Ok(out)
}

fn features_of(path: &Path, n: usize) -> anyhow::Result<Features> {
    let g = read_gray(path)?;
    orb(&g, n).with_context(|| format!("features of {}", path.display()))
}

fn name(p: &Path) -> String {
    p.file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.threshold > 0.0 && args.threshold.is_finite()) {
        bail!(
            "--threshold must be a positive number of pixels, got {}",
            args.threshold
        );
    }
    if !args.frames.is_dir() {
        return super::vo_run::run(&args);
    }
    if args.camera.is_some() {
        bail!("--camera is for runs; a folder of frames takes --calib");
    }
    let Some(calib) = &args.calib else {
        bail!(
            "{}: a folder of frames needs --calib FILE (fx, fy, cx, cy)",
            args.frames.display()
        );
    };
    if !(args.rate > 0.0 && args.rate.is_finite()) {
        bail!("--rate must be a positive number of Hz, got {}", args.rate);
    }
    if !(args.threshold > 0.0 && args.threshold.is_finite()) {
        bail!(
            "--threshold must be a positive number of pixels, got {}",
            args.threshold
        );
    }
    output::ensure_free(args.csv.as_deref(), args.force)?;
    let calib = read_calib(calib)?;
    let solver = args.solver.unwrap_or(Solver::SevenPoint);
    let k = calib.k();
    let paths = frames(&args.frames)?;
    let cfg = Config {
        threshold_px: args.threshold,
        ..Config::default()
    };
    let match_cfg = MatchConfig {
        cross_check: true,
        max_ratio: Some(LOWE_RATIO),
    };
    let mut steps: Vec<Step> = Vec::with_capacity(paths.len() - 1);
    let mut prev = features_of(&paths[0], args.features)?;
    for (i, pair) in paths.windows(2).enumerate() {
        let next = features_of(&pair[1], args.features)?;
        let matches = match_descriptors(&prev.descriptors, &next.descriptors, match_cfg);
        let (pts, scores) = correspondences(&prev, &next, &matches);
        let step = relative_pose(
            &pts,
            Some(&scores),
            &k,
            solver,
            args.method,
            &cfg,
            args.seed.wrapping_add(i as u64 * ATTEMPTS),
        )
        .with_context(|| format!("no pose from {} to {}", name(&pair[0]), name(&pair[1])))?;
        tracing::info!(
            from = %name(&pair[0]),
            to = %name(&pair[1]),
            matches = step.matches,
            inliers = step.inliers,
            "step"
        );
        steps.push(step);
        prev = next;
    }
    let poses: Vec<_> = steps.iter().map(|s| s.pose).collect();
    let places = chain(&poses, 1.0);
    if let Some(path) = &args.csv {
        let mut csv = String::from("frame,time_s,east_m,north_m,up_m,heading_deg\n");
        for (i, p) in places.iter().enumerate() {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{}",
                name(&paths[i]),
                i as f64 / args.rate,
                p.east_m,
                p.north_m,
                p.up_m,
                p.heading_deg
            );
        }
        output::write(path, csv.as_bytes(), args.force)?;
    }
    let rot: Vec<f64> = poses.iter().map(|p| rotation_angle_deg(&p.r)).collect();
    let end = places.last().copied().unwrap_or(places[0]);
    if args.json {
        let per_step: Vec<_> = steps
            .iter()
            .zip(paths.windows(2))
            .zip(&rot)
            .map(|((s, pair), r)| {
                serde_json::json!({
                    "from": name(&pair[0]),
                    "to": name(&pair[1]),
                    "matches": s.matches,
                    "inliers": s.inliers,
                    "in_front": s.in_front,
                    "support": s.support,
                    "rotation_deg": r,
                    "R": (0..9).map(|k| s.pose.r[(k / 3, k % 3)]).collect::<Vec<_>>(),
                    "t": [s.pose.t.x, s.pose.t.y, s.pose.t.z],
                })
            })
            .collect();
        let out = serde_json::json!({
            "method": args.method,
            "solver": solver,
            "seed": args.seed,
            "frames": paths.len(),
            "steps": per_step,
            "totals": {
                "steps": steps.len(),
                "inliers": steps.iter().map(|s| s.inliers).sum::<usize>(),
                "rotation_deg": rot.iter().sum::<f64>(),
                "path_length_units": steps.len(),
                "end": {
                    "east_m": end.east_m,
                    "north_m": end.north_m,
                    "up_m": end.up_m,
                    "heading_deg": end.heading_deg,
                },
            },
        });
        println!("{}", serde_json::to_string(&out)?);
    } else {
        println!(
            "{}: {} frames, {} steps ({}), {} inliers in all, {:.1}° of rotation in all",
            args.frames.display(),
            paths.len(),
            steps.len(),
            args.method.name(),
            steps.iter().map(|s| s.inliers).sum::<usize>(),
            rot.iter().sum::<f64>()
        );
        println!(
            "end: east {:.3}, north {:.3}, up {:.3} (unit steps), heading {:.1}°",
            end.east_m, end.north_m, end.up_m, end.heading_deg
        );
    }
    Ok(ExitCode::SUCCESS)
}
