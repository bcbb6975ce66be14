//! Distance from a cumulative odometer counter: the one state machine the recorder's live
//! status, the operator events' chainage and every workbench verb turn counts into metres
//! with, for the counter line and UBX wheel ticks alike.
//!
//! A counter step is taken as travel only when a vehicle could have made it:
//!
//! ```text
//! count up by k, k within budget             → Moved   (distance += k)
//! count down, prev near the top, wrap within budget → Moved, wrapped (a genuine wrap)
//! count down otherwise                        → Reset   (power cycle, emulator loop, reversal)
//! count up by more than the budget            → Impossible (a corrupt or foreign value)
//! ```
//!
//! After a reset or an impossible step the count there becomes the new baseline and the
//! distance carries on from where it was: chainage is continuous and never decreases, and
//! the step is reported so that the caller records the break (an event, a chainage gap).
//!
//! The budget is a token bucket on the host receive time: it refills at [`MAX_SPEED_MPS`]
//! for the time since the reading before and holds at most that plus [`TIMING_SLACK_S`] of
//! it, so that between any two readings the distance taken is at most
//! `MAX_SPEED_MPS · (elapsed + TIMING_SLACK_S)` however the lines bunch up in transport: a
//! step after a silence may cover the silence, and a single bad value can move the chainage
//! by no more than a vehicle could have moved.

use super::reading::{OdometerReading, OdometerSource};

/// Fastest travel taken as real: 300 km/h (roadscan issue 11, "Counters and clocks"). No
/// public road's limit and no survey van comes near it; anything faster is a counter fault.
pub const MAX_SPEED_MPS: f64 = 300.0 / 3.6;

/// Receive-time jitter allowed for: a line can arrive this much later than the one before
/// it was due and still count. Link and receiver delays of "up to several hundred ms and
/// not constant" are measured for serial navigation sensors [reference/gnss-imu-odometer.md
/// §4]; the recorder also stamps every frame of one read with the same instant.
pub const TIMING_SLACK_S: f64 = 1.0;

/// Label of the `gap` event the recorder writes when the odometer count resets.
pub const RESET_LABEL: &str = "odometer_reset";
/// Label of the `gap` event for a count step no vehicle can make.
pub const IMPOSSIBLE_LABEL: &str = "odometer_impossible_step";

/// What one reading did to the chainage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// The first reading: the baseline.
    Start,
    /// Travelled `ticks` since the reading before (across the counter's wrap if `wrapped`).
    Moved { ticks: u64, wrapped: bool },
    /// The count went back from `from` to `to` and was no wrap: the odometer restarted (power
    /// cycle, emulator loop) or counted down. No distance taken; `to` is the new baseline.
    Reset { from: u32, to: u32 },
    /// The count went up by `ticks`, more than `limit_ticks` a vehicle could travel since
    /// the reading before. No distance taken; the count is the new baseline.
    Impossible { ticks: u64, limit_ticks: f64 },
}

impl Step {
    /// Whether the step breaks the chainage (the caller records it).
    pub fn is_break(&self) -> bool {
        matches!(self, Step::Reset { .. } | Step::Impossible { .. })
    }

    /// The event label of a break: [`RESET_LABEL`] or [`IMPOSSIBLE_LABEL`].
    pub fn label(&self) -> Option<&'static str> {
        match self {
            Step::Reset { .. } => Some(RESET_LABEL),
            Step::Impossible { .. } => Some(IMPOSSIBLE_LABEL),
            Step::Start | Step::Moved { .. } => None,
        }
    }

    /// One line for an event or a log.
    pub fn describe(&self, source: OdometerSource) -> Option<String> {
        let name = source.name();
        match *self {
            Step::Reset { from, to } => Some(format!(
                "odometer {name} count went back from {from} to {to}: reset, chainage carries on"
            )),
            Step::Impossible { ticks, limit_ticks } => Some(format!(
                "odometer {name} count jumped {ticks} ticks, more than {limit_ticks:.0} possible \
                 at {:.0} km/h: gap, chainage carries on",
                MAX_SPEED_MPS * 3.6
            )),
            Step::Start | Step::Moved { .. } => None,
        }
    }
}

/// The chainage of one odometer counter (one source).
#[derive(Debug, Clone, PartialEq)]
pub struct CounterChainage {
    source: OdometerSource,
    ticks_per_m: f64,
    /// Host receive time (ns) and count of the reading before.
    last: Option<(u64, u64)>,
    /// Ticks taken as travel since the start.
    travelled: u64,
    /// Ticks a vehicle could still travel now (token bucket).
    budget: f64,
    resets: u64,
    impossible: u64,
}

impl CounterChainage {
    /// `None` unless `ticks_per_m` is a positive finite number.
    pub fn new(source: OdometerSource, ticks_per_m: f64) -> Option<Self> {
        (ticks_per_m.is_finite() && ticks_per_m > 0.0).then(|| Self {
            source,
            ticks_per_m,
            last: None,
            travelled: 0,
            budget: Self::capacity(ticks_per_m),
            resets: 0,
            impossible: 0,
        })
    }

    fn capacity(ticks_per_m: f64) -> f64 {
        MAX_SPEED_MPS * TIMING_SLACK_S * ticks_per_m
    }

    pub fn source(&self) -> OdometerSource {
        self.source
    }

    /// Takes the count `count` received at host time `t_ns`.
    pub fn push(&mut self, t_ns: u64, count: u32) -> Step {
        let modulus = self.source.modulus();
        let count = u64::from(count) % modulus;
        let Some((t0, prev)) = self.last.replace((t_ns, count)) else {
            return Step::Start;
        };
        let dt_s = t_ns.saturating_sub(t0) as f64 * 1e-9;
        // Refill by the time elapsed, holding at most the elapsed time and the slack: a step
        // after a silence may cover the silence, a burst of lines shares one slack.
        let refill = MAX_SPEED_MPS * dt_s * self.ticks_per_m;
        self.budget = (self.budget + refill).min(refill + Self::capacity(self.ticks_per_m));
        let (ticks, wrapped) = if count >= prev {
            (count - prev, false)
        } else {
            (modulus - prev + count, true)
        };
        if (ticks as f64) <= self.budget {
            self.budget -= ticks as f64;
            self.travelled += ticks;
            return Step::Moved { ticks, wrapped };
        }
        if wrapped {
            self.resets += 1;
            Step::Reset {
                from: prev as u32,
                to: count as u32,
            }
        } else {
            self.impossible += 1;
            Step::Impossible {
                ticks,
                limit_ticks: self.budget,
            }
        }
    }

    /// Distance travelled since the first reading, m.
    pub fn distance_m(&self) -> f64 {
        self.travelled as f64 / self.ticks_per_m
    }

    /// Whether any reading was taken.
    pub fn started(&self) -> bool {
        self.last.is_some()
    }

    /// Resets and impossible steps so far.
    pub fn breaks(&self) -> (u64, u64) {
        (self.resets, self.impossible)
    }
}

/// A break in a chainage track: where and what.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainageBreak {
    /// Host receive time of the reading that broke the count, ns.
    pub t_ns: u64,
    /// Chainage there (the same before and after), m.
    pub chainage_m: f64,
    pub step: Step,
}

/// The chainage of a recorded run's odometer readings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainageTrack {
    /// `(host receive time ns, chainage m)` per reading of the source used.
    pub points: Vec<(u64, f64)>,
    /// Resets and impossible steps, in time order.
    pub breaks: Vec<ChainageBreak>,
    /// The source the track was made from; `None` without readings.
    pub source: Option<OdometerSource>,
}

/// Which source a run's chainage comes from: the counter line when the run has any, else
/// UBX single ticks (one odometer can send both, as the emulated one does; they must not
/// be added).
pub fn preferred_source<'a>(
    readings: impl IntoIterator<Item = &'a OdometerReading>,
) -> Option<OdometerSource> {
    readings.into_iter().map(|r| r.source).min()
}

/// The chainage track of `readings` (`(host receive time ns, reading)`, in file order),
/// starting at `start_m`, from the [`preferred_source`]. `None` when `ticks_per_m` is not a
/// positive number.
pub fn track(
    readings: &[(u64, OdometerReading)],
    ticks_per_m: f64,
    start_m: f64,
) -> Option<ChainageTrack> {
    let source = preferred_source(readings.iter().map(|(_, r)| r));
    let mut counter =
        CounterChainage::new(source.unwrap_or(OdometerSource::CounterLine), ticks_per_m)?;
    let mut out = ChainageTrack {
        source,
        ..ChainageTrack::default()
    };
    for (t_ns, r) in readings.iter().filter(|(_, r)| Some(r.source) == source) {
        let step = counter.push(*t_ns, r.count);
        let chainage_m = start_m + counter.distance_m();
        if step.is_break() {
            out.breaks.push(ChainageBreak {
                t_ns: *t_ns,
                chainage_m,
                step,
            });
        }
        out.points.push((*t_ns, chainage_m));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const LINE: OdometerSource = OdometerSource::CounterLine;
    const UBX: OdometerSource = OdometerSource::UbxSingleTick;
    const MS: u64 = 1_000_000;

    #[test]
    fn the_emulator_loop_is_a_reset_not_a_wrap() {
        // 50 ticks/m, 100 Hz, 20 m/s: 10 ticks a line; at the loop the count starts over.
        let mut c = CounterChainage::new(LINE, 50.0).unwrap();
        assert_eq!(c.push(0, 190_000), Step::Start);
        for i in 1..=100u64 {
            let step = c.push(i * 10 * MS, 190_000 + 10 * i as u32);
            assert_eq!(
                step,
                Step::Moved {
                    ticks: 10,
                    wrapped: false
                }
            );
        }
        assert!((c.distance_m() - 20.0).abs() < 1e-9);
        let step = c.push(1010 * MS, 3);
        assert_eq!(
            step,
            Step::Reset {
                from: 191_000,
                to: 3
            }
        );
        assert!(
            (c.distance_m() - 20.0).abs() < 1e-9,
            "continuous across the reset"
        );
        c.push(1020 * MS, 13);
        assert!(
            (c.distance_m() - 20.2).abs() < 1e-9,
            "resumes from where it was"
        );
        assert_eq!(c.breaks(), (1, 0));
    }

    #[test]
    fn a_genuine_wrap_near_the_top_is_travel() {
        let mut c = CounterChainage::new(LINE, 50.0).unwrap();
        c.push(0, u32::MAX - 4);
        assert_eq!(
            c.push(10 * MS, 5),
            Step::Moved {
                ticks: 10,
                wrapped: true
            }
        );
        // Not near the top: going back is a reset whatever the numbers.
        c.push(20 * MS, 2_000_000_000);
        let step = c.push(30 * MS, 1_999_999_990);
        assert!(matches!(step, Step::Reset { .. }), "{step:?}");
        // UBX wraps at 2^23.
        let mut u = CounterChainage::new(UBX, 50.0).unwrap();
        u.push(0, (1 << 23) - 3);
        assert_eq!(
            u.push(10 * MS, 7),
            Step::Moved {
                ticks: 10,
                wrapped: true
            }
        );
    }

    #[test]
    fn a_step_faster_than_300_km_h_is_a_gap() {
        let mut c = CounterChainage::new(LINE, 50.0).unwrap();
        c.push(0, 0);
        // 10 s later, 10 km further: 3600 km/h.
        let step = c.push(10_000 * MS, 500_000);
        assert!(
            matches!(step, Step::Impossible { ticks: 500_000, .. }),
            "{step:?}"
        );
        assert_eq!(c.distance_m(), 0.0);
        // 10 s later, 250 m further (90 km/h): travel, from the new baseline.
        assert!(matches!(
            c.push(20_000 * MS, 512_500),
            Step::Moved { ticks: 12_500, .. }
        ));
        assert!((c.distance_m() - 250.0).abs() < 1e-9);
    }

    #[test]
    fn no_distance_without_a_scale() {
        assert!(CounterChainage::new(LINE, 0.0).is_none());
        assert!(CounterChainage::new(LINE, f64::NAN).is_none());
        assert!(track(&[], -1.0, 0.0).is_none());
    }

    /// A random odometer: true cumulative ticks (u64) at host times, with the faults a
    /// counter meets. Returns `(t_ns, true travelled ticks, reported count u64)`.
    /// Without `power_cycles` no restart to a count near 0 (which a 23-bit counter just
    /// below its wrap cannot tell from a wrap).
    fn odometer(
        steps: &[(u64, u32, u8)],
        start: u64,
        tpm: f64,
        power_cycles: bool,
    ) -> Vec<(u64, u64, u64)> {
        let mut t = 0u64;
        let (mut travelled, mut count) = (0u64, start);
        let mut out = vec![(t, travelled, count)];
        for &(dt_ms, speed_cm_s, fault) in steps {
            t += dt_ms * MS;
            let ticks = (f64::from(speed_cm_s) * 0.01 * dt_ms as f64 * 1e-3 * tpm) as u64;
            travelled += ticks;
            count += ticks;
            match fault % 16 {
                // Power cycle: starts over near 0.
                0 if power_cycles => count = u64::from(speed_cm_s) % 7,
                // Jumps back.
                1 => count = count.saturating_sub(1 + u64::from(speed_cm_s)),
                // Corrupt: far ahead (2^22 ticks is 2 km at the finest scale tested).
                2 => count += 1 << 22,
                _ => {}
            }
            out.push((t, travelled, count));
        }
        out
    }

    proptest! {
        #[test]
        fn chainage_is_monotonic_continuous_and_physical(
            steps in prop::collection::vec((1u64..400, 0u32..9000, any::<u8>()), 1..400),
            near_top in any::<bool>(),
            tpm in 1.0f64..2000.0,
            ubx in any::<bool>(),
        ) {
            let source = if ubx { UBX } else { LINE };
            let m = source.modulus();
            let start = if near_top { m - 1 - (m / 1000) } else { 0 };
            let mut c = CounterChainage::new(source, tpm).unwrap();
            let mut last = 0.0;
            let mut seen: Vec<(u64, f64)> = Vec::new();
            for (t, _, count) in odometer(&steps, start, tpm, true) {
                let step = c.push(t, (count % m) as u32);
                let d = c.distance_m();
                prop_assert!(d >= last, "chainage went back: {last} → {d}");
                if step.is_break() {
                    prop_assert_eq!(d, last, "a break adds no distance");
                }
                seen.push((t, d));
                // Between any two readings, never more than a vehicle could have travelled.
                for &(ti, di) in &seen {
                    let bound = MAX_SPEED_MPS * ((t - ti) as f64 * 1e-9 + TIMING_SLACK_S);
                    prop_assert!(d - di <= bound + 1e-6, "{} m > {bound} m possible", d - di);
                }
                last = d;
            }
        }

        #[test]
        fn fault_free_counts_give_the_true_distance_across_wraps(
            steps in prop::collection::vec((1u64..200, 0u32..8000), 1..300),
            tpm in 1.0f64..2000.0,
            ubx in any::<bool>(),
        ) {
            let source = if ubx { UBX } else { LINE };
            let m = source.modulus();
            let clean: Vec<_> = steps.iter().map(|&(dt, v)| (dt, v, 255u8)).collect();
            let mut c = CounterChainage::new(source, tpm).unwrap();
            let mut last_true = 0;
            for (t, travelled, count) in odometer(&clean, m - 1 - m / 3000, tpm, true) {
                let step = c.push(t, (count % m) as u32);
                prop_assert!(!step.is_break(), "{step:?}");
                last_true = travelled;
            }
            prop_assert!((c.distance_m() - last_true as f64 / tpm).abs() < 1e-6);
        }

        /// UBX wheel ticks give the chainage the counter line gives on the same motion.
        #[test]
        fn ubx_ticks_and_the_counter_line_agree(
            steps in prop::collection::vec((1u64..200, 0u32..8000, any::<u8>()), 1..300),
            tpm in 1.0f64..2000.0,
        ) {
            // Start below the 23-bit wrap so UBX wraps where the u32 does not.
            let mut readings = Vec::new();
            for (t, _, count) in odometer(&steps, (1 << 23) - 1000, tpm, false) {
                for source in [UBX, LINE] {
                    readings.push((t, OdometerReading {
                        source,
                        count: (count % source.modulus()) as u32,
                        sensor_time_ms: t / MS,
                        direction: None,
                    }));
                }
            }
            let line = track(&readings, tpm, 5.0).unwrap();
            let only_ubx: Vec<_> = readings.iter().copied().filter(|r| r.1.source == UBX).collect();
            let ubx = track(&only_ubx, tpm, 5.0).unwrap();
            prop_assert_eq!(line.source, Some(LINE));
            prop_assert_eq!(ubx.source, Some(UBX));
            prop_assert_eq!(line.points.len(), ubx.points.len());
            for (a, b) in line.points.iter().zip(&ubx.points) {
                prop_assert!((a.1 - b.1).abs() < 1e-9, "{a:?} vs {b:?}");
            }
        }
    }
}
