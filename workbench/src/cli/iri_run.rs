//! `roadscan-workbench iri RUN.mcap`: IRI per wheel path and segment from a run's
//! down-facing LMS400 scans (profiles by [`roadscan_workbench::wheel_path`]).

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::Context as _;
use serde::Serialize;

use roadscan_workbench::calibration::CalibrationChoice;
use roadscan_workbench::iri::{self, IriConfig, LeadIn};
use roadscan_workbench::wheel_path::{self, Config, PathSpec};

use super::iri::Args;

#[derive(Debug, Serialize)]
pub struct RunReport {
    pub file: String,
    pub segment_m: f64,
    pub profiles: Vec<ProfileReport>,
    pub mri_m_per_km: Option<f64>,
}

#[derive(Debug, Serialize)]
pub struct ProfileReport {
    pub name: String,
    pub offset_m: f64,
    pub width_m: f64,
    pub interval_m: f64,
    pub samples: usize,
    pub iri_m_per_km: Option<f64>,
    pub scan_lines: usize,
    pub dropouts: usize,
    pub mean_scan_spacing_m: Option<f64>,
    /// Continuous pieces (each with its own 11 m lead-in) and the gaps between them.
    pub pieces: Vec<[f64; 2]>,
    pub gaps: Vec<[f64; 2]>,
    pub filled_samples: usize,
    pub segments: Vec<SegmentReport>,
}

#[derive(Debug, Serialize)]
pub struct SegmentReport {
    pub start_m: f64,
    pub end_m: f64,
    pub iri_m_per_km: Option<f64>,
    pub coverage: f64,
}

/// `NAME:OFFSET_M:WIDTH_M` (offset left of the vehicle centre line).
pub fn parse_path(s: &str) -> Result<PathSpec, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [name, offset, width] = parts.as_slice() else {
        return Err(format!("expected NAME:OFFSET_M:WIDTH_M, got {s:?}"));
    };
    let num = |v: &str, what: &str| {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{what} in {s:?}: expected a number, got {v:?}"))
    };
    Ok(PathSpec {
        name: (*name).to_owned(),
        offset_m: num(offset, "offset")?,
        width_m: num(width, "width")?,
    })
}

/// The configuration of the run `input` read from `args.profile`: its calibration (or
/// `--survey`'s), the run arguments over it.
pub fn config(args: &Args, input: &wheel_path::RoughnessInput) -> anyhow::Result<Config> {
    let mut choice = match &args.survey {
        Some(p) => CalibrationChoice::from_survey_file(p)?,
        None => CalibrationChoice::default(),
    };
    choice.ticks_per_m = args.ticks_per_m;
    let mut cfg = Config::for_run(&args.profile, input, &choice)?;
    if !args.path.is_empty() {
        cfg.paths = args.path.clone();
    }
    cfg.interval_m = args.interval.unwrap_or(cfg.interval_m);
    cfg.start_m = args.origin.unwrap_or(0.0);
    cfg.max_gap_m = args.max_gap;
    Ok(cfg)
}

/// Reads the run and computes the report.
pub fn analyse(args: &Args) -> anyhow::Result<RunReport> {
    anyhow::ensure!(
        args.segment.is_finite() && args.segment > 0.0,
        "--segment must be a positive length in m, got {}",
        args.segment
    );
    let input = wheel_path::read(&args.profile)?;
    let cfg = config(args, &input)?;
    let profiles = wheel_path::extract(&input, &cfg)
        .with_context(|| format!("{}: wheel-path profiles", args.profile.display()))?;
    if profiles.iter().all(|p| p.pieces.is_empty()) {
        let dropouts: Vec<String> = profiles
            .iter()
            .map(|p| format!("{} {}/{}", p.path.name, p.dropouts, p.scan_lines))
            .collect();
        anyhow::bail!(
            "{}: no wheel-path profile of at least {} m (dropouts per path: {}); the LMS400 must \
             face the road and its calibrated mount match where it sits",
            args.profile.display(),
            cfg.min_piece_m,
            dropouts.join(", ")
        );
    }
    let iri_cfg = IriConfig {
        pre_smoothed: args.pre_smoothed,
        lead_in: if args.astm_start {
            LeadIn::ElevenMetres
        } else {
            LeadIn::ElevenMetresPlusInterval
        },
        ..IriConfig::default()
    };
    let mut reports = Vec::new();
    for p in &profiles {
        let r = wheel_path::iri_of(p, args.segment, &iri_cfg)?;
        reports.push(ProfileReport {
            name: p.path.name.clone(),
            offset_m: p.path.offset_m,
            width_m: p.path.width_m,
            interval_m: p.interval_m,
            samples: r.samples,
            iri_m_per_km: r.iri_m_per_km,
            scan_lines: p.scan_lines,
            dropouts: p.dropouts,
            mean_scan_spacing_m: p.mean_spacing_m,
            pieces: p.pieces.iter().map(|c| [c.start_m, c.end_m()]).collect(),
            gaps: p.gaps.iter().map(|g| [g.from_m, g.to_m]).collect(),
            filled_samples: p.pieces.iter().map(|c| c.filled).sum(),
            segments: r
                .segments
                .iter()
                .map(|s| SegmentReport {
                    start_m: s.start_m,
                    end_m: s.end_m,
                    iri_m_per_km: s.iri_m_per_km,
                    coverage: s.coverage,
                })
                .collect(),
        });
    }
    let mri = match reports.as_slice() {
        [l, r] => l
            .iri_m_per_km
            .zip(r.iri_m_per_km)
            .map(|(l, r)| iri::mri(l, r)),
        _ => None,
    };
    Ok(RunReport {
        file: args.profile.display().to_string(),
        segment_m: args.segment,
        profiles: reports,
        mri_m_per_km: mri,
    })
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let report = analyse(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", render(&report));
    }
    Ok(ExitCode::SUCCESS)
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.2}"))
}

fn render(r: &RunReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "RUN {}", r.file);
    let _ = writeln!(
        out,
        "INTERNATIONAL ROUGHNESS INDEX (IRI) from LMS400 wheel-path profiles"
    );
    for p in &r.profiles {
        let _ = writeln!(
            out,
            "IRI, {:<10} = {:>7} m/km  (offset {:+.2} m, band {:.2} m; {} scan lines, mean spacing {} m, {} dropouts; {} pieces, {} gaps)",
            p.name,
            opt(p.iri_m_per_km),
            p.offset_m,
            p.width_m,
            p.scan_lines,
            p.mean_scan_spacing_m.map_or("-".into(), |s| format!("{s:.3}")),
            p.dropouts,
            p.pieces.len(),
            p.gaps.len()
        );
    }
    let _ = writeln!(out, "IRI, average (MRI)  = {:>7} m/km", opt(r.mri_m_per_km));
    for p in &r.profiles {
        for g in &p.gaps {
            let _ = writeln!(
                out,
                "GAP {}: {:.2} – {:.2} m (not bridged)",
                p.name, g[0], g[1]
            );
        }
    }
    let _ = writeln!(out);
    let _ = write!(
        out,
        "SEGMENTS ({} m)\n{:>10} {:>10}",
        r.segment_m, "start_m", "end_m"
    );
    for p in &r.profiles {
        let _ = write!(out, " {:>10}", p.name);
    }
    let _ = writeln!(out);
    let n = r
        .profiles
        .iter()
        .map(|p| p.segments.len())
        .max()
        .unwrap_or(0);
    for j in 0..n {
        let Some(s) = r.profiles.iter().find_map(|p| p.segments.get(j)) else {
            continue;
        };
        let _ = write!(out, "{:>10.2} {:>10.2}", s.start_m, s.end_m);
        for p in &r.profiles {
            let seg = p.segments.get(j);
            let _ = write!(out, " {:>10}", opt(seg.and_then(|s| s.iri_m_per_km)));
            if let Some(s) = seg.filter(|s| s.coverage < 0.999) {
                let _ = write!(out, " ({:.0} %)", 100.0 * s.coverage);
            }
        }
        let _ = writeln!(out);
    }
    out
}
