//! International Roughness Index (ASTM E1926) of longitudinal profiles: per wheel path, per
//! segment, continuous, with MRI, HRI and ride-quality classes.
//!
//! Everything here is a pure function over slices and a config; reading files is
//! [`crate::profile`]'s job. The conventions that reproduce the published EN 13036-5 and
//! World Bank TP-46 values (shared/data/iri/README.md) are the defaults:
//! base `k = round-half-up(0.25/dx)`, lead-in slope over 11 m + dx, one continuous run per
//! profile, RS assigned to the trailing sample.
//!
//! ```
//! use roadscan::iri::{simulate, IriConfig};
//! let dx = 0.05;
//! let heights_mm: Vec<f64> = (0..4000).map(|i| (i as f64 * dx / 5.0 * std::f64::consts::TAU).sin()).collect();
//! let run = simulate(&heights_mm, dx, &IriConfig::default()).unwrap();
//! let seg = run.segments(20.0, 0.0, 200.0).unwrap();
//! assert!(run.iri_m_per_km() > 0.9 && run.iri_m_per_km() < 1.0); // 1 mm, 5 m sine ≈ 0.93 m/km
//! assert_eq!(seg.len(), 10);
//! ```

pub mod expm;
pub mod quarter_car;
pub mod ride_quality;
pub mod roughness;
pub mod segments;
pub mod simulate;
pub mod slope;

pub use quarter_car::{Discrete, QuarterCar};
pub use ride_quality::{classify, hpms, Hpms, RideClass, Surface};
pub use roughness::{continuous, localised_roughness, RoughSpan, Window};
pub use segments::{cumulative, segments, Segment, TENTH_MILE_M};
pub use simulate::{initial_slope, simulate, simulate_into, IriRun, LEAD_IN_M};
pub use slope::{base_samples, slopes, MOVING_AVERAGE_BASE_M};

/// Inches per mile in one m/km: 63 360 in/mi × 10⁻³ (exact; 1 m/km = 1 mm/m).
pub const IN_PER_MI_PER_M_PER_KM: f64 = 63.36;

/// m/km → in/mi.
#[must_use]
pub fn to_in_per_mi(iri_m_per_km: f64) -> f64 {
    iri_m_per_km * IN_PER_MI_PER_M_PER_KM
}

/// in/mi → m/km.
#[must_use]
pub fn from_in_per_mi(iri_in_per_mi: f64) -> f64 {
    iri_in_per_mi / IN_PER_MI_PER_M_PER_KM
}

/// How the initial state is taken from the first 11 m.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeadIn {
    /// Sayers (1995) Fortran and the thesis' MATLAB port: `(Y[a] − Y[0]) / (dx·(a+1))`, i.e.
    /// over 11 m + dx. The EN 13036-5 true values reproduce with this to < 5e-7 m/km.
    #[default]
    ElevenMetresPlusInterval,
    /// The ASTM E1926 text: `(Y[a] − Y[0]) / 11 m`. Changes the first 20 m by ≤ 0.0092 m/km.
    ElevenMetres,
}

/// What the IRI computation needs besides the heights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IriConfig {
    /// The car; [`QuarterCar::GOLDEN`] for IRI.
    pub car: QuarterCar,
    /// The profile was smoothed by the device: no 250 mm moving average (base k = 1).
    pub pre_smoothed: bool,
    /// Initial-state rule.
    pub lead_in: LeadIn,
}

impl Default for IriConfig {
    fn default() -> Self {
        Self {
            car: QuarterCar::GOLDEN,
            pre_smoothed: false,
            lead_in: LeadIn::default(),
        }
    }
}

/// Why an IRI could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IriError {
    /// The sample interval is not a positive finite length.
    #[error("sampling interval must be a positive length in m, got {interval_m}")]
    BadInterval {
        /// The interval given, m.
        interval_m: f64,
    },
    /// The simulated speed is not positive.
    #[error("simulated speed must be positive, got {speed_m_per_s} m/s")]
    BadSpeed {
        /// The speed given, m/s.
        speed_m_per_s: f64,
    },
    /// The car's A matrix cannot be inverted (zero spring or mass ratio).
    #[error("quarter-car A matrix is singular; check k1, k2 and mu")]
    SingularModel,
    /// Too few samples for a single slope.
    #[error("profile has {samples} samples; at least {needed} are needed for one slope")]
    TooShort {
        /// Samples given.
        samples: usize,
        /// Samples needed (base + 1).
        needed: usize,
    },
    /// A height is NaN or infinite.
    #[error("height at sample {index} is not a finite number")]
    NonFinite {
        /// 0-based sample index.
        index: usize,
    },
    /// The segment or window length is not a positive finite length.
    #[error("segment length must be a positive length in m, got {length_m}")]
    BadSegmentLength {
        /// The length given, m.
        length_m: f64,
    },
    /// A segment shorter than one sample interval would hold no slope.
    #[error("segment length {length_m} m is shorter than the sampling interval {interval_m} m")]
    SegmentShorterThanInterval {
        /// The length given, m.
        length_m: f64,
        /// Sampling interval, m.
        interval_m: f64,
    },
    /// Left and right wheel paths have different lengths.
    #[error("wheel paths differ in length: left {left} samples, right {right}")]
    UnequalPaths {
        /// Left samples.
        left: usize,
        /// Right samples.
        right: usize,
    },
}

impl IriRun {
    /// Segments of `length_m` labelled from `origin_m`, the last clipped at `end_m`.
    pub fn segments(
        &self,
        length_m: f64,
        origin_m: f64,
        end_m: f64,
    ) -> Result<Vec<Segment>, IriError> {
        segments::segments(
            &self.rs_m_per_km,
            self.interval_m,
            length_m,
            origin_m,
            end_m,
        )
    }
}

/// Mean Roughness Index: the mean of the left and right IRI (AASHTO R43).
#[must_use]
pub fn mri(left_m_per_km: f64, right_m_per_km: f64) -> f64 {
    0.5 * (left_m_per_km + right_m_per_km)
}

/// Half-car Roughness Index: the IRI of the point-by-point mean of the two wheel paths.
pub fn hri(
    left_mm: &[f64],
    right_mm: &[f64],
    dx_m: f64,
    config: &IriConfig,
) -> Result<IriRun, IriError> {
    if left_mm.len() != right_mm.len() {
        return Err(IriError::UnequalPaths {
            left: left_mm.len(),
            right: right_mm.len(),
        });
    }
    let mean: Vec<f64> = left_mm
        .iter()
        .zip(right_mm)
        .map(|(l, r)| 0.5 * (l + r))
        .collect();
    simulate(&mean, dx_m, config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_conversion_is_exact() {
        assert_eq!(to_in_per_mi(1.0), 63.36);
        assert!((from_in_per_mi(95.0) - 1.499_368_686).abs() < 1e-9);
    }

    #[test]
    fn hri_of_identical_paths_is_their_iri_and_not_above_mri() {
        let dx = 0.1;
        let l: Vec<f64> = (0..3000).map(|i| (i as f64 * dx * 1.3).sin()).collect();
        let r: Vec<f64> = (0..3000)
            .map(|i| (i as f64 * dx * 0.4).cos() * 2.0)
            .collect();
        let cfg = IriConfig::default();
        let il = simulate(&l, dx, &cfg).unwrap().iri_m_per_km();
        let ir = simulate(&r, dx, &cfg).unwrap().iri_m_per_km();
        assert!((hri(&l, &l, dx, &cfg).unwrap().iri_m_per_km() - il).abs() < 1e-12);
        assert!(hri(&l, &r, dx, &cfg).unwrap().iri_m_per_km() <= mri(il, ir));
        assert!(hri(&l, &r[..10], dx, &cfg).is_err());
    }
}
