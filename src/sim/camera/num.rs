//! `floor` and `round` for the per-pixel arithmetic. On x86-64 without SSE4.1 (the Rust
//! target's baseline) `f64::floor` and `f64::round` are calls into libm, a tenth of a
//! frame's time; truncation is one instruction, and `x − trunc(x)` is exact (Sterbenz), so
//! these give what `floor` and `round` give (a zero's sign aside).

/// Below this magnitude every f64 truncates into an i64 exactly; at and beyond 2⁵² every
/// f64 is an integer already.
const EXACT: f64 = 4.5e15;

/// `x.floor()`.
#[inline]
pub fn floor(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= EXACT {
        return x.floor();
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `x.round()` (half away from zero).
#[inline]
pub fn round(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= EXACT {
        return x.round();
    }
    let t = x as i64 as f64;
    let f = x - t;
    if f >= 0.5 {
        t + 1.0
    } else if f <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_round_are_the_standard_ones() {
        let mut x = -1e6_f64;
        let mut cases = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            -4503599627370495.5,
            1e300,
            -1e300,
            f64::INFINITY,
        ];
        while x < 1e6 {
            cases.push(x);
            x += 0.123_456_789_012_345 * (1.0 + x.abs()).sqrt();
        }
        for x in cases {
            assert_eq!(floor(x), x.floor(), "floor {x}");
            assert_eq!(round(x), x.round(), "round {x}");
        }
        assert!(floor(f64::NAN).is_nan() && round(f64::NAN).is_nan());
    }
}
