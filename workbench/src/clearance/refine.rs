//! Second stage of a lane's minimum: once the lowest window has located it, its height is
//! re-estimated from every echo around it — neighbouring cross-sections and beams — by a
//! least-squares quadratic surface `h(s, y)`, and the surface's lowest point inside the lane
//! is taken. The located window alone is the lowest of thousands of noisy means and so sits
//! about 3σ low; the fitted surface uses ~100 echoes and is not selected for being low.

use crate::normal_equations::solve;

/// One echo in chainage × lateral × height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Echo {
    pub s_m: f64,
    pub y_m: f64,
    pub h_m: f64,
}

/// Neighbourhood of the located minimum: along the road, m, and across, m.
pub const HALF_S_M: f64 = 0.5;
pub const HALF_Y_M: f64 = 0.3;
/// ... and across at least this many beam spacings (far across the road, at grazing
/// incidence, the LMS111's beams land 0.3 m apart: ±0.3 m would hold two).
pub const HALF_Y_SPACINGS: f64 = 2.5;
/// Echoes higher than the located minimum by more than this are another surface (the deck
/// above a pole, the soffit beside a beam), m.
pub const MAX_ABOVE_M: f64 = 0.06;

/// How far the fitted surface is carried past the outermost echo to a lane edge, m (one
/// LMS111 beam spacing, 0.5° at 3 m: 26 mm).
pub const EDGE_EXTENSION_M: f64 = 0.03;

/// The lowest point of the quadratic fitted to `echoes` around `(s0, y0)` inside the lane
/// `[right_y, left_y]`: `(h, s, y)`. Terms are dropped where the data do not span them
/// (a pole seen by one cross-section has no along-road extent).
pub fn refine(
    echoes: &[Echo],
    s0: f64,
    y0: f64,
    right_y: f64,
    left_y: f64,
) -> Option<(f64, f64, f64)> {
    refine_over(echoes, s0, y0, right_y, left_y, HALF_S_M, EDGE_EXTENSION_M)
}

/// [`refine`] with the neighbourhood's half-length along the road `half_s_m` (the echoes
/// given should span it).
pub fn refine_over(
    echoes: &[Echo],
    s0: f64,
    y0: f64,
    right_y: f64,
    left_y: f64,
    half_s_m: f64,
    edge_m: f64,
) -> Option<(f64, f64, f64)> {
    let n = echoes.len();
    if n < 6 {
        return None;
    }
    let (smin, smax) = echoes.iter().fold((f64::MAX, f64::MIN), |a, e| {
        (a.0.min(e.s_m), a.1.max(e.s_m))
    });
    let (ymin, ymax) = echoes.iter().fold((f64::MAX, f64::MIN), |a, e| {
        (a.0.min(e.y_m), a.1.max(e.y_m))
    });
    let distinct_s = {
        let mut v: Vec<i64> = echoes
            .iter()
            .map(|e| (e.s_m * 1000.0).round() as i64)
            .collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    };
    // Columns: 1, dy, dy², ds, ds², dy·ds — as far as the data carry them.
    let use_dy = ymax - ymin > 0.05;
    let use_dy2 = ymax - ymin > 0.15 && n >= 12;
    let use_ds = distinct_s >= 2;
    let use_ds2 = distinct_s >= 3;
    let use_dyds = false;
    let row = |e: &Echo| {
        let (dy, ds) = (e.y_m - y0, e.s_m - s0);
        let mut r = [0.0; 6];
        let mut k = 0;
        let mut put = |on: bool, v: f64| {
            if on {
                r[k] = v;
                k += 1;
            }
        };
        put(true, 1.0);
        put(use_dy, dy);
        put(use_dy2, dy * dy);
        put(use_ds, ds);
        put(use_ds2, ds * ds);
        put(use_dyds, dy * ds);
        (r, k)
    };
    let m = row(&echoes[0]).1;
    let mut ata = [[0.0; 6]; 6];
    let mut atb = [0.0; 6];
    for e in echoes {
        let (r, _) = row(e);
        for i in 0..m {
            for j in 0..m {
                ata[i][j] += r[i] * r[j];
            }
            atb[i] += r[i] * e.h_m;
        }
    }
    let x = solve(ata, atb, m)?;
    let eval = |s: f64, y: f64| {
        let (r, _) = row(&Echo {
            s_m: s,
            y_m: y,
            h_m: 0.0,
        });
        (0..m).map(|i| r[i] * x[i]).sum::<f64>()
    };
    // The lowest point over the lane's part of the neighbourhood across the road, and its
    // middle half along it (extrapolating a curved fit to its corners would invent minima).
    // The lane's edge may lie between the last echo and the next beam: the fit is carried
    // up to it over at most one beam spacing.
    let (y_lo, y_hi) = ((ymin - edge_m).max(right_y), (ymax + edge_m).min(left_y));
    if y_lo > y_hi {
        return None;
    }
    let (s_lo, s_hi) = (
        (s0 - half_s_m / 2.0).max(smin),
        (s0 + half_s_m / 2.0).min(smax),
    );
    let mut best: Option<(f64, f64, f64)> = None;
    const STEPS: usize = 10;
    for i in 0..=STEPS {
        let s = s_lo + (s_hi - s_lo) * i as f64 / STEPS as f64;
        for j in 0..=STEPS {
            let y = y_lo + (y_hi - y_lo) * j as f64 / STEPS as f64;
            let h = eval(s, y);
            if best.is_none_or(|b| h < b.0) {
                best = Some((h, s, y));
            }
        }
    }
    best
}

/// Half-widths along the road tried for the profile's vertex, m: from one LMS111 scan pair
/// to most of a bridge.
const PROFILE_HALF_WINDOWS_M: [f64; 5] = [1.0, 2.0, 4.0, 8.0, 16.0];
/// Echoes within this of the lateral position make a cross-section's profile height, m.
const PROFILE_HALF_Y_M: f64 = 0.1;
/// Largest gap between cross-sections in a profile that is still one surface, m (three LMS111
/// scans at 60 km/h).
const PROFILE_MAX_GAP_M: f64 = 1.0;
/// A wider window is accepted while its fit's RMS stays within this factor of the narrowest
/// window's (plus 1 mm): the surface is still one smooth bowl.
const PROFILE_RMS_FACTOR: f64 = 1.3;

/// Per cross-section, the mean height of the echoes within [`PROFILE_HALF_Y_M`] of `y_m`
/// (inside the lane, below `h_m + MAX_ABOVE_M`): `(chainage, height)`.
pub fn profile_at(
    scans: &[(f64, &[crate::survey::OverheadPoint])],
    y_m: f64,
    right_y: f64,
    left_y: f64,
    h_m: f64,
) -> Vec<(f64, f64)> {
    scans
        .iter()
        .filter_map(|&(s, pts)| {
            let (sum, n) = pts
                .iter()
                .map(|p| (f64::from(p.y_m), f64::from(p.h_m)))
                .filter(|&(y, h)| {
                    (y - y_m).abs() <= PROFILE_HALF_Y_M
                        && (right_y..=left_y).contains(&y)
                        && h <= h_m + MAX_ABOVE_M
                })
                .fold((0.0, 0usize), |(a, n), (_, h)| (a + h, n + 1));
            (n >= 2).then(|| (s, sum / n as f64))
        })
        .collect()
}

/// Least-squares `h = a + b·ds + c·ds²` over `pts` (`ds = s − s0`): `(b, c, rms)`.
fn parabola(pts: &[(f64, f64)], s0: f64) -> Option<(f64, f64, f64)> {
    let mut ata = [[0.0; 6]; 6];
    let mut atb = [0.0; 6];
    for &(s, h) in pts {
        let d = s - s0;
        let r = [1.0, d, d * d];
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += r[i] * r[j];
            }
            atb[i] += r[i] * h;
        }
    }
    let x = solve(ata, atb, 3)?;
    let rms = (pts
        .iter()
        .map(|&(s, h)| {
            let d = s - s0;
            (h - x[0] - x[1] * d - x[2] * d * d).powi(2)
        })
        .sum::<f64>()
        / pts.len() as f64)
        .sqrt();
    Some((x[1], x[2], rms))
}

/// The chainage of the lowest point of a smooth along-road profile around `s0`: parabolas
/// over ever wider windows while they fit as well as the narrowest (a bulge or a beam
/// breaks the fit at its edge), the vertex of the widest that does, if inside it. `None`
/// when no window holds a bowl (upward parabola) with its vertex inside. Returns the vertex,
/// that window's half-width and the bowl's curvature `c` (`h ≈ h0 + c·(s − vertex)²`, 1/m).
pub fn along_road_vertex(profile: &[(f64, f64)], s0: f64) -> Option<(f64, f64, f64)> {
    let mut first_rms: Option<f64> = None;
    let mut found = None;
    for half in PROFILE_HALF_WINDOWS_M {
        let pts: Vec<(f64, f64)> = profile
            .iter()
            .copied()
            .filter(|(s, _)| (s - s0).abs() <= half)
            .collect();
        if pts.len() < 5 {
            continue;
        }
        // A comb of separate features (a steel bridge's cross beams) is no bowl: the
        // profile must run on without gaps.
        let gaps = pts.windows(2).map(|w| (w[1].0 - w[0].0).abs());
        if gaps.fold(0.0_f64, f64::max) > PROFILE_MAX_GAP_M {
            break;
        }
        let Some((b, c, rms)) = parabola(&pts, s0) else {
            continue;
        };
        let limit = *first_rms.get_or_insert(rms) * PROFILE_RMS_FACTOR + 0.001;
        if rms > limit {
            break;
        }
        let vertex = s0 - b / (2.0 * c);
        if c > 0.0 && (vertex - s0).abs() <= half {
            found = Some((vertex, half, c));
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dome_and_a_slope_are_found_at_their_lowest_point() {
        // h = 4.5 + 0.05·(s−1)² + 0.2·(y−0.3)², sampled on a grid.
        let mut echoes = Vec::new();
        for i in 0..9 {
            for j in 0..11 {
                let (s, y) = (0.3 + 0.175 * f64::from(i), 0.05 + 0.05 * f64::from(j));
                echoes.push(Echo {
                    s_m: s,
                    y_m: y,
                    h_m: 4.5 + 0.05 * (s - 1.0).powi(2) + 0.2 * (y - 0.3).powi(2),
                });
            }
        }
        let (h, s, y) = refine(&echoes, 1.0, 0.3, -10.0, 10.0).unwrap();
        assert!(
            (h - 4.5).abs() < 1e-4 && (s - 1.0).abs() < 0.1 && (y - 0.3).abs() < 0.05,
            "{h} {s} {y}"
        );
        // A slope up to the left, the lane ending at y = 0.2: the lowest is at that edge.
        let slope: Vec<Echo> = echoes
            .iter()
            .map(|e| Echo {
                h_m: 5.0 - 0.2 * e.y_m,
                ..*e
            })
            .collect();
        let (h, _, y) = refine(&slope, 1.0, 0.3, -10.0, 0.2).unwrap();
        assert!((y - 0.2).abs() < 1e-9 && (h - 4.96).abs() < 1e-9, "{h} {y}");
    }

    #[test]
    fn too_few_echoes_give_nothing() {
        assert_eq!(
            refine(
                &[Echo {
                    s_m: 0.0,
                    y_m: 0.0,
                    h_m: 1.0
                }; 3],
                0.0,
                0.0,
                -1.0,
                1.0
            ),
            None
        );
    }

    #[test]
    fn a_cambered_deck_is_located_by_its_profile_and_a_bulge_is_not_smeared() {
        // h = 5.3 + 0.06·((s − 8.6)/8)² sampled every 0.39 m with ±2 mm alternating error.
        let deck: Vec<(f64, f64)> = (0..41)
            .map(|k| {
                let s = 0.39 * f64::from(k);
                let e = if k % 2 == 0 { 0.002 } else { -0.002 };
                (s, 5.3 + 0.06 * ((s - 8.6) / 8.0).powi(2) + e)
            })
            .collect();
        let (v, _, _) = along_road_vertex(&deck, 10.2).unwrap();
        assert!((v - 8.6).abs() < 0.3, "{v}");
        // A 3 m bulge 0.2 m deep in a flat ceiling: the wide windows break, the vertex stays
        // inside the bulge.
        let bulge: Vec<(f64, f64)> = (0..100)
            .map(|k| {
                let s = 0.3 * f64::from(k);
                let d = (s - 15.0) / 1.5;
                (
                    s,
                    if d.abs() < 1.0 {
                        4.6 + 0.2 * d * d
                    } else {
                        4.8
                    },
                )
            })
            .collect();
        let (v, half, _) = along_road_vertex(&bulge, 15.2).unwrap();
        assert!(half <= 2.0, "{half}");
        assert!((v - 15.0).abs() < 0.2, "{v}");
        // Cross beams every 3 m, seen only on them: no vertex between them.
        let comb: Vec<(f64, f64)> = (0..8)
            .flat_map(|k| {
                let s = 1.0 + 3.0 * f64::from(k);
                [(s - 0.1, 4.66 + 0.001 * f64::from(k)), (s + 0.15, 4.661)]
            })
            .collect();
        assert_eq!(along_road_vertex(&comb, 10.0), None);
    }
}
