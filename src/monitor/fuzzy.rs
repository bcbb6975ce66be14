//! The fuzzy-logic noise filter for painted-line candidates [thesis §4.3, §3.2].
//!
//! The thesis names the noise (sewer covers, undried water, small white spots) but not the
//! filter's design; this one is a zero-order Sugeno system, documented here in full.
//!
//! Inputs of one candidate stripe:
//! * `width_m` — the stripe's width (uncertain by one beam spacing);
//! * `contrast` — `(r − r_road)/(r_fresh − r_road)`: 1 for fresh paint, 0 for bare road;
//! * `persistence` — how many scans along the run saw a stripe at this lateral position;
//! * `lane_fit` — 0…1, how well its distance to the nearest accepted line or the road edge
//!   matches a whole number of lane widths (step 1.4 of Algorithm 3).
//!
//! Membership functions (trapezoids `a b c d`: 0 below a, rising to 1 at b, 1 to c, 0 at d):
//!
//! | input | term | a | b | c | d |
//! |---|---|---|---|---|---|
//! | width, m | narrow (spot) | −∞ | −∞ | 0.03 | 0.06 |
//! | width, m | line | 0.04 | 0.08 | 0.35 + s | 0.50 + s |
//! | width, m | wide (cover, puddle) | 0.40 + s | 0.55 + s | ∞ | ∞ |
//! | contrast | low | −∞ | −∞ | 0.02 | 0.05 |
//! | contrast | paint | 0.02 | 0.05 | ∞ | ∞ |
//! | persistence, scans | short | −∞ | −∞ | 1 | 3 |
//! | persistence, scans | long | 1 | 3 | ∞ | ∞ |
//! | lane_fit | off | −∞ | −∞ | 0.2 | 0.5 |
//! | lane_fit | fits | 0.2 | 0.5 | ∞ | ∞ |
//!
//! (`s` is the beam spacing at the stripe: a 0.15 m line hit by one beam in 0.3 m spacing
//! measures about 0.3 m.) Rules, AND = min, output = Σ wᵢzᵢ / Σ wᵢ:
//!
//! 1. width line ∧ contrast paint ∧ persistence long → line (z = 1)
//! 2. width line ∧ contrast paint ∧ lane_fit fits → line (z = 1)
//! 3. width narrow → noise (z = 0): small spots
//! 4. width wide → noise (z = 0): sewer covers, wet patches
//! 5. contrast low → noise (z = 0)
//! 6. persistence short ∧ lane_fit off → noise (z = 0): isolated blobs between the lines
//!
//! A candidate is a line when the output exceeds [`FuzzyConfig::accept`].

use serde::{Deserialize, Serialize};

/// The filter's decision threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FuzzyConfig {
    /// Output above which a candidate is a line (0…1).
    pub accept: f64,
}

impl Default for FuzzyConfig {
    fn default() -> Self {
        Self { accept: 0.5 }
    }
}

/// The inputs of one candidate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StripeFeatures {
    pub width_m: f64,
    pub spacing_m: f64,
    pub contrast: f64,
    pub persistence: f64,
    pub lane_fit: f64,
}

/// Trapezoidal membership.
fn trap(x: f64, a: f64, b: f64, c: f64, d: f64) -> f64 {
    if x <= a || x >= d {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x <= c {
        1.0
    } else {
        (d - x) / (d - c)
    }
}

fn at_most(x: f64, c: f64, d: f64) -> f64 {
    if x <= c {
        1.0
    } else {
        trap(x, f64::MIN, f64::MIN, c, d)
    }
}

fn at_least(x: f64, a: f64, b: f64) -> f64 {
    if x >= b {
        1.0
    } else {
        trap(x, a, b, f64::MAX, f64::MAX)
    }
}

/// The filter's output: 0 (noise) … 1 (line).
pub fn line_likelihood(f: &StripeFeatures) -> f64 {
    let s = f.spacing_m.max(0.0);
    let narrow = at_most(f.width_m, 0.03, 0.06);
    let line_w = trap(f.width_m, 0.04, 0.08, 0.35 + s, 0.50 + s);
    let wide = at_least(f.width_m, 0.40 + s, 0.55 + s);
    let low = at_most(f.contrast, 0.02, 0.05);
    let paint = at_least(f.contrast, 0.02, 0.05);
    let short = at_most(f.persistence, 1.0, 3.0);
    let long = at_least(f.persistence, 1.0, 3.0);
    let off = at_most(f.lane_fit, 0.2, 0.5);
    let fits = at_least(f.lane_fit, 0.2, 0.5);
    let rules = [
        (line_w.min(paint).min(long), 1.0),
        (line_w.min(paint).min(fits), 1.0),
        (narrow, 0.0),
        (wide, 0.0),
        (low, 0.0),
        (short.min(off), 0.0),
    ];
    let (num, den) = rules
        .iter()
        .fold((0.0, 0.0), |(n, d), &(w, z)| (n + w * z, d + w));
    if den <= 0.0 {
        0.0
    } else {
        num / den
    }
}

/// How well a lateral gap matches a whole number (≥ 1) of lane widths, 0…1: 1 within
/// `tolerance_m` of a multiple, falling to 0 at 2 × `tolerance_m`.
pub fn lane_fit(gap_m: f64, lane_width_m: f64, tolerance_m: f64) -> f64 {
    let gap = gap_m.abs();
    if lane_width_m <= 0.0 || gap < 0.5 * lane_width_m {
        return 0.0;
    }
    let n = (gap / lane_width_m).round().max(1.0);
    let err = (gap - n * lane_width_m).abs() / n.sqrt();
    at_most(err, tolerance_m, 2.0 * tolerance_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(width_m: f64, contrast: f64, persistence: f64, lane_fit: f64) -> StripeFeatures {
        StripeFeatures {
            width_m,
            spacing_m: 0.05,
            contrast,
            persistence,
            lane_fit,
        }
    }

    #[test]
    fn a_persistent_line_passes_and_each_kind_of_noise_fails() {
        let accept = FuzzyConfig::default().accept;
        assert!(line_likelihood(&f(0.15, 1.0, 20.0, 1.0)) > 0.9);
        // Faded, but long and at lane spacing.
        assert!(line_likelihood(&f(0.15, 0.1, 20.0, 1.0)) > accept);
        // A sewer cover: 0.6 m wide, a couple of scans, mid-lane.
        assert!(line_likelihood(&f(0.6, 0.6, 2.0, 0.0)) < accept);
        // A wet patch: wide, low contrast.
        assert!(line_likelihood(&f(0.8, 0.03, 5.0, 0.0)) < accept);
        // A small white spot: 2 cm, once.
        assert!(line_likelihood(&f(0.02, 0.9, 1.0, 0.0)) < accept);
        // A line-wide blob seen once between the lines.
        assert!(line_likelihood(&f(0.15, 0.9, 1.0, 0.0)) < accept);
        // The first scan of a line at lane spacing is accepted.
        assert!(line_likelihood(&f(0.15, 0.9, 1.0, 1.0)) > accept);
    }

    #[test]
    fn a_single_beam_on_a_far_line_still_reads_as_line_width() {
        let mut x = f(0.32, 0.9, 10.0, 1.0);
        x.spacing_m = 0.3;
        assert!(line_likelihood(&x) > 0.9);
    }

    #[test]
    fn lane_fit_peaks_at_multiples_of_the_lane_width() {
        assert_eq!(lane_fit(3.5, 3.5, 0.3), 1.0);
        assert_eq!(lane_fit(7.1, 3.5, 0.3), 1.0);
        assert_eq!(lane_fit(1.75, 3.5, 0.3), 0.0);
        assert_eq!(lane_fit(0.5, 3.5, 0.3), 0.0);
        assert!(lane_fit(3.95, 3.5, 0.3) > 0.0 && lane_fit(3.95, 3.5, 0.3) < 1.0);
    }
}
