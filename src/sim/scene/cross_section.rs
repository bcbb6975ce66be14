//! The cross-section along the route: lanes, painted lines, kerbs, median, walls.
//!
//! Lateral offsets `u` run from the road's left border (u = 0) to the right. The carriageway
//! is `left_shoulder_m`, the lanes left to right (a median after lane `median.after_lane`
//! splits a divided carriageway), then `right_shoulder_m`. Lines are centred on lane edges.

use serde::Deserialize;

use super::{Scene, SceneError};

/// Diffuse reflectivity of dark asphalt (emulator choice: 5–10 % is typical).
pub const ASPHALT_REMISSION: f64 = 0.08;
/// Fresh white road paint (emulator choice; retroreflective paint reads higher).
pub const PAINT_REMISSION: f64 = 0.75;
/// Concrete kerbs, medians and walls (emulator choice).
pub const CONCRETE_REMISSION: f64 = 0.40;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LineStyle {
    Solid,
    Dashed,
    None,
}

/// Painted longitudinal lines.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lines {
    /// Lines at the outer edges of the lanes (and beside a median).
    pub edge: LineStyle,
    /// Lines between lanes.
    pub separator: LineStyle,
    pub width_m: f64,
    pub remission: f64,
    /// Dash and gap lengths of dashed lines, m (3 m / 9 m: Austroads lane lines).
    pub dash_m: f64,
    pub gap_m: f64,
    /// 0 fresh … 1 worn away: remission falls linearly to the asphalt's.
    pub fade: f64,
}

impl Default for Lines {
    fn default() -> Self {
        Self {
            edge: LineStyle::Solid,
            separator: LineStyle::Dashed,
            width_m: 0.10,
            remission: PAINT_REMISSION,
            dash_m: 3.0,
            gap_m: 9.0,
            fade: 0.0,
        }
    }
}

/// A kerb at one carriageway edge: a vertical face, then a footpath of `width_m`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curb {
    pub side: Side,
    pub height_m: f64,
    #[serde(default = "default_footpath_m")]
    pub width_m: f64,
}

fn default_footpath_m() -> f64 {
    1.5
}

/// A raised median between two lanes (a divided carriageway).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Median {
    /// The median follows this lane (numbered from 1 at the left).
    pub after_lane: u32,
    pub width_m: f64,
    pub height_m: f64,
}

/// Walls beside the road (tunnels bring their own).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    #[serde(default)]
    pub left: bool,
    #[serde(default)]
    pub right: bool,
    pub height_m: f64,
    /// Distance of each wall from the carriageway's outer edge (beyond the kerb's footpath), m.
    #[serde(default)]
    pub gap_m: f64,
}

/// The cross-section from `from_m` until the next one.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossSectionSpec {
    pub from_m: f64,
    pub lanes: u32,
    #[serde(default = "default_lane_width_m")]
    pub lane_width_m: f64,
    #[serde(default = "default_shoulder_m")]
    pub left_shoulder_m: f64,
    #[serde(default = "default_shoulder_m")]
    pub right_shoulder_m: f64,
    #[serde(default)]
    pub lines: Lines,
    #[serde(default)]
    pub curbs: Vec<Curb>,
    pub median: Option<Median>,
    pub walls: Option<Walls>,
    #[serde(default = "default_asphalt")]
    pub asphalt_remission: f64,
}

fn default_lane_width_m() -> f64 {
    3.5
}
fn default_shoulder_m() -> f64 {
    0.5
}
fn default_asphalt() -> f64 {
    ASPHALT_REMISSION
}

/// A painted line across the section.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LinePos {
    pub centre_m: f64,
    pub width_m: f64,
    pub style: LineStyle,
}

/// A kerb face: where it stands, which way the top lies, how high.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurbPos {
    /// The face, m from the left border.
    pub face_m: f64,
    /// The raised top spans face…face±width on this side.
    pub top_from_m: f64,
    pub top_to_m: f64,
    pub height_m: f64,
}

/// The resolved geometry of a section.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Lane `i` spans `lanes[i].0 … lanes[i].1`.
    pub lanes: Vec<(f64, f64)>,
    pub lines: Vec<LinePos>,
    /// Kerbs at the carriageway edges and the median's two faces.
    pub curbs: Vec<CurbPos>,
    /// Right edge of the carriageway, m.
    pub right_border_m: f64,
    /// Outermost extents of the section (footpaths included), m.
    pub extent_m: (f64, f64),
    /// Wall positions and height.
    pub walls: Vec<(f64, f64)>,
}

impl CrossSectionSpec {
    pub(crate) fn validate(&self, scene: &Scene, i: usize) -> Result<(), SceneError> {
        let f = |name: &str| format!("cross_section[{i}].{name}");
        if !(1..=8).contains(&self.lanes) {
            return Err(scene.invalid(f("lanes"), "1…8", self.lanes));
        }
        for (name, x, lo, hi) in [
            ("lane_width_m", self.lane_width_m, 2.0, 6.0),
            ("left_shoulder_m", self.left_shoulder_m, 0.0, 5.0),
            ("right_shoulder_m", self.right_shoulder_m, 0.0, 5.0),
            ("lines.width_m", self.lines.width_m, 0.0, 0.5),
            ("lines.remission", self.lines.remission, 0.0, 1.0),
            ("lines.fade", self.lines.fade, 0.0, 1.0),
            ("asphalt_remission", self.asphalt_remission, 0.0, 1.0),
        ] {
            if !(lo..=hi).contains(&x) {
                return Err(scene.invalid(f(name), "a value in the documented range", x));
            }
        }
        if self.lines.dash_m <= 0.0 || self.lines.gap_m <= 0.0 {
            return Err(scene.invalid(
                f("lines.dash_m"),
                "positive dash and gap",
                self.lines.dash_m,
            ));
        }
        if let Some(m) = self.median {
            if m.after_lane == 0 || m.after_lane >= self.lanes {
                return Err(scene.invalid(
                    f("median.after_lane"),
                    "a lane with another lane to its right",
                    m.after_lane,
                ));
            }
            if !(m.width_m > 0.0 && m.width_m < 20.0 && m.height_m >= 0.0 && m.height_m < 2.0) {
                return Err(scene.invalid(
                    f("median"),
                    "width 0…20 m, height 0…2 m",
                    format!("{} m × {} m", m.width_m, m.height_m),
                ));
            }
        }
        for (j, c) in self.curbs.iter().enumerate() {
            if !(c.height_m > 0.0 && c.height_m < 1.0 && c.width_m > 0.0) {
                return Err(scene.invalid(
                    format!("cross_section[{i}].curbs[{j}]"),
                    "height 0…1 m, width > 0",
                    format!("{} m, {} m", c.height_m, c.width_m),
                ));
            }
        }
        if i > 0
            && self.from_m.partial_cmp(&scene.cross_section[i - 1].from_m)
                != Some(std::cmp::Ordering::Greater)
        {
            return Err(scene.invalid(
                f("from_m"),
                "greater than the previous section's",
                self.from_m,
            ));
        }
        if i == 0 && self.from_m != 0.0 {
            return Err(scene.invalid(f("from_m"), "0 for the first section", self.from_m));
        }
        Ok(())
    }

    /// Lane edges, lines, kerbs and walls of this section.
    pub fn layout(&self) -> Layout {
        let mut lanes = Vec::new();
        let mut lines = Vec::new();
        let mut curbs = Vec::new();
        let mut u = self.left_shoulder_m;
        let line = |centre_m, style| LinePos {
            centre_m,
            width_m: self.lines.width_m,
            style,
        };
        lines.push(line(u, self.lines.edge));
        for lane in 1..=self.lanes {
            lanes.push((u, u + self.lane_width_m));
            u += self.lane_width_m;
            match self.median {
                Some(m) if m.after_lane == lane => {
                    lines.push(line(u, self.lines.edge));
                    curbs.push(CurbPos {
                        face_m: u + 0.3,
                        top_from_m: u + 0.3,
                        top_to_m: u + 0.3 + m.width_m,
                        height_m: m.height_m,
                    });
                    curbs.push(CurbPos {
                        face_m: u + 0.3 + m.width_m,
                        top_from_m: u + 0.3,
                        top_to_m: u + 0.3 + m.width_m,
                        height_m: m.height_m,
                    });
                    // 0.3 m of road each side of the median (the lines sit on the lane edges).
                    u += m.width_m + 0.6;
                    lines.push(line(u, self.lines.edge));
                }
                _ if lane < self.lanes => lines.push(line(u, self.lines.separator)),
                _ => lines.push(line(u, self.lines.edge)),
            }
        }
        let right_border_m = u + self.right_shoulder_m;
        let (mut lo, mut hi) = (0.0_f64, right_border_m);
        for c in &self.curbs {
            match c.side {
                Side::Left => {
                    curbs.push(CurbPos {
                        face_m: 0.0,
                        top_from_m: -c.width_m,
                        top_to_m: 0.0,
                        height_m: c.height_m,
                    });
                    lo = lo.min(-c.width_m);
                }
                Side::Right => {
                    curbs.push(CurbPos {
                        face_m: right_border_m,
                        top_from_m: right_border_m,
                        top_to_m: right_border_m + c.width_m,
                        height_m: c.height_m,
                    });
                    hi = hi.max(right_border_m + c.width_m);
                }
            }
        }
        let mut walls = Vec::new();
        if let Some(w) = self.walls {
            if w.left {
                lo -= w.gap_m;
                walls.push((lo, w.height_m));
            }
            if w.right {
                hi += w.gap_m;
                walls.push((hi, w.height_m));
            }
        }
        lines.retain(|l| l.style != LineStyle::None);
        curbs.sort_by(|a, b| a.face_m.total_cmp(&b.face_m));
        Layout {
            lanes,
            lines,
            curbs,
            right_border_m,
            extent_m: (lo, hi),
            walls,
        }
    }

    /// Whether a line of `style` is painted at chainage `s_m` (dashes start at the section).
    pub fn painted_at(&self, style: LineStyle, s_m: f64) -> bool {
        match style {
            LineStyle::Solid => true,
            LineStyle::None => false,
            LineStyle::Dashed => {
                (s_m - self.from_m).rem_euclid(self.lines.dash_m + self.lines.gap_m)
                    < self.lines.dash_m
            }
        }
    }

    /// Remission of the painted lines after fading.
    pub fn line_remission(&self) -> f64 {
        self.asphalt_remission
            + (self.lines.remission - self.asphalt_remission) * (1.0 - self.lines.fade)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> CrossSectionSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn lanes_and_lines_sit_where_the_widths_put_them() {
        let cs = spec("from_m = 0\nlanes = 3\nlane_width_m = 3.4\nleft_shoulder_m = 0.8");
        let l = cs.layout();
        assert_eq!(l.lanes.len(), 3);
        assert!((l.lanes[2].0 - (0.8 + 6.8)).abs() < 1e-12);
        let centres: Vec<f64> = l.lines.iter().map(|x| x.centre_m).collect();
        assert_eq!(centres.len(), 4);
        assert!((centres[3] - 11.0).abs() < 1e-12);
        assert_eq!(l.lines[1].style, LineStyle::Dashed);
        assert!((l.right_border_m - 11.5).abs() < 1e-12);
    }

    #[test]
    fn a_median_splits_the_carriageway_with_two_faces() {
        let cs = spec(
            "from_m = 0\nlanes = 4\nmedian = { after_lane = 2, width_m = 1.04, height_m = 0.26 }",
        );
        let l = cs.layout();
        let faces: Vec<f64> = l.curbs.iter().map(|c| c.face_m).collect();
        assert_eq!(faces.len(), 2);
        assert!((faces[1] - faces[0] - 1.04).abs() < 1e-12);
        assert!(l.lanes[2].0 > faces[1]);
        assert!(cs.painted_at(LineStyle::Dashed, 1.0) && !cs.painted_at(LineStyle::Dashed, 5.0));
    }
}
