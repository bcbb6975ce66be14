//! Ray casting, one ray per pixel, into the scene the scanners see: the road surface with
//! its paint (the slice's lines and markings, faded as the LMS remission is), kerbs and
//! footpaths, walls, the undersides of structures, the verge, sky and haze.
//!
//! Shading is an emulator choice, not photometry: albedo = the surface's remission (the
//! same numbers the LMS sees) times a world-fixed texture, lit by daylight, a tunnel's
//! lighting or a bridge's shadow, blended into haze with distance, gamma-encoded (sRGB-like
//! 1/2.2) to 8 bits.

use rayon::prelude::*;

use super::pose::{apply, CameraPose};
use super::road::{RoadPoint, Strip};
use super::texture;
use super::CameraRig;
use crate::sim::scene::cross_section::{LineStyle, CONCRETE_REMISSION};
use crate::sim::scene::slicing::material_at;
use crate::sim::scene::surface::Material;
use crate::sim::scene::{Structure, StructureKind};

/// Farthest ground the camera renders, m (beyond it only haze: a 1 px footprint there is
/// ≥ 0.5 m, and the haze has reached 99 %).
pub const MAX_RANGE_M: f64 = 500.0;
/// Haze (aerial perspective) e-folding distance, m: a hazy urban day (visibility ≈ 3·this).
pub const HAZE_M: f64 = 120.0;
/// Light under a tunnel's roof relative to daylight (road tunnels' interior zone is lit to
/// a few % of the daylight luminance, CIE 88:2004; the camera's auto-exposure recovers
/// part of it: 0.3 keeps the image readable yet clearly darker).
pub const TUNNEL_LIGHT: f64 = 0.3;
/// Light in a bridge's shadow relative to daylight (diffuse sky only).
pub const BRIDGE_SHADOW: f64 = 0.55;
/// Light on a vertical face relative to the road (half the sky dome, less the ground's).
pub const WALL_LIGHT: f64 = 0.7;
/// Light on a downward-facing underside relative to the road below it (lit by the light
/// the road and walls bounce, and by the tunnel's lamps).
pub const SOFFIT_LIGHT: f64 = 0.5;
/// Luminance of a tunnel light fitting, in units of a white surface in daylight.
pub const LAMP_LUMINANCE: f64 = 1.6;
/// Remission of the verge beyond the road (grass and soil).
pub const VERGE_REMISSION: f64 = 0.12;
/// Apparent depth of a tunnel portal or a bridge deck's edge above its underside, m.
pub const PORTAL_DEPTH_M: f64 = 2.5;
/// Horizontal step of the march under a structure, m (lights, beams ≥ 0.3 m long).
pub const STRUCTURE_STEP_M: f64 = 0.15;
/// Rays whose descent towards the road is slower than this per metre never meet it.
const MIN_DESCENT: f64 = 1e-4;

/// Linear RGB, 1 = a white surface in daylight.
type Rgb = [f64; 3];

const HAZE: Rgb = [0.80, 0.84, 0.90];
const ZENITH: Rgb = [0.32, 0.48, 0.78];
const ASPHALT_TINT: Rgb = [1.0, 1.0, 1.02];
const CONCRETE_TINT: Rgb = [1.0, 0.98, 0.93];
const VERGE_TINT: Rgb = [0.8, 1.05, 0.55];
const LAMP_TINT: Rgb = [1.0, 0.92, 0.75];

/// One frame's fixed quantities.
pub struct View<'a> {
    pub rig: &'a CameraRig,
    pub pose: CameraPose,
    pub strip: Strip,
    /// The camera in road coordinates.
    pub camera: RoadPoint,
    /// Camera height above the road surface under it, m.
    pub camera_z_m: f64,
    /// Any wall along the visible stretch.
    pub walls: bool,
    /// Structures over the visible stretch, each with the lowest it hangs, m.
    pub structures: Vec<(&'a Structure, f64)>,
}

/// Where a ray ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    Road,
    Paint,
    Kerb,
    KerbFace,
    Verge,
    Wall,
    Structure,
    Lamp,
    Portal,
    Sky,
}

/// What a ray met: the surface and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    pub surface: Surface,
    /// Distance along the unit ray, m (`f64::INFINITY` for the sky).
    pub range_m: f64,
    /// The point, road coordinates (the sky's: none).
    pub s_m: f64,
    pub u_m: f64,
    /// Linear colour.
    pub rgb: [f64; 3],
}

fn scale(c: Rgb, k: f64) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Fraction of `[a, b]` covered by `[lo, hi]`.
fn overlap(a: f64, b: f64, lo: f64, hi: f64) -> f64 {
    if b <= a {
        return f64::from(u8::from((lo..=hi).contains(&a)));
    }
    ((b.min(hi) - a.max(lo)).max(0.0)) / (b - a)
}

/// Painted length of a dash pattern (dash `d`, period `p`, starting at 0) over `[0, x]`.
fn dashed_length(x: f64, d: f64, p: f64) -> f64 {
    let n = (x / p).floor();
    n * d + (x - n * p).clamp(0.0, d)
}

/// Point in polygon (even–odd rule) of `(s, u)` vertices.
fn inside(poly: &[(f64, f64)], s: f64, u: f64) -> bool {
    let mut c = false;
    let n = poly.len();
    for k in 0..n {
        let (sa, ua) = poly[k];
        let (sb, ub) = poly[(k + 1) % n];
        if (sa <= s) != (sb <= s) && u < ua + (s - sa) / (sb - sa) * (ub - ua) {
            c = !c;
        }
    }
    c
}

impl View<'_> {
    fn light_at(&self, s_m: f64) -> f64 {
        match self.rig.model.scene.structure_at(s_m).map(|st| st.kind) {
            Some(StructureKind::Tunnel) => TUNNEL_LIGHT,
            Some(_) => BRIDGE_SHADOW,
            None => 1.0,
        }
    }

    fn point(&self, d: [f64; 3], t: f64) -> [f64; 3] {
        let c = self.pose.position_enu_m;
        [c[0] + t * d[0], c[1] + t * d[1], c[2] + t * d[2]]
    }

    fn locate(&self, d: [f64; 3], t: f64, hint: usize) -> Option<(RoadPoint, [f64; 3])> {
        let p = self.point(d, t);
        self.strip.locate(p[0], p[1], hint).map(|r| (r, p))
    }

    /// The ray's descent towards the road per metre at knot `k` (> 0: going down).
    fn descent(&self, d: [f64; 3], k: usize) -> f64 {
        match self.strip.knot(k) {
            Some(kn) => -(d[2] - kn.grade * (d[0] * kn.te + d[1] * kn.tn)),
            None => -d[2],
        }
    }

    /// Where the ray meets the road's height field (kerbs aside), by Newton's method on
    /// `z_ray(t) − z_road(t)` with the grade as the slope.
    fn ground(&self, d: [f64; 3], hint: &mut usize) -> Option<(f64, RoadPoint)> {
        let q0 = self.descent(d, self.camera.k);
        if q0 < MIN_DESCENT {
            return None;
        }
        let mut t = self.camera_z_m / q0;
        for _ in 0..6 {
            if !(t > 0.0 && t < MAX_RANGE_M * 1.5) {
                return None;
            }
            let (r, p) = self.locate(d, t, *hint)?;
            *hint = r.k;
            let f = p[2] - self.strip.ground_up_m(&self.rig.model.ground, &r);
            let q = self.descent(d, r.k);
            if q < MIN_DESCENT {
                return None;
            }
            let dt = f / q;
            t += dt;
            if dt.abs() < 1e-4 {
                break;
            }
        }
        if !(t > 0.0 && t < MAX_RANGE_M) {
            return None;
        }
        let (r, _) = self.locate(d, t, *hint)?;
        *hint = r.k;
        Some((t, r))
    }

    /// Pixel footprint on a surface at range `t` whose normal makes `cos` with the ray:
    /// across the ray and along its elongation, m.
    fn footprint(&self, t: f64, cos: f64) -> (f64, f64) {
        let across = t / self.rig.spec.fx_px.min(self.rig.spec.fy_px);
        (across, across / cos.abs().max(0.02))
    }

    /// Road-surface colour at `r` seen along `d` from `t`: asphalt texture, lines, markings.
    fn road_colour(&self, d: [f64; 3], t: f64, r: &RoadPoint, q: f64) -> (Surface, Rgb) {
        let scene = &self.rig.model.scene;
        let Some(kn) = self.strip.knot(r.k) else {
            return (Surface::Road, HAZE);
        };
        let section = &scene.cross_section[kn.section.min(scene.cross_section.len() - 1)];
        let layout = &self.rig.layouts[kn.section.min(self.rig.layouts.len() - 1)];
        let (across, along) = self.footprint(t, q);
        // The footprint's extent along s and u: its long axis lies along the ray.
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
        let cos_phi = ((d[0] * kn.te + d[1] * kn.tn) / h).abs();
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        let w_s = (along * cos_phi).hypot(across * sin_phi).max(1e-4);
        let w_u = (along * sin_phi).hypot(across * cos_phi).max(1e-4);
        let p = self.point(d, t);
        let (lo, hi) = layout.extent_m;
        if r.u_m < lo || r.u_m > hi {
            let tex = texture::verge(p[0], p[1], along);
            return (
                Surface::Verge,
                scale(VERGE_TINT, VERGE_REMISSION * tex * self.light_at(r.s_m)),
            );
        }
        let base = match material_at(scene, r.s_m) {
            Material::Asphalt => section.asphalt_remission,
            m => m.remission(),
        };
        // Lines: coverage of the footprint box by each painted line (dashes included).
        let mut cover = 0.0_f64;
        let mut paint = base;
        let line_r = section.line_remission();
        let (s_lo, s_hi) = (r.s_m - w_s / 2.0, r.s_m + w_s / 2.0);
        for l in &layout.lines {
            let cu = overlap(
                r.u_m - w_u / 2.0,
                r.u_m + w_u / 2.0,
                l.centre_m - l.width_m / 2.0,
                l.centre_m + l.width_m / 2.0,
            );
            if cu <= 0.0 {
                continue;
            }
            let cs = match l.style {
                LineStyle::Solid => 1.0,
                LineStyle::None => 0.0,
                LineStyle::Dashed => {
                    let (dash, period) = (
                        section.lines.dash_m,
                        section.lines.dash_m + section.lines.gap_m,
                    );
                    let a = s_lo - section.from_m;
                    let b = s_hi - section.from_m;
                    (dashed_length(b, dash, period) - dashed_length(a, dash, period)) / (b - a)
                }
            };
            if cu * cs > cover {
                cover = cu * cs;
                paint = line_r;
            }
        }
        // Markings (they lie over the lines, as in the slice): 2×2 samples in the footprint.
        for (m, bounds, polys) in &self.rig.markings {
            if r.s_m + w_s < bounds.0
                || r.s_m - w_s > bounds.1
                || r.u_m + w_u < bounds.2
                || r.u_m - w_u > bounds.3
            {
                continue;
            }
            let mut n = 0;
            for (ds, du) in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
                let (s, u) = (r.s_m + ds * w_s, r.u_m + du * w_u);
                if polys.iter().any(|poly| inside(poly, s, u)) {
                    n += 1;
                }
            }
            if n > 0 {
                let c = f64::from(n) / 4.0;
                let rm = m.remission_over(base);
                // Over a line, the marking's share replaces the line's.
                paint = (paint * cover * (1.0 - c) + rm * c) / (cover * (1.0 - c) + c);
                cover = cover * (1.0 - c) + c;
            }
        }
        let tex = texture::asphalt(p[0], p[1], along);
        // Paint fills the asphalt's voids: its texture is weaker.
        let paint_tex = 1.0 + 0.25 * (tex - 1.0);
        let albedo = base * tex * (1.0 - cover) + paint * paint_tex * cover;
        let kind = if cover > 0.5 {
            Surface::Paint
        } else {
            Surface::Road
        };
        (kind, scale(ASPHALT_TINT, albedo * self.light_at(r.s_m)))
    }

    /// A kerb or median the ray meets before it lands at `(t_g, r_g)` (descent `q`).
    fn kerb(&self, d: [f64; 3], t_g: f64, r_g: &RoadPoint, q: f64) -> Option<RayHit> {
        let kn = self.strip.knot(r_g.k)?;
        let layout = self.rig.layouts.get(kn.section)?;
        let uc = self.camera.u_m;
        let du = r_g.u_m - uc;
        if du.abs() < 1e-9 {
            return None;
        }
        let mut best: Option<RayHit> = None;
        for c in &layout.curbs {
            let (near, far) = if uc < c.top_from_m {
                (c.top_from_m, c.top_to_m)
            } else if uc > c.top_to_m {
                (c.top_to_m, c.top_from_m)
            } else {
                continue;
            };
            // Does the ray reach the kerb's near edge before it lands?
            let f_near = (near - uc) / du;
            if !(0.0..=1.0).contains(&f_near) {
                continue;
            }
            let t_near = t_g * f_near;
            let z_near = q * (t_g - t_near);
            let hit = if z_near < c.height_m {
                Some((t_near, Surface::KerbFace))
            } else {
                let t_top = t_g - c.height_m / q;
                let t_far = t_g * ((far - uc) / du);
                (t_top <= t_far || (r_g.u_m - c.top_from_m) * (r_g.u_m - c.top_to_m) <= 0.0)
                    .then_some((t_top, Surface::Kerb))
            };
            let Some((t, kind)) = hit else { continue };
            if best.is_some_and(|b| b.range_m <= t) {
                continue;
            }
            let (r, p) = self.locate(d, t, r_g.k)?;
            let (across, along) = self.footprint(t, if kind == Surface::Kerb { q } else { 0.7 });
            let (tex, light) = match kind {
                Surface::Kerb => (texture::concrete(p[0], p[1], along), 1.0),
                _ => (texture::concrete(r.s_m, p[2], across), WALL_LIGHT),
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

    /// Walls at `s`: (left wall u, right wall u, height), each `None` where there is none.
    fn walls_at(&self, r: &RoadPoint) -> [Option<(f64, f64)>; 2] {
        let mut out = [None, None];
        let Some(kn) = self.strip.knot(r.k) else {
            return out;
        };
        let Some(layout) = self.rig.layouts.get(kn.section) else {
            return out;
        };
        let mid = (layout.extent_m.0 + layout.extent_m.1) / 2.0;
        for &(u, h) in &layout.walls {
            out[usize::from(u > mid)] = Some((u, h));
        }
        for (st, _) in &self.structures {
            if !st.covers(r.s_m) {
                continue;
            }
            use crate::sim::scene::structures::WallSides;
            let (lo, hi) = st.extent(layout.extent_m);
            let top = |u: f64| st.base(u).map_or(6.0, |z| z + st.camber(r.s_m - st.from_m));
            if matches!(st.walls, WallSides::Both | WallSides::Left) {
                out[0] = Some((lo, top(lo)));
            }
            if matches!(st.walls, WallSides::Both | WallSides::Right) {
                out[1] = Some((hi, top(hi)));
            }
        }
        out
    }

    /// Beyond a wall laterally at `t`: the wall's `(u, height)`.
    fn beyond_wall(&self, r: &RoadPoint) -> Option<(f64, f64)> {
        let [l, rr] = self.walls_at(r);
        if let Some((u, h)) = l {
            if r.u_m < u {
                return Some((u, h));
            }
        }
        if let Some((u, h)) = rr {
            if r.u_m > u {
                return Some((u, h));
            }
        }
        None
    }

    /// The first wall the ray meets before `t_end`.
    fn wall(&self, d: [f64; 3], t_end: f64, hint: usize) -> Option<RayHit> {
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
            if b - a < 2e-3 {
                break;
            }
        }
        let (r, p) = self.locate(d, b, hint)?;
        let (_, height) = self.beyond_wall(&r)?;
        let z = p[2] - r.up_m;
        if z > height {
            return None;
        }
        let (across, _) = self.footprint(b, 0.5);
        let tex = texture::concrete(r.s_m, z, across);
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
    fn structure(&self, d: [f64; 3], t_end: f64, hint: usize) -> Option<RayHit> {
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
        for &(st, floor) in &self.structures {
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
                if z >= floor {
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
    fn reach_chainage(&self, d: [f64; 3], s_m: f64, hint: usize) -> Option<f64> {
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

    /// The colour of the sky along `d`: haze at the horizon to blue overhead.
    fn sky(&self, d: [f64; 3]) -> Rgb {
        let e = d[2].clamp(0.0, 1.0);
        mix(HAZE, ZENITH, e.sqrt())
    }

    /// Everything one ray meets, with its colour (haze included).
    pub fn cast(&self, d: [f64; 3], hint: &mut usize) -> RayHit {
        let ground = self.ground(d, hint);
        let t_end = ground.map_or(MAX_RANGE_M, |g| g.0);
        let mut hit = ground.map(|(t, r)| {
            let q = self.descent(d, r.k);
            let kerb = self.kerb(d, t, &r, q);
            kerb.unwrap_or_else(|| {
                let (surface, rgb) = self.road_colour(d, t, &r, q);
                RayHit {
                    surface,
                    range_m: t,
                    s_m: r.s_m,
                    u_m: r.u_m,
                    rgb,
                }
            })
        });
        let t_end = hit.map_or(t_end, |h| h.range_m);
        if self.walls {
            if let Some(w) = self.wall(d, t_end, *hint) {
                hit = Some(w);
            }
        }
        let t_end = hit.map_or(t_end, |h| h.range_m);
        if !self.structures.is_empty() {
            if let Some(s) = self.structure(d, t_end, *hint) {
                hit = Some(s);
            }
        }
        match hit {
            Some(mut h) => {
                let fog = 1.0 - (-h.range_m / HAZE_M).exp();
                h.rgb = mix(h.rgb, HAZE, fog);
                h
            }
            None => RayHit {
                surface: Surface::Sky,
                range_m: f64::INFINITY,
                s_m: f64::NAN,
                u_m: f64::NAN,
                rgb: self.sky(d),
            },
        }
    }

    /// The unit ray of pixel `(x, y)` (pixel centres at integer coordinates) in ENU.
    pub fn ray(&self, x: f64, y: f64) -> [f64; 3] {
        let s = &self.rig.spec;
        let v = [(x - s.cx()) / s.fx_px, (y - s.cy()) / s.fy_px, 1.0];
        let n = (v[0] * v[0] + v[1] * v[1] + 1.0).sqrt();
        apply(&self.pose.enu_from_camera, [v[0] / n, v[1] / n, v[2] / n])
    }

    /// The whole image, RGB8 row-major.
    pub fn render(&self) -> Vec<u8> {
        let (w, h) = (
            self.rig.spec.width_px as usize,
            self.rig.spec.height_px as usize,
        );
        let lut = &self.rig.gamma;
        let mut out = vec![0u8; w * h * 3];
        out.par_chunks_mut(w * 3).enumerate().for_each(|(y, row)| {
            let mut hint = self.camera.k;
            for (x, px) in row.chunks_exact_mut(3).enumerate() {
                let hit = self.cast(self.ray(x as f64, y as f64), &mut hint);
                for (o, c) in px.iter_mut().zip(hit.rgb) {
                    *o = lut.encode(c);
                }
            }
        });
        out
    }
}

/// Linear → 8-bit gamma (1/2.2) by table.
#[derive(Debug, Clone)]
pub struct Gamma {
    table: Vec<u8>,
}

/// Entries of the gamma table over linear 0…1.
const GAMMA_STEPS: usize = 4096;

impl Default for Gamma {
    fn default() -> Self {
        let table = (0..=GAMMA_STEPS)
            .map(|i| {
                let x = i as f64 / GAMMA_STEPS as f64;
                (255.0 * x.powf(1.0 / 2.2)).round().clamp(0.0, 255.0) as u8
            })
            .collect();
        Self { table }
    }
}

impl Gamma {
    pub fn encode(&self, linear: f64) -> u8 {
        let i = (linear.clamp(0.0, 1.0) * GAMMA_STEPS as f64) as usize;
        self.table.get(i).copied().unwrap_or(255)
    }
}
