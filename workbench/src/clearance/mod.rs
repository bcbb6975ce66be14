//! Vertical clearance per structure and lane [thesis §4.5].
//!
//! In each cross-section, the clearance of a lane is the lowest overhead surface within the
//! lane's boundaries, measured from the road; per structure and lane the result is the
//! minimum over all cross-sections, with its chainage from the structure's entrance, its
//! offset from the left border, the scanner that saw it and an uncertainty. The LMS400's
//! denser, more precise scans give the minimum where they reach (up to 3 m above it); the
//! LMS111 everywhere else.
//!
//! Noise: a lane's value in one scan is the lowest mean of [`WINDOW`] neighbouring beams, not
//! the lowest beam, so that the minimum over thousands of scans is not the noise's tail.
//!
//! Sampling ([`sampling`]): a minimum the scans cannot establish — a member shorter than the
//! scan spacing, thinner than a window, at an unseen lane edge — makes the lane incomplete,
//! its value an upper bound, with the speed that would have sufficed.

pub mod marks;
pub mod passes;
pub mod refine;
pub mod road;
pub mod sampling;
pub mod spot;
pub mod structures;

use rayon::prelude::*;
use serde::Serialize;

use crate::calibration::range_bias::corrects_point;
use crate::inventory::lanes::{layout, LaneLayout};
use crate::inventory::numbering::{number, vehicle_lane_at, Numbering};
use crate::survey::{OverheadPoint, ScannerErrors, Section, Survey};
use road::{RoadLine, RoadReference};
use roadscan::monitor::spot::LMS111_SPOT;
use structures::Structure;

/// Beams averaged for one height, per scanner.
pub const WINDOW: usize = 5;
/// Minima closer than this are equal (about the refined estimate's noise), m.
const TIE_LMS111_M: f64 = 0.004;
const TIE_LMS400_M: f64 = 0.001;
/// Lateral search beyond the lanes for structure detection, m.
const DETECT_MARGIN_M: f64 = 0.0;
/// Sections before and after a structure used for its lane layout, m.
const LAYOUT_CONTEXT_M: f64 = 30.0;

/// Which scanner measured a minimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scanner {
    Lms111,
    Lms400,
}

impl Scanner {
    pub fn name(self) -> &'static str {
        match self {
            Scanner::Lms111 => "lms111",
            Scanner::Lms400 => "lms400",
        }
    }
}

/// One lane's clearance under one structure (keys as in the emulator's truth file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneClearance {
    /// From the left, from 1.
    pub lane: u32,
    pub min_clearance_m: f64,
    /// From the structure's entrance, m.
    pub chainage_m: f64,
    pub offset_from_left_border_m: f64,
    pub vehicle_lane: bool,
    /// A 2σ bound of the error of `min_clearance_m` ([`uncertainty_m`]); at least the lane's
    /// tolerance where the sampling limits it ([`sampling`]), m.
    pub uncertainty_m: f64,
    pub scanner: Scanner,
    /// Clearance ≥ the required clearance; `None` when none was given.
    pub pass: Option<bool>,
    /// Offsets from the left border between which the lane's overhead was seen, m.
    pub coverage_m: [f64; 2],
    /// The scanners saw the overhead across the whole lane (to within [`COVER_SLACK_M`] of
    /// each edge). When not (the LMS111 loses dark targets met obliquely: 18 m at 10 % remission, ∝ √(ρ·cos i),
    /// thesis §4.5), the clearance is the minimum over the part seen only: an upper bound.
    pub complete: bool,
    /// Every stretch of the lane, `[from, to]` in chainage from the entrance, whose clearance
    /// is within the measurement's resolution of the minimum (a difference not significant at
    /// 95 % given the statistical and point-density parts of `uncertainty_m`), the reported
    /// one included, m, in chainage order. Identical cross
    /// beams give several short ones, a flat or cambered deck one long one: the minimum is
    /// anywhere in them (`chainage_m` is the first lowest measured) and a surveyor checks
    /// them all.
    pub equal_minima_m: Vec<[f64; 2]>,
    /// The lane lies where the layout saw lines or boundaries; `false`: placed from the
    /// survey's lane count beside what was seen (its edges predicted at the lane width).
    pub lane_seen: bool,
    /// The run this lane's value comes from, when several passes were merged
    /// ([`passes::merge`]); `None` for one run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub run: Option<String>,
    /// Why the lane is not `complete` (empty when it is): what the scans could not
    /// establish ([`sampling`]).
    pub limits: Vec<SamplingLimit>,
    /// Where the minimum may lie between scans (a member seen by one scan or too thin for
    /// the windows): the speed at which two scans would have met it, km/h.
    pub sufficient_speed_kmh: Option<f64>,
}

impl SamplingLimit {
    /// In words, for the notes under the table.
    pub fn describe(self) -> &'static str {
        match self {
            SamplingLimit::Coverage => "not seen across the whole lane",
            SamplingLimit::OneScan => "its lowest member met by one scan only",
            SamplingLimit::ThinMember => "a member too thin for the beam windows",
            SamplingLimit::OtherScannerBlind => {
                "part of the lane seen only by a scanner that does not resolve its lowest member"
            }
            SamplingLimit::OpenEdge => "its lowest point at a lane edge beyond the last echo",
        }
    }
}

/// What keeps a lane's minimum from being established ([`sampling`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplingLimit {
    /// The overhead was not seen across the whole lane.
    Coverage,
    /// The lowest level was seen in one scan only, never again by a consecutive scan at the
    /// same place: a member shorter than the scan spacing along the road.
    OneScan,
    /// Echoes lower than the minimum by more than the noise allows, in runs too narrow for a
    /// window: a member narrower than the windows across the road (a pole, a cable).
    ThinMember,
    /// The other scanner alone sees part of the lane but does not resolve the minimum's
    /// feature where the reporting one saw it: its part may hide the like.
    OtherScannerBlind,
    /// The lowest point lies at an edge of what was seen, the lane going on unseen.
    OpenEdge,
}

/// One structure's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureClearance {
    pub name: String,
    pub kind: structures::Kind,
    /// Entrance chainage on the run, m.
    pub from_m: f64,
    pub length_m: f64,
    pub lane_count: usize,
    pub lanes: Vec<LaneClearance>,
    /// The operator marked it during the run ([`marks`]).
    pub marked: bool,
    /// A clearance was measured in at least one lane; `false` for a structure the operator
    /// marked where the echoes are too few to measure ("marked, not measured").
    pub measured: bool,
    /// Where the lane numbers come from ([`Numbering`]: the left border seen, the survey's
    /// `vehicle_lane`, …).
    pub numbering: Numbering,
    /// Lanes of the road (by the numbering and the survey's lane count) with no overhead echo
    /// at all: not observed, so not in `lanes`.
    pub lanes_not_observed: Vec<u32>,
    /// Disagreements between the numbering's sources, in words.
    pub numbering_notes: Vec<String>,
}

/// A lane's minimum and the separate candidates it was chosen from.
#[derive(Debug, Clone, PartialEq)]
struct LaneMinimum {
    best: Candidate,
    candidates: Vec<Candidate>,
    /// Each scan's lowest window in the lane, `(h, y, spacing)`, index-aligned with the scans.
    per_scan: Vec<Option<(f64, f64, f64)>>,
}

/// A candidate minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Candidate {
    h_m: f64,
    y_m: f64,
    chainage_m: f64,
    spacing_m: f64,
    /// Chainages between which the clearance stays within resolution of `h_m`, m.
    span_m: [f64; 2],
}

/// Whether the echoes of `w` lie on one plane: within 3σ (plus 5 mm) of their least-squares
/// line `h(y)`.
fn on_one_surface(w: &[OverheadPoint], sigma_m: f64) -> bool {
    let n = w.len() as f64;
    let (my, mh) = w.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + f64::from(p.y_m) / n, b + f64::from(p.h_m) / n)
    });
    let (syy, syh) = w.iter().fold((0.0, 0.0), |(a, b), p| {
        let dy = f64::from(p.y_m) - my;
        (a + dy * dy, b + dy * (f64::from(p.h_m) - mh))
    });
    if syy < 1e-9 {
        return false;
    }
    let slope = syh / syy;
    w.iter().all(|p| {
        let r = f64::from(p.h_m) - mh - slope * (f64::from(p.y_m) - my);
        r.abs() <= 3.0 * sigma_m + 0.005
    })
}

/// The lowest window mean of `pts` (one scan, beam order) inside `[right_y, left_y]`.
fn scan_minimum(
    pts: &[OverheadPoint],
    right_y: f64,
    left_y: f64,
    sigma_m: f64,
) -> Option<(f64, f64, f64)> {
    let mut best: Option<(f64, f64, f64)> = None;
    let inside = |p: &OverheadPoint| (right_y..=left_y).contains(&f64::from(p.y_m));
    for w in pts.windows(WINDOW) {
        // Most windows of a scan lie in another lane: that test first.
        if !w.iter().all(inside) || !w.windows(2).all(|ab| ab[1].beam == ab[0].beam + 1) {
            continue;
        }
        let n = WINDOW as f64;
        let h = w.iter().map(|p| f64::from(p.h_m)).sum::<f64>() / n;
        if best.is_some_and(|b| h >= b.0) {
            continue;
        }
        // A window across a step (pole edge, beam flange) is no surface: skip it. A sloping
        // one is (a flange far across the road, its beams 0.3 m apart, falls 0.1 m over five).
        if !on_one_surface(w, sigma_m) {
            continue;
        }
        let y = w.iter().map(|p| f64::from(p.y_m)).sum::<f64>() / n;
        let first = w.first().map_or(0.0, |p| f64::from(p.y_m));
        let last = w.last().map_or(0.0, |p| f64::from(p.y_m));
        let spacing = (last - first).abs() / (n - 1.0);
        best = Some((h, y, spacing));
    }
    best
}

/// A lane counts as seen across when echoes reach this close to each of its edges, m.
pub const COVER_SLACK_M: f64 = 0.15;

/// Candidate sections closer than this along the road are one location, m.
const CLUSTER_GAP_M: f64 = 1.0;

/// A lane's minimum over `scans` (`(chainage, echoes)`), located by the lowest window and
/// measured by [`refine::refine`]. Equal minima (within `tie_m`, e.g. identical cross beams)
/// resolve to the first along the road, as a surveyor reading from the entrance would.
fn lane_minimum(
    scans: &[(f64, &[OverheadPoint])],
    right_y: f64,
    left_y: f64,
    sigma_m: f64,
    tie_m: f64,
    refined: bool,
) -> Option<LaneMinimum> {
    let windows: Vec<Option<(f64, f64, f64)>> = scans
        .iter()
        .map(|&(_, pts)| scan_minimum(pts, right_y, left_y, sigma_m))
        .collect();
    let per_scan: Vec<Candidate> = scans
        .iter()
        .zip(&windows)
        .filter_map(|(&(s, _), w)| {
            let (h, y, sp) = (*w)?;
            Some(Candidate {
                h_m: h,
                y_m: y,
                chainage_m: s,
                spacing_m: sp,
                span_m: [s, s],
            })
        })
        .collect();
    let h0 = per_scan.iter().map(|c| c.h_m).fold(f64::MAX, f64::min);
    let near_min = 3.0 * sigma_m / (WINDOW as f64).sqrt();
    let mut clusters: Vec<Candidate> = Vec::new();
    let mut last_s = f64::MIN;
    for c in per_scan.iter().filter(|c| c.h_m <= h0 + near_min) {
        match clusters.last_mut() {
            Some(b) if c.chainage_m - last_s <= CLUSTER_GAP_M => {
                let from = b.span_m[0];
                if c.h_m < b.h_m {
                    *b = *c;
                }
                b.span_m = [from, c.chainage_m];
            }
            _ => clusters.push(*c),
        }
        last_s = c.chainage_m;
    }
    if !refined {
        return first_lowest(clusters, tie_m, windows)
            .map(|lm| relocated(lm, scans, right_y, left_y));
    }
    let resolution = resolution_m(sigma_m / (WINDOW as f64).sqrt());
    let refined: Vec<Candidate> = clusters
        .iter()
        .map(|c| {
            let local = refine_at(scans, c, right_y, left_y, refine::HALF_S_M);
            // A smooth minimum (a cambered deck) is located along the road by the profile
            // over many cross-sections, not by the noisiest lowest window.
            let profile = refine::profile_at(scans, local.y_m, right_y, left_y, local.h_m);
            let vertex = refine::along_road_vertex(&profile, local.chainage_m);
            let mut found = match vertex {
                Some((s, half, _)) if (s - local.chainage_m).abs() > refine::HALF_S_M / 4.0 => {
                    let moved = refine_at(
                        scans,
                        &Candidate {
                            chainage_m: s,
                            ..local
                        },
                        right_y,
                        left_y,
                        half.clamp(refine::HALF_S_M, MAX_REFINE_HALF_S_M),
                    );
                    Candidate {
                        chainage_m: s,
                        ..moved
                    }
                }
                _ => local,
            };
            // A smooth bowl matches its vertex within the resolution over ±√(resolution/c).
            if let Some((s, half, c)) = vertex {
                let w = (resolution / c).sqrt().min(half);
                found.span_m = [found.span_m[0].min(s - w), found.span_m[1].max(s + w)];
            }
            found
        })
        .collect();
    for (c, r) in clusters.iter().zip(&refined) {
        tracing::trace!(
            lane_right_y_m = right_y,
            lane_left_y_m = left_y,
            chainage_m = c.chainage_m,
            window_h_m = c.h_m,
            window_y_m = c.y_m,
            refined_chainage_m = r.chainage_m,
            refined_h_m = r.h_m,
            refined_y_m = r.y_m,
            "lane minimum candidate"
        );
    }
    first_lowest(refined, tie_m, windows).map(|lm| relocated(lm, scans, right_y, left_y))
}

/// Half-length of the running mean along the road that locates a minimum equalled over
/// metres (a flat or profiled soffit, whose clearance varies only with the road's
/// millimetre unevenness), m.
const RELOCATE_HALF_S_M: f64 = 0.5;
/// Fewest cross-sections in that running mean (fewer: a member met by one or two scans,
/// located by its own echoes).
const RELOCATE_MIN_SCANS: usize = 5;

/// `lm` with its chainage moved to the lowest point of the along-road profile at its place
/// across the road, averaged over ±[`RELOCATE_HALF_S_M`]: the lowest single window of a
/// flat soffit is decided by noise, the averaged profile by the road under it.
fn relocated(
    mut lm: LaneMinimum,
    scans: &[(f64, &[OverheadPoint])],
    right_y: f64,
    left_y: f64,
) -> LaneMinimum {
    let profile = refine::profile_at(scans, lm.best.y_m, right_y, left_y, lm.best.h_m);
    let mut best: Option<(f64, f64)> = None;
    let mut lo = 0;
    for (i, &(s, _)) in profile.iter().enumerate() {
        while profile.get(lo).is_some_and(|p| p.0 < s - RELOCATE_HALF_S_M) {
            lo += 1;
        }
        let win: Vec<f64> = profile[lo..]
            .iter()
            .take_while(|p| p.0 <= s + RELOCATE_HALF_S_M)
            .map(|p| p.1)
            .collect();
        // A window must reach both ways: the profile runs on across it.
        let reaches = i >= lo + 2 && win.len() >= i - lo + 3;
        if win.len() < RELOCATE_MIN_SCANS || !reaches {
            continue;
        }
        let mean = win.iter().sum::<f64>() / win.len() as f64;
        if best.is_none_or(|b| mean < b.1) {
            best = Some((s, mean));
        }
    }
    if let Some((s, _)) = best {
        lm.best.chainage_m = s;
    }
    lm
}

/// Smallest difference between two estimates of error `one_sigma_m` each that is a real one
/// at 95 %: 2σ of their difference, `2·√2·σ`.
fn resolution_m(one_sigma_m: f64) -> f64 {
    2.0 * std::f64::consts::SQRT_2 * one_sigma_m
}

/// The first of `candidates` (in chainage order) within `tie_m` of the lowest.
fn first_lowest(
    candidates: Vec<Candidate>,
    tie_m: f64,
    per_scan: Vec<Option<(f64, f64, f64)>>,
) -> Option<LaneMinimum> {
    let lowest = candidates.iter().map(|c| c.h_m).fold(f64::MAX, f64::min);
    let best = *candidates.iter().find(|c| c.h_m <= lowest + tie_m)?;
    Some(LaneMinimum {
        best,
        candidates,
        per_scan,
    })
}

/// Spans along the road (from `entrance`) of the `candidates` within `resolution_m` of
/// `best`, in chainage order, overlapping ones merged.
fn equal_minima(
    candidates: &[Candidate],
    best: &Candidate,
    resolution_m: f64,
    entrance: f64,
) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = candidates
        .iter()
        .filter(|c| c.h_m <= best.h_m + resolution_m)
        .map(|c| [c.span_m[0] - entrance, c.span_m[1] - entrance])
        .collect();
    out.sort_by(|a, b| a[0].total_cmp(&b[0]));
    // Overlapping stretches (two clusters on one bowl) are one.
    let mut merged: Vec<[f64; 2]> = Vec::with_capacity(out.len());
    for span in out {
        match merged.last_mut() {
            Some(last) if span[0] <= last[1] => last[1] = last[1].max(span[1]),
            _ => merged.push(span),
        }
    }
    merged
}

/// Fewest cross-sections whose echoes are refitted ([`refine_at`]) when they span less
/// than [`MIN_REFINE_SPAN_M`] across the road (a pole, 0.08–0.16 m).
const MIN_REFINE_SECTIONS: usize = 3;
/// Across-road extent of echoes near the minimum below which a member met by few
/// cross-sections is small both ways, m.
const MIN_REFINE_SPAN_M: f64 = 0.2;

/// Longest neighbourhood along the road a smooth minimum is re-measured over, m.
const MAX_REFINE_HALF_S_M: f64 = 2.0;

/// `c` re-measured by [`refine::refine`] from the echoes around it; `c` itself when the fit
/// fails or strays to another surface.
fn refine_at(
    scans: &[(f64, &[OverheadPoint])],
    c: &Candidate,
    right_y: f64,
    left_y: f64,
    half_s_m: f64,
) -> Candidate {
    let half_y_m = refine::HALF_Y_M.max(refine::HALF_Y_SPACINGS * c.spacing_m);
    let echoes: Vec<refine::Echo> = scans
        .iter()
        .filter(|(s, _)| (s - c.chainage_m).abs() <= half_s_m)
        .flat_map(|&(s, pts)| {
            pts.iter().filter_map(move |p| {
                let (y, h) = (f64::from(p.y_m), f64::from(p.h_m));
                ((y - c.y_m).abs() <= half_y_m
                    && (right_y..=left_y).contains(&y)
                    && h <= c.h_m + refine::MAX_ABOVE_M)
                    .then_some(refine::Echo {
                        s_m: s,
                        y_m: y,
                        h_m: h,
                    })
            })
        })
        .collect();
    // A small member met by one or two cross-sections (a pole, a cable) is its window: a
    // surface fitted to its few echoes tilts with their noise and its extrapolated corner
    // lies low (30–50 mm on an APB's pole seen by the LMS111). A cross beam met by as few
    // spans the road and is fitted across it.
    let mut sections: Vec<i64> = echoes
        .iter()
        .map(|e| (e.s_m * 1000.0).round() as i64)
        .collect();
    sections.sort_unstable();
    sections.dedup();
    let (ylo, yhi) = echoes.iter().fold((f64::MAX, f64::MIN), |(a, b), e| {
        (a.min(e.y_m), b.max(e.y_m))
    });
    if sections.len() < MIN_REFINE_SECTIONS && yhi - ylo < MIN_REFINE_SPAN_M {
        return *c;
    }
    let edge_m = refine::EDGE_EXTENSION_M.max(c.spacing_m);
    match refine::refine_over(
        &echoes,
        c.chainage_m,
        c.y_m,
        right_y,
        left_y,
        half_s_m,
        edge_m,
    ) {
        Some((h, s, y)) if (h - c.h_m).abs() < refine::MAX_ABOVE_M => Candidate {
            h_m: h,
            y_m: y,
            chainage_m: s,
            ..*c
        },
        _ => *c,
    }
}

/// The road reference's level error under a lane, 1σ, m: the LMS111 ground line's level per
/// cross-section (about 100 road echoes at its 12 mm σ: 1.2 mm) and the road between the
/// wheel paths taken as the vehicle's plane (class-A unevenness across a track, ~1.5 mm
/// RMS, ISO 8608), together 2 mm.
const ROAD_REFERENCE_M: f64 = 0.002;

/// A lane's uncertainty, a 2σ bound (issue 12 part 5), m: twice the root sum of squares of
/// the scanner's systematic bound as a uniform distribution (`bound/√3`), the statistical
/// error of a window mean (`σ/√5`), the lateral spacing of beams (a feature narrower than
/// the spacing can be missed by up to the local slope × spacing, taken as 0.1 × spacing)
/// and the road reference ([`ROAD_REFERENCE_M`]). Over 40 random scenes
/// (`tests/random_scenes.rs`) 97 % of the in-view lanes' errors lie within it.
fn uncertainty_m(e: &ScannerErrors, spacing_m: f64) -> f64 {
    let sys = e.systematic_mm / 1000.0 / 3f64.sqrt();
    2.0 * sys
        .hypot(local_uncertainty_m(e, spacing_m))
        .hypot(ROAD_REFERENCE_M)
}

/// The part of [`uncertainty_m`] that differs from place to place (the scanner's systematic
/// error is common to all): statistical and point density, m.
fn local_uncertainty_m(e: &ScannerErrors, spacing_m: f64) -> f64 {
    let stat = e.sigma_mm / 1000.0 / (WINDOW as f64).sqrt();
    let density = 0.1 * spacing_m;
    stat.hypot(density)
}

/// Furthest a cross-section's road line is used from it, m (two LMS111 scans at 60 km/h).
const ROAD_GAP_M: f64 = 0.7;

/// `pts` with heights measured from `line` (perpendicular to it) instead of `z = 0`.
fn above_road(
    pts: impl Iterator<Item = OverheadPoint>,
    line: Option<RoadLine>,
) -> Vec<OverheadPoint> {
    // Room for the most `pts` can give at once (a filtered iterator's lower bound is 0;
    // growing instead costs a copy per doubling, for millions of echoes).
    let mut out = Vec::with_capacity(pts.size_hint().1.unwrap_or(0));
    let Some(line) = line else {
        out.extend(pts);
        return out;
    };
    let clearance = line.clearance_fn();
    out.extend(pts.map(|p| OverheadPoint {
        h_m: clearance(f64::from(p.y_m), f64::from(p.h_m)) as f32,
        ..p
    }));
    out
}

/// The vehicle's mean speed over `sections` (chainage over time), m/s.
fn speed_near(sections: &[&Section]) -> Option<f64> {
    let with: Vec<(u64, f64)> = sections
        .iter()
        .filter_map(|s| Some((s.t_ns, s.chainage_m?)))
        .collect();
    let (a, b) = (with.first()?, with.last()?);
    let dt = b.0.checked_sub(a.0)? as f64 * 1e-9;
    (dt > 0.0).then(|| (b.1 - a.1) / dt)
}

/// Clearance of every structure in the survey; `required_m` sets pass/fail.
pub fn clearance(survey: &Survey, required_m: Option<f64>) -> Vec<StructureClearance> {
    let cal = &survey.calibration;
    let all: Vec<&Section> = survey.sections.iter().collect();
    let road = layout(&all, cal.lane_width_m, cal.left_shoulder_m, &cal.lms111);
    let (left_y, right_y) = (
        road.lanes.first().map_or(0.0, |l| l.0) + DETECT_MARGIN_M,
        road.lanes.last().map_or(0.0, |l| l.1) - DETECT_MARGIN_M,
    );
    let split = |a: u64, b: u64| survey.break_between(a, b);
    let found = structures::detect(&survey.sections, split, right_y, left_y);
    let marked = marks::structure_marks(&survey.events);
    let found = structures::reconcile(&survey.sections, found, &marked, right_y, left_y);
    let mut counts = std::collections::BTreeMap::new();
    let named: Vec<(&Structure, String)> = found
        .iter()
        .map(|st| {
            let n = counts.entry(st.kind.name()).or_insert(0);
            *n += 1;
            let name = st
                .name
                .clone()
                .unwrap_or_else(|| format!("{} {}", st.kind.name(), n));
            (st, name)
        })
        .collect();
    // Nominal scan periods (20 ms / 2.7 ms when the scanners run at 50 / 370 Hz).
    let periods = (
        sampling::period_ns(survey.sections.iter().map(|s| s.t_ns)).unwrap_or(f64::MAX),
        sampling::period_ns(survey.lms400.iter().map(|s| s.t_ns)).unwrap_or(f64::MAX),
    );
    // Structures are independent: one per core, results in order.
    named
        .into_par_iter()
        .map(|(st, name)| structure_clearance(survey, st, name, required_m, periods))
        .collect()
}

fn structure_clearance(
    survey: &Survey,
    st: &Structure,
    name: String,
    required_m: Option<f64>,
    periods: (f64, f64),
) -> StructureClearance {
    let cal = &survey.calibration;
    let near: Vec<&Section> = survey
        .sections
        .iter()
        .filter(|s| {
            s.chainage_m.is_some_and(|c| {
                c >= st.from_m - LAYOUT_CONTEXT_M && c <= st.to_m + LAYOUT_CONTEXT_M
            })
        })
        .collect();
    let lay: LaneLayout = layout(&near, cal.lane_width_m, cal.left_shoulder_m, &cal.lms111);
    let vehicle = vehicle_lane_at(
        &survey.lane_setting,
        &survey.events,
        &survey.sections,
        st.from_m,
    );
    let road = number(
        &lay,
        vehicle,
        &survey.lane_setting,
        cal.lane_width_m,
        cal.left_shoulder_m,
    );
    let roads = RoadReference::new(&near, ROAD_GAP_M);
    let sigma111 = cal.lms111_errors.sigma_mm / 1000.0;
    let sigma400 = cal.lms400_errors.sigma_mm / 1000.0;
    let in_structure =
        |c: Option<f64>| c.is_some_and(|c| c >= st.from_m - 0.5 && c <= st.to_m + 0.5);
    // The entrance: the first overhead echo of either scanner.
    let first400 = survey
        .lms400
        .iter()
        .filter(|s| in_structure(s.chainage_m))
        .filter_map(|s| s.chainage_m)
        .fold(f64::MAX, f64::min);
    let entrance = st.from_m.min(first400);
    let lms111_origin = (cal.lms111.lateral_m, cal.lms111.height_m);
    // The structure's overhead echoes above the road, once for all its lanes.
    let owned111: Vec<(f64, u64, Vec<OverheadPoint>)> = st
        .sections(&survey.sections)
        .iter()
        .filter_map(|s| {
            let c = s.chainage_m?;
            let fixed = spot::corrected(&s.overhead, lms111_origin, &LMS111_SPOT);
            Some((c, s.t_ns, above_road(fixed.into_iter(), roads.at(c))))
        })
        .collect();
    let owned400: Vec<(f64, u64, Vec<OverheadPoint>)> = survey
        .lms400
        .iter()
        .filter(|s| in_structure(s.chainage_m))
        .filter_map(|s| {
            let c = s.chainage_m?;
            Some((c, s.t_ns, above_road(s.overhead.points(), roads.at(c))))
        })
        .collect();
    let scans111: Vec<(f64, &[OverheadPoint])> = owned111
        .iter()
        .map(|(c, _, p)| (*c, p.as_slice()))
        .collect();
    let scans400: Vec<(f64, &[OverheadPoint])> = owned400
        .iter()
        .map(|(c, _, p)| (*c, p.as_slice()))
        .collect();
    let times111: Vec<u64> = owned111.iter().map(|x| x.1).collect();
    let times400: Vec<u64> = owned400.iter().map(|x| x.1).collect();
    let sys = |e: &ScannerErrors| e.systematic_mm / 1000.0;
    let calibrated_all = cal.lms111_range_bias.is_some();
    let seq111 = sampling::Scans {
        scans: &scans111,
        times_ns: &times111,
        period_ns: periods.0,
        sigma_m: sigma111,
        systematic_m: if calibrated_all {
            sys(&cal.lms400_errors)
        } else {
            sys(&cal.lms111_errors)
        },
        spot: (
            roadscan::monitor::spot::LMS111_SPOT.divergence_rad,
            roadscan::monitor::spot::LMS111_SPOT.exit_diameter_m,
        ),
        origin: (cal.lms111.lateral_m, cal.lms111.height_m),
    };
    let seq400 = sampling::Scans {
        scans: &scans400,
        times_ns: &times400,
        period_ns: periods.1,
        sigma_m: sigma400,
        systematic_m: sys(&cal.lms400_errors),
        // The LMS400's spot is millimetre-sized (`SpotConfig::POINT`).
        spot: (0.0, 0.0),
        origin: (0.0, 0.0),
    };
    let speed_mps = speed_near(&near);
    // Nominal spacing along the road: speed × period (the scans' own gaps where the speed is
    // unknown).
    let nominal = |seq: &sampling::Scans| {
        speed_mps
            .map(|v| v * seq.period_ns * 1e-9)
            .filter(|d| d.is_finite() && *d > 0.0)
            .or_else(|| seq.spacing_m())
    };
    let (spacing111, spacing400) = (nominal(&seq111), nominal(&seq400));
    // A feature is at most one scan spacing longer than the stretch its echoes cover.
    let longest_feature_m = (st.to_m - st.from_m).max(0.0) + spacing111.unwrap_or(0.0);
    let mut cover = (f64::MAX, f64::MIN);
    for p in scans400.iter().flat_map(|(_, pts)| pts.iter()) {
        cover = (cover.0.min(f64::from(p.y_m)), cover.1.max(f64::from(p.y_m)));
    }
    let lanes = road
        .lanes
        .iter()
        .map(|rl| {
            let (left, right) = (rl.left_y_m, rl.right_y_m);
            // The LMS400's window means are already precise (3 mm σ, 1 cm spacing); the
            // LMS111's need the second stage.
            let best111 = lane_minimum(&scans111, right, left, sigma111, TIE_LMS111_M, true);
            let best400 = lane_minimum(&scans400, right, left, sigma400, TIE_LMS400_M, false);
            // The LMS400 wins where it sees; the LMS111 only where the LMS400 does not reach.
            let (found, scanner) = match (&best400, &best111) {
                (Some(a), Some(b)) => {
                    let outside = b.best.y_m < cover.0 - 0.05 || b.best.y_m > cover.1 + 0.05;
                    if outside && b.best.h_m < a.best.h_m {
                        (b, Scanner::Lms111)
                    } else {
                        (a, Scanner::Lms400)
                    }
                }
                (Some(a), None) => (a, Scanner::Lms400),
                (None, Some(b)) => (b, Scanner::Lms111),
                (None, None) => return Err(rl.lane),
            };
            let mut best = found.best;
            // A calibrated LMS111 beam keeps the reference's systematic error (the LMS400's
            // bound), not the datasheet's ±30 mm.
            let calibrated = cal
                .lms111_range_bias
                .is_some_and(|b| corrects_point(&b, &cal.lms111, best.y_m, best.h_m));
            let calibrated111 = ScannerErrors {
                systematic_mm: cal.lms400_errors.systematic_mm,
                ..cal.lms111_errors
            };
            let errors = match scanner {
                Scanner::Lms111 if calibrated => &calibrated111,
                Scanner::Lms111 => &cal.lms111_errors,
                Scanner::Lms400 => &cal.lms400_errors,
            };
            let seen_in = |scans: &[(f64, &[OverheadPoint])]| {
                let mut seen = (f64::MAX, f64::MIN);
                for y in scans
                    .iter()
                    .flat_map(|(_, pts)| pts.iter())
                    .map(|p| f64::from(p.y_m))
                    .filter(|y| (right..=left).contains(y))
                {
                    seen = (seen.0.min(y), seen.1.max(y));
                }
                seen
            };
            let (seen111, seen400) = (seen_in(&scans111), seen_in(&scans400));
            let (seen_right, seen_left) = (seen111.0.min(seen400.0), seen111.1.max(seen400.1));
            let covered = left - seen_left <= COVER_SLACK_M && seen_right - right <= COVER_SLACK_M;
            // Sampling (issue 12 part 4, [`sampling`]).
            let tol = if rl.lane == road.vehicle_lane {
                sampling::TOL_VEHICLE_M
            } else {
                sampling::TOL_OTHER_M
            };
            let delta = |sigma: f64| tol.max(resolution_m(sigma / (WINDOW as f64).sqrt()));
            let mut limits: Vec<SamplingLimit> = Vec::new();
            let mut speed: Option<f64> = None;
            let mut slower = |spacing: Option<f64>, feature_m: f64| {
                let v = speed_mps.zip(spacing).and_then(|(v, sp)| {
                    sampling::sufficient_speed_kmh(v, sp, feature_m.min(longest_feature_m))
                });
                if let Some(v) = v {
                    speed = Some(speed.map_or(v, |s: f64| s.min(v)));
                }
            };
            let checks = [
                (&seq111, &best111, delta(sigma111), spacing111, seen111),
                (&seq400, &best400, delta(sigma400), spacing400, seen400),
            ];
            for (seq, lm, d, spacing, _) in &checks {
                if let Some(lm) = lm {
                    if let Err(u) = sampling::confirmed(seq, &lm.per_scan, right, left, *d) {
                        limits.push(SamplingLimit::OneScan);
                        slower(*spacing, u.feature_m);
                    }
                }
            }
            let h_ref = best.h_m;
            for (seq, _, d, spacing, _) in &checks {
                if let Some(t) = sampling::thin_run(seq, right, left, h_ref, *d) {
                    if !limits.contains(&SamplingLimit::ThinMember) {
                        limits.push(SamplingLimit::ThinMember);
                    }
                    slower(*spacing, t.width_m);
                    if t.h_m < best.h_m {
                        best = Candidate {
                            h_m: t.h_m,
                            y_m: t.y_m,
                            chainage_m: t.chainage_m,
                            spacing_m: t.width_m / (t.beams as f64 + 1.0),
                            span_m: [t.chainage_m, t.chainage_m],
                        };
                    }
                }
            }
            // Where the other scanner alone sees part of the lane, it must resolve what the
            // reporting one found lowest, or its part may hide the like unseen.
            let (own, other, other_seq, other_delta, own_seq) = match scanner {
                Scanner::Lms111 => (seen111, seen400, &seq400, delta(sigma400), &seq111),
                Scanner::Lms400 => (seen400, seen111, &seq111, delta(sigma111), &seq400),
            };
            let beyond = other.0 < own.0 - COVER_SLACK_M || other.1 > own.1 + COVER_SLACK_M;
            if beyond
                && !sampling::resolves(
                    other_seq,
                    own_seq.spacing_m().unwrap_or(0.0),
                    &found.best,
                    right,
                    left,
                    other_delta + other_seq.systematic_m,
                )
            {
                limits.push(SamplingLimit::OtherScannerBlind);
            }
            let around: Vec<&(f64, &[OverheadPoint])> = scans111
                .iter()
                .chain(&scans400)
                .filter(|(c, _)| (c - best.chainage_m).abs() <= refine::HALF_S_M)
                .collect();
            let fall = sampling::edge_fall_m(
                &around,
                (best.y_m, best.h_m),
                (seen_right, seen_left),
                (right, left),
                best.spacing_m,
                |y| sampling::edge_uncertainty_m(y, cal.lms111.lateral_m, cal.lms111.height_m),
            );
            // The surface may fall across an edge to below the lane's minimum between the
            // last window inside and the first outside (allowing the per-scan windows'
            // selection bias, 3σ of a window mean).
            let falls_across = checks.iter().any(|(seq, _, d, _, _)| {
                sampling::edge_surface_min(seq, right, left).is_some_and(|(h_e, _, _)| {
                    h_e < h_ref - d - 3.0 * seq.sigma_m / (WINDOW as f64).sqrt()
                })
            });
            if fall > sampling::OPEN_EDGE_M || falls_across {
                limits.push(SamplingLimit::OpenEdge);
            }
            if !covered {
                limits.push(SamplingLimit::Coverage);
            }
            // The sampling vouches for the level to its tolerance only: an undersampled
            // lane's value is not known better than that.
            let mut uncertainty = uncertainty_m(errors, best.spacing_m);
            if limits.iter().any(|l| *l != SamplingLimit::Coverage) {
                let d = match scanner {
                    Scanner::Lms111 => delta(sigma111),
                    Scanner::Lms400 => delta(sigma400),
                };
                uncertainty = uncertainty.max(d);
            }
            Ok(LaneClearance {
                coverage_m: [road.offset_m(seen_left), road.offset_m(seen_right)],
                complete: limits.is_empty(),
                lane: rl.lane,
                min_clearance_m: best.h_m,
                chainage_m: best.chainage_m - entrance,
                offset_from_left_border_m: road.offset_m(best.y_m),
                vehicle_lane: rl.lane == road.vehicle_lane,
                uncertainty_m: uncertainty,
                scanner,
                pass: required_m.map(|r| best.h_m >= r),
                equal_minima_m: equal_minima(
                    &found.candidates,
                    &best,
                    resolution_m(local_uncertainty_m(errors, best.spacing_m)),
                    entrance,
                ),
                lane_seen: rl.in_layout,
                run: None,
                sufficient_speed_kmh: speed.filter(|_| {
                    limits
                        .iter()
                        .any(|l| matches!(l, SamplingLimit::OneScan | SamplingLimit::ThinMember))
                }),
                limits,
            })
        })
        .collect::<Vec<_>>();
    StructureClearance {
        name,
        kind: st.kind,
        from_m: entrance,
        length_m: st.to_m - entrance,
        lane_count: road.lanes.len(),
        measured: lanes.iter().any(Result::is_ok),
        lanes_not_observed: lanes
            .iter()
            .filter_map(|l| l.as_ref().err())
            .copied()
            .collect(),
        lanes: lanes.into_iter().flatten().collect(),
        marked: st.marked,
        numbering: road.numbering,
        numbering_notes: road.notes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(h_m: f64, s: f64, span_m: [f64; 2]) -> Candidate {
        Candidate {
            h_m,
            y_m: 0.0,
            chainage_m: s,
            spacing_m: 0.01,
            span_m,
        }
    }

    #[test]
    fn equal_beams_are_all_named_and_a_bowl_is_one_stretch() {
        // Three beams equal within 2 mm, a fourth 30 mm higher; a bowl over two clusters.
        let c = [
            at(4.661, 101.1, [101.0, 101.2]),
            at(4.660, 104.1, [104.0, 104.2]),
            at(4.690, 107.1, [107.0, 107.2]),
            at(4.662, 110.1, [110.0, 110.2]),
            at(4.661, 112.0, [111.0, 114.0]),
            at(4.660, 113.0, [112.5, 115.0]),
        ];
        let out = equal_minima(&c, &c[1], resolution_m(0.012 / 5f64.sqrt()), 100.0);
        let want = [[1.0, 1.2], [4.0, 4.2], [10.0, 10.2], [11.0, 15.0]];
        assert_eq!(out.len(), want.len(), "{out:?}");
        for (o, w) in out.iter().zip(want) {
            assert!(
                (o[0] - w[0]).abs() < 1e-9 && (o[1] - w[1]).abs() < 1e-9,
                "{out:?}"
            );
        }
        // 2σ of the difference of two 5-beam window means at the LMS111's 12 mm σ (datasheet).
        assert!((resolution_m(0.012 / 5f64.sqrt()) - 0.015_179).abs() < 1e-6);
    }

    #[test]
    fn the_first_lowest_within_the_tie_is_reported() {
        let c = vec![at(5.003, 1.0, [1.0, 1.0]), at(5.000, 4.0, [4.0, 4.0])];
        let m = first_lowest(c, 0.004, vec![]).unwrap();
        assert_eq!(m.best.chainage_m, 1.0);
        let c = vec![at(5.010, 1.0, [1.0, 1.0]), at(5.000, 4.0, [4.0, 4.0])];
        assert_eq!(first_lowest(c, 0.004, vec![]).unwrap().best.chainage_m, 4.0);
    }
}
