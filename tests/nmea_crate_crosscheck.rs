//! Cross-check with the independent `nmea` crate (0.8) on the gpsd receiver logs: every
//! sentence both parse gives the same position, time and date.

use std::collections::BTreeMap;
use std::path::Path;

use roadscan::sensors::gps::nmea::{self, framing, SentenceData, UtcTimeOfDay};

/// Seconds of day from chrono's `NaiveTime` display (`hh:mm:ss[.fff]`).
fn seconds_of_day(t: impl std::fmt::Display) -> f64 {
    let s = t.to_string();
    let parts: Vec<f64> = s.split(':').map(|p| p.parse().unwrap()).collect();
    parts[0] * 3600.0 + parts[1] * 60.0 + parts[2]
}

fn same_time(ours: Option<UtcTimeOfDay>, theirs: Option<impl std::fmt::Display>) -> bool {
    match (ours, theirs) {
        (Some(a), Some(b)) => (a.seconds_of_day() - seconds_of_day(b)).abs() < 1e-6,
        (None, None) => true,
        _ => false,
    }
}

/// Both crates compute degrees + minutes / 60 in f64; allow rounding in the last bits.
fn same_angle(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() < 1e-10,
        (None, None) => true,
        _ => false,
    }
}

fn same_f32(a: Option<f64>, b: Option<f32>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - f64::from(b)).abs() <= 1e-6 * a.abs().max(1.0),
        (None, None) => true,
        _ => false,
    }
}

#[test]
fn same_position_time_and_date_as_the_nmea_crate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gpsd-nmea");
    let mut compared: BTreeMap<&str, u64> = BTreeMap::new();
    let mut only_ours: BTreeMap<String, u64> = BTreeMap::new();
    let mut failures = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "log") {
            continue;
        }
        let text = String::from_utf8(std::fs::read(&path).unwrap()).unwrap();
        for line in text
            .lines()
            .map(|l| l.trim_end_matches('\r'))
            .filter(|l| l.starts_with('$'))
        {
            let ours = nmea::parse(&framing::check(line.as_bytes()).unwrap()).unwrap();
            let theirs = match ::nmea::parse_str(line) {
                Ok(t) => t,
                Err(_) => {
                    *only_ours.entry(ours.kind.clone()).or_default() += 1;
                    continue;
                }
            };
            let (kind, ok) = match (&ours.data, &theirs) {
                (SentenceData::Gga(a), ::nmea::ParseResult::GGA(b)) => (
                    "GGA",
                    same_angle(a.lat_deg, b.latitude)
                        && same_angle(a.lon_deg, b.longitude)
                        && same_time(a.utc_time, b.fix_time)
                        && same_f32(a.alt_m, b.altitude),
                ),
                (SentenceData::Rmc(a), ::nmea::ParseResult::RMC(b)) => (
                    "RMC",
                    same_angle(a.lat_deg, b.lat)
                        && same_angle(a.lon_deg, b.lon)
                        && same_time(a.utc_time, b.fix_time)
                        && a.date
                            .map(|d| format!("{:04}-{:02}-{:02}", d.year, d.month, d.day))
                            == b.fix_date.map(|d| d.to_string())
                        && same_f32(a.speed_kn, b.speed_over_ground),
                ),
                (SentenceData::Gll(a), ::nmea::ParseResult::GLL(b)) => (
                    "GLL",
                    same_angle(a.lat_deg, b.latitude)
                        && same_angle(a.lon_deg, b.longitude)
                        && same_time(a.utc_time, b.fix_time),
                ),
                (SentenceData::Zda(a), ::nmea::ParseResult::ZDA(b)) => (
                    "ZDA",
                    same_time(a.utc_time, b.utc_time)
                        && a.date.map(|d| (d.year, d.month, d.day))
                            == b.year.zip(b.month).zip(b.day).map(|((y, m), d)| (y, m, d)),
                ),
                (SentenceData::Gst(a), ::nmea::ParseResult::GST(b)) => (
                    "GST",
                    same_time(a.utc_time, b.time)
                        && same_f32(a.sigma_lat_m, b.lat_sd)
                        && same_f32(a.sigma_lon_m, b.long_sd)
                        && same_f32(a.sigma_alt_m, b.alt_sd),
                ),
                (SentenceData::Vtg(a), ::nmea::ParseResult::VTG(b)) => (
                    "VTG",
                    same_f32(a.course_true_deg, b.true_course)
                        && same_f32(a.speed_kn, b.speed_over_ground),
                ),
                _ => continue,
            };
            *compared.entry(kind).or_default() += 1;
            if !ok {
                failures.push(format!(
                    "{}: {line}",
                    path.file_name().unwrap().to_string_lossy()
                ));
            }
        }
    }
    eprintln!("compared with the nmea crate: {compared:?}; rejected by it only: {only_ours:?}");
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
    for kind in ["GGA", "RMC", "GLL", "ZDA", "GST", "VTG"] {
        assert!(
            compared.get(kind).copied().unwrap_or(0) >= 10,
            "{kind} barely compared: {compared:?}"
        );
    }
}
