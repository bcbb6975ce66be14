//! The route: straights and circular curves by chainage, with grades, as a plane curve plus
//! an elevation profile.
//!
//! The reference line is the road's left border. Grades are stated per segment and
//! interpolated linearly between segment midpoints (a parabolic vertical curve between
//! tangents), so the vehicle's pitch has no steps.

use serde::Deserialize;

use super::{Scene, SceneError};

/// Which way a curve turns, seen in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Turn {
    Left,
    Right,
}

/// One piece of the route.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RouteSegment {
    Straight {
        length_m: f64,
        /// Rise per run, % (negative descends).
        #[serde(default)]
        grade_pct: f64,
    },
    Curve {
        length_m: f64,
        radius_m: f64,
        direction: Turn,
        #[serde(default)]
        grade_pct: f64,
    },
}

impl RouteSegment {
    pub fn length_m(&self) -> f64 {
        match self {
            RouteSegment::Straight { length_m, .. } | RouteSegment::Curve { length_m, .. } => {
                *length_m
            }
        }
    }

    fn grade(&self) -> f64 {
        match self {
            RouteSegment::Straight { grade_pct, .. } | RouteSegment::Curve { grade_pct, .. } => {
                grade_pct / 100.0
            }
        }
    }

    /// Curvature, 1/m, positive turning left.
    fn curvature_per_m(&self) -> f64 {
        match self {
            RouteSegment::Straight { .. } => 0.0,
            RouteSegment::Curve {
                radius_m,
                direction,
                ..
            } => match direction {
                Turn::Left => 1.0 / radius_m,
                Turn::Right => -1.0 / radius_m,
            },
        }
    }

    pub(crate) fn validate(&self, scene: &Scene, i: usize) -> Result<(), SceneError> {
        let l = self.length_m();
        if !(l > 0.0 && l < 1e6) {
            return Err(scene.invalid(format!("route[{i}].length_m"), "0 < length < 1000 km", l));
        }
        if !(-0.3..0.3).contains(&self.grade()) {
            return Err(scene.invalid(
                format!("route[{i}].grade_pct"),
                "−30…30 %",
                self.grade() * 100.0,
            ));
        }
        if let RouteSegment::Curve { radius_m, .. } = self {
            if !(*radius_m >= 5.0 && radius_m.is_finite()) {
                return Err(scene.invalid(format!("route[{i}].radius_m"), "≥ 5 m", radius_m));
            }
        }
        Ok(())
    }
}

/// Where the reference line is at a chainage, local east-north-up, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadPose {
    pub east_m: f64,
    pub north_m: f64,
    pub up_m: f64,
    /// Direction of travel, radians counter-clockwise from east (ENU yaw).
    pub yaw_rad: f64,
    /// dz/ds.
    pub grade: f64,
    /// 1/m, positive turning left.
    pub curvature_per_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct Piece {
    start_m: f64,
    length_m: f64,
    east_m: f64,
    north_m: f64,
    yaw_rad: f64,
    curvature_per_m: f64,
}

/// The route as a function of chainage.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pieces: Vec<Piece>,
    /// (chainage, grade) knots: segment midpoints, plus both ends.
    grade_knots: Vec<(f64, f64)>,
    /// Elevation at each knot, m.
    up_knots: Vec<f64>,
    length_m: f64,
}

impl Route {
    /// The route of `segments`, starting at the origin heading `heading_deg` (from north, clockwise).
    pub fn new(segments: &[RouteSegment], heading_deg: f64) -> Self {
        let mut pieces = Vec::new();
        let (mut s, mut e, mut n) = (0.0, 0.0, 0.0);
        let mut yaw = (90.0 - heading_deg).to_radians();
        let mut knots = Vec::new();
        for seg in segments {
            let (l, k) = (seg.length_m(), seg.curvature_per_m());
            pieces.push(Piece {
                start_m: s,
                length_m: l,
                east_m: e,
                north_m: n,
                yaw_rad: yaw,
                curvature_per_m: k,
            });
            let (de, dn, dyaw) = advance(l, yaw, k);
            e += de;
            n += dn;
            yaw += dyaw;
            knots.push((s + l / 2.0, seg.grade()));
            s += l;
        }
        let first = knots.first().map_or(0.0, |k| k.1);
        let last = knots.last().map_or(0.0, |k| k.1);
        knots.insert(0, (0.0, first));
        knots.push((s, last));
        let mut up = vec![0.0];
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            let prev = up.last().copied().unwrap_or(0.0);
            up.push(prev + (b.0 - a.0) * (a.1 + b.1) / 2.0);
        }
        Self {
            pieces,
            grade_knots: knots,
            up_knots: up,
            length_m: s,
        }
    }

    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The reference line at chainage `s_m` (clamped to the route).
    pub fn pose(&self, s_m: f64) -> RoadPose {
        let s = s_m.clamp(0.0, self.length_m);
        let piece = self
            .pieces
            .iter()
            .rev()
            .find(|p| p.start_m <= s)
            .or(self.pieces.first());
        let (east_m, north_m, yaw_rad, curvature_per_m) = match piece {
            Some(p) => {
                let (de, dn, dyaw) = advance(s - p.start_m, p.yaw_rad, p.curvature_per_m);
                (
                    p.east_m + de,
                    p.north_m + dn,
                    p.yaw_rad + dyaw,
                    p.curvature_per_m,
                )
            }
            None => (0.0, 0.0, 0.0, 0.0),
        };
        let (up_m, grade) = self.elevation(s);
        RoadPose {
            east_m,
            north_m,
            up_m,
            yaw_rad,
            grade,
            curvature_per_m,
        }
    }

    /// Elevation and grade at `s` (grade linear between knots, elevation its integral).
    fn elevation(&self, s: f64) -> (f64, f64) {
        for (i, w) in self.grade_knots.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            if s <= b.0 || i + 2 == self.grade_knots.len() {
                let span = (b.0 - a.0).max(f64::MIN_POSITIVE);
                let x = (s - a.0).clamp(0.0, span);
                let g = a.1 + (b.1 - a.1) * x / span;
                let up = self.up_knots.get(i).copied().unwrap_or(0.0) + x * (a.1 + g) / 2.0;
                return (up, g);
            }
        }
        (0.0, 0.0)
    }
}

/// Displacement and heading change after `l` m from heading `yaw` with curvature `k`.
fn advance(l: f64, yaw: f64, k: f64) -> (f64, f64, f64) {
    if k.abs() < 1e-12 {
        (l * yaw.cos(), l * yaw.sin(), 0.0)
    } else {
        let dyaw = k * l;
        (
            ((yaw + dyaw).sin() - yaw.sin()) / k,
            (yaw.cos() - (yaw + dyaw).cos()) / k,
            dyaw,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_circle_ends_where_geometry_says() {
        let r = 100.0;
        let route = Route::new(
            &[RouteSegment::Curve {
                length_m: r * std::f64::consts::FRAC_PI_2,
                radius_m: r,
                direction: Turn::Left,
                grade_pct: 0.0,
            }],
            0.0,
        );
        // Heading north, turning left by 90° around a centre 100 m west: ends 100 m west, 100 m north.
        let end = route.pose(route.length_m());
        assert!(
            (end.east_m + r).abs() < 1e-9 && (end.north_m - r).abs() < 1e-9,
            "{end:?}"
        );
        assert!((end.yaw_rad - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn grades_interpolate_between_midpoints_and_integrate_to_elevation() {
        let route = Route::new(
            &[
                RouteSegment::Straight {
                    length_m: 100.0,
                    grade_pct: -4.0,
                },
                RouteSegment::Straight {
                    length_m: 100.0,
                    grade_pct: 4.0,
                },
            ],
            0.0,
        );
        assert!((route.pose(25.0).grade + 0.04).abs() < 1e-12);
        assert!((route.pose(100.0).grade).abs() < 1e-12);
        // Down 50 m at 4 %, a symmetric vertical curve over the next 100 m, up 50 m at 4 %: a sag of −2 m + −2 m + 2 m.
        assert!((route.pose(50.0).up_m + 2.0).abs() < 1e-9);
        assert!((route.pose(100.0).up_m + 3.0).abs() < 1e-9);
        assert!(route.pose(200.0).up_m.abs() < 1e-9);
    }
}
