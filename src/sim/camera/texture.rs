//! Procedural surface textures fixed in world coordinates: multi-scale value noise (Perlin,
//! "An image synthesizer", SIGGRAPH 1985, in its value-noise form) hashed on the world
//! east/north (or chainage/height) position, each octave faded out where it is finer than
//! the pixel's footprint, so the same patch of road looks the same in every frame and far
//! road does not alias.

/// Coarsest asphalt wavelength, m (patching and wear blotches).
pub const ASPHALT_COARSEST_M: f64 = 1.0;
/// Octaves of the asphalt texture: 1 m … 1 m / 2⁵ ≈ 3 cm (the aggregate of a dense-graded
/// asphalt is 10–20 mm; finer detail is below any pixel footprint beyond 1 m).
pub const ASPHALT_OCTAVES: u32 = 6;
/// Amplitude of the coarsest octave; each finer one keeps this fraction of the previous
/// (a pink-ish spectrum: fine grain stays visible at close range).
pub const OCTAVE_GAIN: f64 = 0.8;
/// Relative contrast of the asphalt texture (±): strong enough for FAST/ORB corners at
/// 5–20 m, as on real road images where aggregate and stains give most corners.
pub const ASPHALT_CONTRAST: f64 = 0.55;
/// An octave fades in over wavelength/footprint from this ratio…
const FADE_FROM: f64 = 1.5;
/// …to this one (fully present): below 1.5 px per wavelength it would alias (Nyquist: 2).
const FADE_TO: f64 = 3.0;

/// A 64-bit mix of lattice coordinates and a layer (SplitMix64's finaliser, Steele et al.
/// 2014), to a value in [−1, 1].
fn lattice(i: i64, j: i64, layer: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ layer.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Quintic fade 6t⁵ − 15t⁴ + 10t³ (Perlin 2002, "Improving noise"): C² across cells.
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// Value noise in [−1, 1] at `(x, y)` in lattice units.
pub fn value_noise(x: f64, y: f64, layer: u64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (i, j) = (fx as i64, fy as i64);
    let (tx, ty) = (fade(x - fx), fade(y - fy));
    let a = lattice(i, j, layer);
    let b = lattice(i + 1, j, layer);
    let c = lattice(i, j + 1, layer);
    let d = lattice(i + 1, j + 1, layer);
    let top = a + tx * (b - a);
    let bottom = c + tx * (d - c);
    top + ty * (bottom - top)
}

/// Smoothstep of `x` between `a` and `b`.
pub fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Sum of `octaves` of value noise from `coarsest_m` down, at `(x_m, y_m)`, each weighted by
/// how well a pixel of `footprint_m` resolves it; about −1…1.
pub fn fractal(
    x_m: f64,
    y_m: f64,
    coarsest_m: f64,
    octaves: u32,
    footprint_m: f64,
    layer: u64,
) -> f64 {
    // Octaves that fall out still count in the norm: filtered noise loses contrast.
    let norm: f64 = (0..octaves).map(|k| OCTAVE_GAIN.powi(k as i32)).sum();
    let mut sum = 0.0;
    let mut wavelength = coarsest_m;
    let mut amplitude = 1.0;
    for k in 0..octaves {
        let w = smoothstep(FADE_FROM, FADE_TO, wavelength / footprint_m.max(1e-6));
        if w <= 0.0 {
            break;
        }
        let n = value_noise(x_m / wavelength, y_m / wavelength, layer + u64::from(k));
        sum += w * amplitude * n;
        wavelength /= 2.0;
        amplitude *= OCTAVE_GAIN;
    }
    if norm > 0.0 {
        sum / norm
    } else {
        0.0
    }
}

/// Albedo factor of asphalt at world `(east, north)` seen with `footprint_m`: 1 ± contrast.
pub fn asphalt(east_m: f64, north_m: f64, footprint_m: f64) -> f64 {
    let n = fractal(
        east_m,
        north_m,
        ASPHALT_COARSEST_M,
        ASPHALT_OCTAVES,
        footprint_m,
        0xA5,
    );
    // Contrast stretch: value noise sums cluster near 0; 2.2 brings ±1σ to about ±0.5.
    (1.0 + ASPHALT_CONTRAST * (2.2 * n).clamp(-1.0, 1.0)).max(0.05)
}

/// Albedo factor of concrete (kerbs, walls, soffits) at surface coordinates `(a, b)`:
/// smoother and paler than asphalt (3 octaves from 0.5 m, ±20 %).
pub fn concrete(a_m: f64, b_m: f64, footprint_m: f64) -> f64 {
    1.0 + 0.2 * (2.0 * fractal(a_m, b_m, 0.5, 3, footprint_m, 0xC0)).clamp(-1.0, 1.0)
}

/// Albedo factor of the verge beyond the road (grass and soil): 2 octaves from 2 m, ±30 %.
pub fn verge(east_m: f64, north_m: f64, footprint_m: f64) -> f64 {
    1.0 + 0.3 * (2.0 * fractal(east_m, north_m, 2.0, 4, footprint_m, 0x6E)).clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_bounded_and_continuous() {
        for k in 0..1000 {
            let (x, y) = (k as f64 * 0.137 - 50.0, k as f64 * 0.291 + 3.0);
            let a = value_noise(x, y, 1);
            assert_eq!(a, value_noise(x, y, 1));
            assert!((-1.0..=1.0).contains(&a));
            assert!((a - value_noise(x + 1e-7, y, 1)).abs() < 1e-5);
        }
        // Lattice values differ between neighbours (not a constant field).
        assert_ne!(lattice(0, 0, 1), lattice(1, 0, 1));
    }

    #[test]
    fn a_coarse_footprint_filters_the_fine_octaves_out() {
        // Seen through a 5 m footprint no octave (finest 1 m) is resolved: flat albedo.
        for k in 0..100 {
            let x = k as f64 * 0.77;
            assert_eq!(asphalt(x, 2.0 * x, 5.0), 1.0);
        }
        // Seen from 1 cm, the texture varies within 10 cm.
        let v: Vec<f64> = (0..20)
            .map(|k| asphalt(k as f64 * 0.005, 0.3, 0.01))
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi - lo > 0.05, "{lo}…{hi}");
    }
}
