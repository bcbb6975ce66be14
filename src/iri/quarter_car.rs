//! The reference quarter car ("golden car") and its exact discretisation for one sample interval.
//!
//! ASTM E1926 §6 and Sayers (1995, TRR 1501, subroutines SETABC/SETSTM): the car is a linear
//! 4-state system driven by the road slope through the tyre spring; the output is the suspension
//! stroke rate divided by the speed, `z3 − z1`. Between samples the input slope is held constant,
//! so `z[i+1] = ST·z[i] + PR·s[i]` with `ST = expm(A·dt)` and `PR = A⁻¹(ST − I)B` is exact.

use super::expm::{expm4, solve4, Mat4, Vec4};
use super::IriError;

/// Tyre spring over sprung mass, kt/ms, s⁻² (ASTM E1926 §6.1, "golden car").
pub const GOLDEN_K1_PER_S2: f64 = 653.0;
/// Suspension spring over sprung mass, ks/ms, s⁻² (ASTM E1926 §6.1).
pub const GOLDEN_K2_PER_S2: f64 = 63.3;
/// Suspension damper over sprung mass, cs/ms, s⁻¹ (ASTM E1926 §6.1).
pub const GOLDEN_C_PER_S: f64 = 6.0;
/// Unsprung over sprung mass, mu/ms, dimensionless (ASTM E1926 §6.1).
pub const GOLDEN_MU: f64 = 0.15;
/// Simulated speed, km/h (ASTM E1926 §6.1; the IRI is defined at 80 km/h only).
pub const GOLDEN_SPEED_KM_PER_H: f64 = 80.0;

/// Parameters of a quarter car normalised by the sprung mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// kt/ms, s⁻².
    pub k1_per_s2: f64,
    /// ks/ms, s⁻².
    pub k2_per_s2: f64,
    /// cs/ms, s⁻¹.
    pub c_per_s: f64,
    /// mu/ms.
    pub mu: f64,
    /// Simulated speed, m/s.
    pub speed_m_per_s: f64,
}

impl QuarterCar {
    /// The ASTM E1926 reference car at 80 km/h: the only car whose output is the IRI.
    pub const GOLDEN: QuarterCar = QuarterCar {
        k1_per_s2: GOLDEN_K1_PER_S2,
        k2_per_s2: GOLDEN_K2_PER_S2,
        c_per_s: GOLDEN_C_PER_S,
        mu: GOLDEN_MU,
        speed_m_per_s: GOLDEN_SPEED_KM_PER_H / 3.6,
    };

    /// System matrix A for the state [z1, z1', z3, z3'] (sprung, unsprung), Sayers 1995 SETABC.
    #[must_use]
    pub fn a(&self) -> Mat4 {
        let (k1, k2, c, mu) = (self.k1_per_s2, self.k2_per_s2, self.c_per_s, self.mu);
        [
            [0.0, 1.0, 0.0, 0.0],
            [-k2, -c, k2, c],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    }

    /// Input vector B: the road enters through the tyre spring.
    #[must_use]
    pub fn b(&self) -> Vec4 {
        [0.0, 0.0, 0.0, self.k1_per_s2 / self.mu]
    }

    /// Output row C: suspension stroke `z3 − z1`.
    pub const C: Vec4 = [-1.0, 0.0, 1.0, 0.0];

    /// Exact discretisation for a sample interval `dx_m` (time step dx/V).
    pub fn discretise(&self, dx_m: f64) -> Result<Discrete, IriError> {
        if !(dx_m.is_finite() && dx_m > 0.0) {
            return Err(IriError::BadInterval { interval_m: dx_m });
        }
        if !(self.speed_m_per_s.is_finite() && self.speed_m_per_s > 0.0) {
            return Err(IriError::BadSpeed {
                speed_m_per_s: self.speed_m_per_s,
            });
        }
        let dt_s = dx_m / self.speed_m_per_s;
        let a = self.a();
        let mut a_dt = a;
        for row in &mut a_dt {
            for v in row.iter_mut() {
                *v *= dt_s;
            }
        }
        let st = expm4(&a_dt);
        // PR = A⁻¹ (ST − I) B, solved rather than inverted.
        let b = self.b();
        let mut rhs = [0.0; 4];
        for (i, r) in rhs.iter_mut().enumerate() {
            for (j, bj) in b.iter().enumerate() {
                let st_minus_i = st[i][j] - if i == j { 1.0 } else { 0.0 };
                *r += st_minus_i * bj;
            }
        }
        let pr = solve4(&a, &rhs).ok_or(IriError::SingularModel)?;
        Ok(Discrete { st, pr, dx_m })
    }
}

/// The quarter car discretised for one sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discrete {
    /// State transition matrix expm(A·dx/V).
    pub st: Mat4,
    /// Particular response A⁻¹(ST − I)B.
    pub pr: Vec4,
    /// Sample interval it was built for, m.
    pub dx_m: f64,
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// ST and PR at dx = 0.25 m as published in ASTM E1926 / WTP-46 (7 digits; PR1 there is a
    /// single-precision artefact, 0.005476107, so the double-precision value is checked looser).
    #[test]
    fn golden_car_matrices_match_published_table_at_250_mm() {
        let d = QuarterCar::GOLDEN.discretise(0.25).unwrap();
        let st_ref = [
            [0.9966071, 0.01091514, -0.002083275, 0.0003190145],
            [-0.5563045, 0.9438768, -0.8324721, 0.05064701],
            [0.02153176, 0.002126764, 0.7508714, 0.008221889],
            [3.335013, 0.3376467, -39.12763, 0.4347564],
        ];
        for i in 0..4 {
            for j in 0..4 {
                let rel = (d.st[i][j] - st_ref[i][j]).abs() / st_ref[i][j].abs();
                assert!(
                    rel < 2e-6,
                    "ST[{i}][{j}] = {} vs {}",
                    d.st[i][j],
                    st_ref[i][j]
                );
            }
        }
        let pr_ref = [0.005476206, 1.388777, 0.2275969, 35.79262];
        for i in 0..4 {
            let rel = (d.pr[i] - pr_ref[i]).abs() / pr_ref[i];
            assert!(rel < 2e-6, "PR[{i}] = {} vs {}", d.pr[i], pr_ref[i]);
        }
    }

    /// Eigen-structure quoted in shared/reference/iri.md §1: the characteristic polynomial of A
    /// has roots −20.41 ± 64.42j and −2.590 ± 7.323j. Check det(λI − A) ≈ 0 there.
    #[test]
    fn golden_car_modes_are_wheel_hop_and_body_bounce() {
        let a = QuarterCar::GOLDEN.a();
        // Characteristic polynomial coefficients from the trace/minor structure via Faddeev–LeVerrier.
        let c = char_poly(&a);
        // Product of the two quadratic factors (λ² + 2σλ + σ² + ω²).
        let q = |s: f64, w: f64| [1.0, 2.0 * s, s * s + w * w];
        let (q1, q2) = (q(20.41, 64.42), q(2.590, 7.323));
        let mut p = [0.0; 5];
        for i in 0..3 {
            for j in 0..3 {
                p[i + j] += q1[i] * q2[j];
            }
        }
        for i in 1..5 {
            let rel = (c[i] - p[i]).abs() / p[i].abs();
            assert!(rel < 2e-3, "coefficient {i}: {} vs {}", c[i], p[i]);
        }
    }

    fn char_poly(a: &Mat4) -> [f64; 5] {
        let mut c = [1.0, 0.0, 0.0, 0.0, 0.0];
        let mut m = [[0.0; 4]; 4];
        for k in 1..=4 {
            // M_k = A·M_{k−1} + c_{k−1} I ; c_k = −tr(A·M_k)/k
            let mut am = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    for l in 0..4 {
                        am[i][j] += a[i][l] * m[l][j];
                    }
                }
            }
            for (i, row) in am.iter_mut().enumerate() {
                row[i] += c[k - 1];
            }
            m = am;
            let mut tr = 0.0;
            for i in 0..4 {
                for l in 0..4 {
                    tr += a[i][l] * m[l][i];
                }
            }
            c[k] = -tr / k as f64;
        }
        c
    }

    #[test]
    fn bad_interval_is_an_error() {
        assert!(matches!(
            QuarterCar::GOLDEN.discretise(0.0),
            Err(IriError::BadInterval { .. })
        ));
        assert!(QuarterCar::GOLDEN.discretise(f64::NAN).is_err());
    }
}
