//! Sensor models of the emulated vehicle: each turns the true state into the bytes its
//! device sends on the wire. Pure: state and time in, bytes out; randomness from a seeded
//! [`crate::sim::noise::Rng`] per sensor.

pub mod gps;
pub mod imu;
pub mod lms;
pub mod odo;

use crate::sensors::gps::nmea::{UtcDate, UtcTimeOfDay};

/// Civil UTC date and time of `t_ns` since the Unix epoch.
pub fn utc_parts(t_ns: u64) -> (UtcDate, UtcTimeOfDay) {
    let nanosecond = (t_ns % 1_000_000_000) as u32;
    let c = crate::civil_time::civil_from_unix_seconds((t_ns / 1_000_000_000) as i64);
    (
        UtcDate {
            year: c.year.clamp(0, i64::from(u16::MAX)) as u16,
            month: c.month,
            day: c.day,
        },
        UtcTimeOfDay {
            hour: c.hour,
            minute: c.minute,
            second: c.second,
            nanosecond,
        },
    )
}

/// Emission times of a periodic sensor: sample `k` at `t0 + round(k·10⁹/rate)` ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    pub rate_hz: f64,
    pub k: u64,
}

impl Schedule {
    pub fn new(rate_hz: f64) -> Self {
        Self { rate_hz, k: 0 }
    }

    /// Time of the next sample since the start, ns.
    pub fn next_ns(&self) -> u64 {
        (self.k as f64 * 1e9 / self.rate_hz).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_parts_of_a_known_instant() {
        // 2026-03-02T01:00:00.25Z = 1 772 413 200.25 s.
        let (d, t) = utc_parts(1_772_413_200_250_000_000);
        assert_eq!((d.year, d.month, d.day), (2026, 3, 2));
        assert_eq!(
            (t.hour, t.minute, t.second, t.nanosecond),
            (1, 0, 0, 250_000_000)
        );
    }
}
