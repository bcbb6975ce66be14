//! Verbs of `roadscan-workbench`; each verb lives in its own file. Only built verbs are listed:
//! planned ones (visual odometry of recorded runs, once the camera is recorded) join when they work.

mod batch;
mod calibrate;
mod clearance;
mod export;
mod fmatrix;
mod iri;
mod iri_run;
mod nav;
mod process;
mod report;
mod road;
mod run_args;
mod view;
mod vo;
mod vo_run;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code for a failure that scripts can tell from success (0) and usage errors (2, clap's).
pub const EXIT_FAILURE: u8 = 1;

/// roadscan-workbench — office processing of roadscan survey runs.
#[derive(Debug, Parser)]
#[command(name = "roadscan-workbench", version, about, long_about = None)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// IRI (ASTM E1926) per wheel path and segment, from a profile file or a run.
    Iri(iri::Args),
    /// Process a run: one read, clearance table and road inventory written to a directory.
    Process(process::Args),
    /// Per-lane vertical clearance of tunnels and bridges in a run.
    Clearance(clearance::Args),
    /// LMS111 range bias per beam angle against the LMS400 (a survey-file fragment).
    Calibrate(calibrate::Args),
    /// Road inventory of a run: lines, lanes, curbs, markings.
    Road(road::Args),
    /// Fundamental matrix of an image pair or correspondence file (RANSAC/MLESAC/PROSAC/PURSAC).
    Fmatrix(fmatrix::Args),
    /// Fused trajectory (GNSS, IMU, odometer; Kalman filter + smoother) of a run or of logs.
    Nav(nav::Args),
    /// Export a run: GeoJSON and KML maps, ERD wheel-path profiles, LAS point cloud.
    Export(export::Args),
    /// Visual odometry of a run's camera (scaled by the odometer) or a folder of frames.
    Vo(vo::Args),
    /// The run in an interactive 3D window: point cloud, trajectory, lane minima.
    View(view::Args),
    /// PDF survey report of one or more runs (passes of one survey), laid out by a template.
    Report(report::Args),
    /// Many runs on all cores: one Parquet dataset, a summary row and a report per run.
    Batch(batch::Args),
}

pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Iri(args) => iri::run(args),
        Command::Process(args) => process::run(args),
        Command::Clearance(args) => clearance::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Road(args) => road::run(args),
        Command::Fmatrix(args) => fmatrix::run(args),
        Command::Nav(args) => nav::run(args),
        Command::Export(args) => export::run(args),
        Command::Vo(args) => vo::run(args),
        Command::View(args) => view::run(args),
        Command::Report(args) => report::run(args),
        Command::Batch(args) => batch::run(args),
    }
}
