//! Surface markings as polygons in road coordinates (chainage s, offset u): digits and words
//! (drawn with a seven-segment stroke font), arrows, sewer covers, or explicit polygons, each
//! with a fade level.
//!
//! Characters are read by the driver: their height runs along the chainage (road legends are
//! elongated, 2–5 m long), successive characters run across the road from left to right.

use serde::Deserialize;

use super::cross_section::{ASPHALT_REMISSION, PAINT_REMISSION};
use super::{Scene, SceneError};

/// Cast-iron sewer cover (emulator choice: dull metal, darker than paint, lighter than asphalt).
pub const COVER_REMISSION: f64 = 0.25;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MarkingKind {
    /// Digits (speed limits): `text`.
    Digits,
    /// Letters: `text` (seven-segment shapes: A b C d E F H L n O P r S t U y and digits).
    Word,
    /// A straight-ahead arrow pointing in the direction of travel.
    Arrow,
    /// A round sewer or utility cover of `diameter_m`.
    Cover,
    /// `polygons` given explicitly as `[s_m, u_m]` vertices.
    Polygon,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Marking {
    pub name: String,
    pub kind: MarkingKind,
    /// 0 fresh … 1 worn away: remission falls linearly towards the asphalt's.
    #[serde(default)]
    pub fade: f64,
    /// Remission when fresh (default: paint, or cast iron for covers).
    pub remission: Option<f64>,
    /// Chainage of the near end (or centre of a cover), m.
    #[serde(default)]
    pub at_m: f64,
    /// Offset of the left edge (or centre of a cover) from the left border, m.
    #[serde(default)]
    pub offset_m: f64,
    /// Length along the road of a character or arrow, m.
    #[serde(default = "default_height_m")]
    pub height_m: f64,
    /// Width across the road of a character, m.
    #[serde(default = "default_char_width_m")]
    pub char_width_m: f64,
    #[serde(default)]
    pub text: String,
    #[serde(default = "default_cover_m")]
    pub diameter_m: f64,
    #[serde(default)]
    pub polygons: Vec<Vec<[f64; 2]>>,
}

fn default_height_m() -> f64 {
    2.5
}
fn default_char_width_m() -> f64 {
    0.6
}
fn default_cover_m() -> f64 {
    0.6
}

/// Stroke width of characters as a fraction of their width (road legends ≈ 0.1–0.15 m).
const STROKE_OF_WIDTH: f64 = 0.22;
/// Gap between characters as a fraction of their width.
const SPACING_OF_WIDTH: f64 = 0.35;
/// Vertices of a cover's circle.
const COVER_VERTICES: usize = 24;

/// Seven-segment bits `gfedcba` of a character, `None` for one the font cannot draw.
fn segments(c: char) -> Option<u8> {
    Some(match c.to_ascii_uppercase() {
        '0' | 'O' => 0b011_1111,
        'D' => 0b101_1110,
        '1' => 0b000_0110,
        '2' => 0b101_1011,
        '3' => 0b100_1111,
        '4' => 0b110_0110,
        '5' | 'S' => 0b110_1101,
        '6' => 0b111_1101,
        '7' => 0b000_0111,
        '8' => 0b111_1111,
        '9' => 0b110_1111,
        'A' => 0b111_0111,
        'B' => 0b111_1100,
        'C' => 0b011_1001,
        'E' => 0b111_1001,
        'F' => 0b111_0001,
        'H' => 0b111_0110,
        'L' => 0b011_1000,
        'N' => 0b101_0100,
        'P' => 0b111_0011,
        'R' => 0b101_0000,
        'T' => 0b111_1000,
        'U' => 0b011_1110,
        'Y' => 0b110_1110,
        ' ' => 0,
        _ => return None,
    })
}

type Poly = Vec<(f64, f64)>;

fn rect(s0: f64, s1: f64, u0: f64, u1: f64) -> Poly {
    vec![(s0, u0), (s1, u0), (s1, u1), (s0, u1)]
}

impl Marking {
    pub(crate) fn validate(&self, scene: &Scene, i: usize) -> Result<(), SceneError> {
        let f = |name: &str| format!("markings[{i}].{name}");
        if !(0.0..=1.0).contains(&self.fade) {
            return Err(scene.invalid(f("fade"), "0…1", self.fade));
        }
        if let Some(r) = self.remission {
            if !(0.0..=1.0).contains(&r) {
                return Err(scene.invalid(f("remission"), "0…1", r));
            }
        }
        if let Some(bad) = self.text.chars().find(|&c| segments(c).is_none()) {
            return Err(scene.invalid(
                f("text"),
                "digits, space or A b C d E F H L n O P r S t U y",
                bad,
            ));
        }
        if matches!(self.kind, MarkingKind::Digits | MarkingKind::Word)
            && self.text.trim().is_empty()
        {
            return Err(scene.invalid(f("text"), "a legend", "nothing"));
        }
        if self.kind == MarkingKind::Polygon && self.polygons.iter().all(|p| p.len() < 3) {
            return Err(scene.invalid(
                f("polygons"),
                "polygons of 3 or more [s_m, u_m] vertices",
                self.polygons.len(),
            ));
        }
        if !(self.height_m > 0.0 && self.char_width_m > 0.0 && self.diameter_m > 0.0) {
            return Err(scene.invalid(f("height_m"), "positive sizes", self.height_m));
        }
        Ok(())
    }

    /// Fresh remission of the material.
    pub fn fresh_remission(&self) -> f64 {
        self.remission.unwrap_or(match self.kind {
            MarkingKind::Cover => COVER_REMISSION,
            _ => PAINT_REMISSION,
        })
    }

    /// Remission after fading over asphalt of `asphalt`.
    pub fn remission_over(&self, asphalt: f64) -> f64 {
        asphalt + (self.fresh_remission() - asphalt) * (1.0 - self.fade)
    }

    /// Remission after fading over default asphalt (for the truth).
    pub fn effective_remission(&self) -> f64 {
        self.remission_over(ASPHALT_REMISSION)
    }

    /// The marking as polygons of `(s, u)` vertices.
    pub fn polygons(&self) -> Vec<Poly> {
        let (s0, u0, h) = (self.at_m, self.offset_m, self.height_m);
        match self.kind {
            MarkingKind::Digits | MarkingKind::Word => {
                let w = self.char_width_m;
                let t = w * STROKE_OF_WIDTH;
                let mut out = Vec::new();
                for (k, c) in self.text.chars().enumerate() {
                    let bits = segments(c).unwrap_or(0);
                    let u = u0 + k as f64 * w * (1.0 + SPACING_OF_WIDTH);
                    let mid = s0 + h / 2.0;
                    let bars = [
                        rect(s0 + h - t, s0 + h, u, u + w),           // a: far end
                        rect(mid, s0 + h, u + w - t, u + w),          // b: far right
                        rect(s0, mid, u + w - t, u + w),              // c: near right
                        rect(s0, s0 + t, u, u + w),                   // d: near end
                        rect(s0, mid, u, u + t),                      // e: near left
                        rect(mid, s0 + h, u, u + t),                  // f: far left
                        rect(mid - t / 2.0, mid + t / 2.0, u, u + w), // g: middle
                    ];
                    for (bit, bar) in bars.into_iter().enumerate() {
                        if bits & (1 << bit) != 0 {
                            out.push(bar);
                        }
                    }
                }
                out
            }
            MarkingKind::Arrow => {
                let (shaft, head) = (0.15, 0.6);
                let c = u0 + head / 2.0;
                let tip = s0 + h;
                let neck = s0 + 0.6 * h;
                vec![
                    rect(s0, neck, c - shaft / 2.0, c + shaft / 2.0),
                    vec![(neck, c - head / 2.0), (tip, c), (neck, c + head / 2.0)],
                ]
            }
            MarkingKind::Cover => {
                let r = self.diameter_m / 2.0;
                vec![(0..COVER_VERTICES)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / COVER_VERTICES as f64;
                        (self.at_m + r * a.cos(), self.offset_m + r * a.sin())
                    })
                    .collect()]
            }
            MarkingKind::Polygon => self
                .polygons
                .iter()
                .map(|p| p.iter().map(|v| (v[0], v[1])).collect())
                .collect(),
        }
    }

    /// Chainage and offset extents: `(s_from, s_to, u_from, u_to)`.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut b = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in self.polygons() {
            for (s, u) in p {
                b = (b.0.min(s), b.1.max(s), b.2.min(u), b.3.max(u));
            }
        }
        b
    }
}

/// The `u` intervals where the line `s = s_m` crosses the polygons (their union, sorted).
pub fn spans_at(polygons: &[Poly], s_m: f64) -> Vec<(f64, f64)> {
    let mut spans = Vec::new();
    for p in polygons {
        let mut xs = Vec::new();
        for (k, &(sa, ua)) in p.iter().enumerate() {
            let (sb, ub) = p[(k + 1) % p.len()];
            // Half-open rule: each crossing counted once.
            if (sa <= s_m) != (sb <= s_m) {
                xs.push(ua + (s_m - sa) / (sb - sa) * (ub - ua));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            spans.push((pair[0], pair[1]));
        }
    }
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for (a, b) in spans {
        match merged.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    fn marking(kind: MarkingKind, text: &str) -> Marking {
        Marking {
            name: "m".into(),
            kind,
            fade: 0.5,
            remission: None,
            at_m: 10.0,
            offset_m: 1.0,
            height_m: 2.5,
            char_width_m: 0.6,
            text: text.into(),
            diameter_m: 0.6,
            polygons: vec![],
        }
    }

    #[test]
    fn an_eight_crossed_at_its_middle_shows_one_bar_and_at_a_quarter_two_strokes() {
        let m = marking(MarkingKind::Digits, "8");
        let polys = m.polygons();
        assert_eq!(polys.len(), 7);
        let mid = spans_at(&polys, 11.25);
        assert_eq!(mid.len(), 1);
        assert!((mid[0].0 - 1.0).abs() < 1e-12 && (mid[0].1 - 1.6).abs() < 1e-12);
        let quarter = spans_at(&polys, 10.6);
        assert_eq!(quarter.len(), 2, "{quarter:?}");
        assert!((quarter[0].1 - quarter[0].0 - 0.6 * STROKE_OF_WIDTH).abs() < 1e-12);
    }

    #[test]
    fn fade_moves_remission_towards_asphalt_and_covers_are_round() {
        let m = marking(MarkingKind::Digits, "80");
        assert!((m.remission_over(0.1) - (0.1 + (PAINT_REMISSION - 0.1) * 0.5)).abs() < 1e-12);
        let c = marking(MarkingKind::Cover, "");
        let across = spans_at(&c.polygons(), 10.0);
        assert_eq!(across.len(), 1);
        // A 24-gon's width through its centre equals the diameter (a vertex lies on the axis).
        assert!((across[0].1 - across[0].0 - 0.6).abs() < 1e-9);
    }
}
