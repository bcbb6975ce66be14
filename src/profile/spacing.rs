//! Sampling-interval checks: profiles must be uniformly spaced for the quarter-car recursion;
//! irregular ones (laser scanning at varying speed) are detected and can be resampled.

/// Allowed deviation of one step from the mean interval, as a share of the interval. Distances
/// printed with a few decimals are exact at the usual intervals (0.025, 0.05, 0.1, 0.125, 0.25 m);
/// anything looser is an irregular profile, not rounding.
pub const STEP_TOLERANCE: f64 = 1e-3;

/// Why a distance column is not a uniform grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpacingIssue {
    /// Distance at `index` is not above the one before.
    NotIncreasing {
        /// 0-based sample index.
        index: usize,
        /// Previous distance, m.
        previous_m: f64,
        /// This distance, m.
        got_m: f64,
    },
    /// The step ending at `index` differs from the mean interval.
    NonUniform {
        /// 0-based sample index.
        index: usize,
        /// Mean interval, m.
        expected_m: f64,
        /// This step, m.
        got_m: f64,
    },
}

/// The mean interval `(x_last − x_0)/(n − 1)` if every step is within [`STEP_TOLERANCE`] of it.
pub fn uniform_interval(x_m: &[f64]) -> Result<f64, SpacingIssue> {
    check_increasing(x_m)?;
    let (Some(first), Some(last)) = (x_m.first(), x_m.last()) else {
        return Ok(f64::NAN);
    };
    if x_m.len() < 2 {
        return Ok(f64::NAN);
    }
    let dx = (last - first) / (x_m.len() - 1) as f64;
    for (i, w) in x_m.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - dx).abs() > STEP_TOLERANCE * dx {
            return Err(SpacingIssue::NonUniform {
                index: i + 1,
                expected_m: dx,
                got_m: step,
            });
        }
    }
    Ok(dx)
}

/// Mean interval of a strictly increasing distance column, uniform or not.
pub fn mean_interval(x_m: &[f64]) -> Result<f64, SpacingIssue> {
    check_increasing(x_m)?;
    match (x_m.first(), x_m.last()) {
        (Some(a), Some(b)) if x_m.len() > 1 => Ok((b - a) / (x_m.len() - 1) as f64),
        _ => Ok(f64::NAN),
    }
}

fn check_increasing(x_m: &[f64]) -> Result<(), SpacingIssue> {
    for (i, w) in x_m.windows(2).enumerate() {
        if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
            return Err(SpacingIssue::NotIncreasing {
                index: i + 1,
                previous_m: w[0],
                got_m: w[1],
            });
        }
    }
    Ok(())
}

/// Linear interpolation of `y` (at strictly increasing `x_m`) onto `x_0 + i·dx_m`, up to the last
/// distance. Linear resampling smooths short waves (Šroubek et al. 2021: −6.5 % IRI on their
/// irregular profile), so results from resampled profiles are flagged.
#[must_use]
pub fn resample_linear(x_m: &[f64], y: &[f64], dx_m: f64) -> Vec<f64> {
    let (Some(&x0), Some(&xn)) = (x_m.first(), x_m.last()) else {
        return Vec::new();
    };
    if dx_m.is_nan() || dx_m <= 0.0 || x_m.len() != y.len() {
        return Vec::new();
    }
    let count = ((xn - x0) / dx_m + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(count);
    let mut j = 0usize;
    for i in 0..count {
        let t = x0 + i as f64 * dx_m;
        while j + 2 < x_m.len() && x_m[j + 1] < t {
            j += 1;
        }
        let (xa, xb) = (x_m[j], x_m[(j + 1).min(x_m.len() - 1)]);
        let (ya, yb) = (y[j], y[(j + 1).min(y.len() - 1)]);
        let f = if xb > xa { (t - xa) / (xb - xa) } else { 0.0 };
        out.push(ya + f * (yb - ya));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_grid_is_accepted_and_gaps_are_named() {
        let x: Vec<f64> = (1..=20000).map(|i| f64::from(i) * 0.05).collect();
        assert!((uniform_interval(&x).unwrap() - 0.05).abs() < 1e-12);
        let mut y = x.clone();
        y.remove(100);
        match uniform_interval(&y) {
            Err(SpacingIssue::NonUniform {
                index: 100, got_m, ..
            }) => {
                assert!((got_m - 0.1).abs() < 1e-9)
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            uniform_interval(&[0.0, 0.1, 0.1, 0.2]),
            Err(SpacingIssue::NotIncreasing { index: 2, .. })
        ));
    }

    #[test]
    fn resampling_a_line_is_exact() {
        let x = [0.0, 0.3, 0.35, 1.0, 2.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        let r = resample_linear(&x, &y, 0.25);
        assert_eq!(r.len(), 9);
        for (i, v) in r.iter().enumerate() {
            assert!((v - (2.0 * 0.25 * i as f64 + 1.0)).abs() < 1e-12);
        }
    }
}
