//! Verbs of `roadscan-workbench`; each verb lives in its own file. Only built verbs are listed:
//! planned ones (reports, batch, 3D view, exports, visual odometry) join when they work.

mod calibrate;
mod clearance;
mod iri;
mod iri_run;
mod process;
mod road;
mod run_args;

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
}

pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Iri(args) => iri::run(args),
        Command::Process(args) => process::run(args),
        Command::Clearance(args) => clearance::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Road(args) => road::run(args),
    }
}
