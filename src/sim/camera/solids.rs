//! The solid parts of the scene a ray can meet above the road surface: kerbs and medians,
//! walls (the cross-section's and structures'), and the undersides and portals of
//! structures, as [`View`] methods beside the road-surface ones of `render`.

use super::render::{
    scale, RayHit, Rgb, Surface, View, BRIDGE_SHADOW, CONCRETE_TINT, MAX_RANGE_M, MIN_DESCENT,
    TUNNEL_LIGHT, WALL_LIGHT,
};
use super::road::RoadPoint;
use super::texture;
use crate::sim::scene::cross_section::CONCRETE_REMISSION;
use crate::sim::scene::{Structure, StructureKind};

/// Apparent depth of a tunnel portal or a bridge deck's edge above its underside, m.
pub const PORTAL_DEPTH_M: f64 = 2.5;
/// Height of a wall beside an open structure side or without a stated height, m (as the
/// slice: `scene::slicing`).
const DEFAULT_WALL_M: f64 = 6.0;
/// Horizontal step of the march under a structure, m (lights, beams ≥ 0.3 m long).
pub const STRUCTURE_STEP_M: f64 = 0.15;
/// Light on a downward-facing underside relative to the road below it (lit by the light
/// the road and walls bounce, and by the tunnel's lamps).
pub const SOFFIT_LIGHT: f64 = 0.5;
/// Luminance of a tunnel light fitting, in units of a white surface in daylight.
pub const LAMP_LUMINANCE: f64 = 1.6;
const LAMP_TINT: Rgb = [1.0, 0.92, 0.75];

impl View<'_> {
    /// A kerb or median the ray meets before it lands at `(t_g, r_g)` (descent `q`).
    ///
    /// Only the last stretch of the ray, from where it is a kerb's height above the road
    /// (`t_top`) down to the road, can meet a kerb: on its top if the ray is over the top
    /// at `t_top`, else on its face if the ray crosses the face's offset on the way down
    /// (the short stretch is straight in road coordinates even on a curve).
    pub(super) fn kerb(&self, d: [f64; 3], t_g: f64, r_g: &RoadPoint, q: f64) -> Option<RayHit> {
        let kn = self.strip.knot(r_g.k)?;
        let layout = self.rig.layouts.get(kn.section)?;
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let uc = self.camera.u_m;
        let mut best: Option<RayHit> = None;
        for c in &layout.curbs {
            // The lateral ground the stretch covers is at most its horizontal length.
            let reach = h * c.height_m / q + 1e-3;
            if r_g.u_m + reach < c.top_from_m || r_g.u_m - reach > c.top_to_m {
                continue;
            }
            // The face the camera sees: the edge on its side of the top.
            let near = if uc < c.top_from_m {
                c.top_from_m
            } else if uc > c.top_to_m {
                c.top_to_m
            } else {
                continue;
            };
            let t_top = t_g - c.height_m / q;
            if t_top <= 0.0 {
                continue;
            }
            let (r_top, _) = self.locate(d, t_top, r_g.k)?;
            let hit = if (c.top_from_m..=c.top_to_m).contains(&r_top.u_m) {
                Some((t_top, Surface::Kerb))
            } else if (r_top.u_m - near) * (r_g.u_m - near) <= 0.0 {
                let f = (near - r_top.u_m) / (r_g.u_m - r_top.u_m);
                Some((t_top + f.clamp(0.0, 1.0) * (t_g - t_top), Surface::KerbFace))
            } else {
                None
            };
            let Some((t, kind)) = hit else { continue };
            if best.is_some_and(|b| b.range_m <= t) {
                continue;
            }
            let (r, p) = self.locate(d, t, r_g.k)?;
            let (tex, light) = match kind {
                Surface::Kerb => (texture::concrete(p[0], p[1], self.footprint(t, q).1), 1.0),
                _ => {
                    let cos = (d[0] * kn.tn - d[1] * kn.te).abs();
                    let z = p[2] - self.strip.ground_up_m(&self.rig.model.ground, &r);
                    let along = self.footprint(t, cos).1;
                    (texture::concrete(r.s_m, z, along), WALL_LIGHT)
                }
            };
            best = Some(RayHit {
                surface: kind,
                range_m: t,
                s_m: r.s_m,
                u_m: r.u_m,
                rgb: scale(
                    CONCRETE_TINT,
                    CONCRETE_REMISSION * tex * light * self.light_at(r.s_m),
                ),
            });
        }
        best
    }

    /// Walls at `r`'s chainage: the left and right wall's offset, each `None` where there is
    /// none, and the structure whose wall it is (`None`: the cross-section's own wall).
    pub(super) fn walls_at(&self, r: &RoadPoint) -> [Option<(f64, Option<&Structure>)>; 2] {
        use crate::sim::scene::structures::WallSides;
        let mut out = [None, None];
        let Some(layout) = self
            .strip
            .knot(r.k)
            .and_then(|kn| self.rig.layouts.get(kn.section))
        else {
            return out;
        };
        let mid = (layout.extent_m.0 + layout.extent_m.1) / 2.0;
        for &(u, _) in &layout.walls {
            out[usize::from(u > mid)] = Some((u, None));
        }
        for &(st, _) in &self.structures {
            if !st.covers(r.s_m) {
                continue;
            }
            let (lo, hi) = st.extent(layout.extent_m);
            if matches!(st.walls, WallSides::Both | WallSides::Left) {
                out[0] = Some((lo, Some(st)));
            }
            if matches!(st.walls, WallSides::Both | WallSides::Right) {
                out[1] = Some((hi, Some(st)));
            }
        }
        out
    }

    /// The wall `r` lies beyond laterally: its offset and whose it is.
    pub(super) fn beyond_wall(&self, r: &RoadPoint) -> Option<(f64, Option<&Structure>)> {
        let [left, right] = self.walls_at(r);
        left.filter(|w| r.u_m < w.0)
            .or(right.filter(|w| r.u_m > w.0))
    }

    /// Height of the wall at offset `u` of `st` (its underside there) or of the section.
    pub(super) fn wall_height(&self, r: &RoadPoint, u: f64, st: Option<&Structure>) -> f64 {
        match st {
            Some(st) => st
                .base(u)
                .map_or(DEFAULT_WALL_M, |z| z + st.camber(r.s_m - st.from_m)),
            None => self
                .strip
                .knot(r.k)
                .and_then(|kn| self.rig.layouts.get(kn.section))
                .and_then(|l| l.walls.iter().find(|w| (w.0 - u).abs() < 1e-9))
                .map_or(DEFAULT_WALL_M, |w| w.1),
        }
    }

    /// The first wall the ray meets before `t_end`.
    pub(super) fn wall(&self, d: [f64; 3], t_end: f64, hint: usize) -> Option<RayHit> {
        let mut t_prev = 0.0;
        let mut t = 0.5_f64.min(t_end);
        loop {
            let (r, _) = self.locate(d, t, hint)?;
            if self.beyond_wall(&r).is_some() {
                break;
            }
            if t >= t_end {
                return None;
            }
            t_prev = t;
            t = (t * 1.6).min(t_end);
        }
        let (mut a, mut b) = (t_prev, t);
        for _ in 0..24 {
            let m = (a + b) / 2.0;
            let (r, _) = self.locate(d, m, hint)?;
            if self.beyond_wall(&r).is_some() {
                b = m;
            } else {
                a = m;
            }
            // 1 mm, or a twentieth of the pixel's footprint there.
            if b - a < (b / self.rig.spec.fx_px / 20.0).max(1e-3) {
                break;
            }
        }
        let (r, p) = self.locate(d, b, hint)?;
        let (u_wall, st) = self.beyond_wall(&r)?;
        let height = self.wall_height(&r, u_wall, st);
        let z = p[2] - r.up_m;
        if z > height {
            return None;
        }
        // The wall's face along the road, or the end face where a wall starts (an abutment).
        let kn = self.strip.knot(r.k)?;
        let side = (r.u_m - u_wall).abs() < 0.05;
        let (cos, a) = if side {
            ((d[0] * kn.tn - d[1] * kn.te).abs(), r.s_m)
        } else {
            ((d[0] * kn.te + d[1] * kn.tn).abs(), r.u_m)
        };
        let (_, along) = self.footprint(b, cos);
        let tex = texture::concrete(a, z, along);
        Some(RayHit {
            surface: Surface::Wall,
            range_m: b,
            s_m: r.s_m,
            u_m: r.u_m,
            rgb: scale(
                CONCRETE_TINT,
                CONCRETE_REMISSION * tex * WALL_LIGHT * self.light_at(r.s_m),
            ),
        })
    }

    /// The underside (or portal) of a structure the ray meets before `t_end`.
    pub(super) fn structure(&self, d: [f64; 3], t_end: f64, hint: usize) -> Option<RayHit> {
        let rise = -self.descent(d, self.camera.k);
        if rise <= MIN_DESCENT {
            return None;
        }
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if h < 1e-6 {
            return None;
        }
        let kn = self.strip.knot(self.camera.k)?;
        let forward = (d[0] * kn.te + d[1] * kn.tn) / h;
        let mut best: Option<RayHit> = None;
        for &(st, fl) in &self.structures {
            let floor = fl.all;
            let (s0, s1) = (st.from_m, st.from_m + st.length_m);
            let inside_now = (s0..=s1).contains(&self.camera.s_m);
            let mut t = if inside_now {
                0.0
            } else if self.camera.s_m < s0 && forward > 0.05 {
                self.reach_chainage(d, s0, hint)?
            } else if self.camera.s_m > s1 && forward < -0.05 {
                self.reach_chainage(d, s1, hint)?
            } else {
                continue;
            };
            if t >= t_end || best.is_some_and(|b| b.range_m <= t) {
                continue;
            }
            let layout_extent = |r: &RoadPoint| {
                self.strip
                    .knot(r.k)
                    .and_then(|k| self.rig.layouts.get(k.section))
                    .map_or((0.0, 0.0), |l| l.extent_m)
            };
            if !inside_now {
                let (r, p) = self.locate(d, t, hint)?;
                let (lo, hi) = st.extent(layout_extent(&r));
                if r.u_m < lo || r.u_m > hi {
                    continue;
                }
                let z = p[2] - r.up_m;
                let edge_s = if self.camera.s_m < s0 {
                    0.0
                } else {
                    st.length_m
                };
                let under = st.underside(edge_s, r.u_m).unwrap_or(0.0);
                if z >= under {
                    if z < under + PORTAL_DEPTH_M {
                        let (across, _) = self.footprint(t, 0.9);
                        let tex = texture::concrete(r.u_m, z, across);
                        best = Some(RayHit {
                            surface: Surface::Portal,
                            range_m: t,
                            s_m: r.s_m,
                            u_m: r.u_m,
                            rgb: scale(CONCRETE_TINT, st.remission() * tex * WALL_LIGHT),
                        });
                    }
                    continue;
                }
            }
            // March under the structure from where the ray can reach its lowest point.
            let dt = STRUCTURE_STEP_M / h;
            let t_floor = (floor - self.camera_z_m) / rise;
            t = t.max(t_floor - dt);
            let mut prev = t;
            let mut found = None;
            while t < t_end {
                let (r, p) = self.locate(d, t, hint)?;
                if !(s0..=s1).contains(&r.s_m) {
                    break;
                }
                let (lo, hi) = st.extent(layout_extent(&r));
                if r.u_m < lo || r.u_m > hi {
                    break;
                }
                let z = p[2] - r.up_m;
                // The full underside only where the ray is as high as something there hangs.
                let reach =
                    z >= fl.features || st.base(r.u_m).is_some_and(|b| z >= b + fl.camber_m);
                if reach {
                    if let Some(under) = st.underside(r.s_m - s0, r.u_m) {
                        if z >= under {
                            found = Some((prev, t));
                            break;
                        }
                    }
                }
                prev = t;
                t += dt;
            }
            let Some((mut a, mut b)) = found else {
                continue;
            };
            for _ in 0..8 {
                let m = (a + b) / 2.0;
                let (r, p) = self.locate(d, m, hint)?;
                let z = p[2] - r.up_m;
                if st.underside(r.s_m - s0, r.u_m).is_some_and(|u| z >= u) {
                    b = m;
                } else {
                    a = m;
                }
            }
            let (r, p) = self.locate(d, b, hint)?;
            let z = p[2] - r.up_m;
            let s_rel = r.s_m - s0;
            let lamp = st.lights.as_ref().is_some_and(|l| {
                let k = ((s_rel - l.first_m) / l.spacing_m).floor();
                k >= 0.0
                    && s_rel - (l.first_m + k * l.spacing_m) <= l.length_m
                    && (l.offset_m..=l.offset_m + l.width_m).contains(&r.u_m)
                    && z <= l.bottom_m + 0.05
            });
            let (_, along) = self.footprint(b, rise);
            let rgb = if lamp {
                scale(LAMP_TINT, LAMP_LUMINANCE)
            } else {
                let tex = texture::concrete(r.s_m, r.u_m, along);
                let light = match st.kind {
                    StructureKind::Tunnel => TUNNEL_LIGHT,
                    _ => BRIDGE_SHADOW,
                };
                scale(CONCRETE_TINT, st.remission() * tex * SOFFIT_LIGHT * light)
            };
            best = Some(RayHit {
                surface: if lamp {
                    Surface::Lamp
                } else {
                    Surface::Structure
                },
                range_m: b,
                s_m: r.s_m,
                u_m: r.u_m,
                rgb,
            });
        }
        best
    }

    /// The range at which the ray reaches chainage `s_m` (secant steps on `s(t)`).
    pub(super) fn reach_chainage(&self, d: [f64; 3], s_m: f64, hint: usize) -> Option<f64> {
        let kn = self.strip.knot(self.camera.k)?;
        let rate = d[0] * kn.te + d[1] * kn.tn;
        if rate.abs() < 1e-6 {
            return None;
        }
        let mut t = (s_m - self.camera.s_m) / rate;
        for _ in 0..6 {
            if !(t > 0.0 && t < MAX_RANGE_M) {
                return None;
            }
            let (r, _) = self.locate(d, t, hint)?;
            let kn = self.strip.knot(r.k)?;
            let rate = d[0] * kn.te + d[1] * kn.tn;
            if rate.abs() < 1e-6 {
                return None;
            }
            let dt = (s_m - r.s_m) / rate;
            t += dt;
            if dt.abs() < 1e-4 {
                break;
            }
        }
        (t > 0.0 && t < MAX_RANGE_M).then_some(t)
    }
}
