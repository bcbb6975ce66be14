//! Ride-quality classes of an IRI value: the ASTM/World Bank scales for paved and unpaved roads,
//! and the HPMS Good/Fair/Poor rating.
//!
//! Scales: thesis (Tung & Luo 2012) Appendix A "IRI Roughness Scales for Asphalt/Concrete" and
//! Appendix B "IRI Roughness Scales for Gravel/Earth", attributed there to ASTM E1926-08 (they are
//! the World Bank TP-46 scales). The appendices describe the ride at anchor values (2, 4, … m/km
//! paved; 0, 4, … m/km unpaved); this module assigns each value to the nearest anchor, i.e. the
//! class boundaries are the midpoints between anchors. That choice is ours and is stated in
//! [`PAVED`] and [`UNPAVED`].

use std::fmt;

/// Surface family selecting the scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Surface {
    /// Asphalt or concrete (thesis Appendix A).
    #[default]
    Paved,
    /// Gravel or earth (thesis Appendix B).
    Unpaved,
}

/// One class of a ride-quality scale: IRI in `[from, to)` m/km.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideClass {
    /// Anchor IRI of the description, m/km.
    pub anchor_m_per_km: f64,
    /// Lower bound, m/km (inclusive).
    pub from_m_per_km: f64,
    /// Upper bound, m/km (exclusive; infinite for the last class).
    pub to_m_per_km: f64,
    /// Comfortable driving speed as written in the appendix.
    pub comfortable_speed: &'static str,
    /// Short description of the typical surface.
    pub surface: &'static str,
}

/// Paved scale (thesis Appendix A). Boundaries midway between the anchors 2, 4, 6, 8, 10.
#[rustfmt::skip]
pub const PAVED: [RideClass; 5] = [
    RideClass { anchor_m_per_km: 2.0, from_m_per_km: 0.0, to_m_per_km: 3.0, comfortable_speed: "over 120 km/h", surface: "no noticeable depressions (< 2 mm/3 m)" },
    RideClass { anchor_m_per_km: 4.0, from_m_per_km: 3.0, to_m_per_km: 5.0, comfortable_speed: "100-120 km/h", surface: "occasional depressions, patches or potholes" },
    RideClass { anchor_m_per_km: 6.0, from_m_per_km: 5.0, to_m_per_km: 7.0, comfortable_speed: "70-90 km/h", surface: "frequent moderate depressions or patches" },
    RideClass { anchor_m_per_km: 8.0, from_m_per_km: 7.0, to_m_per_km: 9.0, comfortable_speed: "50-60 km/h", surface: "severe defects, frequent potholes" },
    RideClass { anchor_m_per_km: 10.0, from_m_per_km: 9.0, to_m_per_km: f64::INFINITY, comfortable_speed: "below 50 km/h", surface: "many deep depressions, potholes, disintegration" },
];

/// Unpaved scale (thesis Appendix B). Boundaries midway between the anchors 0, 4, …, 20.
#[rustfmt::skip]
pub const UNPAVED: [RideClass; 6] = [
    RideClass { anchor_m_per_km: 0.0, from_m_per_km: 0.0, to_m_per_km: 2.0, comfortable_speed: "-", surface: "recently bladed fine gravel or excellent earth" },
    RideClass { anchor_m_per_km: 4.0, from_m_per_km: 2.0, to_m_per_km: 6.0, comfortable_speed: "80-100 km/h", surface: "gentle undulation, negligible depressions" },
    RideClass { anchor_m_per_km: 8.0, from_m_per_km: 6.0, to_m_per_km: 10.0, comfortable_speed: "70-80 km/h", surface: "frequent shallow depressions, moderate corrugation" },
    RideClass { anchor_m_per_km: 12.0, from_m_per_km: 10.0, to_m_per_km: 14.0, comfortable_speed: "50 km/h", surface: "moderate transverse depressions, strong corrugation" },
    RideClass { anchor_m_per_km: 16.0, from_m_per_km: 14.0, to_m_per_km: 18.0, comfortable_speed: "30-40 km/h", surface: "frequent deep depressions or potholes" },
    RideClass { anchor_m_per_km: 20.0, from_m_per_km: 18.0, to_m_per_km: f64::INFINITY, comfortable_speed: "20-30 km/h", surface: "frequent deep and very deep depressions" },
];

/// The scale for a surface.
#[must_use]
pub fn scale(surface: Surface) -> &'static [RideClass] {
    match surface {
        Surface::Paved => &PAVED,
        Surface::Unpaved => &UNPAVED,
    }
}

/// The class of an IRI value; `None` for a negative or non-finite value.
#[must_use]
pub fn classify(iri_m_per_km: f64, surface: Surface) -> Option<&'static RideClass> {
    if !iri_m_per_km.is_finite() {
        return None;
    }
    scale(surface)
        .iter()
        .find(|c| iri_m_per_km >= c.from_m_per_km && iri_m_per_km < c.to_m_per_km)
}

/// HPMS condition rating (23 CFR 490.313(c)): Good < 95 in/mi, Fair 95–170, Poor > 170.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hpms {
    /// IRI < 95 in/mi.
    Good,
    /// 95 ≤ IRI ≤ 170 in/mi.
    Fair,
    /// IRI > 170 in/mi.
    Poor,
}

/// Good/Fair upper bound, in/mi (23 CFR 490.313(c)(1)).
pub const HPMS_GOOD_BELOW_IN_PER_MI: f64 = 95.0;
/// Fair upper bound, in/mi (23 CFR 490.313(c)(1)).
pub const HPMS_FAIR_UP_TO_IN_PER_MI: f64 = 170.0;

/// HPMS rating of an IRI in m/km; `None` if non-finite.
#[must_use]
pub fn hpms(iri_m_per_km: f64) -> Option<Hpms> {
    let in_per_mi = super::to_in_per_mi(iri_m_per_km);
    if !in_per_mi.is_finite() {
        None
    } else if in_per_mi < HPMS_GOOD_BELOW_IN_PER_MI {
        Some(Hpms::Good)
    } else if in_per_mi <= HPMS_FAIR_UP_TO_IN_PER_MI {
        Some(Hpms::Fair)
    } else {
        Some(Hpms::Poor)
    }
}

impl fmt::Display for Hpms {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Hpms::Good => "good",
            Hpms::Fair => "fair",
            Hpms::Poor => "poor",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_are_contiguous_and_classify_thesis_results() {
        for s in [Surface::Paved, Surface::Unpaved] {
            let t = scale(s);
            assert_eq!(t[0].from_m_per_km, 0.0);
            for w in t.windows(2) {
                assert_eq!(w[0].to_m_per_km, w[1].from_m_per_km);
            }
        }
        // Thesis §4.7: asphalt 2.19 m/km rides comfortably above 90 km/h; concrete 8.51 → 50-60.
        assert_eq!(classify(2.19, Surface::Paved).unwrap().anchor_m_per_km, 2.0);
        assert_eq!(
            classify(8.51, Surface::Paved).unwrap().comfortable_speed,
            "50-60 km/h"
        );
        assert_eq!(
            classify(31.44, Surface::Unpaved).unwrap().anchor_m_per_km,
            20.0
        );
        assert_eq!(
            classify(14.23, Surface::Unpaved).unwrap().anchor_m_per_km,
            16.0
        );
        assert!(classify(-1.0, Surface::Paved).is_none());
        assert!(classify(f64::NAN, Surface::Paved).is_none());
    }

    #[test]
    fn hpms_boundaries_are_in_inches_per_mile() {
        assert_eq!(hpms(1.49), Some(Hpms::Good));
        assert_eq!(hpms(95.0 / 63.36), Some(Hpms::Fair));
        assert_eq!(hpms(170.0 / 63.36), Some(Hpms::Fair));
        assert_eq!(hpms(2.69), Some(Hpms::Poor));
    }
}
