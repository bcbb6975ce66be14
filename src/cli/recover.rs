//! `roadscan recover RUN.mcap`: a run cut short (kill -9, power cut) rewritten whole as
//! `RUN.recovered.mcap` beside it; the original is never touched.

use std::path::PathBuf;
use std::process::ExitCode;

use roadscan::run::recover::{default_output, recover};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run to recover.
    pub run: PathBuf,
    /// Output file (default: RUN.recovered.mcap beside the run; never overwritten).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let out = args.out.unwrap_or_else(|| default_output(&args.run));
    let r = recover(&args.run, &out)?;
    let end = match &r.cut {
        Some(cut) => format!("source cut short: {cut}"),
        None if r.source_complete => "source was complete".to_owned(),
        None => "source had no footer".to_owned(),
    };
    println!(
        "{}: {} messages on {} channels ({end})",
        r.output.display(),
        r.messages,
        r.channels
    );
    Ok(ExitCode::SUCCESS)
}
