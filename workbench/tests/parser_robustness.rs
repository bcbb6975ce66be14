//! Bad input never panics: arbitrary text through every reader gives a profile or an error, and
//! IRI is linear in the heights and blind to offset and grade (ASTM lead-in).

use std::path::Path;

use proptest::prelude::*;
use roadscan_workbench::iri::{self, IriConfig, LeadIn};
use roadscan_workbench::profile::{self, Format, ReadOptions};

fn lines() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        "[-0-9.eE, \t]{0,30}",
        Just("distance_m,left_mm,right_mm".to_string()),
        Just("ERDFILEV2.00".to_string()),
        Just("      2,      3,     -1,      1,      5,       0.0250,     -1,".to_string()),
        Just("UNITSNAMmm      in".to_string()),
        Just("END".to_string()),
        "\\PC{0,20}",
    ];
    prop::collection::vec(line, 0..12).prop_map(|v| v.join("\n"))
}

proptest! {
    #[test]
    fn readers_never_panic(text in lines(), resample in any::<bool>(), dx in prop::option::of(-1.0f64..1.0)) {
        let opts = ReadOptions { resample, interval_m: dx, ..ReadOptions::default() };
        for format in [Format::Csv, Format::Erd, Format::Columns] {
            if let Ok(p) = profile::parse(&text, format, Path::new("fuzz"), &opts) {
                prop_assert!(p.interval_m > 0.0);
                let n = p.samples();
                prop_assert!(p.tracks.iter().all(|t| t.elevation_mm.len() == n));
                for t in &p.tracks {
                    let _ = iri::simulate(&t.elevation_mm, p.interval_m, &IriConfig::default());
                }
            }
        }
    }

    #[test]
    fn iri_is_linear_and_ignores_offset_and_grade(
        heights in prop::collection::vec(-20.0f64..20.0, 300..600),
        scale in -5.0f64..5.0,
        offset in -1e4f64..1e4,
        grade_mm_per_m in -80.0f64..80.0,
    ) {
        let dx = 0.1;
        let cfg = IriConfig { lead_in: LeadIn::ElevenMetres, ..IriConfig::default() };
        let base = iri::simulate(&heights, dx, &cfg).unwrap().iri_m_per_km();
        let scaled: Vec<f64> = heights.iter().map(|h| h * scale).collect();
        let got = iri::simulate(&scaled, dx, &cfg).unwrap().iri_m_per_km();
        prop_assert!((got - scale.abs() * base).abs() <= 1e-9 * (1.0 + base * scale.abs()));
        let tilted: Vec<f64> = heights
            .iter()
            .enumerate()
            .map(|(i, h)| h + offset + grade_mm_per_m * dx * i as f64)
            .collect();
        let got = iri::simulate(&tilted, dx, &cfg).unwrap().iri_m_per_km();
        prop_assert!((got - base).abs() <= 1e-7 * (1.0 + base + grade_mm_per_m.abs()), "{got} vs {base}");
    }
}
