//! Ray casting, one ray per pixel, into the scene the scanners see: the road surface with
//! its paint (the slice's lines and markings, faded as the LMS remission is), kerbs and
//! footpaths, walls, the undersides of structures (those in `solids`), the verge, sky and
//! haze.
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
use crate::sim::scene::cross_section::LineStyle;
use crate::sim::scene::slicing::material_at;
use crate::sim::scene::surface::Material;
use crate::sim::scene::{Structure, StructureKind};

/// Farthest ground the camera renders, m (beyond it only haze: a 1 px footprint there is
/// ≥ 0.5 m, and the haze has reached 99 %).
pub const MAX_RANGE_M: f64 = 500.0;
/// Haze (aerial perspective) e-folding distance, m: a hazy urban day (visibility ≈ 3·this
/// by Koschmieder's 3.9/σ for 2 % contrast).
pub const HAZE_M: f64 = 180.0;
/// Light under a tunnel's roof relative to daylight (road tunnels' interior zone is lit to
/// a few % of the daylight luminance, CIE 88:2004; the camera's auto-exposure recovers
/// part of it: 0.3 keeps the image readable yet clearly darker).
pub const TUNNEL_LIGHT: f64 = 0.3;
/// Light in a bridge's shadow relative to daylight (diffuse sky only).
pub const BRIDGE_SHADOW: f64 = 0.55;
/// Light on a vertical face relative to the road (half the sky dome, less the ground's).
pub const WALL_LIGHT: f64 = 0.7;
/// Remission of the verge beyond the road (grass and soil).
pub const VERGE_REMISSION: f64 = 0.12;
/// Rays whose descent towards the road is slower than this per metre never meet it.
pub(super) const MIN_DESCENT: f64 = 1e-4;
/// Step along a ray searching for road rising ahead, as a fraction of the range (a 1 px
/// footprint is ~range/560: 2 % steps cannot step over a visible rise).
const RISING_STEP_OF_RANGE: f64 = 0.02;

/// Linear RGB, 1 = a white surface in daylight.
pub(super) type Rgb = [f64; 3];

const HAZE: Rgb = [0.80, 0.84, 0.90];
const ZENITH: Rgb = [0.32, 0.48, 0.78];
const ASPHALT_TINT: Rgb = [1.0, 1.0, 1.02];
pub(super) const CONCRETE_TINT: Rgb = [1.0, 0.98, 0.93];
const VERGE_TINT: Rgb = [0.8, 1.05, 0.55];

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
    /// The steepest elevation (tan) at which the camera sees any road of the stretch: rays
    /// above it meet no road.
    pub max_road_tan: f64,
    /// Structures over the visible stretch, each with how low it hangs.
    pub structures: Vec<(&'a Structure, Floor)>,
}

/// How low a structure hangs above the nominal road, m: anything of it, its hanging
/// features (lights, beams, girders, poles, bulges), and the camber's lowest term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    pub all: f64,
    pub features: f64,
    pub camber_m: f64,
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

pub(super) fn scale(c: Rgb, k: f64) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

pub(super) fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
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
    let n = super::num::floor(x / p);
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
    pub(super) fn light_at(&self, s_m: f64) -> f64 {
        match self.rig.model.scene.structure_at(s_m).map(|st| st.kind) {
            Some(StructureKind::Tunnel) => TUNNEL_LIGHT,
            Some(_) => BRIDGE_SHADOW,
            None => 1.0,
        }
    }

    pub(super) fn point(&self, d: [f64; 3], t: f64) -> [f64; 3] {
        let c = self.pose.position_enu_m;
        [c[0] + t * d[0], c[1] + t * d[1], c[2] + t * d[2]]
    }

    pub(super) fn locate(&self, d: [f64; 3], t: f64, hint: usize) -> Option<(RoadPoint, [f64; 3])> {
        let p = self.point(d, t);
        self.strip.locate(p[0], p[1], hint).map(|r| (r, p))
    }

    /// The ray's descent towards the road per metre at knot `k` (> 0: going down).
    pub(super) fn descent(&self, d: [f64; 3], k: usize) -> f64 {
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
            return self.rising_ground(d, hint);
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
                // Converged: the point moved less than 0.1 mm, its road coordinates stand.
                return (t > 0.0 && t < MAX_RANGE_M).then_some((t, r));
            }
        }
        if !(t > 0.0 && t < MAX_RANGE_M) {
            return None;
        }
        let (r, _) = self.locate(d, t, *hint)?;
        *hint = r.k;
        Some((t, r))
    }

    /// Where a ray that does not descend towards the road under the camera meets road that
    /// rises ahead (a sag, an upgrade), by stepping along it and bisecting the crossing.
    fn rising_ground(&self, d: [f64; 3], hint: &mut usize) -> Option<(f64, RoadPoint)> {
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if h < 1e-9 || d[2] / h >= self.max_road_tan {
            return None;
        }
        let above = |t: f64, hint: usize| -> Option<(bool, RoadPoint)> {
            let (r, p) = self.locate(d, t, hint)?;
            Some((p[2] > self.strip.ground_up_m(&self.rig.model.ground, &r), r))
        };
        let (mut a, mut b) = (0.0, 1.0);
        loop {
            if b > MAX_RANGE_M {
                return None;
            }
            let (up, r) = above(b, *hint)?;
            *hint = r.k;
            if !up {
                break;
            }
            a = b;
            b += (RISING_STEP_OF_RANGE * b).max(0.5);
        }
        for _ in 0..20 {
            let m = (a + b) / 2.0;
            if above(m, *hint)?.0 {
                a = m;
            } else {
                b = m;
            }
        }
        let (r, _) = self.locate(d, b, *hint)?;
        Some((b, r))
    }

    /// Pixel footprint on a surface at range `t` whose normal makes `cos` with the ray:
    /// across the ray and along its elongation, m.
    pub(super) fn footprint(&self, t: f64, cos: f64) -> (f64, f64) {
        let across = t / self.rig.spec.fx_px.min(self.rig.spec.fy_px);
        (across, across / cos.abs().max(0.02))
    }

    /// Road-surface colour at `r` seen along `d` from `t`: asphalt texture, lines, markings.
    fn road_colour(&self, d: [f64; 3], t: f64, r: &RoadPoint, q: f64) -> (Surface, Rgb) {
        let (Some(kn), Some(layout)) = (
            self.strip.knot(r.k),
            self.strip
                .knot(r.k)
                .and_then(|k| self.rig.layouts.get(k.section)),
        ) else {
            return (Surface::Road, HAZE);
        };
        let (across, along) = self.footprint(t, q);
        // The footprint's extent along s and u: its long axis lies along the ray.
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
        let cos_phi = ((d[0] * kn.te + d[1] * kn.tn) / h).abs();
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        // √(a² + b²), not `hypot` (a libm call; these are metres, far from overflow).
        let norm = |a: f64, b: f64| (a * a + b * b).sqrt();
        let w_s = norm(along * cos_phi, across * sin_phi).max(1e-4);
        let w_u = norm(along * sin_phi, across * cos_phi).max(1e-4);
        let p = self.point(d, t);
        let (lo, hi) = layout.extent_m;
        if r.u_m < lo || r.u_m > hi {
            let tex = texture::verge(p[0], p[1], along);
            return (
                Surface::Verge,
                scale(VERGE_TINT, VERGE_REMISSION * tex * self.light_at(r.s_m)),
            );
        }
        let (base, cover, paint) = paint_at(self.rig, kn.section, r.s_m, r.u_m, w_s, w_u);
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

    /// Rows of the image a core renders at a time.
    const ROWS_PER_TASK: usize = 4;

    /// The whole image, RGB8 row-major.
    pub fn render(&self) -> Vec<u8> {
        let (w, h) = (
            self.rig.spec.width_px as usize,
            self.rig.spec.height_px as usize,
        );
        let lut = &self.rig.gamma;
        let mut out = vec![0u8; w * h * 3];
        // Rows cost very unequally (sky above the horizon, the road's texture below): in
        // pieces of a few rows every core keeps busy to the end (rayon would otherwise split
        // the image into about as many pieces as cores, and one core waits for the other).
        out.par_chunks_mut(w * 3)
            .with_max_len(Self::ROWS_PER_TASK)
            .enumerate()
            .for_each(|(y, row)| {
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

/// The road's paint at `(s, u)` over a footprint `w_s × w_u` in section `section`, as the
/// scanners' slice paints it (`scene::slicing::slice_at`: lines painted where their style
/// says, faded by `line_remission`; markings over them, faded by `remission_over` the
/// road's base): `(base remission, painted fraction, paint remission)`.
fn paint_at(
    rig: &CameraRig,
    section: usize,
    s_m: f64,
    u_m: f64,
    w_s: f64,
    w_u: f64,
) -> (f64, f64, f64) {
    let scene = &rig.model.scene;
    let (Some(section), Some(layout)) =
        (scene.cross_section.get(section), rig.layouts.get(section))
    else {
        return (0.0, 0.0, 0.0);
    };
    let base = match material_at(scene, s_m) {
        Material::Asphalt => section.asphalt_remission,
        m => m.remission(),
    };
    // Lines: coverage of the footprint box by each painted line (dashes included).
    let mut cover = 0.0_f64;
    let mut paint = base;
    let line_r = section.line_remission();
    let (s_lo, s_hi) = (s_m - w_s / 2.0, s_m + w_s / 2.0);
    for l in &layout.lines {
        let cu = overlap(
            u_m - w_u / 2.0,
            u_m + w_u / 2.0,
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
    for (m, bounds, polys) in &rig.markings {
        if s_m + w_s < bounds.0
            || s_m - w_s > bounds.1
            || u_m + w_u < bounds.2
            || u_m - w_u > bounds.3
        {
            continue;
        }
        let mut n = 0;
        for (ds, du) in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
            let (s, u) = (s_m + ds * w_s, u_m + du * w_u);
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
    (base, cover, paint)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_of_a_footprint_by_a_line_and_by_dashes() {
        // A 0.1 m footprint half over a line's edge.
        assert!((overlap(0.95, 1.05, 1.0, 1.2) - 0.5).abs() < 1e-12);
        assert_eq!(overlap(0.0, 0.1, 1.0, 1.2), 0.0);
        // 3 m dashes every 12 m: 0…12 holds 3 m of paint, 10.5…13.5 half a dash.
        assert!((dashed_length(12.0, 3.0, 12.0) - 3.0).abs() < 1e-12);
        assert!((dashed_length(25.0, 3.0, 12.0) - 7.0).abs() < 1e-12);
        let c = (dashed_length(13.5, 3.0, 12.0) - dashed_length(10.5, 3.0, 12.0)) / 3.0;
        assert!((c - 0.5).abs() < 1e-12);
    }

    #[test]
    fn points_inside_and_outside_a_triangle() {
        let tri = [(0.0, 0.0), (2.0, 1.0), (0.0, 2.0)];
        assert!(inside(&tri, 0.5, 1.0));
        assert!(!inside(&tri, 1.9, 0.2));
        assert!(!inside(&tri, -0.1, 1.0));
    }

    #[test]
    fn the_cameras_paint_is_the_scanners_slice_paint() {
        use crate::sim::scene::slicing::slice_at;
        use crate::sim::slice::SurfaceKind;
        use crate::sim::{Scene, SimSettings, WorldModel};
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("samples/scenes/urban-street.toml");
        let scene = Scene::load(&path).unwrap();
        let model =
            std::sync::Arc::new(WorldModel::new(scene, &SimSettings::default(), 1).unwrap());
        let rig = CameraRig::of_scene(&model).unwrap();
        let (mut compared, mut painted) = (0, 0);
        // Over the "80", the "ED ONLY" and the arrow, dashes and edge lines (3.7 cm × 1.3 cm).
        for i in 0..4000 {
            let s_m = 55.0 + 0.037 * f64::from(i);
            let slice = slice_at(&model.scene, &model.ground, s_m);
            let section = crate::sim::camera::road::section_index(&model.scene, s_m);
            for j in 0..600 {
                let u_m = 0.013 * f64::from(j);
                let Some(piece) = slice.surfaces.iter().find(|f| {
                    matches!(
                        f.kind,
                        SurfaceKind::Asphalt | SurfaceKind::PaintedLine | SurfaceKind::Marking
                    ) && f.from.y_m + 2e-3 < u_m
                        && u_m < f.to.y_m - 2e-3
                }) else {
                    continue;
                };
                let (base, cover, paint) = paint_at(&rig, section, s_m, u_m, 1e-7, 1e-7);
                let seen = if cover > 0.5 { paint } else { base };
                // Polygons' vertices in s: a sample within 2 mm of a marking's end may differ.
                let near_end = rig
                    .markings
                    .iter()
                    .any(|(_, b, _)| (s_m - b.0).abs() < 2e-3 || (s_m - b.1).abs() < 2e-3);
                if !near_end {
                    assert!(
                        (seen - piece.remission).abs() < 1e-12,
                        "s {s_m} u {u_m}: camera {seen}, slice {} ({:?})",
                        piece.remission,
                        piece.kind
                    );
                }
                compared += 1;
                painted += usize::from(piece.kind != SurfaceKind::Asphalt);
            }
        }
        assert!(
            compared > 1_000_000 && painted > 50_000,
            "{compared} {painted}"
        );
    }

    #[test]
    fn gamma_maps_black_white_and_mid_grey() {
        let g = Gamma::default();
        assert_eq!((g.encode(0.0), g.encode(1.0), g.encode(7.0)), (0, 255, 255));
        // 0.5^(1/2.2) = 0.7297 → 186.
        assert_eq!(g.encode(0.5), 186);
    }
}
