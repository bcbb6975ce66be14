//! The emulator's world: a road cross-section made of flat surfaces, and 2-D ray casting into it.
//!
//! Everything happens in the scan plane, which is perpendicular to the direction of travel
//! (DESIGN.md, "Mounting"). Coordinates of the cross-section, in metres:
//!
//! ```text
//!            z (up)
//!            ▲      ceiling (z = ceiling_height_m)
//!   ┌────────┼────────┐
//!   │ wall   │   wall │        lanes are lane_width_m wide; painted lines (line_width_m) sit
//!   │        │        │        centred on each lane boundary, high remission; asphalt is low
//!   └──═─────═─────═──┘──► y   the road surface is z = 0; y = 0 is the centre line
//! ```
//!
//! A scene is a list of straight [`Surface`] segments, each with a remission (diffuse
//! reflectivity, 0…1). The flat road of [`FlatRoad`] is built from such segments, so a later
//! scene file (curbs, barriers, bridges) only adds segments.

use serde::Deserialize;

/// A point of the cross-section, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Lateral position, m (+y towards device angle 0°).
    pub y_m: f64,
    /// Height above the road surface, m.
    pub z_m: f64,
}

/// What a surface is made of; lets ground truth tell lines from asphalt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceKind {
    Asphalt,
    PaintedLine,
    Wall,
    Ceiling,
    /// A surface marking (digits, arrows, words) painted on the road.
    Marking,
    /// Kerb or median face and top.
    Curb,
    /// Underside of an overhead structure (tunnel ceiling, bridge deck, beams, poles).
    Structure,
}

/// One straight piece of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub kind: SurfaceKind,
    pub from: Point,
    pub to: Point,
    /// Diffuse reflectivity, 0 (black) … 1 (white paper).
    pub remission: f64,
}

/// What a ray met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance from the ray origin, m.
    pub range_m: f64,
    /// Remission of the surface hit, 0…1.
    pub remission: f64,
    pub kind: SurfaceKind,
    /// |cos| of the angle between the ray and the surface normal (1 = head-on).
    pub incidence_cos: f64,
}

/// A flat road in a tunnel-like box: two lanes, three painted lines, shoulders, walls, ceiling.
///
/// The default is a two-lane road of 3.5 m lanes (a common trunk-road lane width) with 0.15 m
/// lines, 1 m shoulders, and a ceiling at 5 m (a typical tunnel/overpass clearance).
/// Remissions are plausible values (dark asphalt ≈ 8 %, fresh paint ≈ 80 %, concrete ≈ 45 %);
/// they are emulator choices, not measurements.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlatRoad {
    pub lane_count: u32,
    pub lane_width_m: f64,
    pub line_width_m: f64,
    pub shoulder_width_m: f64,
    pub ceiling_height_m: f64,
    pub asphalt_remission: f64,
    pub line_remission: f64,
    pub wall_remission: f64,
    pub ceiling_remission: f64,
}

impl Default for FlatRoad {
    fn default() -> Self {
        Self {
            lane_count: 2,
            lane_width_m: 3.5,
            line_width_m: 0.15,
            shoulder_width_m: 1.0,
            ceiling_height_m: 5.0,
            asphalt_remission: 0.08,
            line_remission: 0.80,
            wall_remission: 0.45,
            ceiling_remission: 0.35,
        }
    }
}

impl FlatRoad {
    /// Half the width between the walls, m.
    pub fn half_width_m(&self) -> f64 {
        f64::from(self.lane_count) * self.lane_width_m / 2.0 + self.shoulder_width_m
    }

    /// Lateral centres of the painted lines (every lane boundary, edges included), m.
    pub fn line_centres_m(&self) -> Vec<f64> {
        let road_half_m = f64::from(self.lane_count) * self.lane_width_m / 2.0;
        (0..=self.lane_count)
            .map(|i| -road_half_m + f64::from(i) * self.lane_width_m)
            .collect()
    }

    /// The scene as surfaces: road pieces (asphalt and paint alternating), two walls, ceiling.
    pub fn slice(&self) -> Slice {
        let half = self.half_width_m();
        let top = self.ceiling_height_m;
        let at = |y_m: f64, z_m: f64| Point { y_m, z_m };
        let mut surfaces = Vec::new();
        let mut y = -half;
        for centre in self.line_centres_m() {
            let (left, right) = (
                centre - self.line_width_m / 2.0,
                centre + self.line_width_m / 2.0,
            );
            surfaces.push(Surface {
                kind: SurfaceKind::Asphalt,
                from: at(y, 0.0),
                to: at(left, 0.0),
                remission: self.asphalt_remission,
            });
            surfaces.push(Surface {
                kind: SurfaceKind::PaintedLine,
                from: at(left, 0.0),
                to: at(right, 0.0),
                remission: self.line_remission,
            });
            y = right;
        }
        surfaces.push(Surface {
            kind: SurfaceKind::Asphalt,
            from: at(y, 0.0),
            to: at(half, 0.0),
            remission: self.asphalt_remission,
        });
        for side in [-half, half] {
            surfaces.push(Surface {
                kind: SurfaceKind::Wall,
                from: at(side, 0.0),
                to: at(side, top),
                remission: self.wall_remission,
            });
        }
        surfaces.push(Surface {
            kind: SurfaceKind::Ceiling,
            from: at(-half, top),
            to: at(half, top),
            remission: self.ceiling_remission,
        });
        Slice {
            surfaces,
            arcs: Vec::new(),
        }
    }
}

/// A set of surfaces that rays can be cast against.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Slice {
    pub surfaces: Vec<Surface>,
    /// Circular arcs (cylinder ceilings cut by the scan plane), intersected exactly.
    pub arcs: Vec<ArcSurface>,
}

/// A circular arc of the cross-section: the points `centre + radius·(cos a, sin a)` with
/// `from_deg ≤ a ≤ to_deg` (angles from +y towards +z).
#[derive(Debug, Clone, PartialEq)]
pub struct ArcSurface {
    pub kind: SurfaceKind,
    pub centre: Point,
    pub radius_m: f64,
    pub from_deg: f64,
    pub to_deg: f64,
    pub remission: f64,
}

/// Rays closer than this to a surface's line are treated as parallel to it (no hit).
const PARALLEL_EPSILON: f64 = 1e-12;

impl Slice {
    /// The nearest surface a ray from `origin` in direction `angle_deg` meets.
    ///
    /// `angle_deg` is measured in the cross-section from +y towards +z (90° = straight up).
    /// Returns `None` when the ray meets nothing (it leaves the scene).
    pub fn cast(&self, origin: Point, angle_deg: f64) -> Option<Hit> {
        let (dz, dy) = angle_deg.to_radians().sin_cos();
        let mut best: Option<Hit> = None;
        for surface in &self.surfaces {
            let Some(range_m) = intersect(origin, dy, dz, surface) else {
                continue;
            };
            if best.is_none_or(|b| range_m < b.range_m) {
                best = Some(Hit {
                    range_m,
                    remission: surface.remission,
                    kind: surface.kind,
                    incidence_cos: incidence_cos(dy, dz, surface),
                });
            }
        }
        for arc in &self.arcs {
            let Some((range_m, cos)) = intersect_arc(origin, dy, dz, arc) else {
                continue;
            };
            if best.is_none_or(|b| range_m < b.range_m) {
                best = Some(Hit {
                    range_m,
                    remission: arc.remission,
                    kind: arc.kind,
                    incidence_cos: cos,
                });
            }
        }
        best
    }
}

/// |cos| of the incidence angle of the unit ray (dy, dz) on a segment.
fn incidence_cos(dy: f64, dz: f64, surface: &Surface) -> f64 {
    let (ey, ez) = (
        surface.to.y_m - surface.from.y_m,
        surface.to.z_m - surface.from.z_m,
    );
    let len = ey.hypot(ez);
    if len == 0.0 {
        return 1.0;
    }
    // Normal (−ez, ey)/len; cos = |d·n|.
    ((-ez * dy + ey * dz) / len).abs()
}

/// Nearest hit ahead of the unit ray on an arc: distance and |cos| of incidence.
fn intersect_arc(origin: Point, dy: f64, dz: f64, arc: &ArcSurface) -> Option<(f64, f64)> {
    // |o + t·d − c|² = r²  →  t² + 2t(w·d) + |w|² − r² = 0 with w = o − c.
    let (wy, wz) = (origin.y_m - arc.centre.y_m, origin.z_m - arc.centre.z_m);
    let b = wy * dy + wz * dz;
    let c = wy * wy + wz * wz - arc.radius_m * arc.radius_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    [-b - root, -b + root]
        .into_iter()
        .filter(|&t| t > 0.0)
        .find_map(|t| {
            let (py, pz) = (wy + t * dy, wz + t * dz);
            let a = pz.atan2(py).to_degrees();
            let within = (arc.from_deg..=arc.to_deg).contains(&a)
                || (arc.from_deg..=arc.to_deg).contains(&(a + 360.0))
                || (arc.from_deg..=arc.to_deg).contains(&(a - 360.0));
            within.then(|| (t, ((py * dy + pz * dz) / arc.radius_m).abs()))
        })
}

/// Distance along the unit ray (dy, dz) from `origin` to the segment, if it is hit ahead.
fn intersect(origin: Point, dy: f64, dz: f64, surface: &Surface) -> Option<f64> {
    // Solve origin + t·d = from + s·(to − from) for t ≥ 0, 0 ≤ s ≤ 1 (Cramer's rule).
    let (ey, ez) = (
        surface.to.y_m - surface.from.y_m,
        surface.to.z_m - surface.from.z_m,
    );
    let denom = dy * ez - dz * ey;
    if denom.abs() < PARALLEL_EPSILON {
        return None;
    }
    let (wy, wz) = (surface.from.y_m - origin.y_m, surface.from.z_m - origin.z_m);
    let t = (wy * ez - wz * ey) / denom;
    let s = (wy * dz - wz * dy) / denom;
    (t > 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    const H_M: f64 = 2.3;

    fn scanner() -> Point {
        Point { y_m: 0.3, z_m: H_M }
    }

    #[test]
    fn straight_up_meets_the_ceiling_at_its_height_above_the_scanner() {
        let road = FlatRoad::default();
        let hit = road.slice().cast(scanner(), 90.0).unwrap();
        assert_eq!(hit.kind, SurfaceKind::Ceiling);
        assert!((hit.range_m - (road.ceiling_height_m - H_M)).abs() < 1e-12);
    }

    #[test]
    fn oblique_rays_to_the_road_are_h_over_cos_offset() {
        let scene = FlatRoad::default().slice();
        for offset_deg in [0.0_f64, 10.0, 25.0, 44.0, -30.0] {
            let hit = scene.cast(scanner(), 270.0 + offset_deg).unwrap();
            let expected = H_M / offset_deg.to_radians().cos();
            assert!(
                (hit.range_m - expected).abs() < 1e-9,
                "{offset_deg}°: {hit:?}"
            );
        }
    }

    #[test]
    fn horizontal_rays_meet_the_walls() {
        let road = FlatRoad::default();
        let scene = road.slice();
        let right = scene.cast(scanner(), 0.0).unwrap();
        let left = scene.cast(scanner(), 180.0).unwrap();
        assert_eq!(right.kind, SurfaceKind::Wall);
        assert!((right.range_m - (road.half_width_m() - 0.3)).abs() < 1e-12);
        assert!((left.range_m - (road.half_width_m() + 0.3)).abs() < 1e-12);
    }

    #[test]
    fn a_ray_aimed_at_a_line_centre_sees_paint_and_beside_it_asphalt() {
        let road = FlatRoad::default();
        let scene = road.slice();
        let origin = Point { y_m: 0.0, z_m: H_M };
        for centre in road.line_centres_m() {
            let aim = |y: f64| (-H_M).atan2(y - origin.y_m).to_degrees();
            let on = scene.cast(origin, aim(centre)).unwrap();
            assert_eq!(on.kind, SurfaceKind::PaintedLine);
            assert_eq!(on.remission, road.line_remission);
            let beside = scene.cast(origin, aim(centre + 0.3)).unwrap();
            assert_eq!(beside.kind, SurfaceKind::Asphalt);
        }
    }

    #[test]
    fn a_ray_from_outside_pointing_away_hits_nothing() {
        let scene = FlatRoad::default().slice();
        let outside = Point {
            y_m: 0.0,
            z_m: 10.0,
        };
        assert_eq!(scene.cast(outside, 90.0), None);
    }
}
