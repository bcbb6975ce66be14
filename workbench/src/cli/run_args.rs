//! The run-file arguments `clearance` and `road` share, and the one way they open a run.

use std::path::PathBuf;

use anyhow::Context;
use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::survey::{collect_run_with, CollectOptions, Survey};

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run file (.mcap). Its roadscan.calibration record gives the scanner mounts (found by
    /// model: the LMS111 and the LMS400, whatever their names) and the odometer scale
    /// (docs/mounting.md).
    pub run: PathBuf,
    /// Survey file whose [calibration] replaces the run's (for runs recorded without one, or
    /// to correct it).
    #[arg(long, value_name = "FILE")]
    pub survey: Option<PathBuf>,
    /// Nominal lane width, m (default 3.5).
    #[arg(long, value_name = "M")]
    pub lane_width: Option<f64>,
    /// Odometer ticks per metre, over the calibration's `odometer.ticks_per_m`.
    #[arg(long, value_name = "N")]
    pub ticks_per_m: Option<f64>,
}

impl RunArgs {
    /// Reads the run into cross-sections; a run without odometer has no chainage and is refused.
    pub fn survey(&self) -> anyhow::Result<Survey> {
        self.survey_with(&CollectOptions::default())
    }

    /// [`RunArgs::survey`], reading only what `options` asks for.
    pub fn survey_with(&self, options: &CollectOptions<'_>) -> anyhow::Result<Survey> {
        let mut choice = match &self.survey {
            Some(p) => CalibrationChoice::from_survey_file(p)?,
            None => CalibrationChoice::default(),
        };
        choice.ticks_per_m = self.ticks_per_m;
        choice.lane_width_m = self.lane_width;
        let survey = collect_run_with(&self.run, &choice, options)
            .with_context(|| format!("reading {}", self.run.display()))?;
        if survey.odometer.is_empty() {
            anyhow::bail!(
                "{}: no odometer lines: chainage unknown",
                self.run.display()
            );
        }
        Ok(survey)
    }
}
