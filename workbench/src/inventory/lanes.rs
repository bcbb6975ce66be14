//! Lanes along the run from the road evidence of many cross-sections.
//!
//! The LMS111 on the frame does not see the road within about its own height to either side
//! (its 90° blind sector points down), so the lines of the vehicle's own lane are rarely
//! seen. The lane model therefore starts from the survey practice that the vehicle drives in
//! the middle of its lane, lane width from calibration, and adds a lane on either side while
//! road-level evidence (road inliers, painted lines, the road boundary) reaches past that
//! lane's centre — the road width as the condition for predicting lines [thesis §4.3].

use serde::Serialize;

use crate::survey::Section;

/// Lanes of one stretch, numbered from the left (1 = leftmost).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneLayout {
    /// `(left_y_m, right_y_m)` per lane, left to right (y is positive to the left).
    pub lanes: Vec<(f64, f64)>,
    /// Index into `lanes` of the vehicle's lane.
    pub vehicle_lane: usize,
    /// Lateral position of the road's left border, m.
    pub left_border_y_m: f64,
    /// Evidence: farthest road-level returns to the left and right (medians), m.
    pub left_reach_m: Option<f64>,
    pub right_reach_m: Option<f64>,
}

impl LaneLayout {
    /// Offset of `y_m` from the left border, m (positive to the right).
    pub fn offset_m(&self, y_m: f64) -> f64 {
        self.left_border_y_m - y_m
    }

    /// 1-based lane number containing `y_m`.
    pub fn lane_of(&self, y_m: f64) -> Option<usize> {
        self.lanes
            .iter()
            .position(|&(l, r)| y_m <= l && y_m >= r)
            .map(|i| i + 1)
    }
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The lane layout over `sections`.
pub fn layout(sections: &[&Section], lane_width_m: f64, left_shoulder_m: f64) -> LaneLayout {
    let half = lane_width_m / 2.0;
    let mut lefts = Vec::new();
    let mut rights = Vec::new();
    let mut left_walls = Vec::new();
    for s in sections {
        let Some(g) = s.ground else { continue };
        let mut lo = g.right_y_m;
        let mut hi = g.left_y_m;
        for st in s.stripes.iter().filter(|st| st.contrast > 0.3) {
            let c = st.stripe.centre_y_m();
            lo = lo.min(c);
            hi = hi.max(c);
        }
        if let Some(b) = s.right {
            lo = lo.min(b.y_m);
        }
        if let Some(b) = s.left {
            hi = hi.max(b.y_m);
            left_walls.push(b.y_m);
        }
        lefts.push(hi);
        rights.push(lo);
    }
    let left_reach = median(&mut lefts);
    let right_reach = median(&mut rights);
    let mut lanes = vec![(half, -half)];
    let mut vehicle_lane = 0;
    // To the left: a lane whose centre the road evidence passes.
    let mut k = 1.0;
    while let Some(reach) = left_reach {
        let centre = k * lane_width_m;
        if reach < centre || k > 6.0 {
            break;
        }
        lanes.insert(0, (centre + half, centre - half));
        vehicle_lane += 1;
        k += 1.0;
    }
    let mut k = 1.0;
    while let Some(reach) = right_reach {
        let centre = -k * lane_width_m;
        if reach > centre || k > 6.0 {
            break;
        }
        lanes.push((centre + half, centre - half));
        k += 1.0;
    }
    let leftmost = lanes.first().map_or(half, |l| l.0);
    let left_border_y_m = median(&mut left_walls)
        .filter(|&w| (w - leftmost).abs() < 1.0)
        .unwrap_or(leftmost + left_shoulder_m);
    LaneLayout {
        lanes,
        vehicle_lane,
        left_border_y_m,
        left_reach_m: left_reach,
        right_reach_m: right_reach,
    }
}
