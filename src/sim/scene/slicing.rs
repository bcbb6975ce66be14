//! The scene cut by a scan plane at one chainage: the [`Slice`] the scanners' rays meet.
//!
//! Slice coordinates are the road frame's: `y_m` = offset `u` from the left border (to the
//! right), `z_m` = height above the nominal road. The road surface follows the true wheel
//! path profiles, linear across the road between the two paths and level beyond them.

use super::cross_section::{LineStyle, CONCRETE_REMISSION};
use super::markings::spans_at;
use super::structures::{in_beam, polyline, Structure, Underside, WallSides};
use super::surface::{Material, WheelPaths};
use super::Scene;
use crate::sim::slice::{ArcSurface, Point, Slice, Surface, SurfaceKind};

/// Segments per bulge cross-section.
const BULGE_SEGMENTS: usize = 12;
/// Height of the wall beside an open structure side, m.
const DEFAULT_WALL_M: f64 = 6.0;

/// The road's height field: the vehicle's lane's two wheel paths.
#[derive(Debug, Clone, PartialEq)]
pub struct Ground {
    pub paths: WheelPaths,
    /// Vehicle lane and track, to place the paths at each chainage.
    pub lane: u32,
    pub track_m: f64,
}

impl Ground {
    /// Offsets of the left and right wheel paths at `s_m`.
    pub fn path_offsets(&self, scene: &Scene, s_m: f64) -> (f64, f64) {
        let c = lane_centre(scene, self.lane, s_m);
        (c - self.track_m / 2.0, c + self.track_m / 2.0)
    }

    /// Road surface height at `(s, u)`, m.
    pub fn z_m(&self, scene: &Scene, s_m: f64, u_m: f64) -> f64 {
        let (ul, ur) = self.path_offsets(scene, s_m);
        self.z_between_m(s_m, u_m, ul, ur)
    }

    /// Road surface height at `(s, u)` with the wheel paths at `ul`, `ur` (computed once per slice).
    pub fn z_between_m(&self, s_m: f64, u_m: f64, ul: f64, ur: f64) -> f64 {
        let zl = WheelPaths::height_mm(&self.paths.left_mm, s_m) / 1000.0;
        let zr = WheelPaths::height_mm(&self.paths.right_mm, s_m) / 1000.0;
        let t = ((u_m - ul) / (ur - ul)).clamp(0.0, 1.0);
        zl + t * (zr - zl)
    }
}

/// Centre of lane `lane` (1 = leftmost) at `s_m`.
pub fn lane_centre(scene: &Scene, lane: u32, s_m: f64) -> f64 {
    let layout = scene.section_at(s_m).layout();
    let i = (lane.max(1) - 1) as usize;
    layout
        .lanes
        .get(i)
        .or(layout.lanes.last())
        .map_or(0.0, |(a, b)| (a + b) / 2.0)
}

/// Material of the road at `s_m`.
pub fn material_at(scene: &Scene, s_m: f64) -> Material {
    scene
        .surface
        .iter()
        .find(|sf| (sf.from_m..=sf.to_m).contains(&s_m))
        .map(|sf| sf.material)
        .unwrap_or_default()
}

fn seg(kind: SurfaceKind, a: (f64, f64), b: (f64, f64), remission: f64) -> Surface {
    Surface {
        kind,
        from: Point { y_m: a.0, z_m: a.1 },
        to: Point { y_m: b.0, z_m: b.1 },
        remission,
    }
}

/// The slice at chainage `s_m`.
pub fn slice_at(scene: &Scene, ground: &Ground, s_m: f64) -> Slice {
    let section = scene.section_at(s_m);
    let layout = section.layout();
    let material = material_at(scene, s_m);
    let base_remission = match material {
        Material::Asphalt => section.asphalt_remission,
        m => m.remission(),
    };
    let line_remission = section.line_remission();
    // Painted intervals at this chainage: (from, to, remission, kind).
    let mut paint: Vec<(f64, f64, f64, SurfaceKind)> = layout
        .lines
        .iter()
        .filter(|l| section.painted_at(l.style, s_m) && l.style != LineStyle::None)
        .map(|l| {
            (
                l.centre_m - l.width_m / 2.0,
                l.centre_m + l.width_m / 2.0,
                line_remission,
                SurfaceKind::PaintedLine,
            )
        })
        .collect();
    for m in &scene.markings {
        let (s0, s1, _, _) = m.bounds();
        if (s0..=s1).contains(&s_m) {
            let r = m.remission_over(base_remission);
            paint.extend(
                spans_at(&m.polygons(), s_m)
                    .into_iter()
                    .map(|(a, b)| (a, b, r, SurfaceKind::Marking)),
            );
        }
    }
    let (lo, hi) = layout.extent_m;
    let (ul, ur) = ground.path_offsets(scene, s_m);
    let mut breaks = vec![lo, hi, ul, ur];
    for p in &paint {
        breaks.extend([p.0, p.1]);
    }
    for c in &layout.curbs {
        breaks.extend([c.top_from_m, c.top_to_m]);
    }
    breaks.retain(|u| (lo..=hi).contains(u));
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mut surfaces = Vec::new();
    let mut prev: Option<(f64, f64)> = None; // (u, z) of the last piece's right end
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mid = (a + b) / 2.0;
        let curb = layout
            .curbs
            .iter()
            .find(|c| (c.top_from_m..=c.top_to_m).contains(&mid));
        let (lift, kind, remission) = match curb {
            Some(c) => (c.height_m, SurfaceKind::Curb, CONCRETE_REMISSION),
            None => match paint.iter().rev().find(|p| (p.0..=p.1).contains(&mid)) {
                Some(p) => (0.0, p.3, p.2),
                None => (0.0, SurfaceKind::Asphalt, base_remission),
            },
        };
        let za = ground.z_between_m(s_m, a, ul, ur) + lift;
        let zb = ground.z_between_m(s_m, b, ul, ur) + lift;
        if let Some((pu, pz)) = prev {
            if (pz - za).abs() > 1e-6 {
                surfaces.push(seg(
                    SurfaceKind::Curb,
                    (pu, pz),
                    (a, za),
                    CONCRETE_REMISSION,
                ));
            }
        }
        surfaces.push(seg(kind, (a, za), (b, zb), remission));
        prev = Some((b, zb));
    }
    let structure = scene.structure_at(s_m);
    for &(u, h) in &layout.walls {
        surfaces.push(seg(SurfaceKind::Wall, (u, 0.0), (u, h), CONCRETE_REMISSION));
    }
    let mut arcs = Vec::new();
    if let Some(st) = structure {
        add_structure(st, s_m - st.from_m, (lo, hi), &mut surfaces, &mut arcs);
    }
    Slice { surfaces, arcs }
}

/// Adds the structure's cut at `s_rel` over the road spanning `road`.
fn add_structure(
    st: &Structure,
    s_rel: f64,
    road: (f64, f64),
    out: &mut Vec<Surface>,
    arcs: &mut Vec<ArcSurface>,
) {
    let (lo, hi) = st.extent(road);
    let r = st.remission();
    let k = SurfaceKind::Structure;
    let camber = st.camber(s_rel);
    let base = |u: f64| st.base(u).map(|z| z + camber);
    match &st.underside {
        Underside::Flat { height_m } => {
            out.push(seg(k, (lo, height_m + camber), (hi, height_m + camber), r))
        }
        Underside::Arch {
            crown_height_m,
            crown_offset_m,
            radius_m,
        } => {
            let centre = Point {
                y_m: *crown_offset_m,
                z_m: crown_height_m + camber - radius_m,
            };
            let angle = |u: f64| {
                let d = (u - crown_offset_m).clamp(-radius_m + 1e-9, radius_m - 1e-9);
                (radius_m * radius_m - d * d).sqrt().atan2(d).to_degrees()
            };
            arcs.push(ArcSurface {
                kind: k,
                centre,
                radius_m: *radius_m,
                from_deg: angle(hi),
                to_deg: angle(lo),
                remission: r,
            });
        }
        Underside::Profile { points } => {
            let mut us: Vec<f64> = points
                .iter()
                .map(|p| p[0])
                .filter(|u| (lo..hi).contains(u))
                .collect();
            us.insert(0, lo);
            us.push(hi);
            for w in us.windows(2) {
                let (za, zb) = (
                    polyline(points, w[0]).unwrap_or(0.0),
                    polyline(points, w[1]).unwrap_or(0.0),
                );
                out.push(seg(k, (w[0], za + camber), (w[1], zb + camber), r));
            }
        }
    }
    let wall_top = |u: f64| base(u).unwrap_or(DEFAULT_WALL_M);
    if matches!(st.walls, WallSides::Both | WallSides::Left) {
        out.push(seg(
            SurfaceKind::Wall,
            (lo, 0.0),
            (lo, wall_top(lo)),
            crate::sim::scene::cross_section::CONCRETE_REMISSION,
        ));
    }
    if matches!(st.walls, WallSides::Both | WallSides::Right) {
        out.push(seg(
            SurfaceKind::Wall,
            (hi, 0.0),
            (hi, wall_top(hi)),
            crate::sim::scene::cross_section::CONCRETE_REMISSION,
        ));
    }
    // A hanging box from the base down to `bottom` over [a, b].
    let mut hang = |a: f64, b: f64, bottom: f64| {
        let (ta, tb) = (base(a).unwrap_or(bottom), base(b).unwrap_or(bottom));
        out.push(seg(k, (a, ta.max(bottom)), (a, bottom), r));
        out.push(seg(k, (a, bottom), (b, bottom), r));
        out.push(seg(k, (b, bottom), (b, tb.max(bottom)), r));
    };
    if let Some(l) = &st.lights {
        let n = ((s_rel - l.first_m) / l.spacing_m).floor();
        if n >= 0.0 && s_rel - (l.first_m + n * l.spacing_m) <= l.length_m {
            hang(l.offset_m, l.offset_m + l.width_m, l.bottom_m);
        }
    }
    for g in &st.girders {
        hang(g.offset_m, g.offset_m + g.width_m, g.bottom_m);
    }
    let pr = st.pole_diameter_m / 2.0;
    for p in &st.poles {
        let ds = s_rel - p.at_m;
        if ds.abs() < pr {
            let half = (pr * pr - ds * ds).sqrt();
            hang(p.offset_m - half, p.offset_m + half, p.bottom_m);
        }
    }
    if let Some(cb) = &st.cross_beams {
        if in_beam(cb, s_rel) {
            let mut us: Vec<f64> = cb
                .bottom
                .iter()
                .map(|p| p[0])
                .filter(|u| (lo..hi).contains(u))
                .collect();
            us.insert(0, lo);
            us.push(hi);
            for w in us.windows(2) {
                let (za, zb) = (
                    polyline(&cb.bottom, w[0]).unwrap_or(0.0),
                    polyline(&cb.bottom, w[1]).unwrap_or(0.0),
                );
                out.push(seg(k, (w[0], za), (w[1], zb), r));
            }
        }
    }
    for b in &st.bulges {
        let rs = (s_rel - b.at_m) / (b.length_m / 2.0);
        if rs.abs() >= 1.0 {
            continue;
        }
        let rim = st
            .base(b.offset_m)
            .map_or(b.bottom_m, |z| z + st.camber(b.at_m));
        let half_u = (1.0 - rs * rs).sqrt() * b.width_m / 2.0;
        let pts: Vec<(f64, f64)> = (0..=BULGE_SEGMENTS)
            .map(|j| {
                let u = b.offset_m - half_u + 2.0 * half_u * j as f64 / BULGE_SEGMENTS as f64;
                let ru = (u - b.offset_m) / (b.width_m / 2.0);
                (u, b.bottom_m + (rim - b.bottom_m) * (rs * rs + ru * ru))
            })
            .collect();
        for w in pts.windows(2) {
            out.push(seg(k, w[0], w[1], r));
        }
    }
}
