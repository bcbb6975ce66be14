//! Scan timing of an emulated scanner: scan k is due at `start + k·period`, on the real clock.
//!
//! Deadlines are computed from the start instant, never by adding periods to the last wake-up,
//! so timer jitter does not accumulate and the mean rate is exactly the configured one.

use std::time::{Duration, Instant};

/// When the scans of a stream are due.
#[derive(Debug, Clone)]
pub struct Pacer {
    start: Instant,
    period: Duration,
    next_index: u64,
}

/// Falling further behind than this (a stalled reader, a suspended process) makes the
/// scanner skip the missed scans instead of sending them in a burst, as a real scanner with
/// a full send buffer drops them. Half a second absorbs scheduler stalls of a loaded host.
pub const MAX_BACKLOG: Duration = Duration::from_millis(500);

/// What the pacer decided at a wake-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tick {
    /// Send the scan with this index now.
    Send(u64),
    /// Nothing due before this instant.
    WaitUntil(Instant),
}

impl Pacer {
    /// A pacer whose scan 0 is due at `start`.
    pub fn new(start: Instant, frequency_hz: f64) -> Self {
        let period = Duration::from_secs_f64(1.0 / frequency_hz.max(f64::MIN_POSITIVE));
        Self {
            start,
            period,
            next_index: 0,
        }
    }

    pub fn period(&self) -> Duration {
        self.period
    }

    /// Due instant of scan `index`.
    pub fn due(&self, index: u64) -> Instant {
        // u32 periods cover 2³² scans (99 days at 500 Hz); beyond that saturate.
        let k = u32::try_from(index).unwrap_or(u32::MAX);
        self.start + self.period * k
    }

    /// When the next scan is due.
    pub fn next_due(&self) -> Instant {
        self.due(self.next_index)
    }

    /// The scan to send at `now`, or when to wake up next; skips a backlog beyond
    /// [`MAX_BACKLOG`]. Returns how many scans were skipped alongside.
    pub fn tick(&mut self, now: Instant) -> (Tick, u64) {
        let due = self.due(self.next_index);
        if now < due {
            return (Tick::WaitUntil(due), 0);
        }
        let behind = ((now - due).as_secs_f64() / self.period.as_secs_f64()) as u64;
        let max_backlog = (MAX_BACKLOG.as_secs_f64() / self.period.as_secs_f64()) as u64;
        let skipped = behind.saturating_sub(max_backlog);
        self.next_index += skipped;
        let index = self.next_index;
        self.next_index += 1;
        (Tick::Send(index), skipped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_follow_the_start_not_the_wakeups() {
        let t0 = Instant::now();
        let mut pacer = Pacer::new(t0, 500.0);
        assert_eq!(pacer.tick(t0), (Tick::Send(0), 0));
        // Woken late (1.5 ms into a 2 ms period): scan 1 is still due at exactly 2 ms.
        let (tick, _) = pacer.tick(t0 + Duration::from_micros(1500));
        assert_eq!(tick, Tick::WaitUntil(t0 + Duration::from_millis(2)));
        // A loop that always wakes 0.3 ms late still sends exactly 500 scans in 1 s.
        let (mut sent, mut now) = (1, t0 + Duration::from_micros(1500));
        let one_s = t0 + Duration::from_secs(1);
        loop {
            match pacer.tick(now) {
                (Tick::Send(i), 0) => {
                    assert_eq!(i, sent);
                    sent += 1;
                }
                (Tick::WaitUntil(t), 0) if t < one_s => now = t + Duration::from_micros(300),
                _ => break,
            }
        }
        assert_eq!(sent, 500);
    }

    #[test]
    fn a_long_stall_skips_the_backlog() {
        let t0 = Instant::now();
        let mut pacer = Pacer::new(t0, 100.0);
        let (tick, skipped) = pacer.tick(t0 + Duration::from_secs(10));
        // 10 s late at 100 Hz: 1000 scans due, the last 0.5 s (50 scans) still sent.
        assert_eq!(skipped, 950);
        assert_eq!(tick, Tick::Send(950));
    }
}
