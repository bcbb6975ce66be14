//! Overhead structures: tunnels, bridges, steel bridges and advanced protective barriers,
//! as an underside height over the road `z(s, u)` built from simple parts.
//!
//! Parts: a base underside (flat, a cylinder arch across the road, or a polyline across the
//! road), a camber along the road, local bulges (downward domes), hanging lights, cross beams
//! (with their own bottom profile across the road) and longitudinal girders of steel bridges,
//! and the hanging poles of a protective barrier. Heights are above the nominal road surface,
//! perpendicular to it; chainages inside a structure count from its entrance (`from_m`).

use serde::{Deserialize, Serialize};

use super::{Scene, SceneError};

/// Concrete soffit / tunnel lining (emulator choice).
pub const SOFFIT_REMISSION: f64 = 0.35;
/// Painted steel (emulator choice).
pub const STEEL_REMISSION: f64 = 0.20;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StructureKind {
    Tunnel,
    Bridge,
    SteelBridge,
    /// Advanced protective barrier: a gantry with hanging poles before a low structure.
    Apb,
}

impl StructureKind {
    pub fn name(self) -> &'static str {
        match self {
            StructureKind::Tunnel => "tunnel",
            StructureKind::Bridge => "bridge",
            StructureKind::SteelBridge => "steel_bridge",
            StructureKind::Apb => "apb",
        }
    }
}

/// Base shape of the underside across the road.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Underside {
    Flat {
        height_m: f64,
    },
    /// A cylinder ceiling whose axis runs along the road: crown at `crown_offset_m`.
    Arch {
        crown_height_m: f64,
        crown_offset_m: f64,
        radius_m: f64,
    },
    /// `[u_m, height_m]` points, linear in between, held beyond the ends.
    Profile {
        points: Vec<[f64; 2]>,
    },
}

/// A downward dome: lowest (`bottom_m`) at its centre, meeting the base at its rim.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bulge {
    /// From the entrance, m.
    pub at_m: f64,
    pub offset_m: f64,
    pub bottom_m: f64,
    pub length_m: f64,
    pub width_m: f64,
}

/// A row of hanging luminaires.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lights {
    pub first_m: f64,
    pub spacing_m: f64,
    pub length_m: f64,
    pub offset_m: f64,
    pub width_m: f64,
    pub bottom_m: f64,
}

/// Steel cross beams at a spacing, each `width_m` long along the road.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossBeams {
    pub first_m: f64,
    pub spacing_m: f64,
    pub width_m: f64,
    /// Bottom flange height across the road: `[u_m, height_m]` points.
    pub bottom: Vec<[f64; 2]>,
}

/// A longitudinal girder over the whole structure.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Girder {
    pub offset_m: f64,
    pub width_m: f64,
    pub bottom_m: f64,
}

/// A pole hanging from the underside down to `bottom_m` (a barrier's feeler).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pole {
    pub at_m: f64,
    pub offset_m: f64,
    pub bottom_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WallSides {
    Both,
    Left,
    Right,
    #[default]
    None,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Structure {
    pub name: String,
    pub kind: StructureKind,
    pub from_m: f64,
    pub length_m: f64,
    pub underside: Underside,
    /// Rise of the underside from the middle to both ends, m (quadratic along the road).
    #[serde(default)]
    pub camber_m: f64,
    #[serde(default)]
    pub bulges: Vec<Bulge>,
    pub lights: Option<Lights>,
    pub cross_beams: Option<CrossBeams>,
    #[serde(default)]
    pub girders: Vec<Girder>,
    #[serde(default)]
    pub poles: Vec<Pole>,
    #[serde(default = "default_pole_m")]
    pub pole_diameter_m: f64,
    /// Walls standing from the road to the underside (tunnels: both).
    #[serde(default)]
    pub walls: WallSides,
    /// Lateral extent `[u_from, u_to]`, m; default: the road section, 15 m more to the right
    /// when the right side is open (a bridge over the opposite carriageway).
    pub extent_m: Option<[f64; 2]>,
    pub remission: Option<f64>,
    /// Clearance on the signs before the structure, m (reported in the truth only).
    pub marked_clearance_m: Option<f64>,
}

fn default_pole_m() -> f64 {
    0.1
}

/// Linear interpolation in `[x, y]` points, held beyond the ends.
pub fn polyline(points: &[[f64; 2]], x: f64) -> Option<f64> {
    let first = points.first()?;
    if x <= first[0] {
        return Some(first[1]);
    }
    for w in points.windows(2) {
        if x <= w[1][0] {
            let t = (x - w[0][0]) / (w[1][0] - w[0][0]);
            return Some(w[0][1] + t * (w[1][1] - w[0][1]));
        }
    }
    points.last().map(|p| p[1])
}

impl Structure {
    pub fn covers(&self, s_m: f64) -> bool {
        (self.from_m..=self.from_m + self.length_m).contains(&s_m)
    }

    pub fn remission(&self) -> f64 {
        self.remission.unwrap_or(match self.kind {
            StructureKind::SteelBridge | StructureKind::Apb => STEEL_REMISSION,
            _ => SOFFIT_REMISSION,
        })
    }

    pub(crate) fn validate(&self, scene: &Scene, i: usize) -> Result<(), SceneError> {
        let f = |name: &str| format!("structures[{i}].{name}");
        if !(self.length_m > 0.0
            && self.from_m >= 0.0
            && self.from_m + self.length_m <= scene.length_m())
        {
            return Err(scene.invalid(
                f("length_m"),
                "a structure within the route",
                format!("{}…{}", self.from_m, self.from_m + self.length_m),
            ));
        }
        match &self.underside {
            Underside::Flat { height_m } if !(*height_m > 2.0 && *height_m < 30.0) => {
                return Err(scene.invalid(f("underside.height_m"), "2…30 m", height_m))
            }
            Underside::Arch {
                radius_m,
                crown_height_m,
                ..
            } if !(*radius_m > 1.0 && *crown_height_m > 2.0) => {
                return Err(scene.invalid(
                    f("underside.radius_m"),
                    "radius > 1 m, crown > 2 m",
                    radius_m,
                ))
            }
            Underside::Profile { points }
                if points.len() < 2 || points.windows(2).any(|w| w[1][0] <= w[0][0]) =>
            {
                return Err(scene.invalid(
                    f("underside.points"),
                    "two or more points with increasing u",
                    points.len(),
                ))
            }
            _ => {}
        }
        if let Some(b) = &self.cross_beams {
            if !(b.spacing_m > b.width_m && b.width_m > 0.0 && b.bottom.len() >= 2) {
                return Err(scene.invalid(
                    f("cross_beams"),
                    "0 < width < spacing, 2+ bottom points",
                    b.spacing_m,
                ));
            }
        }
        if let Some(l) = &self.lights {
            if !(l.spacing_m > l.length_m && l.length_m > 0.0 && l.width_m > 0.0) {
                return Err(scene.invalid(
                    f("lights"),
                    "0 < length < spacing, width > 0",
                    l.spacing_m,
                ));
            }
        }
        for (j, b) in self.bulges.iter().enumerate() {
            if !(b.length_m > 0.0 && b.width_m > 0.0 && (0.0..=self.length_m).contains(&b.at_m)) {
                return Err(scene.invalid(
                    format!("structures[{i}].bulges[{j}]"),
                    "positive size, at_m inside the structure",
                    b.at_m,
                ));
            }
        }
        Ok(())
    }

    /// Lateral extent of the structure over a road section spanning `road_extent`.
    pub fn extent(&self, road_extent: (f64, f64)) -> (f64, f64) {
        match self.extent_m {
            Some([a, b]) => (a, b),
            None => match self.walls {
                WallSides::Both | WallSides::Right => road_extent,
                _ => (road_extent.0, road_extent.1 + 15.0),
            },
        }
    }

    /// Camber term at `s_rel`, m.
    pub fn camber(&self, s_rel: f64) -> f64 {
        let x = (s_rel - self.length_m / 2.0) / (self.length_m / 2.0);
        self.camber_m * x * x
    }

    /// Base underside height at `u` (camber excluded); `None` outside an arch's radius.
    pub fn base(&self, u: f64) -> Option<f64> {
        match &self.underside {
            Underside::Flat { height_m } => Some(*height_m),
            Underside::Arch {
                crown_height_m,
                crown_offset_m,
                radius_m,
            } => {
                let d = u - crown_offset_m;
                (d.abs() < *radius_m)
                    .then(|| crown_height_m - radius_m + (radius_m * radius_m - d * d).sqrt())
            }
            Underside::Profile { points } => polyline(points, u),
        }
    }

    /// Lowest point of the structure over `(s_rel, u)` (heights above the nominal road).
    pub fn underside(&self, s_rel: f64, u: f64) -> Option<f64> {
        if !(0.0..=self.length_m).contains(&s_rel) {
            return None;
        }
        let mut z = self.base(u)? + self.camber(s_rel);
        for b in &self.bulges {
            let (rs, ru) = (
                (s_rel - b.at_m) / (b.length_m / 2.0),
                (u - b.offset_m) / (b.width_m / 2.0),
            );
            let r2 = rs * rs + ru * ru;
            if r2 < 1.0 {
                let rim = self.base(b.offset_m).unwrap_or(z) + self.camber(b.at_m);
                z = z.min(b.bottom_m + (rim - b.bottom_m) * r2);
            }
        }
        if let Some(l) = &self.lights {
            let k = ((s_rel - l.first_m) / l.spacing_m).floor();
            let start = l.first_m + k * l.spacing_m;
            if k >= 0.0
                && s_rel - start <= l.length_m
                && (l.offset_m..=l.offset_m + l.width_m).contains(&u)
            {
                z = z.min(l.bottom_m);
            }
        }
        if let Some(b) = &self.cross_beams {
            if in_beam(b, s_rel) {
                z = z.min(polyline(&b.bottom, u).unwrap_or(z));
            }
        }
        for g in &self.girders {
            if (g.offset_m..=g.offset_m + g.width_m).contains(&u) {
                z = z.min(g.bottom_m);
            }
        }
        let r = self.pole_diameter_m / 2.0;
        for p in &self.poles {
            if (s_rel - p.at_m).powi(2) + (u - p.offset_m).powi(2) <= r * r {
                z = z.min(p.bottom_m);
            }
        }
        Some(z)
    }

    /// Chainages (from the entrance) where minima can sit: feature centres and edges, ends, middle.
    pub fn candidate_chainages(&self) -> Vec<f64> {
        let mut c = vec![0.0, self.length_m / 2.0, self.length_m];
        c.extend(self.bulges.iter().map(|b| b.at_m));
        c.extend(self.poles.iter().map(|p| p.at_m));
        if let Some(l) = &self.lights {
            let mut s = l.first_m;
            while s <= self.length_m {
                c.extend([s, s + l.length_m / 2.0, s + l.length_m]);
                s += l.spacing_m;
            }
        }
        if let Some(b) = &self.cross_beams {
            let mut s = b.first_m;
            while s <= self.length_m {
                c.extend([s, s + b.width_m / 2.0, s + b.width_m]);
                s += b.spacing_m;
            }
        }
        c.retain(|s| (0.0..=self.length_m).contains(s));
        c
    }

    /// Offsets where minima can sit inside `[a, b]`: feature centres and edges, shape vertices.
    pub fn candidate_offsets(&self, a: f64, b: f64) -> Vec<f64> {
        let mut c = vec![a, b];
        c.extend(self.bulges.iter().map(|x| x.offset_m));
        c.extend(self.poles.iter().map(|x| x.offset_m));
        c.extend(
            self.girders
                .iter()
                .flat_map(|g| [g.offset_m, g.offset_m + g.width_m]),
        );
        if let Some(l) = &self.lights {
            c.extend([l.offset_m, l.offset_m + l.width_m]);
        }
        if let Some(cb) = &self.cross_beams {
            c.extend(cb.bottom.iter().map(|p| p[0]));
        }
        match &self.underside {
            Underside::Profile { points } => c.extend(points.iter().map(|p| p[0])),
            Underside::Arch { crown_offset_m, .. } => c.push(*crown_offset_m),
            Underside::Flat { .. } => {}
        }
        c.retain(|u| (a..=b).contains(u));
        c
    }
}

/// Whether `s_rel` falls on one of the cross beams.
pub fn in_beam(b: &CrossBeams, s_rel: f64) -> bool {
    s_rel >= b.first_m && (s_rel - b.first_m).rem_euclid(b.spacing_m) <= b.width_m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tunnel() -> Structure {
        toml::from_str(
            r#"
name = "t"
kind = "tunnel"
from_m = 100
length_m = 200
underside = { shape = "arch", crown_height_m = 5.2, crown_offset_m = 3.5, radius_m = 12.0 }
walls = "both"
bulges = [{ at_m = 20, offset_m = 1.8, bottom_m = 4.55, length_m = 2, width_m = 1 }]
lights = { first_m = 5, spacing_m = 25, length_m = 1.2, offset_m = 3.3, width_m = 0.4, bottom_m = 4.9 }
"#,
        )
        .unwrap()
    }

    #[test]
    fn arch_bulge_and_light_give_their_heights() {
        let t = tunnel();
        // Crown.
        assert!((t.underside(50.0, 3.5).unwrap() - 5.2).abs() < 1e-12);
        // 3.5 m off the crown: 5.2 − (12 − √(144 − 12.25)).
        let edge = 5.2 - (12.0 - (144.0_f64 - 12.25).sqrt());
        assert!((t.underside(50.0, 0.0).unwrap() - edge).abs() < 1e-12);
        assert!((t.underside(20.0, 1.8).unwrap() - 4.55).abs() < 1e-12);
        assert!((t.underside(5.6, 3.5).unwrap() - 4.9).abs() < 1e-12);
        assert_eq!(t.underside(-1.0, 3.5), None);
        assert!(t.candidate_chainages().contains(&20.0));
    }
}
