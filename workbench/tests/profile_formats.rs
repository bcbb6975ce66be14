//! Profile formats: write → read round trips and IRI invariance across formats.

use std::path::Path;

use roadscan_workbench::iri::{self, IriConfig};
use roadscan_workbench::profile::{self, csv, erd, Format, Profile, ReadOptions, Spacing, Track};

fn two_track() -> Profile {
    let n = 1234;
    let dx = 0.125;
    let left = (0..n)
        .map(|i| (i as f64 * 0.37).sin() * 3.0 + i as f64 * 0.01)
        .collect();
    let right = (0..n)
        .map(|i| (i as f64 * 0.11).cos() * 1.7 - 1e-3 * i as f64)
        .collect();
    Profile {
        start_m: 478.0,
        interval_m: dx,
        tracks: vec![
            Track {
                name: "left".into(),
                elevation_mm: left,
            },
            Track {
                name: "right".into(),
                elevation_mm: right,
            },
        ],
        spacing: Spacing::Uniform,
    }
}

#[test]
fn csv_round_trip_is_exact() {
    let p = two_track();
    let text = csv::write(&p);
    assert!(text.starts_with("distance_m,left_mm,right_mm\n478,"));
    let back = profile::parse(
        &text,
        Format::Csv,
        Path::new("rt.csv"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(back.tracks, p.tracks);
    assert_eq!(back.start_m, p.start_m);
    assert!((back.interval_m - p.interval_m).abs() < 1e-12);
    assert_eq!(back.spacing, Spacing::Uniform);
}

#[test]
fn erd_round_trip_is_exact() {
    let p = two_track();
    let text = erd::write(&p, "round trip");
    assert!(text.starts_with("ERDFILEV2.00\n      2,   1234,"));
    assert_eq!(profile::detect(Path::new("x.dat"), &text), Format::Erd);
    let back = profile::parse(
        &text,
        Format::Erd,
        Path::new("rt.erd"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(
        back,
        Profile {
            spacing: Spacing::Declared,
            ..p
        }
    );
}

#[test]
fn iri_is_the_same_from_every_format() {
    let p = two_track();
    let cfg = IriConfig::default();
    let direct = iri::simulate(&p.tracks[1].elevation_mm, p.interval_m, &cfg)
        .unwrap()
        .iri_m_per_km();
    let columns: String = (0..p.samples())
        .map(|i| {
            format!(
                "{}\t{}\t{}\n",
                p.start_m + i as f64 * p.interval_m,
                p.tracks[0].elevation_mm[i],
                p.tracks[1].elevation_mm[i]
            )
        })
        .collect();
    for (text, format) in [
        (csv::write(&p), Format::Csv),
        (erd::write(&p, "t"), Format::Erd),
        (columns, Format::Columns),
    ] {
        let back = profile::parse(&text, format, Path::new("f"), &ReadOptions::default()).unwrap();
        let got = iri::simulate(&back.tracks[1].elevation_mm, back.interval_m, &cfg)
            .unwrap()
            .iri_m_per_km();
        assert!((got - direct).abs() < 1e-12, "{format:?}");
        assert_eq!(back.tracks[1].name, "right");
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = profile::read(Path::new("/nonexistent/p.csv"), &ReadOptions::default()).unwrap_err();
    assert!(err.to_string().starts_with("/nonexistent/p.csv: "), "{err}");
}
