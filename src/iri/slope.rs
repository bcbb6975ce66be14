//! Slope input of the quarter car: the 250 mm moving average of the profile written as a slope.
//!
//! ASTM E1926 §8.2 / Sayers (1995) GETPI: the tyre envelopment is modelled by a moving average
//! over a base length of 250 mm. Averaging heights over `k` samples and differencing gives the
//! same sequence as the slope `(Y[i+k] − Y[i]) / (k·dx)`, so `N = n − k` slopes come out of `n`
//! heights, each computed from a running difference with no temporary buffer.

/// Moving-average base length, m (ASTM E1926 §8.2.1: 250 mm for unfiltered profiles).
pub const MOVING_AVERAGE_BASE_M: f64 = 0.25;

/// Tolerance on 0.25/dx before rounding: 0.25/0.1 evaluates to 2.4999999999999996 in IEEE
/// double, and the EN 13036-5 true values need it to round to 3 (Fortran NINT) — see
/// shared/data/iri/README.md, convention 1.
const ROUNDING_SLACK: f64 = 1e-9;

/// Number of samples `k` in the slope base: `max(1, round-half-up(base/dx))`, or 1 for a
/// profile the device has already smoothed (ASTM E1926 §8.2.2: base 0).
#[must_use]
pub fn base_samples(dx_m: f64, pre_smoothed: bool) -> usize {
    if pre_smoothed || dx_m.is_nan() || dx_m <= 0.0 {
        return 1;
    }
    let k = (MOVING_AVERAGE_BASE_M / dx_m + 0.5 + ROUNDING_SLACK).floor();
    if k.is_finite() && k >= 1.0 {
        k as usize
    } else {
        1
    }
}

/// Iterator over the slopes `(Y[i+k] − Y[i]) / (k·dx)` of a height profile, in the profile's
/// height unit per metre (mm/m = m/km for heights in mm).
pub fn slopes(heights: &[f64], k: usize, dx_m: f64) -> impl Iterator<Item = f64> + '_ {
    let k = k.max(1);
    let scale = 1.0 / (k as f64 * dx_m);
    let n = heights.len().saturating_sub(k);
    heights[..n]
        .iter()
        .zip(&heights[k.min(heights.len())..])
        .map(move |(a, b)| (b - a) * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_rounds_half_up_including_the_point_one_trap() {
        assert_eq!(base_samples(0.025, false), 10);
        assert_eq!(base_samples(0.05, false), 5);
        assert_eq!(
            base_samples(0.1, false),
            3,
            "0.25/0.1 = 2.4999999999999996 must give 3"
        );
        assert_eq!(base_samples(0.125, false), 2);
        assert_eq!(base_samples(0.25, false), 1);
        assert_eq!(base_samples(0.3048, false), 1);
        assert_eq!(base_samples(0.05, true), 1);
        assert_eq!(base_samples(0.0, false), 1);
    }

    #[test]
    fn slopes_are_differences_over_the_base() {
        let y = [0.0, 1.0, 4.0, 9.0, 16.0];
        let s: Vec<f64> = slopes(&y, 2, 0.5).collect();
        assert_eq!(s, vec![4.0, 8.0, 12.0]);
        assert_eq!(slopes(&y, 5, 0.5).count(), 0);
        assert_eq!(slopes(&y, 9, 0.5).count(), 0);
    }
}
