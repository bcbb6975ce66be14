//! The marker-fade alarm: per monitored LMS111 scan, whether a detected marking's fade index
//! has crossed the configured threshold (issue 5: banner, bell, an event in the run).
//!
//! A single noisy scan must not ring the bell, and a long worn marking must ring it once: the
//! alarm fires after [`FadeAlarmConfig::confirm_scans`] consecutive scans with a marking past
//! the threshold, then stays quiet until [`FadeAlarmConfig::rearm_scans`] scans without one.
//! At 50 Hz, two confirming scans put the decision 20–40 ms after the first telegram that
//! showed the worn paint, well inside the 100 ms budget (DESIGN.md "Budgets").

use serde::{Deserialize, Serialize};

use crate::monitor::fade::FadeConfig;
use crate::monitor::ScoredStripe;

/// Alarm settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FadeAlarmConfig {
    /// Fade index (0 fresh … 1 gone) above which a marking raises the alarm.
    pub threshold: f64,
    /// Consecutive scans with a faded marking before the alarm fires.
    pub confirm_scans: u32,
    /// Scans without a faded marking before the alarm can fire again (25 scans at 50 Hz =
    /// 0.5 s, about 8 m at 60 km/h: the next marking, not the same one).
    pub rearm_scans: u32,
    /// Widest stripe taken for paint, m: painted lines and symbol strokes are 0.08–0.3 m
    /// (thesis §4.4); the stripe finder also reports kerb tops and footpaths, 0.5 m and wider.
    pub max_width_m: f64,
}

impl Default for FadeAlarmConfig {
    fn default() -> Self {
        Self {
            threshold: FadeConfig::default().flag_above,
            confirm_scans: 2,
            rearm_scans: 25,
            max_width_m: 0.45,
        }
    }
}

/// What the alarm saw when it fired: the most faded marking of the confirming scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FadeAlarmHit {
    /// Lateral position of the marking's centre in the vehicle frame (y left), m.
    pub lateral_m: f64,
    pub width_m: f64,
    /// Fade index 0…1.
    pub fade: f64,
    /// Mean remission of the marking, 0…1.
    pub remission: f64,
    /// Remission of the road beside it, 0…1.
    pub road_remission: f64,
    pub threshold: f64,
}

/// The alarm's state between scans.
#[derive(Debug, Clone)]
pub struct FadeAlarm {
    cfg: FadeAlarmConfig,
    streak: u32,
    quiet: u32,
    armed: bool,
}

impl FadeAlarm {
    pub fn new(cfg: FadeAlarmConfig) -> Self {
        Self {
            cfg,
            streak: 0,
            quiet: 0,
            armed: true,
        }
    }

    pub fn config(&self) -> &FadeAlarmConfig {
        &self.cfg
    }

    /// The most faded marking past the threshold in one scan's stripes, if any.
    pub fn worst(stripes: &[ScoredStripe], cfg: &FadeAlarmConfig) -> Option<FadeAlarmHit> {
        let threshold = cfg.threshold;
        stripes
            .iter()
            .filter(|s| s.stripe.width_m() <= cfg.max_width_m)
            .filter_map(|s| s.fade.map(|f| (s, f)))
            .filter(|(_, f)| *f > threshold)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(s, fade)| FadeAlarmHit {
                lateral_m: s.stripe.centre_y_m(),
                width_m: s.stripe.width_m(),
                fade,
                remission: f64::from(s.stripe.mean_remission),
                road_remission: f64::from(s.stripe.background_remission),
                threshold,
            })
    }

    /// One scan's stripes; `Some` exactly when the alarm fires on this scan.
    pub fn observe(&mut self, stripes: &[ScoredStripe]) -> Option<FadeAlarmHit> {
        match Self::worst(stripes, &self.cfg) {
            Some(hit) => {
                self.quiet = 0;
                self.streak = self.streak.saturating_add(1);
                if self.armed && self.streak >= self.cfg.confirm_scans {
                    self.armed = false;
                    return Some(hit);
                }
                None
            }
            None => {
                self.streak = 0;
                self.quiet = self.quiet.saturating_add(1);
                if self.quiet >= self.cfg.rearm_scans {
                    self.armed = true;
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::lines::Stripe;

    fn stripe(centre: f64, fade: Option<f64>) -> ScoredStripe {
        ScoredStripe {
            stripe: Stripe {
                right_y_m: centre - 0.05,
                left_y_m: centre + 0.05,
                points: 5,
                mean_remission: 0.5,
                background_remission: 0.1,
                spacing_m: 0.02,
            },
            contrast: 1.0 - fade.unwrap_or(0.0),
            fade,
            likelihood: 0.9,
            is_line: true,
        }
    }

    #[test]
    fn fires_once_after_confirmation_and_rearms_after_quiet() {
        let mut a = FadeAlarm::new(FadeAlarmConfig::default());
        let worn = [stripe(1.0, Some(0.1)), stripe(-1.5, Some(0.7))];
        assert_eq!(a.observe(&worn), None, "one scan is not enough");
        let hit = a.observe(&worn).expect("second scan confirms");
        assert_eq!(hit.lateral_m, -1.5);
        assert_eq!(hit.fade, 0.7);
        for _ in 0..100 {
            assert_eq!(a.observe(&worn), None, "the same marking rings once");
        }
        for _ in 0..25 {
            assert_eq!(a.observe(&[stripe(1.0, Some(0.1))]), None);
        }
        assert_eq!(a.observe(&worn), None);
        assert!(
            a.observe(&worn).is_some(),
            "a new faded marking rings again"
        );
    }

    #[test]
    fn a_kerb_top_is_not_paint() {
        let mut a = FadeAlarm::new(FadeAlarmConfig::default());
        let mut kerb = stripe(-5.2, Some(0.8));
        kerb.stripe.right_y_m = -5.5;
        kerb.stripe.left_y_m = -4.9;
        for _ in 0..10 {
            assert_eq!(a.observe(&[kerb]), None);
        }
    }

    #[test]
    fn fresh_or_unknown_fade_never_fires() {
        let mut a = FadeAlarm::new(FadeAlarmConfig::default());
        for _ in 0..100 {
            assert_eq!(
                a.observe(&[stripe(0.0, Some(0.5)), stripe(2.0, None)]),
                None
            );
        }
    }
}
