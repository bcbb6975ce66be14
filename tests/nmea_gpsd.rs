//! NMEA decoding against gpsd's own decoding of real receiver logs (tests/data/gpsd-nmea).
//!
//! Each `.chk` echoes every sentence and then the reports gpsd emitted. gpsd merges a whole
//! cycle into one report, so a report field is matched against the sentences since the
//! previous report of the same class that carry that field (or, if none, the latest earlier
//! one). Only fields gpsd copies straight from a sentence are compared; gpsd's own estimates
//! (eph, climb, altHAE, magvar when modelled, …) are not.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roadscan::sensors::nav_decode::{decode_nav_to_json_lines, NavFormat};
use serde_json::Value;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gpsd-nmea")
}

fn logs() -> Vec<PathBuf> {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .expect("tests/data/gpsd-nmea must exist")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "log"))
        .collect();
    logs.sort();
    assert_eq!(logs.len(), 12, "expected the 12 gpsd NMEA logs");
    logs
}

fn decode(bytes: &[u8]) -> Vec<Value> {
    let mut out = Vec::new();
    decode_nav_to_json_lines(NavFormat::Nmea, bytes, &mut out).unwrap();
    String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

enum ChkLine {
    Sentence(Value),
    Report(Value),
}

/// The `.chk` as a sequence of decoded echoed sentences and gpsd reports.
fn read_chk(path: &Path) -> (Vec<ChkLine>, Vec<Value>) {
    let text = std::fs::read_to_string(path).unwrap();
    let echoed: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with('$') || l.starts_with('!'))
        .collect();
    let joined = echoed
        .iter()
        .map(|l| format!("{l}\r\n"))
        .collect::<String>();
    let mut decoded = decode(joined.as_bytes());
    let summary = decoded.pop().unwrap();
    assert_eq!(summary["type"], "summary");
    assert_eq!(
        decoded.len(),
        echoed.len(),
        "{}: one object per echoed sentence",
        path.display()
    );
    let mut it = decoded.clone().into_iter();
    let mut seq = Vec::new();
    for l in text.lines() {
        if l.starts_with('$') || l.starts_with('!') {
            seq.push(ChkLine::Sentence(it.next().unwrap()));
        } else if l.starts_with('{') {
            seq.push(ChkLine::Report(serde_json::from_str(l).unwrap()));
        }
    }
    (seq, decoded)
}

/// Values our decoding of `s` gives for gpsd report field `class.field`, if `s` carries it.
fn carried(class: &str, field: &str, s: &Value) -> Option<Value> {
    let kind = s["sentence"].as_str()?;
    let get = |k: &str| s.get(k).filter(|v| !v.is_null()).cloned();
    let void = s["status"] == "V";
    let no_fix = s["fix_quality"] == 0;
    match (class, field, kind) {
        ("TPV", "lat", "GGA" | "RMC" | "GLL") => get("lat_deg"),
        ("TPV", "lon", "GGA" | "RMC" | "GLL") => get("lon_deg"),
        ("TPV", "altMSL", "GGA") => get("alt_m"),
        ("TPV", "geoidSep", "GGA") => get("geoid_sep_m"),
        ("TPV", "dgpsAge", "GGA") => get("dgps_age_s"),
        ("TPV", "dgpsSta", "GGA") => get("dgps_station"),
        ("TPV", "speed", "RMC" | "VTG") => get("speed_mps"),
        ("TPV", "track", "RMC" | "VTG") => get("course_deg"),
        ("TPV", "mode", "GSA") => get("fix_mode"),
        // gpsd status from GGA quality [shared/data/nav/README.md: 1 GPS, 2 DGPS, 3 RTK fixed,
        // 4 RTK float, 5 DR]; quality 0 leaves status out.
        ("TPV", "status", "GGA") => match get("fix_quality")?.as_u64()? {
            q @ (1 | 2) => Some(q.into()),
            4 => Some(3.into()),
            5 => Some(4.into()),
            6 => Some(5.into()),
            _ => None,
        },
        ("TPV", "mode", "RMC" | "GLL") if void => Some(1.into()),
        ("TPV", "mode", "GGA") if no_fix => Some(1.into()),
        ("TPV", "time", "RMC" | "ZDA") => get("utc").or_else(|| get("utc_time")),
        ("TPV", "time", "GGA" | "GLL") | ("GST", "time", "GST") => get("utc_time"),
        ("SKY", "hdop", "GSA" | "GGA") => get("hdop"),
        ("SKY", "pdop", "GSA") => get("pdop"),
        ("SKY", "vdop", "GSA") => get("vdop"),
        // gpsd merges the per-constellation GSA lists itself; GGA's count is the straight field.
        ("SKY", "uSat", "GGA") => get("satellites"),
        ("GST", "rms", "GST") => get("rms"),
        ("GST", "major", "GST") => get("sigma_major_m"),
        ("GST", "minor", "GST") => get("sigma_minor_m"),
        ("GST", "orient", "GST") => get("orientation_deg"),
        ("GST", "lat", "GST") => get("sigma_lat_m"),
        ("GST", "lon", "GST") => get("sigma_lon_m"),
        ("GST", "alt", "GST") => get("sigma_alt_m"),
        _ => None,
    }
}

/// Half a unit in the last decimal gpsd prints for the field (plus float slack).
fn tolerance(class: &str, field: &str) -> f64 {
    match (class, field) {
        ("TPV", "lat" | "lon") => 0.5e-9 + 1e-12,
        ("TPV", "altMSL" | "track") => 0.5e-4 + 1e-9,
        ("TPV", "speed" | "geoidSep") | ("GST", _) => 0.5e-3 + 1e-9,
        ("TPV", "dgpsAge") => 0.05 + 1e-9,
        ("SKY", _) => 0.5e-2 + 1e-9,
        _ => 0.0,
    }
}

fn matches(class: &str, field: &str, want: &Value, got: &Value) -> bool {
    if field == "time" {
        let (Some(w), Some(g)) = (want.as_str(), got.as_str()) else {
            return false;
        };
        // A sentence without a date gives hh:mm:ss.fff; gpsd adds its remembered date.
        return if g.contains('T') {
            w == g
        } else {
            w.split('T').nth(1) == Some(&format!("{g}Z"))
        };
    }
    match (want.as_f64(), got.as_f64()) {
        (Some(w), Some(g)) => (w - g).abs() <= tolerance(class, field),
        _ => false,
    }
}

const FIELDS: &[(&str, &str)] = &[
    ("TPV", "time"),
    ("TPV", "lat"),
    ("TPV", "lon"),
    ("TPV", "altMSL"),
    ("TPV", "geoidSep"),
    ("TPV", "speed"),
    ("TPV", "track"),
    ("TPV", "mode"),
    ("TPV", "status"),
    ("TPV", "dgpsAge"),
    ("TPV", "dgpsSta"),
    ("SKY", "hdop"),
    ("SKY", "pdop"),
    ("SKY", "vdop"),
    ("SKY", "uSat"),
    ("GST", "time"),
    ("GST", "rms"),
    ("GST", "major"),
    ("GST", "minor"),
    ("GST", "orient"),
    ("GST", "lat"),
    ("GST", "lon"),
    ("GST", "alt"),
];

#[derive(Default)]
struct Tally {
    matched: u64,
    /// gpsd gave the field but no sentence in reach carries it (gpsd computed or remembered it).
    not_carried: u64,
    mismatches: Vec<String>,
}

fn compare_log(chk: &Path, tally: &mut BTreeMap<(&'static str, &'static str), Tally>) {
    let (seq, _) = read_chk(chk);
    let mut sentences: Vec<&Value> = Vec::new();
    let mut last_report_at: BTreeMap<String, usize> = BTreeMap::new();
    for line in &seq {
        match line {
            ChkLine::Sentence(s) => sentences.push(s),
            ChkLine::Report(r) => {
                let class = r["class"].as_str().unwrap_or_default().to_owned();
                let since = last_report_at.get(&class).copied().unwrap_or(0);
                for &(c, f) in FIELDS {
                    let Some(want) = r.get(f).filter(|_| c == class) else {
                        continue;
                    };
                    let window = &sentences[since..];
                    let mut candidates: Vec<Value> =
                        window.iter().filter_map(|s| carried(c, f, s)).collect();
                    // Fields gpsd also derives from its own state (satellite "used" flags,
                    // fix mode) are compared only with the sentence that triggered the report.
                    let state_derived = matches!((c, f), ("SKY", "uSat") | ("TPV", "mode"));
                    if state_derived {
                        candidates = sentences
                            .last()
                            .and_then(|s| carried(c, f, s))
                            .into_iter()
                            .collect();
                    }
                    // While the receiver reports no fix gpsd keeps its own clock of the last fix.
                    let no_fix = window
                        .iter()
                        .any(|s| s["status"] == "V" || s["fix_quality"] == 0);
                    if (c, f) == ("TPV", "time") && no_fix {
                        candidates.clear();
                    } else if candidates.is_empty() && !state_derived {
                        candidates.extend(sentences.iter().rev().find_map(|s| carried(c, f, s)));
                    }
                    let t = tally.entry((c, f)).or_default();
                    if candidates.is_empty() {
                        t.not_carried += 1;
                    } else if candidates.iter().any(|g| matches(c, f, want, g)) {
                        t.matched += 1;
                    } else {
                        t.mismatches.push(format!(
                            "{}: {c}.{f} gpsd {want} vs decoded {candidates:?}",
                            chk.file_name().unwrap().to_string_lossy()
                        ));
                    }
                }
                last_report_at.insert(class, sentences.len());
            }
        }
    }
}

#[test]
fn log_decoding_gives_the_sentences_gpsd_echoed() {
    for log in logs() {
        let mut decoded = decode(&std::fs::read(&log).unwrap());
        let summary = decoded.pop().unwrap();
        let (_, echoed) = read_chk(&log.with_extension("log.chk"));
        assert_eq!(decoded, echoed, "{}", log.display());
        assert_eq!(summary["checksum_errors"], 0, "{}", log.display());
        assert_eq!(summary["decode_errors"], 0, "{}", log.display());
        assert!(summary["comment_lines"].as_u64().unwrap() >= 5);
    }
}

#[test]
fn report_fields_match_gpsd() {
    let mut tally = BTreeMap::new();
    for log in logs() {
        compare_log(&log.with_extension("log.chk"), &mut tally);
    }
    let mut problems = Vec::new();
    for ((c, f), t) in &tally {
        eprintln!(
            "{c}.{f}: {} matched, {} not carried by a sentence, {} mismatched",
            t.matched,
            t.not_carried,
            t.mismatches.len()
        );
        // gpsd raises a GSA 2-D mode to 3-D when GGA gives an altitude: informative only.
        if (*c, *f) != ("TPV", "mode") {
            problems.extend(t.mismatches.iter().take(5).cloned());
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    for key in [
        ("TPV", "lat"),
        ("TPV", "time"),
        ("TPV", "altMSL"),
        ("TPV", "speed"),
        ("SKY", "hdop"),
        ("GST", "rms"),
    ] {
        assert!(
            tally[&key].matched > 20,
            "{key:?} must be checked on real reports"
        );
    }
}

#[test]
fn corrupted_checksum_is_an_error_not_a_fix() {
    let log = std::fs::read(data_dir().join("nmea-rtk.log")).unwrap();
    let text = String::from_utf8(log).unwrap();
    let good = decode(text.as_bytes());
    // Change one latitude digit in the first GGA: the checksum no longer matches.
    let corrupted = text.replacen("4134.49821229", "4134.49821228", 1);
    let bad = decode(corrupted.as_bytes());
    let summary = bad.last().unwrap();
    assert_eq!(summary["checksum_errors"], 1);
    let errors: Vec<&Value> = bad.iter().filter(|v| v["type"] == "error").collect();
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0]["kind"], "checksum");
    assert!(errors[0]["raw"].as_str().unwrap().contains("4134.49821228"));
    assert_eq!(good.len(), bad.len());
    let fixes = |v: &[Value]| v.iter().filter(|o| o["lat_deg"].is_number()).count();
    assert_eq!(fixes(&good), fixes(&bad) + 1);
}
