//! The LMS111's systematic range error per device beam angle, measured against the LMS400 on
//! one overhead surface both scanners see (thesis §3.6: "both LMS sensors are pointing at an
//! object that has a uniform surface"), and its correction.
//!
//! This module is the table and its use: read from a run's metadata or a survey file,
//! interpolated per beam, subtracted from LMS111 ranges. How it is measured is [`estimate`].
//! The table covers only the angles where both scanners saw the surface; beyond that span no
//! correction is made (the error is a property of the unit: an extrapolated model would be a
//! guess).

use roadscan::monitor::cartesian::Mounting;
use roadscan::sensors::lms::ScanData;
use std::collections::BTreeMap;
use thiserror::Error;

mod estimate;

pub use estimate::{
    bin_residuals, estimate, residual_m, Beam, Bin, Estimate, EstimateConfig, RefPoint,
};

/// Most entries a [`RangeBias`] table holds (1° bins over the LMS111's 270° field: 271).
pub const MAX_ENTRIES: usize = 272;
/// Metadata keys of the table in `roadscan.calibration` (flattened from the survey file's
/// `[calibration.lms111.range_bias]`).
pub const KEY_ANGLES: &str = "lms111.range_bias.angles_deg";
pub const KEY_BIAS: &str = "lms111.range_bias.bias_mm";
/// Neighbouring entries further apart than this bound a gap nothing was measured in (a light
/// fitting, an edge): no correction inside it, degrees.
pub const MAX_GAP_DEG: f32 = 5.0;

#[derive(Debug, Error, PartialEq)]
pub enum RangeBiasError {
    #[error("{key}: {got} entries, {expected} in {other}")]
    LengthMismatch {
        key: &'static str,
        other: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{key}: expected 1…{max} entries, got {got}")]
    Count {
        key: &'static str,
        max: usize,
        got: usize,
    },
    #[error("{key}: entry {index}: expected a number, got {got:?}")]
    Number {
        key: &'static str,
        index: usize,
        got: String,
    },
    #[error("{key}: expected an array [a, b, …], got {got:?}")]
    NotArray { key: &'static str, got: String },
    #[error("{key}: entry {index}: angles must increase, got {got} after {previous}")]
    NotIncreasing {
        key: &'static str,
        index: usize,
        previous: f64,
        got: f64,
    },
    #[error("{key} given without {missing}")]
    Missing {
        key: &'static str,
        missing: &'static str,
    },
}

impl RangeBiasError {
    /// The calibration key at fault.
    pub fn key(&self) -> &'static str {
        match self {
            RangeBiasError::LengthMismatch { key, .. }
            | RangeBiasError::Count { key, .. }
            | RangeBiasError::Number { key, .. }
            | RangeBiasError::NotArray { key, .. }
            | RangeBiasError::NotIncreasing { key, .. }
            | RangeBiasError::Missing { key, .. } => key,
        }
    }
}

/// A range-bias table: device angle (degrees) → bias (mm, measured − true), linear between
/// entries, no correction outside `[first, last]` nor in gaps wider than [`MAX_GAP_DEG`]. Fixed capacity, so it is `Copy` like the
/// rest of the calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBias {
    len: usize,
    angles_deg: [f32; MAX_ENTRIES],
    bias_mm: [f32; MAX_ENTRIES],
}

impl RangeBias {
    /// A table from increasing angles and their biases.
    pub fn new(angles_deg: &[f64], bias_mm: &[f64]) -> Result<RangeBias, RangeBiasError> {
        if angles_deg.is_empty() || angles_deg.len() > MAX_ENTRIES {
            return Err(RangeBiasError::Count {
                key: KEY_ANGLES,
                max: MAX_ENTRIES,
                got: angles_deg.len(),
            });
        }
        if bias_mm.len() != angles_deg.len() {
            return Err(RangeBiasError::LengthMismatch {
                key: KEY_BIAS,
                other: KEY_ANGLES,
                expected: angles_deg.len(),
                got: bias_mm.len(),
            });
        }
        let mut t = RangeBias {
            len: angles_deg.len(),
            angles_deg: [0.0; MAX_ENTRIES],
            bias_mm: [0.0; MAX_ENTRIES],
        };
        for (i, (&a, &b)) in angles_deg.iter().zip(bias_mm).enumerate() {
            let number = |key, v: f64| {
                v.is_finite().then_some(v).ok_or(RangeBiasError::Number {
                    key,
                    index: i,
                    got: v.to_string(),
                })
            };
            number(KEY_ANGLES, a)?;
            number(KEY_BIAS, b)?;
            if let Some(&p) = i.checked_sub(1).and_then(|k| angles_deg.get(k)) {
                if a <= p {
                    return Err(RangeBiasError::NotIncreasing {
                        key: KEY_ANGLES,
                        index: i,
                        previous: p,
                        got: a,
                    });
                }
            }
            if let (Some(x), Some(y)) = (t.angles_deg.get_mut(i), t.bias_mm.get_mut(i)) {
                (*x, *y) = (a as f32, b as f32);
            }
        }
        Ok(t)
    }

    /// The table's angles, degrees.
    pub fn angles_deg(&self) -> &[f32] {
        self.angles_deg.get(..self.len).unwrap_or(&[])
    }

    /// The table's biases, mm.
    pub fn bias_table_mm(&self) -> &[f32] {
        self.bias_mm.get(..self.len).unwrap_or(&[])
    }

    /// Device angles the table covers, degrees.
    pub fn span_deg(&self) -> (f64, f64) {
        let a = self.angles_deg();
        (
            a.first().map_or(f64::NAN, |&x| f64::from(x)),
            a.last().map_or(f64::NAN, |&x| f64::from(x)),
        )
    }

    /// The bias at `device_deg`, m; `None` outside the covered span and in its gaps.
    pub fn bias_m(&self, device_deg: f64) -> Option<f64> {
        let x = device_deg as f32;
        self.bias_at(self.angles_deg().partition_point(|&v| v < x), x)
    }

    /// The bias at `x` degrees, m, given `k`, the first table index whose angle is not below
    /// `x` (`partition_point`).
    fn bias_at(&self, k: usize, x: f32) -> Option<f64> {
        let (a, b) = (self.angles_deg(), self.bias_table_mm());
        let mm = match (
            k.checked_sub(1).and_then(|j| a.get(j).zip(b.get(j))),
            a.get(k).zip(b.get(k)),
        ) {
            (_, Some((&a1, &b1))) if a1 == x => b1,
            (Some((&a0, &b0)), Some((&a1, &b1))) if a1 - a0 <= MAX_GAP_DEG => {
                b0 + (b1 - b0) * (x - a0) / (a1 - a0)
            }
            _ => return None,
        };
        Some(f64::from(mm) / 1000.0)
    }

    /// Subtracts the bias from every echo of the scan's `DIST1` channel (in the channel's raw
    /// units, rounded; an echo stays an echo). Beams outside the span are left alone.
    pub fn apply(&self, scan: &mut ScanData) {
        for ch in scan
            .channels_16bit
            .iter_mut()
            .filter(|c| &c.name == b"DIST1")
        {
            let per_mm = f64::from(ch.scale_factor);
            if per_mm.is_nan() || per_mm <= 0.0 {
                continue;
            }
            let (start, step) = (ch.start_angle_deg(), ch.angular_step_deg());
            let angles = self.angles_deg();
            // The beams' angles rise with the index: the table position moves forward with
            // them instead of being searched for every beam (the same index as `bias_m`).
            let mut k = 0;
            let mut last = f32::NEG_INFINITY;
            for (i, v) in ch.values.iter_mut().enumerate() {
                if *v == 0 {
                    continue;
                }
                let x = (start + i as f64 * step) as f32;
                if x >= last {
                    while angles.get(k).is_some_and(|&a| a < x) {
                        k += 1;
                    }
                } else {
                    k = angles.partition_point(|&a| a < x);
                }
                last = x;
                if let Some(b) = self.bias_at(k, x) {
                    let raw = f64::from(*v) - b * 1000.0 / per_mm;
                    *v = raw.round().clamp(1.0, f64::from(u16::MAX)) as u16;
                }
            }
        }
    }

    /// `scan` with `bias` applied (copied into `scratch`), or `scan` itself without one: the
    /// hook for the one place LMS111 scans become points.
    pub fn corrected<'a>(
        bias: Option<&RangeBias>,
        scan: &'a ScanData,
        scratch: &'a mut ScanData,
    ) -> &'a ScanData {
        match bias {
            Some(b) => {
                scratch.clone_from(scan);
                b.apply(scratch);
                scratch
            }
            None => scan,
        }
    }

    /// The table from a run's `roadscan.calibration` metadata; `None` when it has none.
    pub fn from_metadata(
        meta: &BTreeMap<String, String>,
    ) -> Result<Option<RangeBias>, RangeBiasError> {
        match (meta.get(KEY_ANGLES), meta.get(KEY_BIAS)) {
            (None, None) => Ok(None),
            (Some(_), None) => Err(RangeBiasError::Missing {
                key: KEY_ANGLES,
                missing: KEY_BIAS,
            }),
            (None, Some(_)) => Err(RangeBiasError::Missing {
                key: KEY_BIAS,
                missing: KEY_ANGLES,
            }),
            (Some(a), Some(b)) => {
                RangeBias::new(&parse_array(KEY_ANGLES, a)?, &parse_array(KEY_BIAS, b)?).map(Some)
            }
        }
    }
}

/// A flattened TOML array (`[1.0, -2.5, 3]`) back into numbers.
pub fn parse_array(key: &'static str, text: &str) -> Result<Vec<f64>, RangeBiasError> {
    let inner = text
        .trim()
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(|| RangeBiasError::NotArray {
            key,
            got: text.chars().take(40).collect(),
        })?;
    if inner.trim().is_empty() {
        return Ok(Vec::new());
    }
    inner
        .split(',')
        .enumerate()
        .filter(|(i, t)| !(t.trim().is_empty() && *i > 0))
        .map(|(index, t)| {
            t.trim().parse::<f64>().map_err(|_| RangeBiasError::Number {
                key,
                index,
                got: t.trim().chars().take(40).collect(),
            })
        })
        .collect()
}

/// The device angle of a beam seen from `mounting` in vehicle direction `direction_deg`,
/// degrees in [−135, 225) (the LMS111's field is −45…225°).
pub fn device_angle_deg(mounting: &Mounting, direction_deg: f64) -> f64 {
    let hand = if mounting.mirrored { -1.0 } else { 1.0 };
    (hand * (direction_deg - mounting.rotation_deg) + 135.0).rem_euclid(360.0) - 135.0
}

/// Whether `bias` corrects the LMS111 beam from `mounting` through the vehicle-frame point
/// `(y_m, z_m)`.
pub fn corrects_point(bias: &RangeBias, mounting: &Mounting, y_m: f64, z_m: f64) -> bool {
    let direction = (z_m - mounting.height_m)
        .atan2(y_m - mounting.lateral_m)
        .to_degrees();
    bias.bias_m(device_angle_deg(mounting, direction)).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::sensors::lms::scandata::Channel;

    #[test]
    fn the_table_interpolates_and_corrects_a_scan() {
        let t = RangeBias::new(&[80.0, 85.0, 90.0], &[10.0, -10.0, 0.0]).unwrap();
        assert_eq!(t.bias_m(80.0), Some(0.01));
        assert!((t.bias_m(82.5).unwrap()).abs() < 1e-9);
        assert!((t.bias_m(87.5).unwrap() + 0.005).abs() < 1e-9);
        assert_eq!(t.bias_m(79.9), None);
        assert_eq!(t.bias_m(90.1), None);
        let gap = RangeBias::new(&[80.0, 81.0, 90.0], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(gap.bias_m(85.0), None);
        assert!((gap.bias_m(80.5).unwrap() - 0.0015).abs() < 1e-9);
        let mut scan = ScanData {
            channels_16bit: vec![Channel {
                name: *b"DIST1",
                scale_factor: 1.0,
                scale_offset: 0.0,
                start_angle_1e4deg: 775_000,
                angular_step_1e4deg: 25_000,
                values: vec![3000, 2000, 0, 3000, 3000, 3000, 3000],
            }],
            ..ScanData::default()
        };
        t.apply(&mut scan);
        // 77.5° (outside), 80°, 82.5° (no echo), 85°, 87.5°, 90°, 92.5° (outside).
        assert_eq!(
            scan.channels_16bit[0].values,
            vec![3000, 1990, 0, 3010, 3005, 3000, 3000]
        );
    }

    #[test]
    fn a_scan_is_corrected_beam_by_beam_as_bias_m_says() {
        use roadscan::monitor::ground::SplitMix64;
        let mut rng = SplitMix64::new(7);
        for _ in 0..200 {
            // Random tables: uneven angles, some gaps wider than MAX_GAP_DEG.
            let n = 1 + rng.below(40);
            let mut a = -50.0 + rng.below(100) as f64;
            let (mut angles, mut bias) = (Vec::new(), Vec::new());
            for _ in 0..n {
                angles.push(a);
                bias.push(rng.below(2000) as f64 / 100.0 - 10.0);
                a += 0.25 + rng.below(700) as f64 / 100.0;
            }
            let t = RangeBias::new(&angles, &bias).unwrap();
            let mut scan = ScanData {
                channels_16bit: vec![Channel {
                    name: *b"DIST1",
                    scale_factor: [1.0, 2.0, 0.5][rng.below(3)],
                    scale_offset: 0.0,
                    start_angle_1e4deg: -450_000 + rng.below(100_000) as i32,
                    angular_step_1e4deg: [2_500u16, 5_000, 3_333][rng.below(3)],
                    values: (0..600).map(|_| rng.below(20_000) as u16).collect(),
                }],
                ..ScanData::default()
            };
            let ch = &scan.channels_16bit[0];
            let want: Vec<u16> = (0..ch.values.len())
                .map(|i| {
                    let v = ch.values[i];
                    match t.bias_m(ch.angle_deg(i)) {
                        Some(b) if v != 0 => {
                            (f64::from(v) - b * 1000.0 / f64::from(ch.scale_factor))
                                .round()
                                .clamp(1.0, f64::from(u16::MAX)) as u16
                        }
                        _ => v,
                    }
                })
                .collect();
            t.apply(&mut scan);
            assert_eq!(scan.channels_16bit[0].values, want);
        }
    }

    #[test]
    fn metadata_round_trips_and_bad_tables_name_the_key() {
        let meta = |a: &str, b: &str| {
            let mut m = BTreeMap::new();
            m.insert(KEY_ANGLES.to_owned(), a.to_owned());
            m.insert(KEY_BIAS.to_owned(), b.to_owned());
            m
        };
        // As toml::Value::to_string flattens arrays.
        let t = RangeBias::from_metadata(&meta("[150.0, 151.0, 152]", "[-3.5, 0.25, 4.0]"))
            .unwrap()
            .unwrap();
        assert_eq!(t.angles_deg(), &[150.0, 151.0, 152.0]);
        assert_eq!(RangeBias::from_metadata(&BTreeMap::new()), Ok(None));
        let err = |a: &str, b: &str| {
            RangeBias::from_metadata(&meta(a, b))
                .unwrap_err()
                .to_string()
        };
        assert!(err("[1, 2]", "[1]").contains(KEY_BIAS));
        assert!(err("[1, x]", "[1, 2]").contains("lms111.range_bias.angles_deg: entry 1"));
        assert!(err("1, 2", "[1, 2]").contains("expected an array"));
        assert!(err("[2, 1]", "[1, 2]").contains("must increase"));
        assert!(err("[]", "[]").contains("expected 1…"));
        let mut only = BTreeMap::new();
        only.insert(KEY_BIAS.to_owned(), "[1]".to_owned());
        assert!(RangeBias::from_metadata(&only)
            .unwrap_err()
            .to_string()
            .contains("without lms111.range_bias.angles_deg"));
    }

    #[test]
    fn device_angles_invert_the_mounting() {
        for m in [
            Mounting {
                lateral_m: 0.3,
                height_m: 2.3,
                rotation_deg: 180.0,
                mirrored: true,
            },
            Mounting {
                lateral_m: 0.3,
                height_m: 2.3,
                rotation_deg: 262.0,
                mirrored: false,
            },
        ] {
            let t = roadscan::monitor::cartesian::vehicle_from_scanner(&m);
            for dev in [-45.0, 0.0, 90.0, 200.0, 224.5] {
                let d = device_angle_deg(&m, t.beam_direction_deg(dev));
                assert!((d - dev).abs() < 1e-9, "{dev}: {d}");
            }
            let table = RangeBias::new(&[150.0, 152.0], &[1.0, 1.0]).unwrap();
            let (r, a) = (3.0, 151.0_f64);
            let (y, z) = t.apply(r * a.to_radians().cos(), r * a.to_radians().sin());
            assert!(corrects_point(&table, &m, y, z));
            let (y, z) = t.apply(r * 1.0, 0.0);
            assert!(!corrects_point(&table, &m, y, z));
        }
    }
}
