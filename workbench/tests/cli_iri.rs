//! End to end: the `iri` verb on profile files, as the acceptance check calls it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn wb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_roadscan-workbench"))
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadscan-iri-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn shared_en(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../shared/data/iri/en13036-5/{name}"));
    assert!(p.exists(), "reference data missing: {}", p.display());
    p
}

/// The EN 13036-5 medium profile at 0.1 m, written like the acceptance check (x from dx, tab,
/// two decimals), gives the official 20 m values with ends 20, 40, … 1000.
#[test]
fn json_segments_match_official_en_values() {
    let text = std::fs::read_to_string(shared_en("medium_dx_50mm.txt")).unwrap();
    let rows: String = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .skip(1)
        .step_by(2)
        .map(|l| {
            let mut f = l.split_whitespace();
            let x: f64 = f.next().unwrap().parse().unwrap();
            format!("{x:.2}\t{}\n", f.next().unwrap())
        })
        .collect();
    let path = temp("medium_0.1.txt", &rows);
    let out = wb()
        .args(["iri"])
        .arg(&path)
        .args(["--segment", "20", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &v["profiles"][0];
    assert_eq!(p["samples"], 10000);
    assert!((p["interval_m"].as_f64().unwrap() - 0.1).abs() < 1e-12);
    let seg = p["segments"].as_array().unwrap();
    assert_eq!(seg.len(), 50);
    let expected = std::fs::read_to_string(shared_en("expected_iri20.csv")).unwrap();
    for line in expected.lines().filter(|l| l.starts_with("medium,0.1,")) {
        let f: Vec<&str> = line.split(',').collect();
        let j: usize = f[2].parse().unwrap();
        let end: f64 = f[4].parse().unwrap();
        let value: f64 = f[5].parse().unwrap();
        assert!((seg[j - 1]["end_m"].as_f64().unwrap() - end).abs() < 1e-6);
        assert!((seg[j - 1]["iri_m_per_km"].as_f64().unwrap() - value).abs() < 1e-4);
    }
    assert!(v["mri_m_per_km"].is_null(), "one wheel path has no MRI");
}

#[test]
fn two_wheel_paths_give_mri_hri_and_the_appendix_e_report() {
    let mut csv = String::from("distance_m,left_mm,right_mm\n");
    for i in 0..4000 {
        let x = i as f64 * 0.05;
        let _ = std::fmt::Write::write_fmt(
            &mut csv,
            format_args!("{x},{},{}\n", (x * 1.3).sin(), (x * 0.7).cos() * 2.0),
        );
    }
    let path = temp("pair.csv", &csv);
    let out = wb()
        .arg("iri")
        .arg(&path)
        .args(["--units", "in-per-mi"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "INPUT PROFILE DATA",
        "Number of samples          : 4000",
        "Sampling interval          : 0.050 m",
        "Input profile pre-smoothed : No",
        "IRI, left wheel track",
        "IRI, right wheel track",
        "IRI, average (MRI)",
        "in/mi",
        "Section length             =  199.95 metres",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let out = wb().arg("iri").arg(&path).arg("--json").output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (l, r) = (
        v["profiles"][0]["iri_m_per_km"].as_f64().unwrap(),
        v["profiles"][1]["iri_m_per_km"].as_f64().unwrap(),
    );
    assert!((v["mri_m_per_km"].as_f64().unwrap() - (l + r) / 2.0).abs() < 1e-12);
    assert!(v["hri_m_per_km"].as_f64().unwrap() <= v["mri_m_per_km"].as_f64().unwrap());
    assert_eq!(v["profiles"][0]["segments"].as_array().unwrap().len(), 2);
}

#[test]
fn run_input_and_bad_files_give_clear_errors() {
    let out = wb().args(["iri", "survey.mcap"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("survey.mcap"));
    let path = temp("bad.csv", "distance_m,elevation_mm\n0,1\n0.05,two\n");
    let out = wb().arg("iri").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv:3: field elevation_mm: expected a number, got \"two\""),
        "{err}"
    );
}
