//! Fade index of a painted marking from its remission.
//!
//! `fade = 1 − (r − r_road)/(r_fresh − r_road)`, clamped to 0…1: 0 is fresh paint, 1 is
//! paint worn down to the bare road. `r` is the marking's mean remission, `r_road` the road
//! beside it in the same scans and `r_fresh` the remission of fresh paint (calibration: a
//! freshly painted reference line; 0.80 is the emulator's fresh paint). The index is linear
//! in remission because worn paint leaves bare road showing through in proportion to wear.

use serde::{Deserialize, Serialize};

/// Remission of fresh paint on the LMS111's 0…1 scale (emulator's fresh paint; the thesis
/// quotes no value — calibrate on a fresh line for a real device).
pub const FRESH_PAINT_REMISSION: f64 = 0.80;

/// Fade settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FadeConfig {
    /// Remission of fresh paint, 0…1.
    pub fresh_remission: f64,
    /// Fade index above which a marking is flagged "below threshold" (needs repainting).
    pub flag_above: f64,
}

impl Default for FadeConfig {
    fn default() -> Self {
        Self {
            fresh_remission: FRESH_PAINT_REMISSION,
            flag_above: 0.5,
        }
    }
}

/// The fade index, `None` when fresh paint is not brighter than the road.
pub fn fade_index(mean_remission: f64, road_remission: f64, cfg: &FadeConfig) -> Option<f64> {
    let span = cfg.fresh_remission - road_remission;
    (span > 1e-6 && mean_remission.is_finite())
        .then(|| (1.0 - (mean_remission - road_remission) / span).clamp(0.0, 1.0))
}

/// Paint contrast `1 − fade` without clamping (the fuzzy filter's input).
pub fn contrast(mean_remission: f64, road_remission: f64, cfg: &FadeConfig) -> Option<f64> {
    let span = cfg.fresh_remission - road_remission;
    (span > 1e-6).then(|| (mean_remission - road_remission) / span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_faded_and_gone() {
        let c = FadeConfig::default();
        assert_eq!(fade_index(0.80, 0.08, &c), Some(0.0));
        assert!((fade_index(0.44, 0.08, &c).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(fade_index(0.08, 0.08, &c), Some(1.0));
        assert_eq!(fade_index(0.95, 0.08, &c), Some(0.0), "clamped");
        assert_eq!(fade_index(0.5, 0.9, &c), None);
    }
}
