//! Command-line verbs of the `roadscan` binary; each verb lives in its own file.

mod console;
mod decode;
mod demo;
mod info;
mod lms;
mod record;
mod recover;
mod sim;
mod sim_scene;
mod status;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code for a failure that scripts can tell from success (0) and usage errors (2, clap's).
pub const EXIT_FAILURE: u8 = 1;

/// roadscan — mobile road-survey acquisition: SICK LMS111/LMS400, GPS, IMU, odometer.
#[derive(Debug, Parser)]
#[command(name = "roadscan", version, about, long_about = None)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the sensor emulator: LMS111/LMS400 over TCP; with --scene also GPS, IMU, odometer.
    Sim(sim::Args),
    /// Talk to a SICK scanner from the shell: identity, configuration, scans, streaming.
    Lms(lms::Args),
    /// Emulated survey end to end: emulator + client on loopback, rate and lost telegrams.
    Demo(demo::Args),
    /// Decode a capture (raw sensor→host bytes or a pcapng) into JSON lines.
    Decode(decode::Args),
    /// The field console (TUI): attach to the recorder; `--sim SCENE` starts emulator + recorder.
    Console(console::Args),
    /// Record a survey run (the acquisition daemon): sensors of the survey file into one MCAP run.
    Record(record::Args),
    /// Status of the running recorder (over its control socket).
    Status(status::StatusArgs),
    /// Stop the running recorder cleanly.
    Stop(status::StopArgs),
    /// Add an operator mark (event) to the run being recorded.
    Event(status::EventArgs),
    /// Rewrite a run cut short (kill -9, power cut) into RUN.recovered.mcap beside it.
    Recover(recover::Args),
    /// Summarise a run: duration, per-sensor counts and rates, losses, gaps, events, alignment.
    Info(info::Args),
}

impl Command {
    /// Whether the verb writes only to stdout, files and TCP, so that the default SIGPIPE
    /// action (a quiet end in a closed pipe) is safe; the recorder, its control-socket clients
    /// and the console write to Unix sockets and children's pipes, where SIGPIPE would kill
    /// them, and instead end quietly on the `EPIPE` error (see `main`).
    pub fn writes_only_stdout_files_and_tcp(&self) -> bool {
        match self {
            Command::Sim(_)
            | Command::Lms(_)
            | Command::Demo(_)
            | Command::Decode(_)
            | Command::Recover(_)
            | Command::Info(_) => true,
            Command::Console(_)
            | Command::Record(_)
            | Command::Status(_)
            | Command::Stop(_)
            | Command::Event(_) => false,
        }
    }
}

pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Sim(args) => sim::run(args),
        Command::Lms(args) => lms::run(args),
        Command::Decode(args) => decode::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Console(args) => console::run(args),
        Command::Recover(args) => recover::run(args),
        Command::Record(args) => record::run(args, cli.verbose),
        Command::Status(args) => status::status(args),
        Command::Stop(args) => status::stop(args),
        Command::Event(args) => status::event(args),
        Command::Info(args) => info::run(args),
    }
}
