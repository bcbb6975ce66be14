//! Road surface per wheel path: material and roughness, generated as height profiles.
//!
//! Roughness models:
//! * `psd`: ISO 8608:2016 random profile with displacement PSD `Gd(n) = Gd(n0)·(n/n0)^−2`,
//!   `n0 = 0.1 cycles/m`, classes A–H by their geometric-mean `Gd(n0)` (ISO 8608 Table 1:
//!   A 16, B 64, C 256, D 1024, E 4096, F 16 384, G 65 536, H 262 144 × 10⁻⁶ m³), synthesised
//!   as a sum of cosines with seeded random phases over 0.01…5 cycles/m (ISO 8608 Annex);
//! * `sine`: `amplitude_mm · sin(2π s / wavelength_m)`;
//! * `file`: a profile file read with [`crate::profile`] (ERD, CSV or columns, e.g. those in
//!   shared/data/iri), resampled to the grid and repeated if shorter than the section;
//! * `flat`.
//!
//! Jointed concrete adds slab faulting: each slab is shifted by a normal deviate of
//! `fault_mm`, a step at every joint. Sections blend over [`BLEND_M`] so no artificial steps
//! appear between them. Left and right paths use independent phases (no coherence model).

use std::path::PathBuf;

use serde::Deserialize;

use super::{Scene, SceneError};
use crate::sim::noise::Rng;

/// Spacing of the generated wheel-path profiles, m (finer than the 0.25 m IRI base).
pub const INTERVAL_M: f64 = 0.05;
/// ISO 8608 reference spatial frequency n0, cycles/m.
pub const ISO8608_N0_PER_M: f64 = 0.1;
/// Synthesis band of the random profile, cycles/m.
const PSD_BAND_PER_M: (f64, f64) = (0.01, 5.0);
/// Cosines in the synthesis (log-spaced).
const PSD_COMPONENTS: usize = 300;
/// Blend length at the ends of a roughness section, m.
pub const BLEND_M: f64 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    #[default]
    Asphalt,
    Concrete,
    Gravel,
}

impl Material {
    /// Diffuse reflectivity (emulator choices: dark asphalt 8 %, concrete 30 %, gravel 20 %).
    pub fn remission(self) -> f64 {
        match self {
            Material::Asphalt => 0.08,
            Material::Concrete => 0.30,
            Material::Gravel => 0.20,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Roughness {
    Flat,
    Psd {
        /// ISO 8608 class letter A–H.
        class: Option<String>,
        /// Or `Gd(n0)` directly, m³.
        gd_n0_m3: Option<f64>,
    },
    Sine {
        amplitude_mm: f64,
        wavelength_m: f64,
    },
    File {
        /// Relative to the scene file.
        path: PathBuf,
        /// Track name in the file; default the first.
        track: Option<String>,
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    pub spacing_m: f64,
    pub fault_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    pub from_m: f64,
    pub to_m: f64,
    #[serde(default)]
    pub material: Material,
    pub left: Roughness,
    pub right: Roughness,
    pub joints: Option<Joints>,
}

/// ISO 8608 `Gd(n0)` of a class letter, m³ (geometric mean of the class).
pub fn iso8608_gd_n0_m3(class: &str) -> Option<f64> {
    let k = "ABCDEFGH"
        .find(class.trim().to_ascii_uppercase().as_str())
        .filter(|_| class.trim().len() == 1)?;
    Some(16e-6 * 4f64.powi(k as i32))
}

impl SurfaceSpec {
    pub(crate) fn validate(&self, scene: &Scene, i: usize) -> Result<(), SceneError> {
        if !(self.to_m > self.from_m && self.from_m >= 0.0) {
            return Err(scene.invalid(
                format!("surface[{i}].to_m"),
                "from_m < to_m",
                format!("{}…{}", self.from_m, self.to_m),
            ));
        }
        for (side, r) in [("left", &self.left), ("right", &self.right)] {
            let f = format!("surface[{i}].{side}");
            match r {
                Roughness::Psd { class: Some(c), .. } if iso8608_gd_n0_m3(c).is_none() => {
                    return Err(scene.invalid(f + ".class", "an ISO 8608 class A…H", c))
                }
                Roughness::Psd {
                    class: None,
                    gd_n0_m3: None,
                } => return Err(scene.invalid(f, "class or gd_n0_m3", "neither")),
                Roughness::Psd {
                    gd_n0_m3: Some(g), ..
                } if !(*g > 0.0 && *g < 1e-2) => {
                    return Err(scene.invalid(f + ".gd_n0_m3", "0…1e-2 m³", g))
                }
                Roughness::Sine { wavelength_m, .. }
                    if wavelength_m.partial_cmp(&0.1) != Some(std::cmp::Ordering::Greater) =>
                {
                    return Err(scene.invalid(f + ".wavelength_m", "> 0.1 m", wavelength_m))
                }
                _ => {}
            }
        }
        if let Some(j) = self.joints {
            if !(j.spacing_m > 0.5 && j.fault_mm >= 0.0) {
                return Err(scene.invalid(
                    format!("surface[{i}].joints"),
                    "spacing > 0.5 m, fault ≥ 0",
                    j.spacing_m,
                ));
            }
        }
        Ok(())
    }
}

/// The true profiles of the vehicle's two wheel paths over the whole route.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelPaths {
    pub interval_m: f64,
    pub left_mm: Vec<f64>,
    pub right_mm: Vec<f64>,
}

/// Random streams of the wheel paths (see [`Rng::fork`]).
const STREAM_LEFT: u64 = 0x5EF7;
const STREAM_RIGHT: u64 = 0x5EF8;
const STREAM_JOINTS: u64 = 0x501F;

impl WheelPaths {
    /// Generates both paths for `scene` with `seed`.
    pub fn build(scene: &Scene, seed: u64) -> Result<Self, SceneError> {
        let n = (scene.length_m() / INTERVAL_M).ceil() as usize + 1;
        let mut left = vec![0.0; n];
        let mut right = vec![0.0; n];
        for (i, spec) in scene.surface.iter().enumerate() {
            let a = ((spec.from_m / INTERVAL_M).round() as usize).min(n);
            let b = ((spec.to_m / INTERVAL_M).round() as usize + 1).min(n);
            if a >= b {
                continue;
            }
            let mut joints = Rng::fork(seed, STREAM_JOINTS + i as u64);
            let slab: Vec<f64> = match spec.joints {
                Some(j) => {
                    let slabs = ((spec.to_m - spec.from_m) / j.spacing_m).ceil() as usize + 1;
                    (0..slabs).map(|_| joints.normal() * j.fault_mm).collect()
                }
                None => Vec::new(),
            };
            for (side, path, stream) in [
                ("left", &mut left, STREAM_LEFT),
                ("right", &mut right, STREAM_RIGHT),
            ] {
                let r = if side == "left" {
                    &spec.left
                } else {
                    &spec.right
                };
                let mut rng = Rng::fork(seed, stream + 16 * i as u64);
                let heights = generate(scene, i, side, r, b - a, &mut rng)?;
                for (k, h) in heights.iter().enumerate() {
                    let s = (a + k) as f64 * INTERVAL_M;
                    let from_start = s - spec.from_m;
                    let to_end = spec.to_m - s;
                    let w = blend(from_start.min(to_end));
                    let step = spec.joints.map_or(0.0, |j| {
                        slab.get((from_start / j.spacing_m).floor().max(0.0) as usize)
                            .copied()
                            .unwrap_or(0.0)
                    });
                    if let Some(p) = path.get_mut(a + k) {
                        *p += w * (h + step);
                    }
                }
            }
        }
        Ok(Self {
            interval_m: INTERVAL_M,
            left_mm: left,
            right_mm: right,
        })
    }

    /// Height of a path at chainage `s_m`, mm (linear between samples).
    pub fn height_mm(path: &[f64], s_m: f64) -> f64 {
        let x = (s_m / INTERVAL_M).max(0.0);
        // x ≥ 0 (NaN → 0): truncation is the floor, without libm's call.
        let i = x as usize;
        let t = x - i as f64;
        match (path.get(i), path.get(i + 1)) {
            (Some(a), Some(b)) => a + t * (b - a),
            (Some(a), None) => *a,
            _ => path.last().copied().unwrap_or(0.0),
        }
    }
}

/// Cosine blend 0 → 1 over the first [`BLEND_M`] of a section.
fn blend(d_m: f64) -> f64 {
    if d_m >= BLEND_M {
        1.0
    } else if d_m <= 0.0 {
        0.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * d_m / BLEND_M).cos()
    }
}

fn generate(
    scene: &Scene,
    i: usize,
    side: &str,
    r: &Roughness,
    n: usize,
    rng: &mut Rng,
) -> Result<Vec<f64>, SceneError> {
    Ok(match r {
        Roughness::Flat => vec![0.0; n],
        Roughness::Sine {
            amplitude_mm,
            wavelength_m,
        } => (0..n)
            .map(|k| {
                amplitude_mm * (std::f64::consts::TAU * k as f64 * INTERVAL_M / wavelength_m).sin()
            })
            .collect(),
        Roughness::Psd { class, gd_n0_m3 } => {
            let gd = gd_n0_m3
                .or_else(|| class.as_deref().and_then(iso8608_gd_n0_m3))
                .unwrap_or(0.0);
            psd_profile_mm(gd, n, rng)
        }
        Roughness::File { path, track, scale } => {
            let full = scene.base_dir.join(path);
            let field = format!("surface[{i}].{side}.path");
            let profile = crate::profile::read(&full, &crate::profile::ReadOptions::default())
                .map_err(|e| SceneError::Profile {
                    path: scene.path.clone(),
                    field: field.clone(),
                    source: Box::new(e),
                })?;
            let t = match track {
                Some(name) => profile.tracks.iter().find(|t| &t.name == name),
                None => profile.tracks.first(),
            }
            .ok_or_else(|| {
                scene.invalid(
                    field.clone(),
                    "a track in the file",
                    track.clone().unwrap_or_default(),
                )
            })?;
            if t.elevation_mm.len() < 2 {
                return Err(scene.invalid(field, "a profile of 2+ samples", t.elevation_mm.len()));
            }
            let len_m = (t.elevation_mm.len() - 1) as f64 * profile.interval_m;
            (0..n)
                .map(|k| {
                    let x = (k as f64 * INTERVAL_M).rem_euclid(len_m) / profile.interval_m;
                    let j = x.floor() as usize;
                    let f = x - j as f64;
                    let a = t.elevation_mm.get(j).copied().unwrap_or(0.0);
                    let b = t.elevation_mm.get(j + 1).copied().unwrap_or(a);
                    scale * (a + f * (b - a))
                })
                .collect()
        }
    })
}

/// An ISO 8608 random profile of `n` samples, mm.
pub fn psd_profile_mm(gd_n0_m3: f64, n: usize, rng: &mut Rng) -> Vec<f64> {
    let mut out = vec![0.0; n];
    let (lo, hi) = PSD_BAND_PER_M;
    let ratio = (hi / lo).powf(1.0 / PSD_COMPONENTS as f64);
    for k in 0..PSD_COMPONENTS {
        let n_lo = lo * ratio.powi(k as i32);
        let n_hi = n_lo * ratio;
        let nc = (n_lo * n_hi).sqrt();
        let gd = gd_n0_m3 * (nc / ISO8608_N0_PER_M).powi(-2);
        // One-sided PSD: a cosine of amplitude √(2·Gd·Δn) carries Gd·Δn of variance.
        let amp_mm = (2.0 * gd * (n_hi - n_lo)).sqrt() * 1000.0;
        let phase = rng.uniform(0.0, std::f64::consts::TAU);
        let w = std::f64::consts::TAU * nc * INTERVAL_M;
        // Rotate a phasor instead of calling cos per sample.
        let (mut c, mut s) = (phase.cos(), phase.sin());
        let (cw, sw) = (w.cos(), w.sin());
        for v in out.iter_mut() {
            *v += amp_mm * c;
            let c2 = c * cw - s * sw;
            s = s * cw + c * sw;
            c = c2;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_classes_quadruple() {
        assert_eq!(iso8608_gd_n0_m3("A"), Some(16e-6));
        assert!((iso8608_gd_n0_m3("c").unwrap() - 256e-6).abs() < 1e-18);
        assert_eq!(iso8608_gd_n0_m3("I"), None);
        assert_eq!(iso8608_gd_n0_m3("AB"), None);
    }

    #[test]
    fn psd_profile_variance_matches_the_integral_of_its_psd() {
        // ∫ Gd(n0)(n/n0)^−2 dn over [a, b] = Gd(n0)·n0²·(1/a − 1/b).
        let gd = 256e-6;
        let expected_mm2 = gd * ISO8608_N0_PER_M.powi(2) * (1.0 / 0.01 - 1.0 / 5.0) * 1e6;
        let mut total = 0.0;
        let runs = 6;
        for seed in 0..runs {
            let p = psd_profile_mm(gd, 40_000, &mut Rng::new(seed));
            let mean = p.iter().sum::<f64>() / p.len() as f64;
            total += p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / p.len() as f64;
        }
        let var = total / runs as f64;
        // Long waves dominate; over 2 km the sample variance is within ~30 % of the ensemble.
        assert!(
            (var / expected_mm2 - 1.0).abs() < 0.35,
            "{var} vs {expected_mm2}"
        );
    }

    #[test]
    fn a_profile_file_from_shared_data_becomes_the_wheel_path() {
        // EN 13036-5 "low" reference profile, 50 mm spacing (shared/data/iri/README.md §1).
        let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let file = manifest.join("../shared/data/iri/en13036-5/low_dx_50mm.txt");
        assert!(file.exists(), "missing test data {}", file.display());
        let text = format!(
            "name = \"f\"\n[[route]]\nkind = \"straight\"\nlength_m = 100\n[[cross_section]]\nfrom_m = 0\nlanes = 1\n\
             [[surface]]\nfrom_m = 0\nto_m = 100\nleft = {{ model = \"file\", path = {:?} }}\nright = {{ model = \"flat\" }}\n\
             [vehicle]\nlane = 1\nspeed_kmh = [[0, 50]]\n",
            file.display().to_string()
        );
        let scene = Scene::parse(&text, &manifest.join("samples/scenes/x.toml")).unwrap();
        let paths = WheelPaths::build(&scene, 1).unwrap();
        let profile = crate::profile::read(&file, &crate::profile::ReadOptions::default()).unwrap();
        let want = &profile.tracks[0].elevation_mm;
        // Away from the 2 m blends at the ends, the path is the file's samples.
        for (k, w) in want.iter().enumerate().take(1900).skip(100) {
            assert!((paths.left_mm[k] - w).abs() < 1e-9, "sample {k}");
            assert_eq!(paths.right_mm[k], 0.0);
        }
        let missing = text.replace("low_dx_50mm", "no_such_profile");
        let err = WheelPaths::build(
            &Scene::parse(&missing, &manifest.join("samples/scenes/x.toml")).unwrap(),
            1,
        )
        .unwrap_err();
        assert!(err.to_string().contains("surface[0].left.path"), "{err}");
    }
}
