//! The 5-point essential matrix: every real E of rank 2 with equal singular values that five
//! calibrated correspondences admit (up to 10).
//!
//! Formulation of Stewénius, Engels & Nistér, "Recent developments on direct relative
//! orientation" (ISPRS J. 60, 2006), which solves Nistér's system ("An efficient solution to
//! the five-point relative pose problem", PAMI 26(6), 2004):
//! 1. the five epipolar constraints x2ᵀ E x1 = 0 leave a 4-dimensional null space, so
//!    E = x·X + y·Y + z·Z + W (Nistér §3.2.1, scale fixed by the coefficient of W);
//! 2. det E = 0 and the trace constraint 2 E Eᵀ E − tr(E Eᵀ) E = 0 (Nistér eq. 3–4) give ten
//!    cubic equations in the 20 monomials of x, y, z up to degree 3;
//! 3. Gauss–Jordan elimination of the ten leading cubic monomials expresses them in the
//!    remaining ten (a Gröbner basis in grevlex order, Stewénius §3), from which the 10 × 10
//!    action matrix of multiplication by x follows; its real eigenvalues are the x of the
//!    solutions, the eigenvectors hold (…, x, y, z, 1).
//!
//! Convention as [`super::fundamental`]: a correspondence `[x1, y1, x2, y2]`, here in
//! normalised image coordinates (K⁻¹ applied), and x2ᵀ E x1 = 0.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::fundamental::Correspondence;

/// Points of the minimal sample.
pub const SAMPLE: usize = 5;

/// Ratio of the fifth to the first singular value of the 5 × 9 constraint matrix below which
/// the five correspondences are taken as dependent (repeated points, points on one line in
/// both images): the null space is then more than 4-dimensional and E is not determined.
const RANK_TOLERANCE: f64 = 1e-10;

/// Smallest pivot (relative to the largest coefficient) of the elimination; below it the
/// cubic system has no Gröbner basis of the generic shape (degenerate configuration).
const PIVOT_TOLERANCE: f64 = 1e-12;

/// Largest imaginary part, relative to 1 + |real part|, of an eigenvalue still taken as a
/// real root. A double root splits into a conjugate pair ≈ √ε apart under rounding, which is
/// why this is looser than ε.
const IMAGINARY_TOLERANCE: f64 = 1e-8;

/// Monomials of degree ≤ 3 in x, y, z as exponents, in the order of the columns of the
/// elimination: the ten cubics (eliminated), then the basis of the quotient ring
/// x², xy, xz, y², yz, z², x, y, z, 1 (Stewénius et al. 2006, §3).
const MONOMIALS: [[u8; 3]; 20] = [
    [3, 0, 0],
    [2, 1, 0],
    [2, 0, 1],
    [1, 2, 0],
    [1, 1, 1],
    [1, 0, 2],
    [0, 3, 0],
    [0, 2, 1],
    [0, 1, 2],
    [0, 0, 3],
    [2, 0, 0],
    [1, 1, 0],
    [1, 0, 1],
    [0, 2, 0],
    [0, 1, 1],
    [0, 0, 2],
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [0, 0, 0],
];

/// A polynomial of degree ≤ 3 in x, y, z: coefficients by [`MONOMIALS`] index.
type Poly = [f64; 20];

fn index_of(e: [u8; 3]) -> usize {
    // Only called with products of degree ≤ 3, which are all in the table.
    MONOMIALS.iter().position(|m| *m == e).unwrap_or(19)
}

fn mul(a: &Poly, b: &Poly) -> Poly {
    let mut out = [0.0; 20];
    for (i, &ca) in a.iter().enumerate() {
        if ca == 0.0 {
            continue;
        }
        for (j, &cb) in b.iter().enumerate() {
            if cb == 0.0 {
                continue;
            }
            let (ea, eb) = (MONOMIALS[i], MONOMIALS[j]);
            let e = [ea[0] + eb[0], ea[1] + eb[1], ea[2] + eb[2]];
            if e.iter().map(|&d| u32::from(d)).sum::<u32>() <= 3 {
                out[index_of(e)] += ca * cb;
            }
        }
    }
    out
}

fn add(a: &Poly, b: &Poly) -> Poly {
    std::array::from_fn(|k| a[k] + b[k])
}

fn scale(a: &Poly, s: f64) -> Poly {
    a.map(|c| c * s)
}

/// The 3 × 3 matrix of polynomials E(x, y, z) = x X + y Y + z Z + W.
type PolyMatrix = [[Poly; 3]; 3];

fn poly_matrix_mul(a: &PolyMatrix, b: &PolyMatrix) -> PolyMatrix {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            (0..3).fold([0.0; 20], |acc, k| add(&acc, &mul(&a[r][k], &b[k][c])))
        })
    })
}

fn transpose(a: &PolyMatrix) -> PolyMatrix {
    std::array::from_fn(|r| std::array::from_fn(|c| a[c][r]))
}

/// The ten cubic constraints (Nistér eq. 3 and 4) on E(x, y, z), one a row.
fn constraints(basis: &[Matrix3<f64>; 4]) -> [Poly; 10] {
    let e: PolyMatrix = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let mut p = [0.0; 20];
            p[16] = basis[0][(r, c)];
            p[17] = basis[1][(r, c)];
            p[18] = basis[2][(r, c)];
            p[19] = basis[3][(r, c)];
            p
        })
    });
    // det E by the first row's cofactors.
    let minor = |r1: usize, r2: usize, c1: usize, c2: usize| {
        add(
            &mul(&e[r1][c1], &e[r2][c2]),
            &scale(&mul(&e[r1][c2], &e[r2][c1]), -1.0),
        )
    };
    let det = add(
        &add(
            &mul(&e[0][0], &minor(1, 2, 1, 2)),
            &scale(&mul(&e[0][1], &minor(1, 2, 0, 2)), -1.0),
        ),
        &mul(&e[0][2], &minor(1, 2, 0, 1)),
    );
    let eet = poly_matrix_mul(&e, &transpose(&e));
    let trace = add(&add(&eet[0][0], &eet[1][1]), &eet[2][2]);
    let eete = poly_matrix_mul(&eet, &e);
    let mut rows = [[0.0; 20]; 10];
    rows[0] = det;
    for r in 0..3 {
        for c in 0..3 {
            rows[1 + 3 * r + c] = add(
                &scale(&eete[r][c], 2.0),
                &scale(&mul(&trace, &e[r][c]), -1.0),
            );
        }
    }
    rows
}

/// The four null vectors of the 5 × 9 epipolar constraint matrix as 3 × 3 matrices, or `None`
/// when the correspondences do not determine a 4-dimensional space.
fn null_basis(pts: &[Correspondence; SAMPLE]) -> Option<[Matrix3<f64>; 4]> {
    // Padded to 9 × 9 with zero rows so the SVD returns all nine right singular vectors.
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    for (r, p) in pts.iter().enumerate() {
        let (x1, y1, x2, y2) = (p[0], p[1], p[2], p[3]);
        let row = [x2 * x1, x2 * y1, x2, y2 * x1, y2 * y1, y2, x1, y1, 1.0];
        for (c, v) in row.into_iter().enumerate() {
            a[(r, c)] = v;
        }
    }
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = a.try_svd(false, true, 1e-15, 200)?;
    let v_t = svd.v_t?;
    let s = svd.singular_values;
    let mut order: Vec<usize> = (0..9).collect();
    order.sort_by(|&i, &j| s[j].total_cmp(&s[i]));
    if s[order[0]] <= 0.0 || s[order[4]] < RANK_TOLERANCE * s[order[0]] {
        return None;
    }
    let m = |k: usize| {
        let v = v_t.row(order[5 + k]);
        Matrix3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
    };
    Some([m(0), m(1), m(2), m(3)])
}

/// Gauss–Jordan elimination with partial pivoting of the first ten columns of `m`; `None` if a
/// pivot vanishes.
fn eliminate(m: &mut SMatrix<f64, 10, 20>) -> Option<()> {
    let largest = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(largest > 0.0 && largest.is_finite()) {
        return None;
    }
    for col in 0..10 {
        let (pivot_row, pivot) = (col..10)
            .map(|r| (r, m[(r, col)].abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        if pivot < PIVOT_TOLERANCE * largest {
            return None;
        }
        m.swap_rows(col, pivot_row);
        let p = m[(col, col)];
        for c in 0..20 {
            m[(col, c)] /= p;
        }
        for r in 0..10 {
            if r != col {
                let f = m[(r, col)];
                if f != 0.0 {
                    for c in 0..20 {
                        m[(r, c)] -= f * m[(col, c)];
                    }
                }
            }
        }
    }
    Some(())
}

/// Every real essential matrix of the five correspondences `pts` (normalised coordinates),
/// unit Frobenius norm, sign arbitrary; empty for a degenerate sample. Never panics.
#[must_use]
pub fn five_point(pts: &[Correspondence; SAMPLE]) -> Vec<Matrix3<f64>> {
    let Some(basis) = null_basis(pts) else {
        return Vec::new();
    };
    let rows = constraints(&basis);
    let mut m = SMatrix::<f64, 10, 20>::from_fn(|r, c| rows[r][c]);
    if eliminate(&mut m).is_none() {
        return Vec::new();
    }
    // Row i now reads: monomial_i + Σ_j m[i, 10 + j] · b_j = 0, b the quotient basis
    // (x², xy, xz, y², yz, z², x, y, z, 1). Multiplication by x maps b to A b:
    // x·(x², xy, xz, y², yz, z²) are the eliminated x³, x²y, x²z, xy², xyz, xz² (rows 0–5),
    // x·(x, y, z, 1) = (x², xy, xz, x) are basis monomials.
    let mut action = SMatrix::<f64, 10, 10>::zeros();
    for k in 0..6 {
        for j in 0..10 {
            action[(k, j)] = -m[(k, 10 + j)];
        }
    }
    action[(6, 0)] = 1.0;
    action[(7, 1)] = 1.0;
    action[(8, 2)] = 1.0;
    action[(9, 6)] = 1.0;
    if !action.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let Some(schur) = action.try_schur(1e-14, 1000) else {
        return Vec::new();
    };
    let mut out: Vec<Matrix3<f64>> = Vec::new();
    for lambda in schur.complex_eigenvalues().iter() {
        if lambda.im.abs() > IMAGINARY_TOLERANCE * (1.0 + lambda.re.abs()) {
            continue;
        }
        let Some(b) = null_vector(&action, lambda.re) else {
            continue;
        };
        if b[9].abs() < 1e-300 {
            continue;
        }
        let (x, y, z) = (b[6] / b[9], b[7] / b[9], b[8] / b[9]);
        let e = basis[0] * x + basis[1] * y + basis[2] * z + basis[3];
        let n = e.norm();
        if !(n.is_finite() && n > 0.0) {
            continue;
        }
        let e = e / n;
        // A double real root appears twice: keep one.
        if out
            .iter()
            .any(|o| (o - e).norm() < 1e-9 || (o + e).norm() < 1e-9)
        {
            continue;
        }
        out.push(e);
    }
    out
}

/// The unit vector spanning the null space of A − λI (the eigenvector of λ), by SVD.
fn null_vector(a: &SMatrix<f64, 10, 10>, lambda: f64) -> Option<SVector<f64, 10>> {
    let shifted = a - SMatrix::<f64, 10, 10>::identity() * lambda;
    let svd = shifted.try_svd(false, true, 1e-15, 500)?;
    let v_t = svd.v_t?;
    let k = svd.singular_values.imin();
    Some(v_t.row(k).transpose())
}

/// The residuals of the two essential-matrix constraints, for checks: |det E| and the
/// Frobenius norm of 2 E Eᵀ E − tr(E Eᵀ) E, both for E scaled to unit norm.
#[must_use]
pub fn constraint_residuals(e: &Matrix3<f64>) -> (f64, f64) {
    let n = e.norm();
    if n == 0.0 {
        return (0.0, 0.0);
    }
    let e = e / n;
    let eet = e * e.transpose();
    (
        e.determinant().abs(),
        (2.0 * eet * e - eet.trace() * e).norm(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn skew(t: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::new(0.0, -t.z, t.y, t.z, 0.0, -t.x, -t.y, t.x, 0.0)
    }

    /// Five points in front of both cameras of X₂ = R X₁ + t, and the true E = [t]× R.
    fn scene(
        r: &Matrix3<f64>,
        t: &Vector3<f64>,
        points: &[Vector3<f64>],
    ) -> ([Correspondence; SAMPLE], Matrix3<f64>) {
        let pts = std::array::from_fn(|i| {
            let x1 = points[i];
            let x2 = r * x1 + t;
            [x1.x / x1.z, x1.y / x1.z, x2.x / x2.z, x2.y / x2.z]
        });
        let e = skew(t) * r;
        (pts, e / e.norm())
    }

    fn closest(solutions: &[Matrix3<f64>], truth: &Matrix3<f64>) -> f64 {
        solutions
            .iter()
            .map(|e| (e - truth).norm().min((e + truth).norm()))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn recovers_a_known_pose() {
        let r = *Rotation3::from_euler_angles(0.05, -0.1, 0.2).matrix();
        let t = Vector3::new(0.3, -0.1, 1.0);
        let points = [
            Vector3::new(-1.0, 0.5, 5.0),
            Vector3::new(1.2, -0.4, 6.0),
            Vector3::new(0.3, 1.1, 4.0),
            Vector3::new(-0.7, -0.9, 7.5),
            Vector3::new(0.9, 0.8, 5.5),
        ];
        let (pts, truth) = scene(&r, &t, &points);
        let sols = five_point(&pts);
        assert!(!sols.is_empty() && sols.len() <= 10, "{}", sols.len());
        assert!(closest(&sols, &truth) < 1e-6, "{}", closest(&sols, &truth));
        for e in &sols {
            let (d, tr) = constraint_residuals(e);
            assert!(d < 1e-8 && tr < 1e-8, "det {d}, trace {tr}");
            for p in &pts {
                let r = Vector3::new(p[2], p[3], 1.0).dot(&(e * Vector3::new(p[0], p[1], 1.0)));
                assert!(r.abs() < 1e-9, "{r}");
            }
        }
    }

    #[test]
    fn repeated_and_collinear_points_give_nothing() {
        let p = [0.1, 0.2, 0.15, 0.18];
        assert!(five_point(&[p; SAMPLE]).is_empty());
        // Points on one line in both images (a 3D line through neither centre).
        let line: [Correspondence; SAMPLE] = std::array::from_fn(|i| {
            let s = i as f64 * 0.1;
            [s, 0.5 * s + 0.1, 0.9 * s + 0.02, -0.3 * s + 0.2]
        });
        assert!(five_point(&line).is_empty());
        assert!(five_point(&[[f64::NAN; 4]; SAMPLE]).is_empty());
        assert!(five_point(&[[0.0; 4]; SAMPLE]).is_empty());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
        /// Random rotations up to 30°, translation directions and points 2–20 m ahead of both
        /// cameras: one solution is the true E.
        #[test]
        fn random_poses(
            w in proptest::array::uniform3(-0.3f64..0.3),
            t in proptest::array::uniform3(-1.0f64..1.0),
            xy in proptest::array::uniform10(-1.0f64..1.0),
            z in proptest::array::uniform5(2.0f64..20.0),
        ) {
            let t = Vector3::from(t);
            proptest::prop_assume!(t.norm() > 0.1);
            let r = *Rotation3::new(Vector3::from(w)).matrix();
            let points: Vec<Vector3<f64>> =
                (0..SAMPLE).map(|i| Vector3::new(xy[2 * i] * z[i], xy[2 * i + 1] * z[i], z[i])).collect();
            proptest::prop_assume!(points.iter().all(|p| (r * p + t).z > 0.5));
            let (pts, truth) = scene(&r, &t, &points);
            let sols = five_point(&pts);
            proptest::prop_assert!(sols.len() <= 10);
            let err = closest(&sols, &truth);
            proptest::prop_assert!(err < 1e-6, "{} solutions, closest {err}", sols.len());
            for e in &sols {
                let (d, tr) = constraint_residuals(e);
                proptest::prop_assert!(d < 1e-6 && tr < 1e-6, "det {d}, trace {tr}");
            }
        }
    }
}
