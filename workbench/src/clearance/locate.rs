//! Where a lane's minimum is when several members equal it within the noise.
//!
//! Identical cross beams, the gantries of a row or the bays of a soffit differ in clearance
//! only by the road under them, millimetres that follow its long waves and grade; each
//! member's measured value carries its own noise of about as much. The lowest measured
//! member is then a draw of the noise. A surveyor reads such a row against its trend along
//! the road: each member's value is shrunk towards a low-order fit through all of them by
//! as much as its noise exceeds the members' real spread about that fit (an empirical-Bayes
//! estimate, Efron & Morris 1975), and the lowest of those estimates, among the members
//! indistinguishable from the lowest measured, is the minimum's location. Where the spread
//! is real (members that do differ), the shrinkage vanishes and the lowest measured wins.

use crate::normal_equations::solve;

/// Fewest members for a trend: below this the lowest measured is taken.
const MIN_MEMBERS: usize = 3;
/// Members from which the trend is a parabola (the road's vertical curve) rather than a line.
const MIN_MEMBERS_QUADRATIC: usize = 5;

/// Index of the location among `members` (`(chainage, measured height)`, any order), each
/// measured with a standard error `sigma_m`: the one with the lowest shrunk estimate among
/// those within `resolution_m` of the lowest measured. `None` for no members.
pub fn located(members: &[(f64, f64)], sigma_m: f64, resolution_m: f64) -> Option<usize> {
    let lowest = members.iter().map(|m| m.1).fold(f64::INFINITY, f64::min);
    let equal: Vec<usize> = (0..members.len())
        .filter(|&i| members[i].1 <= lowest + resolution_m)
        .collect();
    let first_lowest = || {
        equal
            .iter()
            .copied()
            .min_by(|&a, &b| members[a].1.total_cmp(&members[b].1))
    };
    if equal.len() < 2 || members.len() < MIN_MEMBERS {
        return first_lowest();
    }
    let Some(shrunk) = shrunk(members, sigma_m) else {
        return first_lowest();
    };
    equal
        .into_iter()
        .min_by(|&a, &b| shrunk[a].total_cmp(&shrunk[b]))
}

/// Each member's value shrunk towards the least-squares trend through all of them by the
/// factor `τ²/(τ² + σ²)`, `τ²` the spread about the trend beyond the noise.
fn shrunk(members: &[(f64, f64)], sigma_m: f64) -> Option<Vec<f64>> {
    let n = members.len();
    let terms = if n >= MIN_MEMBERS_QUADRATIC { 3 } else { 2 };
    // Centred and scaled chainage keeps the normal equations well conditioned.
    let s0 = members.iter().map(|m| m.0).sum::<f64>() / n as f64;
    let half = members
        .iter()
        .map(|m| (m.0 - s0).abs())
        .fold(0.0_f64, f64::max);
    if half <= 0.0 {
        return None;
    }
    let x = |s: f64| (s - s0) / half;
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for &(s, h) in members {
        let r = [1.0, x(s), x(s) * x(s)];
        for i in 0..terms {
            for j in 0..terms {
                ata[i][j] += r[i] * r[j];
            }
            atb[i] += r[i] * h;
        }
    }
    let c = solve(ata, atb, terms)?;
    let trend = |s: f64| {
        let r = [1.0, x(s), x(s) * x(s)];
        (0..terms).map(|i| r[i] * c[i]).sum::<f64>()
    };
    let rss: f64 = members.iter().map(|&(s, h)| (h - trend(s)).powi(2)).sum();
    let dof = n.saturating_sub(terms).max(1) as f64;
    let spread = (rss / dof - sigma_m * sigma_m).max(0.0);
    let keep = spread / (spread + sigma_m * sigma_m);
    Some(
        members
            .iter()
            .map(|&(s, h)| trend(s) + keep * (h - trend(s)))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_on_a_grade_is_read_against_the_trend() {
        // Seven beams whose true clearance falls 3 mm per beam along the road, measured
        // with noise that makes the third look lowest: the last is the minimum.
        let noise = [2.0, -3.0, -12.5, 3.0, -2.0, 1.0, 0.0];
        let m: Vec<(f64, f64)> = (0..7)
            .map(|k| {
                let s = 1.0 + 3.0 * f64::from(k);
                (s, 4.660 - 0.003 * f64::from(k) + noise[k as usize] / 1000.0)
            })
            .collect();
        let lowest = (0..7).min_by(|&a, &b| m[a].1.total_cmp(&m[b].1)).unwrap();
        assert_eq!(lowest, 2);
        assert_eq!(located(&m, 0.005, 0.015), Some(6));
    }

    #[test]
    fn a_real_difference_is_not_shrunk_away() {
        // One beam 30 mm lower than the rest (noise-free): the lowest measured stays.
        let m: Vec<(f64, f64)> = (0..7)
            .map(|k| {
                let s = 1.0 + 3.0 * f64::from(k);
                (s, if k == 3 { 4.63 } else { 4.66 })
            })
            .collect();
        assert_eq!(located(&m, 0.005, 0.015), Some(3));
        // Two members: the lowest measured.
        assert_eq!(
            located(&[(1.0, 4.661), (4.0, 4.660)], 0.005, 0.015),
            Some(1)
        );
        assert_eq!(located(&[], 0.005, 0.015), None);
    }
}
