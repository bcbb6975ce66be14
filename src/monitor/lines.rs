//! Algorithm 3 of the thesis: painted stripes from the remission of the road's points.
//!
//! Steps 1.1–1.3 [thesis §4.3]: a rising remission edge, a falling edge, and a width under
//! `width_threshold` make a candidate stripe. Step 1.4 (noise between lines, lane width as
//! threshold) is the fuzzy filter of [`super::fuzzy`]. Walking the road in lateral order
//! rather than beam order makes both sides of the vehicle alike for any mount.

use serde::{Deserialize, Serialize};

use super::cartesian::ScanPoint;

/// Stripe-detection settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineConfig {
    /// `rem_threshold`: least remission step (0…1 full scale) of a rising or falling edge.
    /// Asphalt is about 0.08 and fresh paint 0.80 (emulator defaults); 0.04 keeps paint
    /// faded to 95 % in view.
    pub rem_threshold: f32,
    /// `width_threshold`: widest candidate, m. Road lines are 0.08–0.30 m wide (Austroads);
    /// 0.9 m keeps sewer covers and wet patches as candidates for the fuzzy filter to judge.
    pub width_threshold_m: f64,
}

impl Default for LineConfig {
    fn default() -> Self {
        Self {
            rem_threshold: 0.04,
            width_threshold_m: 0.9,
        }
    }
}

/// One candidate stripe of high remission across the road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stripe {
    /// Edges halfway between the last background beam and the first stripe beam, m
    /// (`right_y_m < left_y_m`).
    pub right_y_m: f64,
    pub left_y_m: f64,
    /// Beams on the stripe.
    pub points: u32,
    /// Mean remission of those beams.
    pub mean_remission: f32,
    /// Remission of the road right beside it (mean of the two neighbouring beams, which
    /// see the road at nearly the same incidence).
    pub background_remission: f32,
    /// Mean lateral spacing of beams at the stripe, m: the width is uncertain by about this.
    pub spacing_m: f64,
}

impl Stripe {
    pub fn centre_y_m(&self) -> f64 {
        0.5 * (self.right_y_m + self.left_y_m)
    }

    pub fn width_m(&self) -> f64 {
        self.left_y_m - self.right_y_m
    }
}

/// Steps 1.1–1.3 over the road beams `road` (indices into `points`, lateral order). The
/// candidates are appended to `out` (cleared first).
pub fn find_stripes(points: &[ScanPoint], road: &[u32], cfg: &LineConfig, out: &mut Vec<Stripe>) {
    out.clear();
    if road.len() < 3 {
        return;
    }
    if road.iter().any(|&i| points[i as usize].remission.is_nan()) {
        return;
    }
    let p = |k: usize| &points[road[k] as usize];
    let mut k = 1;
    while k < road.len() {
        // 1.1 rising edge between k−1 and k.
        if p(k).remission - p(k - 1).remission <= cfg.rem_threshold {
            k += 1;
            continue;
        }
        let rise = k;
        // 1.2 falling edge between j and j+1.
        let mut j = k;
        while j + 1 < road.len() && p(j + 1).remission - p(j).remission >= -cfg.rem_threshold {
            j += 1;
        }
        if j + 1 >= road.len() {
            break;
        }
        let right_y_m = 0.5 * (p(rise - 1).y_m + p(rise).y_m);
        let left_y_m = 0.5 * (p(j).y_m + p(j + 1).y_m);
        // 1.3 narrower than the width threshold: a candidate.
        if left_y_m - right_y_m < cfg.width_threshold_m {
            let n = j + 1 - rise;
            let sum: f32 = (rise..=j).map(|m| p(m).remission).sum();
            out.push(Stripe {
                right_y_m,
                left_y_m,
                points: n as u32,
                mean_remission: sum / n as f32,
                background_remission: 0.5 * (p(rise - 1).remission + p(j + 1).remission),
                spacing_m: (p(j + 1).y_m - p(rise - 1).y_m) / (n + 1) as f64,
            });
        }
        k = j + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::ground::{fit_ground, GroundConfig, GroundScratch};
    use crate::monitor::testscan::{points, seg, Seg};

    /// A flat road with stripes `(centre, width, remission)` on 0.08 asphalt.
    pub fn painted(stripes: &[(f64, f64, f64)]) -> Vec<Seg> {
        let mut segs = vec![seg((-12.0, 0.0), (12.0, 0.0), 0.08)];
        // Paint is cast in front of the asphalt by lifting it a hair (0.1 mm).
        for &(c, w, r) in stripes {
            segs.push(seg((c - w / 2.0, 1e-4), (c + w / 2.0, 1e-4), r));
        }
        segs
    }

    fn stripes_of(segs: &[Seg]) -> Vec<Stripe> {
        let pts = points(segs, 0.012, 21);
        let mut s = GroundScratch::default();
        let g = fit_ground(&pts, &GroundConfig::default(), 0.0, &mut s).unwrap();
        let road: Vec<u32> = s
            .order
            .iter()
            .copied()
            .filter(|&i| {
                let p = &pts[i as usize];
                (g.right_y_m..=g.left_y_m).contains(&p.y_m)
            })
            .collect();
        let mut out = Vec::new();
        find_stripes(&pts, &road, &LineConfig::default(), &mut out);
        out
    }

    #[test]
    fn three_lines_of_a_two_lane_road_within_5_cm() {
        let truth = [(-3.5, 0.15, 0.8), (0.0, 0.15, 0.8), (3.5, 0.15, 0.8)];
        let found = stripes_of(&painted(&truth));
        let centres: Vec<f64> = found.iter().map(Stripe::centre_y_m).collect();
        assert_eq!(found.len(), 3, "{found:?}");
        for (f, t) in centres.iter().zip(truth) {
            assert!((f - t.0).abs() < 0.05, "{centres:?}");
        }
        assert!((found[1].mean_remission - 0.8).abs() < 1e-6);
        assert!((found[1].background_remission - 0.08).abs() < 1e-6);
    }

    #[test]
    fn a_faded_line_is_still_a_candidate_and_a_wide_patch_is_not() {
        // 90 % faded: 0.08 + 0.1·0.72 = 0.152; a 1.2 m bright patch exceeds the width.
        let found = stripes_of(&painted(&[(1.0, 0.15, 0.152), (-4.0, 1.2, 0.6)]));
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0].centre_y_m() - 1.0).abs() < 0.05);
    }

    #[test]
    fn no_remission_channel_gives_no_stripes() {
        let mut pts = points(&painted(&[(0.0, 0.15, 0.8)]), 0.0, 1);
        for p in &mut pts {
            p.remission = f32::NAN;
        }
        let road: Vec<u32> = (0..pts.len() as u32).collect();
        let mut out = vec![];
        find_stripes(&pts, &road, &LineConfig::default(), &mut out);
        assert!(out.is_empty());
    }
}
