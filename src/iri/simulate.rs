//! One continuous quarter-car run over a whole profile, giving the rectified slope series RS.
//!
//! Sayers (1995) GETPI/STFILT and ASTM E1926 §8: start from the 11 m lead-in slope, step
//! `z ← ST·z + PR·s_i` over every slope, and keep `RS_i = |z3 − z1|`. The IRI of any stretch is
//! the mean of RS over it; segments never restart the car (shared/data/iri/README.md, conv. 3).

use super::quarter_car::Discrete;
use super::slope::base_samples;
use super::{IriConfig, IriError, LeadIn};

/// Length of road whose mean slope sets the initial state, m (ASTM E1926 §8.3.1; Sayers 1995).
pub const LEAD_IN_M: f64 = 11.0;

/// The rectified slope series of one profile: `rs_m_per_km[i]` belongs to the trailing sample
/// `i` of its slope base (shared/data/iri/README.md, convention 3).
#[derive(Debug, Clone, PartialEq)]
pub struct IriRun {
    /// |z3 − z1| after each step, m/km (heights in mm over distances in m).
    pub rs_m_per_km: Vec<f64>,
    /// Slope base in samples (k).
    pub base_samples: usize,
    /// Sample interval, m.
    pub interval_m: f64,
}

impl IriRun {
    /// IRI of the whole profile: the mean of every RS value.
    #[must_use]
    pub fn iri_m_per_km(&self) -> f64 {
        mean(&self.rs_m_per_km)
    }
}

pub(crate) fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Initial slope z1 = z3 from the lead-in (heights in mm, result in mm/m).
#[must_use]
pub fn initial_slope(heights_mm: &[f64], dx_m: f64, lead_in: LeadIn) -> f64 {
    let n = heights_mm.len();
    if n < 2 {
        return 0.0;
    }
    let a = ((LEAD_IN_M / dx_m + 0.5 + 1e-9).floor() as usize).min(n - 1);
    let rise = heights_mm[a] - heights_mm[0];
    match lead_in {
        LeadIn::ElevenMetresPlusInterval => rise / (dx_m * (a as f64 + 1.0)),
        LeadIn::ElevenMetres => rise / LEAD_IN_M,
    }
}

/// Runs the car over `heights_mm` sampled every `dx_m` metres, writing RS into `out` (cleared
/// first; reuse it to avoid allocation across profiles).
pub fn simulate_into(
    heights_mm: &[f64],
    dx_m: f64,
    config: &IriConfig,
    out: &mut Vec<f64>,
) -> Result<usize, IriError> {
    let car = config.car.discretise(dx_m)?;
    let k = base_samples(dx_m, config.pre_smoothed);
    let n = heights_mm.len();
    if n <= k {
        return Err(IriError::TooShort {
            samples: n,
            needed: k + 1,
        });
    }
    if let Some(index) = heights_mm.iter().position(|h| !h.is_finite()) {
        return Err(IriError::NonFinite { index });
    }
    let z0 = initial_slope(heights_mm, dx_m, config.lead_in);
    out.clear();
    out.reserve(n - k);
    run(&car, heights_mm, k, z0, out);
    Ok(k)
}

/// Runs the car over a profile; see [`simulate_into`].
pub fn simulate(heights_mm: &[f64], dx_m: f64, config: &IriConfig) -> Result<IriRun, IriError> {
    let mut rs = Vec::new();
    let k = simulate_into(heights_mm, dx_m, config, &mut rs)?;
    Ok(IriRun {
        rs_m_per_km: rs,
        base_samples: k,
        interval_m: dx_m,
    })
}

/// The inner loop: 4×4 state update with the matrices held in locals, slope from a running
/// difference, one push per sample into pre-reserved space.
fn run(car: &Discrete, h: &[f64], k: usize, z0: f64, out: &mut Vec<f64>) {
    let [[s00, s01, s02, s03], [s10, s11, s12, s13], [s20, s21, s22, s23], [s30, s31, s32, s33]] =
        car.st;
    let [p0, p1, p2, p3] = car.pr;
    let scale = 1.0 / (k as f64 * car.dx_m);
    let (mut z1, mut z2, mut z3, mut z4) = (z0, 0.0, z0, 0.0);
    let n = h.len() - k;
    for (a, b) in h[..n].iter().zip(&h[k..]) {
        let s = (b - a) * scale;
        let n1 = s00 * z1 + s01 * z2 + s02 * z3 + s03 * z4 + p0 * s;
        let n2 = s10 * z1 + s11 * z2 + s12 * z3 + s13 * z4 + p1 * s;
        let n3 = s20 * z1 + s21 * z2 + s22 * z3 + s23 * z4 + p2 * s;
        let n4 = s30 * z1 + s31 * z2 + s32 * z3 + s33 * z4 + p3 * s;
        (z1, z2, z3, z4) = (n1, n2, n3, n4);
        out.push((z3 - z1).abs());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_and_constant_grade_profiles_have_zero_iri() {
        let cfg = IriConfig::default();
        let flat = vec![12.5; 4000];
        let run = simulate(&flat, 0.05, &cfg).unwrap();
        assert_eq!(run.iri_m_per_km(), 0.0);
        // 3 % grade in mm: the lead-in slope starts the car in equilibrium, so RS stays ~0.
        // With the ASTM ÷11 m start the initial slope is exactly the grade.
        let grade: Vec<f64> = (0..4000).map(|i| 30.0 * 0.05 * i as f64 - 700.0).collect();
        let astm = IriConfig {
            lead_in: LeadIn::ElevenMetres,
            ..IriConfig::default()
        };
        let run = simulate(&grade, 0.05, &astm).unwrap();
        assert!(run.iri_m_per_km() < 1e-9, "{}", run.iri_m_per_km());
        assert_eq!(run.rs_m_per_km.len(), 4000 - 5);
        // The Sayers ÷(11 m + dx) start is off by 1/221 of the grade; the transient is gone
        // after ~50 m (length constant 8.6 m).
        let run = simulate(&grade, 0.05, &cfg).unwrap();
        let tail = &run.rs_m_per_km[3000..];
        assert!(tail.iter().all(|r| *r < 1e-7), "{:?}", &tail[..3]);
    }

    #[test]
    fn short_or_broken_input_is_an_error() {
        let cfg = IriConfig::default();
        assert!(matches!(
            simulate(&[1.0, 2.0], 0.05, &cfg),
            Err(IriError::TooShort {
                samples: 2,
                needed: 6
            })
        ));
        let mut y = vec![0.0; 100];
        y[42] = f64::NAN;
        assert!(matches!(
            simulate(&y, 0.05, &cfg),
            Err(IriError::NonFinite { index: 42 })
        ));
    }

    #[test]
    fn lead_in_uses_eleven_metres_plus_interval_by_default() {
        let y: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        // a = round(11/0.25) = 44; rise 44 over 0.25·45 = 11.25 m.
        let s = initial_slope(&y, 0.25, LeadIn::ElevenMetresPlusInterval);
        assert!((s - 44.0 / 11.25).abs() < 1e-12);
        let s = initial_slope(&y, 0.25, LeadIn::ElevenMetres);
        assert!((s - 4.0).abs() < 1e-12);
    }
}
