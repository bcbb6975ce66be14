//! `roadscan`: the field program — emulator, scanner shell, capture decoder.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use roadscan::output;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    if cli.command.writes_only_stdout_files_and_tcp() {
        output::default_sigpipe();
    }
    roadscan::logging::init(cli.verbose);
    match cli::run(cli) {
        Ok(code) => code,
        // `… | head`: the reader has what it wanted.
        Err(err) if output::is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", output::error_text(&err));
            ExitCode::from(output::exit_code(&err, cli::EXIT_FAILURE))
        }
    }
}
