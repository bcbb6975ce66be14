//! Frames a camera dropped, from the gaps in its exposure time stamps.

/// A gap counts as lost frames beyond this many periods of the configured rate: half a
/// period of jitter either way is a late or early frame, not a missing one.
pub const LOST_AFTER_PERIODS: f64 = 1.5;

/// Counts missing frames between consecutive time stamps: a gap longer than
/// [`LOST_AFTER_PERIODS`] periods lost `round(gap / period) − 1` frames.
#[derive(Debug, Clone)]
pub struct FrameGaps {
    period_ns: f64,
    last_ns: Option<u64>,
}

impl FrameGaps {
    /// `None` without a positive rate: no period to measure gaps by.
    pub fn new(rate_hz: Option<f64>) -> Option<Self> {
        let hz = rate_hz.filter(|hz| hz.is_finite() && *hz > 0.0)?;
        Some(Self {
            period_ns: 1e9 / hz,
            last_ns: None,
        })
    }

    /// The frames lost before the one stamped `t_ns`. A stamp that goes back (a camera
    /// clock reset) starts over without counting.
    pub fn observe(&mut self, t_ns: u64) -> u64 {
        let lost = match self.last_ns {
            Some(last) if t_ns > last => {
                let gap = (t_ns - last) as f64;
                if gap > LOST_AFTER_PERIODS * self.period_ns {
                    (gap / self.period_ns).round() as u64 - 1
                } else {
                    0
                }
            }
            _ => 0,
        };
        self.last_ns = Some(t_ns);
        lost
    }

    /// The last stamp seen (kept across reconnections: the camera's stamps carry on, so a
    /// gap across one counts its frames too).
    pub fn last_ns(&self) -> Option<u64> {
        self.last_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_whole_periods() {
        let mut g = FrameGaps::new(Some(10.0)).unwrap();
        let ms = |m: u64| m * 1_000_000;
        assert_eq!(g.observe(ms(0)), 0);
        assert_eq!(g.observe(ms(100)), 0);
        assert_eq!(g.observe(ms(249)), 0); // 1.49 periods: late, not lost
        assert_eq!(g.observe(ms(350)), 0);
        assert_eq!(g.observe(ms(501)), 1); // 1.51 periods round to 2: one lost
        assert_eq!(g.observe(ms(1001)), 4);
        assert_eq!(g.observe(ms(10)), 0); // back in time: starts over
        assert_eq!(g.observe(ms(110)), 0);
        assert!(FrameGaps::new(None).is_none());
        assert!(FrameGaps::new(Some(0.0)).is_none());
    }
}
