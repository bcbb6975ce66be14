//! `roadscan info RUN`: duration, per-sensor counts and rates, lost telegrams, gaps,
//! events and time alignment of a run (`--json` for scripts).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use roadscan::run::info::{render_text, summarise};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run file (.mcap), complete or cut short.
    pub run: PathBuf,
    /// One JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let info = summarise(&args.run)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &info).context("cannot write JSON")?;
        writeln!(out)?;
    } else {
        out.write_all(render_text(&info).as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}
