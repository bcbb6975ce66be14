//! Host ↔ sensor clock alignment, robust against receive jitter.
//!
//! Every message pairs a sensor time `s` (the sensor's clock, or UTC from an RMC/ZDA) with
//! the host receive time `h`. Transport only ever delays: `h = s·(1+drift) + offset + delay`,
//! `delay ≥ 0`, with jitter of milliseconds and jumps of hundreds (NMEA arrival, reference
//! gnss-imu-odometer §4). The estimate therefore follows the *lower envelope* of `h − s`:
//! the window is cut into [`SEGMENTS`] spans of sensor time, the least-delayed sample of
//! each span is kept, and a Theil–Sen line (median of pairwise slopes, then median
//! intercept) through those minima gives drift and offset. A few delayed or jumping
//! samples move neither medians nor minima. `jitter_ns` is the median delay above the line.

use std::collections::VecDeque;

use crate::stats::median;
use serde::{Deserialize, Serialize};

/// Spans the window is cut into; each contributes its least-delayed sample.
pub const SEGMENTS: usize = 8;
/// Samples kept per clock (at 400 Hz, 20 s).
pub const WINDOW_SAMPLES: usize = 8192;
/// Fewest samples for an estimate.
pub const MIN_SAMPLES: usize = 16;

/// Line `h − s = offset_ns + drift · (s − s_ref)`, in ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeFit {
    /// Sensor time the offset refers to (the window's first sample).
    pub ref_sensor_ns: i128,
    /// Host minus sensor at `ref_sensor_ns`, ns (transport latency at its minimum included).
    pub offset_ns: f64,
    /// Host clock rate relative to the sensor's, minus one (1e-6 = 1 ppm).
    pub drift: f64,
    /// Median delay of the samples above the envelope, ns.
    pub jitter_ns: f64,
}

impl EnvelopeFit {
    /// Host time (ns) for sensor time `s_ns`.
    pub fn host_from_sensor(&self, s_ns: i128) -> f64 {
        let ds = (s_ns - self.ref_sensor_ns) as f64;
        s_ns as f64 + self.offset_ns + self.drift * ds
    }
}

/// Fits the lower envelope of `(sensor_ns, host_ns)` pairs (sensor times increasing).
pub fn fit_lower_envelope(samples: &[(i128, i128)]) -> Option<EnvelopeFit> {
    if samples.len() < MIN_SAMPLES {
        return None;
    }
    let (first, last) = (samples.first()?.0, samples.last()?.0);
    let span = last - first;
    if span <= 0 {
        return None;
    }
    // Least-delayed sample per span of sensor time: (x = s − s_ref, y = h − s).
    let mut minima: Vec<Option<(f64, f64)>> = vec![None; SEGMENTS];
    for &(s, h) in samples {
        let seg = (((s - first) * SEGMENTS as i128) / (span + 1)) as usize;
        let point = ((s - first) as f64, (h - s) as f64);
        if let Some(slot) = minima.get_mut(seg.min(SEGMENTS - 1)) {
            if slot.is_none_or(|(_, y)| point.1 < y) {
                *slot = Some(point);
            }
        }
    }
    let minima: Vec<(f64, f64)> = minima.into_iter().flatten().collect();
    let mut slopes = Vec::new();
    for (i, a) in minima.iter().enumerate() {
        for b in minima.iter().skip(i + 1) {
            if b.0 > a.0 {
                slopes.push((b.1 - a.1) / (b.0 - a.0));
            }
        }
    }
    let drift = median(&mut slopes).unwrap_or(0.0);
    let mut intercepts: Vec<f64> = minima.iter().map(|(x, y)| y - drift * x).collect();
    let offset_ns = median(&mut intercepts)?;
    let mut delays: Vec<f64> = samples
        .iter()
        .map(|&(s, h)| (h - s) as f64 - (offset_ns + drift * (s - first) as f64))
        .collect();
    let jitter_ns = median(&mut delays).unwrap_or(0.0).max(0.0);
    Some(EnvelopeFit {
        ref_sensor_ns: first,
        offset_ns,
        drift,
        jitter_ns,
    })
}

/// Extends a wrapping counter (LMS µs in u32, wraps every 71.6 min) to a monotonic value.
///
/// A step back is a wrap only when the count was in the top [`WRAP_ZONE`] of its range and
/// lands in the bottom one (a clock read every few ms crosses its wrap that way); any other
/// step back is a restart of the sensor (power cycle) and is passed on as one, so the clock
/// trackers start over instead of placing the sensor days ahead.
#[derive(Debug, Clone, Default)]
pub struct Unwrapper {
    last: Option<u64>,
    epoch: u64,
}

/// Fraction of a counter's range next to its wrap, on either side: 1/8 (9 min of the LMS's
/// 71.6 min µs counter, 15 h of the IMU's 5-day SampleTimeFine), far more than any gap
/// between two readings of a live clock.
pub const WRAP_ZONE: u64 = 8;

impl Unwrapper {
    /// `value` of a counter with `modulus` states (2^32 for a u32).
    pub fn unwrap(&mut self, value: u64, modulus: u64) -> u64 {
        if let Some(last) = self.last {
            let zone = modulus / WRAP_ZONE;
            if value < last && last >= modulus - zone && value < zone {
                self.epoch += modulus;
            }
        }
        self.last = Some(value);
        self.epoch + value
    }
}

/// What the run and the status report for one clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClockEstimate {
    pub clock: String,
    pub samples: u64,
    /// Host minus sensor at `ref_sensor_ns`, ns.
    pub offset_ns: Option<f64>,
    pub drift_ppm: Option<f64>,
    pub jitter_ms: Option<f64>,
    pub ref_sensor_ns: Option<i128>,
    /// An estimate exists and the latest sample is within 2 s of host time.
    pub healthy: bool,
}

/// A sliding window of samples for one clock.
#[derive(Debug, Clone)]
pub struct ClockTracker {
    name: String,
    window: VecDeque<(i128, i128)>,
    samples: u64,
    fit: Option<EnvelopeFit>,
    since_fit: usize,
}

/// A sensor clock stepping back by more than this is a restart (ns).
const RESTART_STEP_BACK_NS: i128 = 1_000_000_000;

/// Refit after this many new samples (a fit over 8192 samples costs ≈ 0.3 ms).
const REFIT_EVERY: usize = 64;

impl ClockTracker {
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            window: VecDeque::with_capacity(WINDOW_SAMPLES),
            samples: 0,
            fit: None,
            since_fit: 0,
        }
    }

    pub fn add(&mut self, sensor_ns: i128, host_ns: i128) {
        if self
            .window
            .back()
            .is_some_and(|&(s, _)| sensor_ns < s - RESTART_STEP_BACK_NS)
        {
            // A clock that stepped back (sensor restart): start over. Equal or slightly
            // earlier times are normal: a GPS names one epoch in several sentences.
            self.window.clear();
            self.fit = None;
        }
        if self.window.len() == WINDOW_SAMPLES {
            self.window.pop_front();
        }
        self.window.push_back((sensor_ns, host_ns));
        self.samples += 1;
        self.since_fit += 1;
        if self.fit.is_none() && self.window.len() >= MIN_SAMPLES || self.since_fit >= REFIT_EVERY {
            self.refit();
        }
    }

    fn refit(&mut self) {
        self.since_fit = 0;
        let v: Vec<(i128, i128)> = self.window.iter().copied().collect();
        self.fit = fit_lower_envelope(&v).or(self.fit);
    }

    pub fn fit(&self) -> Option<EnvelopeFit> {
        self.fit
    }

    pub fn estimate(&self, now_host_ns: i128) -> ClockEstimate {
        let fresh = self
            .window
            .back()
            .is_some_and(|&(_, h)| (now_host_ns - h).abs() < 2_000_000_000);
        ClockEstimate {
            clock: self.name.clone(),
            samples: self.samples,
            offset_ns: self.fit.map(|f| f.offset_ns),
            drift_ppm: self.fit.map(|f| f.drift * 1e6),
            jitter_ms: self.fit.map(|f| f.jitter_ns * 1e-6),
            ref_sensor_ns: self.fit.map(|f| f.ref_sensor_ns),
            healthy: self.fit.is_some() && fresh,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random delays (xorshift), 0…`max_ns`.
    fn delays(n: usize, max_ns: u64) -> Vec<i128> {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                i128::from(x % max_ns)
            })
            .collect()
    }

    #[test]
    fn envelope_recovers_offset_and_drift_through_jitter_and_jumps() {
        let offset = 1_234_567_890i128;
        let drift = 40e-6;
        let d = delays(2000, 5_000_000);
        let samples: Vec<(i128, i128)> = (0..2000)
            .map(|i| {
                let s = i as i128 * 10_000_000; // 100 Hz for 20 s
                                                // Every 97th sample arrives 200 ms late (a receiver hiccup).
                let late = if i % 97 == 0 { 200_000_000 } else { 0 };
                let h = s + offset + (drift * s as f64) as i128 + d[i] + late;
                (s, h)
            })
            .collect();
        let fit = fit_lower_envelope(&samples).unwrap();
        // The envelope sits at the least delay per span: within 0.1 ms of the true line.
        assert!((fit.offset_ns - offset as f64).abs() < 100_000.0, "{fit:?}");
        assert!((fit.drift - drift).abs() < 2e-6, "{fit:?}");
        // Uniform 0–5 ms delays: median ≈ 2.5 ms.
        assert!((fit.jitter_ns - 2.5e6).abs() < 0.4e6, "{fit:?}");
        let s = 15_000_000_000i128;
        let want = (s + offset) as f64 + drift * s as f64;
        assert!((fit.host_from_sensor(s) - want).abs() < 200_000.0);
    }

    #[test]
    fn too_few_samples_give_no_estimate() {
        assert!(fit_lower_envelope(&[(0, 5), (1, 6)]).is_none());
        let t = ClockTracker::new("x");
        let e = t.estimate(0);
        assert_eq!(e.offset_ns, None);
        assert!(!e.healthy);
    }

    #[test]
    fn unwrapper_crosses_the_u32_wrap() {
        let m = 1u64 << 32;
        let mut u = Unwrapper::default();
        assert_eq!(u.unwrap(m - 10, m), m - 10);
        assert_eq!(u.unwrap(5, m), m + 5);
        assert_eq!(u.unwrap(100, m), m + 100);
        // A restart mid-range is no wrap: the value steps back.
        assert_eq!(u.unwrap(2_000_000_000, m), m + 2_000_000_000);
        assert_eq!(u.unwrap(1_000, m), m + 1_000);
    }

    #[test]
    fn tracker_restarts_when_the_sensor_clock_steps_back() {
        let mut t = ClockTracker::new("lms111");
        for i in 0..100 {
            t.add(i * 100_000_000, i * 100_000_000 + 7_000);
        }
        assert!((t.fit().unwrap().offset_ns - 7_000.0).abs() < 1.0);
        // The same epoch again (several GPS sentences per fix) is no restart.
        t.add(99 * 100_000_000, 99 * 100_000_000 + 9_000);
        assert!(t.fit().is_some());
        t.add(0, 500);
        assert!(t.fit().is_none());
    }
}
