//! Lost-telegram accounting from the scanner's 16-bit telegram counter.
//!
//! The counter goes up by one per telegram and wraps from 65535 to 0 (reference §3, offset 26,
//! u16). A gap of g between consecutive counters means g − 1 telegrams were lost; the modular
//! difference makes the wrap invisible.

/// Counts telegrams received and lost on one stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LossCounter {
    last: Option<u16>,
    /// Telegrams received.
    pub received: u64,
    /// Telegrams missing between those received.
    pub lost: u64,
    /// Counters that repeated or went back (a restarted device or a duplicate).
    pub restarts: u64,
}

/// A modular jump larger than this is taken as the counter restarting, not as 30 000 losses.
pub const MAX_PLAUSIBLE_GAP: u16 = 0x8000;

impl LossCounter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Records one received counter value; returns how many telegrams were lost before it.
    pub fn observe(&mut self, counter: u16) -> u64 {
        self.received += 1;
        let Some(last) = self.last.replace(counter) else {
            return 0;
        };
        let gap = counter.wrapping_sub(last);
        if gap == 0 || gap >= MAX_PLAUSIBLE_GAP {
            self.restarts += 1;
            return 0;
        }
        let lost = u64::from(gap - 1);
        self.lost += lost;
        lost
    }

    /// Forgets the last counter (after a reconnect the device starts a new sequence).
    pub fn resync(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_counters_lose_nothing_across_the_wrap() {
        let mut c = LossCounter::new();
        for v in [65533u16, 65534, 65535, 0, 1, 2] {
            assert_eq!(c.observe(v), 0);
        }
        assert_eq!((c.received, c.lost), (6, 0));
    }

    #[test]
    fn gaps_count_missing_telegrams_also_over_the_wrap() {
        let mut c = LossCounter::new();
        c.observe(10);
        assert_eq!(c.observe(13), 2);
        c.observe(65534);
        assert_eq!(c.restarts, 1, "a jump of 65521 is a restart");
        assert_eq!(c.observe(2), 3, "65535, 0, 1 missing");
        assert_eq!(c.lost, 5);
    }

    #[test]
    fn resync_starts_a_new_sequence() {
        let mut c = LossCounter::new();
        c.observe(100);
        c.resync();
        assert_eq!(c.observe(1), 0);
        assert_eq!(c.lost, 0);
    }
}
