//! Lane division of one cross-section from its lines, remembered lines and road boundaries.
//!
//! Lines seen in the scan come first; a line remembered from the scans before but missing
//! now is predicted at its remembered position; a gap wider than 1.5 lane widths with no line
//! is split into equal lanes (the road width as the condition for line estimation
//! [thesis §4.3]); a boundary stands in for an edge line that is not painted.

use serde::{Deserialize, Serialize};

/// Lane-division settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaneConfig {
    /// Expected lane width, m (Austroads: 3.5 m on arterial roads and motorways).
    pub lane_width_m: f64,
    /// Tolerance on the lane width when judging line spacing, m.
    pub tolerance_m: f64,
    /// Narrowest lane, m (Austroads' narrowest traffic lane is 2.8 m; narrower gaps are
    /// shoulders or the space between double lines).
    pub min_lane_width_m: f64,
}

impl Default for LaneConfig {
    fn default() -> Self {
        Self {
            lane_width_m: 3.5,
            tolerance_m: 0.35,
            min_lane_width_m: 2.5,
        }
    }
}

/// A lane boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaneLine {
    pub y_m: f64,
    pub source: LineSource,
}

/// Where a lane boundary comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineSource {
    /// A painted line in this scan.
    Seen,
    /// A line of the scans before, missing in this one.
    Remembered,
    /// Split from the road width.
    Predicted,
    /// The road boundary (curb, wall, road edge).
    Boundary,
}

/// One lane, right to left (y grows to the left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lane {
    pub right_y_m: f64,
    pub left_y_m: f64,
}

impl Lane {
    pub fn width_m(&self) -> f64 {
        self.left_y_m - self.right_y_m
    }
}

/// Boundaries and lanes of one cross-section, right to left.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LaneSet {
    pub lines: Vec<LaneLine>,
    pub lanes: Vec<Lane>,
}

/// Lines closer than this are one line, m.
const SAME_LINE_M: f64 = 0.3;

/// Divides the road between `edges` = [right, left] boundary into lanes.
pub fn divide(
    seen: impl Iterator<Item = f64>,
    remembered: impl Iterator<Item = f64>,
    edges: [f64; 2],
    cfg: &LaneConfig,
) -> LaneSet {
    let mut set = LaneSet::default();
    divide_into(seen, remembered, edges, cfg, &mut set);
    set
}

/// As [`divide`], reusing `set`'s buffers.
pub fn divide_into(
    seen: impl Iterator<Item = f64>,
    remembered: impl Iterator<Item = f64>,
    edges: [f64; 2],
    cfg: &LaneConfig,
    set: &mut LaneSet,
) {
    set.lines.clear();
    set.lanes.clear();
    let inside = |y: f64| y > edges[0] - SAME_LINE_M && y < edges[1] + SAME_LINE_M;
    let add = |lines: &mut Vec<LaneLine>, y: f64, source| {
        if inside(y) && !lines.iter().any(|l| (l.y_m - y).abs() < SAME_LINE_M) {
            lines.push(LaneLine { y_m: y, source });
        }
    };
    for y in seen {
        add(&mut set.lines, y, LineSource::Seen);
    }
    for y in remembered {
        add(&mut set.lines, y, LineSource::Remembered);
    }
    // A boundary closes the road where no edge line is near it.
    for y in edges {
        let near = set
            .lines
            .iter()
            .any(|l| (l.y_m - y).abs() < 0.5 * cfg.min_lane_width_m);
        if !near {
            set.lines.push(LaneLine {
                y_m: y,
                source: LineSource::Boundary,
            });
        }
    }
    set.lines.sort_by(|a, b| a.y_m.total_cmp(&b.y_m));
    let mut k = 0;
    while k + 1 < set.lines.len() {
        let (a, b) = (set.lines[k].y_m, set.lines[k + 1].y_m);
        let gap = b - a;
        if gap >= cfg.min_lane_width_m {
            let n = (gap / cfg.lane_width_m).round().max(1.0) as usize;
            if n > 1 && gap > 1.5 * cfg.lane_width_m {
                let w = gap / n as f64;
                for j in 1..n {
                    set.lines.insert(
                        k + j,
                        LaneLine {
                            y_m: a + w * j as f64,
                            source: LineSource::Predicted,
                        },
                    );
                }
                continue;
            }
            set.lanes.push(Lane {
                right_y_m: a,
                left_y_m: b,
            });
        }
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lanes(seen: &[f64], remembered: &[f64], edges: [f64; 2]) -> LaneSet {
        divide(
            seen.iter().copied(),
            remembered.iter().copied(),
            edges,
            &LaneConfig::default(),
        )
    }

    #[test]
    fn three_lines_two_lanes_and_shoulders_are_no_lanes() {
        let s = lanes(&[-3.5, 0.0, 3.5], &[], [-4.5, 4.5]);
        assert_eq!(s.lanes.len(), 2);
        assert_eq!(
            s.lanes[0],
            Lane {
                right_y_m: -3.5,
                left_y_m: 0.0
            }
        );
    }

    #[test]
    fn a_missing_centre_line_is_remembered_or_predicted_from_the_width() {
        let s = lanes(&[-3.5, 3.5], &[0.05], [-4.5, 4.5]);
        assert_eq!(s.lanes.len(), 2);
        assert_eq!(s.lines[1].source, LineSource::Remembered);
        let s = lanes(&[-5.25, 5.25], &[], [-6.0, 6.0]);
        assert_eq!(s.lanes.len(), 3, "{s:?}");
        assert!(
            s.lines
                .iter()
                .filter(|l| l.source == LineSource::Predicted)
                .count()
                == 2
        );
    }

    #[test]
    fn unmarked_road_between_walls_is_divided_by_its_width() {
        let s = lanes(&[], &[], [-3.6, 3.6]);
        assert_eq!(s.lanes.len(), 2, "{s:?}");
        assert_eq!(s.lines[0].source, LineSource::Boundary);
    }
}
