//! The sample survey announces the rates the emulator sends, so the console's amber (measured
//! rate off the configured one) means a real problem, not a sample out of step.

use roadscan::sim::SimSettings;
use roadscan::survey::SurveyFile;

#[test]
fn sample_survey_rates_are_what_the_emulator_sends() {
    let survey = SurveyFile::sample().expect("the built-in survey parses");
    let sim = SimSettings::default();
    let want = [
        ("gps", sim.gps.rate_hz),
        ("imu", sim.imu.rate_hz),
        ("odometer", sim.odometer.line_rate_hz),
    ];
    for (name, hz) in want {
        let s = survey
            .survey
            .serial
            .iter()
            .find(|s| s.name == name)
            .unwrap_or_else(|| panic!("no [[serial]] {name} in samples/survey.toml"));
        assert_eq!(s.rate_hz, Some(hz), "{name}: survey vs emulator");
    }
}
