//! Matrix exponential and linear solve for the 4×4 quarter-car system, in plain f64 arrays.
//!
//! `expm4` is scaling and squaring with a diagonal (6, 6) Padé approximant (Moler & Van Loan,
//! "Nineteen dubious ways…", SIAM Review 45 (2003), method 3): the matrix is scaled by 2⁻ˢ until
//! its 1-norm is ≤ 0.5, where the (6, 6) approximant's relative error bound is below 1e-16, and
//! the result is squared s times. Written out for 4×4 so that no allocation or dependency is needed.

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

/// A 4×4 matrix, row-major.
pub type Mat4 = [[f64; 4]; 4];
/// A 4-vector.
pub type Vec4 = [f64; 4];

/// 1-norm bound on the scaled matrix (Moler & Van Loan 2003, Table 1: q = 6 is accurate to
/// double precision for ‖A‖ ≤ 1/2).
const SCALED_NORM_MAX: f64 = 0.5;

/// Coefficients c_k = (2q−k)! q! / ((2q)! k! (q−k)!) of the (6, 6) Padé approximant of eˣ.
const PADE6: [f64; 7] = [
    1.0,
    1.0 / 2.0,
    5.0 / 44.0,
    1.0 / 66.0,
    1.0 / 792.0,
    1.0 / 15_840.0,
    1.0 / 665_280.0,
];

const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// Matrix product a·b.
#[must_use]
pub fn mul4(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut out = [[0.0; 4]; 4];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

fn norm1(a: &Mat4) -> f64 {
    (0..4)
        .map(|j| (0..4).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// e^A for a 4×4 matrix. Non-finite input gives non-finite output (callers check their input).
#[must_use]
pub fn expm4(a: &Mat4) -> Mat4 {
    let norm = norm1(a);
    let squarings = if norm > SCALED_NORM_MAX && norm.is_finite() {
        // Smallest s with ‖A‖/2ˢ ≤ 0.5.
        (norm / SCALED_NORM_MAX).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scale = 0.5_f64.powi(squarings);
    let mut x = *a;
    for row in &mut x {
        for v in row.iter_mut() {
            *v *= scale;
        }
    }
    // N = Σ c_k Xᵏ, D = Σ (−1)ᵏ c_k Xᵏ.
    let mut n = IDENTITY;
    let mut d = IDENTITY;
    let mut power = IDENTITY;
    for (k, c) in PADE6.iter().enumerate().skip(1) {
        power = mul4(&power, &x);
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        for i in 0..4 {
            for j in 0..4 {
                n[i][j] += c * power[i][j];
                d[i][j] += sign * c * power[i][j];
            }
        }
    }
    let mut e = solve4_matrix(&d, &n).unwrap_or([[f64::NAN; 4]; 4]);
    for _ in 0..squarings {
        e = mul4(&e, &e);
    }
    e
}

/// Solves a·x = b for x (Gaussian elimination with partial pivoting); `None` if a is singular.
#[must_use]
pub fn solve4(a: &Mat4, b: &Vec4) -> Option<Vec4> {
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        m[i] = [b[i], 0.0, 0.0, 0.0];
    }
    let x = solve4_matrix(a, &m)?;
    Some([x[0][0], x[1][0], x[2][0], x[3][0]])
}

/// Solves a·X = b for the 4×4 matrix X; `None` if a is singular.
fn solve4_matrix(a: &Mat4, b: &Mat4) -> Option<Mat4> {
    let mut a = *a;
    let mut b = *b;
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    for col in 0..4 {
        let pivot = (col..4).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        let pivot_abs = a[pivot][col].abs();
        if pivot_abs.is_nan() || pivot_abs <= scale * 1e-14 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..4 {
            let f = a[row][col] / a[col][col];
            for k in col..4 {
                a[row][k] -= f * a[col][k];
            }
            for k in 0..4 {
                b[row][k] -= f * b[col][k];
            }
        }
    }
    let mut x = [[0.0; 4]; 4];
    for k in 0..4 {
        for row in (0..4).rev() {
            let mut s = b[row][k];
            for j in row + 1..4 {
                s -= a[row][j] * x[j][k];
            }
            x[row][k] = s / a[row][row];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    /// Analytic case: a block of two harmonic oscillators with damping,
    /// exp([[σ, ω], [−ω, σ]]·t) = e^{σt}[[cos ωt, sin ωt], [−sin ωt, cos ωt]].
    #[test]
    fn damped_rotation_blocks_are_exact() {
        let (s1, w1, s2, w2) = (-2.0, 30.0, -0.3, 3.0);
        let a = [
            [s1, w1, 0.0, 0.0],
            [-w1, s1, 0.0, 0.0],
            [0.0, 0.0, s2, w2],
            [0.0, 0.0, -w2, s2],
        ];
        let e = expm4(&a);
        let blk = |s: f64, w: f64| {
            let g = s.exp();
            [[g * w.cos(), g * w.sin()], [-g * w.sin(), g * w.cos()]]
        };
        let (b1, b2) = (blk(s1, w1), blk(s2, w2));
        for i in 0..2 {
            for j in 0..2 {
                assert!(close(e[i][j], b1[i][j], 1e-12), "{:?}", e);
                assert!(close(e[i + 2][j + 2], b2[i][j], 1e-13), "{:?}", e);
                assert!(e[i][j + 2].abs() < 1e-15 && e[i + 2][j].abs() < 1e-15);
            }
        }
    }

    /// A nilpotent Jordan block: exp(N) = I + N + N²/2 + N³/6 exactly.
    #[test]
    fn nilpotent_block_is_exact() {
        let a = [
            [0.0, 2.0, 0.0, 0.0],
            [0.0, 0.0, 2.0, 0.0],
            [0.0, 0.0, 0.0, 2.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let e = expm4(&a);
        let expect = [
            [1.0, 2.0, 2.0, 8.0 / 6.0],
            [0.0, 1.0, 2.0, 2.0],
            [0.0, 0.0, 1.0, 2.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for i in 0..4 {
            for j in 0..4 {
                assert!(close(e[i][j], expect[i][j], 1e-14), "{e:?}");
            }
        }
    }

    /// Cross-check against nalgebra's own Padé `exp` on a dense, non-normal matrix.
    #[test]
    fn agrees_with_nalgebra_exp() {
        let a = [
            [0.1, 1.3, -0.4, 2.0],
            [-3.0, -0.5, 0.7, 0.2],
            [0.0, 1.1, -2.0, 1.0],
            [4.0, 0.3, -6.0, -1.0],
        ];
        let e = expm4(&a);
        let m = nalgebra::Matrix4::from_fn(|i, j| a[i][j]);
        let n = m.exp();
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    close(e[i][j], n[(i, j)], 1e-12),
                    "{i},{j}: {} vs {}",
                    e[i][j],
                    n[(i, j)]
                );
            }
        }
    }

    #[test]
    fn solve_recovers_known_solution_and_rejects_singular() {
        let a = [
            [0.0, 1.0, 0.0, 0.0],
            [2.0, 0.0, 1.0, 0.0],
            [0.0, 3.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 4.0],
        ];
        let x = [1.0, -2.0, 0.5, 3.0];
        let b: Vec4 = std::array::from_fn(|i| (0..4).map(|j| a[i][j] * x[j]).sum());
        let got = solve4(&a, &b).unwrap();
        for i in 0..4 {
            assert!(close(got[i], x[i], 1e-14));
        }
        let singular = [
            [1.0, 2.0, 0.0, 0.0],
            [2.0, 4.0, 0.0, 0.0],
            [0.0; 4],
            [0.0; 4],
        ];
        assert!(solve4(&singular, &b).is_none());
    }
}
