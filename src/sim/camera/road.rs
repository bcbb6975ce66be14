//! The road near the camera as a table of chainage knots, to map world points to road
//! coordinates `(s, u)` and heights quickly (the route itself is exact but slow per pixel).
//!
//! Between knots [`KNOT_SPACING_M`] apart the reference line is taken as straight: on a
//! curve of radius R that misplaces a point by at most (ds/2)²/(2R) (0.4 mm at R = 20 m).

use crate::sim::scene::slicing::Ground;
use crate::sim::scene::{Layout, Scene};
use crate::sim::world::WorldModel;

/// Chainage step of the knot table, m.
pub const KNOT_SPACING_M: f64 = 0.25;
/// Locating a point re-picks its knot at most this many times (from a far hint).
const MAX_LOCATE_STEPS: usize = 12;

/// One chainage sample of the reference line (the road's left border).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    pub s_m: f64,
    pub east_m: f64,
    pub north_m: f64,
    /// Elevation of the nominal road, m.
    pub up_m: f64,
    /// Unit tangent (east, north).
    pub te: f64,
    pub tn: f64,
    pub grade: f64,
    /// Index of the cross-section in force.
    pub section: usize,
    /// The vehicle lane's wheel-path offsets (the road's height field is built on them).
    pub ul_m: f64,
    pub ur_m: f64,
}

/// A world point in road coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadPoint {
    pub s_m: f64,
    /// Offset from the left border, to the right, m.
    pub u_m: f64,
    /// Knot used (a hint for the next point).
    pub k: usize,
    /// Elevation of the nominal road at `s`, m.
    pub up_m: f64,
}

/// The knot table over a chainage range.
#[derive(Debug, Clone)]
pub struct Strip {
    pub knots: Vec<Knot>,
}

/// Index of the cross-section in force at `s_m` (the last one starting at or before it).
pub fn section_index(scene: &Scene, s_m: f64) -> usize {
    scene
        .cross_section
        .iter()
        .rposition(|cs| cs.from_m <= s_m)
        .unwrap_or(0)
}

impl Strip {
    /// Knots from `from_m` to `to_m` (beyond the route's ends the road runs on straight).
    pub fn new(model: &WorldModel, layouts: &[Layout], from_m: f64, to_m: f64) -> Strip {
        let route = &model.route;
        let length = route.length_m();
        let n = ((to_m - from_m) / KNOT_SPACING_M).ceil().max(1.0) as usize + 1;
        let knots = (0..n)
            .map(|i| {
                let s = from_m + i as f64 * KNOT_SPACING_M;
                let sc = s.clamp(0.0, length);
                let p = route.pose(sc);
                let (tn, te) = p.yaw_rad.sin_cos();
                let beyond = s - sc;
                let section = section_index(&model.scene, s);
                let centre = layouts
                    .get(section)
                    .and_then(|l| {
                        let lane = model.ground.lane.max(1) as usize - 1;
                        l.lanes.get(lane).or(l.lanes.last())
                    })
                    .map_or(0.0, |(a, b)| (a + b) / 2.0);
                let half = model.ground.track_m / 2.0;
                Knot {
                    s_m: s,
                    east_m: p.east_m + beyond * te,
                    north_m: p.north_m + beyond * tn,
                    up_m: p.up_m + beyond * p.grade,
                    te,
                    tn,
                    grade: p.grade,
                    section,
                    ul_m: centre - half,
                    ur_m: centre + half,
                }
            })
            .collect();
        Strip { knots }
    }

    /// The knot nearest `s_m` (clamped to the table).
    pub fn knot_at(&self, s_m: f64) -> usize {
        let s0 = self.knots.first().map_or(0.0, |k| k.s_m);
        let i = ((s_m - s0) / KNOT_SPACING_M).round().max(0.0) as usize;
        i.min(self.knots.len().saturating_sub(1))
    }

    /// Road coordinates of world `(east, north)`, starting the search at knot `hint`.
    pub fn locate(&self, east_m: f64, north_m: f64, hint: usize) -> Option<RoadPoint> {
        let last = self.knots.len().checked_sub(1)?;
        let mut k = hint.min(last);
        for _ in 0..MAX_LOCATE_STEPS {
            let kn = self.knots.get(k)?;
            let (de, dn) = (east_m - kn.east_m, north_m - kn.north_m);
            let a = de * kn.te + dn * kn.tn;
            let step = (a / KNOT_SPACING_M).round();
            let next = (k as f64 + step).clamp(0.0, last as f64) as usize;
            if next == k {
                return Some(RoadPoint {
                    s_m: kn.s_m + a,
                    u_m: de * kn.tn - dn * kn.te,
                    k,
                    up_m: kn.up_m + a * kn.grade,
                });
            }
            k = next;
        }
        let kn = self.knots.get(k)?;
        let (de, dn) = (east_m - kn.east_m, north_m - kn.north_m);
        let a = de * kn.te + dn * kn.tn;
        Some(RoadPoint {
            s_m: kn.s_m + a,
            u_m: de * kn.tn - dn * kn.te,
            k,
            up_m: kn.up_m + a * kn.grade,
        })
    }

    /// Height of the road surface (kerbs aside) at `p`, m: the nominal road plus the
    /// vehicle lane's wheel-path profiles (`Ground::z_between_m`, as the scanners see it).
    pub fn ground_up_m(&self, ground: &Ground, p: &RoadPoint) -> f64 {
        match self.knots.get(p.k) {
            Some(kn) => p.up_m + ground.z_between_m(p.s_m, p.u_m, kn.ul_m, kn.ur_m),
            None => p.up_m,
        }
    }

    pub fn knot(&self, k: usize) -> Option<&Knot> {
        self.knots.get(k)
    }
}
