//! `roadscan-workbench`: the office side — clearance, IRI, road inventory, calibration.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use roadscan::output;

fn main() -> ExitCode {
    // Every verb writes only to stdout and files (no socket, no child): a closed pipe ends the
    // program quietly, as `head` expects of a filter.
    output::default_sigpipe();
    let cli = cli::Cli::parse();
    roadscan::logging::init(cli.verbose);
    match cli::run(cli) {
        Ok(code) => code,
        Err(err) if output::is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", output::error_text(&err));
            ExitCode::from(output::exit_code(&err, cli::EXIT_FAILURE))
        }
    }
}
