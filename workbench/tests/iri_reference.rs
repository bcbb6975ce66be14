//! IRI against published and independently computed reference values (shared/data/iri).
//!
//! EN 13036-5 data carry no licence, so they are read from ../shared/data/iri relative to the
//! repository (CARGO_MANIFEST_DIR/../../shared); a missing file fails the test with its path.
//! The Šroubek–Šorel profile (MIT) is copied under tests/data/iri/sorel-iri with its licence.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use roadscan_workbench::iri::{self, IriConfig, LeadIn};
use roadscan_workbench::profile::{self, Format, ReadOptions};

fn shared_iri() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/iri")
}

fn read_text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!(
            "reference data missing: {} ({e}); it lives in /work/shared/data/iri",
            path.display()
        )
    })
}

fn read_columns(path: &Path) -> profile::Profile {
    let text = read_text(path);
    profile::parse(&text, Format::Columns, path, &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The EN profile at 0.05 m and the two derivations of shared/data/iri/README.md §1: every
/// second row for 0.1 m; linear interpolation of the 0.1 m series at 0.125 m steps.
fn en_profile(name: &str, dx: f64) -> (Vec<f64>, Vec<f64>) {
    let p = read_columns(&shared_iri().join(format!("en13036-5/{name}_dx_50mm.txt")));
    let y = &p.tracks[0].elevation_mm;
    let x: Vec<f64> = (0..y.len())
        .map(|i| p.start_m + i as f64 * p.interval_m)
        .collect();
    if dx == 0.05 {
        return (x, y.clone());
    }
    let x1: Vec<f64> = (0..y.len() / 2).map(|i| (i + 1) as f64 * 0.1).collect();
    let y1: Vec<f64> = y.iter().skip(1).step_by(2).copied().collect();
    if dx == 0.1 {
        return (x1, y1);
    }
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut j = 0;
    for i in 1..=8000 {
        let t = i as f64 * 0.125;
        while j + 2 < x1.len() && x1[j + 1] < t - 1e-12 {
            j += 1;
        }
        let f = (t - x1[j]) / (x1[j + 1] - x1[j]);
        xs.push(t);
        ys.push(y1[j] + f * (y1[j + 1] - y1[j]));
    }
    (xs, ys)
}

fn expected_en() -> Vec<(String, f64, usize, f64, f64)> {
    let text = read_text(&shared_iri().join("en13036-5/expected_iri20.csv"));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].to_string(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[4].parse().unwrap(),
                f[5].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn en13036_5_twenty_metre_segments_at_all_three_intervals() {
    let expected = expected_en();
    assert_eq!(expected.len(), 300);
    let cfg = IriConfig::default();
    let mut worst: HashMap<String, f64> = HashMap::new();
    for name in ["low", "medium"] {
        for dx in [0.05, 0.1, 0.125] {
            let (x, y) = en_profile(name, dx);
            assert!((x[0] - dx).abs() < 1e-12);
            let run = iri::simulate(&y, dx, &cfg).unwrap();
            let seg = run.segments(20.0, 0.0, *x.last().unwrap()).unwrap();
            assert_eq!(seg.len(), 50, "{name} {dx}");
            for (p, edx, number, end_m, value) in
                expected.iter().filter(|e| e.0 == name && e.1 == dx)
            {
                let s = &seg[number - 1];
                assert!(
                    (s.end_m - end_m).abs() < 1e-9,
                    "{p} {edx}: end {} vs {end_m}",
                    s.end_m
                );
                let err = (s.iri_m_per_km - value).abs();
                assert!(
                    err < 1e-6, // published to 6 decimals; the brief asks 1e-4
                    "{p} dx {edx} segment {number}: {} vs {value}",
                    s.iri_m_per_km
                );
                let w = worst.entry(format!("{p} {edx}")).or_default();
                *w = w.max(err);
            }
        }
    }
    eprintln!("EN 13036-5 worst 20 m error per profile/interval (m/km): {worst:?}");
}

#[test]
fn en13036_5_whole_profiles_mri_and_hri() {
    let cfg = IriConfig::default();
    // Whole-profile values (README §1, computed independently; = count-weighted mean of the
    // official 20 m values).
    let whole = [
        ("low", 0.05, 0.802448),
        ("low", 0.1, 0.794881),
        ("low", 0.125, 0.797639),
        ("medium", 0.05, 2.274295),
        ("medium", 0.1, 2.256336),
        ("medium", 0.125, 2.257220),
    ];
    for (name, dx, value) in whole {
        let (_, y) = en_profile(name, dx);
        let got = iri::simulate(&y, dx, &cfg).unwrap().iri_m_per_km();
        assert!((got - value).abs() < 1e-6, "{name} {dx}: {got} vs {value}");
    }
    let (_, l) = en_profile("low", 0.05);
    let (_, r) = en_profile("medium", 0.05);
    let il = iri::simulate(&l, 0.05, &cfg).unwrap().iri_m_per_km();
    let ir = iri::simulate(&r, 0.05, &cfg).unwrap().iri_m_per_km();
    assert!((iri::mri(il, ir) - 1.538372).abs() < 1e-6);
    let h = iri::hri(&l, &r, 0.05, &cfg).unwrap().iri_m_per_km();
    assert!((h - 1.227254).abs() < 1e-6, "HRI {h}");
}

#[test]
fn en13036_5_astm_start_changes_only_the_first_segments() {
    let cfg = IriConfig {
        lead_in: LeadIn::ElevenMetres,
        ..IriConfig::default()
    };
    let expected = expected_en();
    let (x, y) = en_profile("medium", 0.05);
    let seg = iri::simulate(&y, 0.05, &cfg)
        .unwrap()
        .segments(20.0, 0.0, *x.last().unwrap())
        .unwrap();
    for (_, _, number, _, value) in expected.iter().filter(|e| e.0 == "medium" && e.1 == 0.05) {
        let tol = if *number <= 2 { 0.01 } else { 1e-4 };
        assert!(
            (seg[number - 1].iri_m_per_km - value).abs() < tol,
            "segment {number}"
        );
    }
}

#[test]
fn wtp46_bump_running_iri() {
    let path = shared_iri().join("wtp46/bump_dx0.25.csv");
    let p = profile::read(&path, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.interval_m, 0.25);
    let run = iri::simulate(
        &p.tracks[0].elevation_mm,
        p.interval_m,
        &IriConfig::default(),
    )
    .unwrap();
    let running = iri::cumulative(&run.rs_m_per_km);
    let text = read_text(&shared_iri().join("wtp46/expected_cumulative_iri.csv"));
    let mut worst = 0.0_f64;
    let mut n = 0;
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let (station, official) = (f[0], f[1]);
        let i = (station / 0.25).round() as usize; // mean of the first s/dx RS values
        let got = running[i - 1];
        // The table is printed to 5 decimals.
        assert!(
            (got - official).abs() < 1e-4,
            "station {station}: {got} vs {official}"
        );
        worst = worst.max((got - official).abs());
        n += 1;
    }
    assert_eq!(n, 120);
    eprintln!("WTP-46 worst running-IRI error {worst:.2e} m/km over {n} stations");
}

fn sine(length_m: f64, dx: f64, amplitude_mm: f64) -> Vec<f64> {
    let n = (1000.0 / dx).round() as usize;
    (0..=n)
        .map(|i| amplitude_mm * (std::f64::consts::TAU * i as f64 * dx / length_m).sin())
        .collect()
}

#[test]
fn sine_windows_match_the_closed_form() {
    let text = read_text(&shared_iri().join("synthetic/sine_expected.csv"));
    let cfg = IriConfig {
        lead_in: LeadIn::ElevenMetres,
        ..IriConfig::default()
    };
    let mut worst = 0.0_f64;
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let (l, dx, a, k, w0, w1, exact, whole) = (f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7]);
        assert_eq!(iri::base_samples(dx, false) as f64, k);
        let run = iri::simulate(&sine(l, dx, a), dx, &cfg).unwrap();
        let (i0, i1) = ((w0 / dx).round() as usize, (w1 / dx).round() as usize);
        let window = &run.rs_m_per_km[i0..i1];
        let got = window.iter().sum::<f64>() / window.len() as f64;
        let rel = (got - exact).abs() / exact;
        assert!(rel < 1e-6, "L {l} dx {dx}: {got} vs {exact}");
        worst = worst.max(rel);
        // Whole-profile value is printed to 6 decimals.
        assert!(
            (run.iri_m_per_km() - whole).abs() < 2e-6,
            "whole L {l} dx {dx}"
        );
    }
    eprintln!("sine window worst relative error {worst:.2e}");
}

/// Steady-state IRI per mm of amplitude against the gain-curve table, both with and without
/// the 250 mm average (long profiles at dx = 0.025 m approach the continuous-time limit).
#[test]
fn gain_curve_for_sines() {
    let text = read_text(&shared_iri().join("synthetic/iri_gain_curve.csv"));
    let dx = 0.01;
    let mut worst = 0.0_f64;
    for (row, line) in text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .enumerate()
    {
        if row % 10 != 0 {
            continue; // a spread of wavelengths keeps the test fast
        }
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let (l, gain, no_ma, ma) = (f[0], f[1], f[2], f[3]);
        // IRI of a unit sine without the average is (2/π)(2π/L)|H| = 4|H|/L (m/km per mm).
        assert!(
            (4.0 * gain / l - no_ma).abs() < 1e-6 + 1e-5 * no_ma,
            "L {l}: table identity"
        );
        // Integer number of periods in the window removes the phase-averaging error.
        let periods = (400.0 / l).floor().max(1.0);
        let len = periods * l;
        let n = (300.0 + len + 1.0) / dx;
        let y: Vec<f64> = (0..n as usize)
            .map(|i| (std::f64::consts::TAU * i as f64 * dx / l).sin())
            .collect();
        for (pre_smoothed, expected) in [(true, no_ma), (false, ma)] {
            let cfg = IriConfig {
                pre_smoothed,
                ..IriConfig::default()
            };
            // Base at dx = 0.01: k = 25 samples = 0.25 m exactly.
            let run = iri::simulate(&y, dx, &cfg).unwrap();
            let (i0, i1) = ((200.0 / dx) as usize, ((200.0 + len) / dx) as usize);
            let w = &run.rs_m_per_km[i0..i1];
            let got = w.iter().sum::<f64>() / w.len() as f64;
            // Discretisation at 0.01 m against the continuous limit: within 0.5 % down to 0.5 m.
            worst = worst.max((got - expected).abs() / expected);
            assert!(
                (got - expected).abs() < 3e-3 * expected + 1e-5,
                "L {l} smoothed {pre_smoothed}: {got} vs {expected}"
            );
        }
    }
    eprintln!("gain curve worst relative error {worst:.2e}");
}

#[test]
fn sorel_profile_1_segments_and_whole() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/iri/sorel-iri");
    let path = dir.join("profile_1.txt");
    let text = read_text(&path);
    let opts = ReadOptions {
        column_unit: Some(profile::LengthUnit::M),
        ..ReadOptions::default()
    };
    let p = profile::parse(&text, Format::Columns, &path, &opts).unwrap();
    assert_eq!(p.interval_m, 0.25);
    assert_eq!(p.segment_origin_m(), 478.0);
    let expected = read_text(&shared_iri().join("sorel-iri/expected_profile_1.csv"));
    for (lead_in, column) in [
        (LeadIn::ElevenMetresPlusInterval, 5),
        (LeadIn::ElevenMetres, 6),
    ] {
        let cfg = IriConfig {
            lead_in,
            ..IriConfig::default()
        };
        let run = iri::simulate(&p.tracks[0].elevation_mm, p.interval_m, &cfg).unwrap();
        for line in expected.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let value: f64 = f[column].parse().unwrap();
            let slopes: usize = f[4].parse().unwrap();
            if f[0] == "whole" {
                assert_eq!(run.rs_m_per_km.len(), slopes);
                assert!(
                    (run.iri_m_per_km() - value).abs() < 2e-6,
                    "whole {lead_in:?}"
                );
                continue;
            }
            let length: f64 = f[0].parse().unwrap();
            let number: usize = f[1].parse().unwrap();
            let seg = run
                .segments(length, p.segment_origin_m(), p.end_m())
                .unwrap();
            let s = &seg[number - 1];
            assert_eq!(s.slopes, slopes);
            assert!((s.start_m - f[2].parse::<f64>().unwrap()).abs() < 1e-9);
            assert!(
                (s.iri_m_per_km - value).abs() < 2e-6,
                "{length} m segment {number} {lead_in:?}: {} vs {value}",
                s.iri_m_per_km
            );
        }
    }
}

/// The irregular profile 2 is detected as such; resampled linearly to 0.25 m it loses about
/// 6.5 % of the IRI (README §3: 3.118 against 3.335), which is why resampling is flagged.
#[test]
fn sorel_profile_2_is_irregular() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/iri/sorel-iri/profile_2.txt");
    let text = read_text(&path);
    let opts = ReadOptions {
        column_unit: Some(profile::LengthUnit::M),
        ..ReadOptions::default()
    };
    let err = profile::parse(&text, Format::Columns, &path, &opts).unwrap_err();
    assert!(
        matches!(err, profile::ProfileError::NonUniform { .. }),
        "{err}"
    );
    let opts = ReadOptions {
        resample: true,
        interval_m: Some(0.25),
        ..opts
    };
    let p = profile::parse(&text, Format::Columns, &path, &opts).unwrap();
    assert_eq!(p.spacing, profile::Spacing::Resampled);
    let got = iri::simulate(&p.tracks[0].elevation_mm, 0.25, &IriConfig::default())
        .unwrap()
        .iri_m_per_km();
    assert!((got - 3.118).abs() < 5e-3, "{got}");
}
