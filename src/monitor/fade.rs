//! Fade index of a painted marking from its remission.
//!
//! Worn paint lets the road show through in proportion to the wear, so a marking's
//! reflectivity is `ρ = ρ_road + (ρ_fresh − ρ_road)·(1 − fade)` — exactly the emulator's
//! fade level (`samples/scenes/README.md`, `Marking::remission_over`). The scanner reports
//! `ρ·cos i` (Lambertian, `i` the incidence), so a marking is compared with the road right
//! beside it in the same scan, at the same incidence: with `q = r/r_road` and
//! `q_fresh = ρ_fresh/ρ_road`,
//!
//! `fade = 1 − (q − 1)/(q_fresh − 1)`, clamped to 0…1 (0 fresh paint, 1 worn to bare road).
//!
//! This equals the emulator's fade level whenever the calibration's `ρ_fresh` and `ρ_road`
//! are the scene's paint and asphalt (0.75 and 0.08 by default); on a real road they come
//! from a fresh reference line and the bare asphalt beside it.

use serde::{Deserialize, Serialize};

/// Remission of fresh road paint, 0…1 (emulator's `PAINT_REMISSION`; calibrate on a fresh
/// line for a real device).
pub const FRESH_PAINT_REMISSION: f64 = 0.75;
/// Remission of bare dark asphalt, 0…1 (emulator's `ASPHALT_REMISSION`; 5–10 % is typical).
pub const ROAD_REMISSION: f64 = 0.08;

/// Fade settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FadeConfig {
    /// Remission of fresh paint, 0…1.
    pub fresh_remission: f64,
    /// Remission of the bare road, 0…1.
    pub road_remission: f64,
    /// Fade index above which a marking is flagged "below threshold" (needs repainting).
    pub flag_above: f64,
}

impl Default for FadeConfig {
    fn default() -> Self {
        Self {
            fresh_remission: FRESH_PAINT_REMISSION,
            road_remission: ROAD_REMISSION,
            flag_above: 0.5,
        }
    }
}

/// Paint contrast `1 − fade`, unclamped; `None` without a usable road remission.
pub fn contrast(mean_remission: f64, local_road_remission: f64, cfg: &FadeConfig) -> Option<f64> {
    let q_fresh = cfg.fresh_remission / cfg.road_remission;
    (local_road_remission > 1e-6 && q_fresh > 1.0 + 1e-6 && mean_remission.is_finite())
        .then(|| (mean_remission / local_road_remission - 1.0) / (q_fresh - 1.0))
}

/// The fade index 0…1; `None` without a usable road remission.
pub fn fade_index(mean_remission: f64, local_road_remission: f64, cfg: &FadeConfig) -> Option<f64> {
    contrast(mean_remission, local_road_remission, cfg).map(|c| (1.0 - c).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_faded_and_gone_at_any_incidence() {
        let c = FadeConfig::default();
        for cos_i in [1.0, 0.5, 0.2] {
            let road = 0.08 * cos_i;
            let paint = |fade: f64| (0.08 + (0.75 - 0.08) * (1.0 - fade)) * cos_i;
            for fade in [0.0, 0.3, 0.6, 0.8, 1.0] {
                let f = fade_index(paint(fade), road, &c).unwrap();
                assert!((f - fade).abs() < 1e-12, "{cos_i} {fade} {f}");
            }
        }
        assert_eq!(fade_index(0.95, 0.08, &c), Some(0.0), "clamped");
        assert_eq!(fade_index(0.5, 0.0, &c), None);
    }
}
