//! `roadscan-workbench calibrate RUN`: the LMS111's range bias per beam angle, measured
//! against the LMS400 on an overhead surface both see (thesis §3.6), as a survey-file fragment.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use super::run_args::RunArgs;
use roadscan_workbench::calibration::echoes::collect_echoes;
use roadscan_workbench::calibration::range_bias::{estimate, EstimateConfig};
use roadscan_workbench::calibration::CalibrationChoice;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: RunArgs,
    /// Also write the `[calibration.lms111.range_bias]` fragment to this file.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// Overwrite --out if it exists already.
    #[arg(long)]
    pub force: bool,
    /// Width of an angle bin, degrees.
    #[arg(long, value_name = "DEG", default_value_t = EstimateConfig::default().bin_deg)]
    pub bin: f64,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.bin >= 0.5 && args.bin <= 30.0) {
        anyhow::bail!("--bin must be 0.5…30 degrees, got {}", args.bin);
    }
    roadscan::output::ensure_free(args.out.as_deref(), args.force)?;
    // The raw ranges as the scanners sent them (no correction, no spot correction).
    let mut choice = match &args.input.survey {
        Some(p) => CalibrationChoice::from_survey_file(p)?,
        None => CalibrationChoice::default(),
    };
    choice.ticks_per_m = args.input.ticks_per_m;
    let echoes = collect_echoes(&args.input.run, &choice)
        .with_context(|| format!("reading {}", args.input.run.display()))?;
    let (beams, refs) = (&echoes.beams, &echoes.refs);
    let cfg = EstimateConfig {
        bin_deg: args.bin,
        ..EstimateConfig::default()
    };
    let est = estimate(beams, refs, &cfg);
    if est.bins.is_empty() {
        anyhow::bail!(
            "{}: no overhead surface seen by both scanners ({} LMS111 and {} LMS400 overhead echoes); \
             calibrate on a run under a tunnel or a bridge deck within the LMS400's reach",
            args.input.run.display(),
            beams.len(),
            refs.len()
        );
    }
    println!(
        "LMS111 range bias against the LMS400, {}",
        args.input.run.display()
    );
    println!(
        "{:>9} {:>9} {:>7} {:>10} {:>9}",
        "angle_deg", "bias_mm", "count", "spread_mm", "se_mm"
    );
    for b in &est.bins {
        println!(
            "{:>9.1} {:>9.2} {:>7} {:>10.2} {:>9.2}",
            b.angle_deg, b.bias_mm, b.count, b.spread_mm, b.std_error_mm
        );
    }
    let table = est.range_bias()?;
    let (lo, hi) = table.span_deg();
    println!(
        "span {lo:.1}…{hi:.1}° (no correction outside); {} residuals; single-beam σ {:.1} mm; \
         table error {:.2} mm RMS",
        est.samples, est.residual_sigma_mm, est.table_error_mm
    );
    let comments = [
        format!(
            "Measured by `roadscan-workbench calibrate {}` (roadscan {})",
            args.input.run.display(),
            env!("CARGO_PKG_VERSION")
        ),
        format!(
            "on {} (UTC, from the run's first scan).",
            run_date(echoes.first_t_ns)
        ),
        "LMS111 range bias (measured − true) per device beam angle, against the LMS400;".to_owned(),
        "subtracted from LMS111 ranges inside the span, none outside (thesis §3.6).".to_owned(),
    ];
    let fragment = est.toml_fragment(&comments);
    println!("\n{fragment}");
    if let Some(path) = &args.out {
        roadscan::output::write(path, fragment.as_bytes(), args.force)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The date of `t_ns` (UTC).
fn run_date(t_ns: Option<u64>) -> String {
    let Some(t_ns) = t_ns else {
        return "unknown date".to_owned();
    };
    let days = (t_ns / 1_000_000_000 / 86_400) as i64;
    let (y, m, d) = roadscan::run::stamp::civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02}")
}
