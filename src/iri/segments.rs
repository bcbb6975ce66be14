//! Averages of one continuous RS series inside fixed-length intervals, and the running IRI.
//!
//! Segment j of length L holds the slopes whose trailing sample index i satisfies
//! j·L ≤ i·dx < (j+1)·L (shared/reference/iri.md §5). For the EN 13036-5 files, whose first sample
//! is at x = dx, this is the official (20(j−1), 20j] rule; for a profile starting at its first
//! sample it is [x0 + jL, x0 + (j+1)L). The last segment may be short; it carries its length.

use super::IriError;

/// 0.1 mile in metres: 528 ft × 0.3048 m/ft (HPMS/FHWA section length, 23 CFR 490.309).
pub const TENTH_MILE_M: f64 = 160.9344;

/// Tolerance on i·dx/L before flooring, so that sample 400 at 0.05 m starts the 20 m segment 2
/// although 400·0.05 evaluates to 20.000000000000004 or 19.999999999999996.
const BOUNDARY_SLACK: f64 = 1e-9;

/// IRI of one fixed interval of a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Segment number from 1.
    pub number: usize,
    /// Start distance, m.
    pub start_m: f64,
    /// End distance, m (the profile end for a short last segment).
    pub end_m: f64,
    /// Number of RS values averaged.
    pub slopes: usize,
    /// Share of the nominal L/dx slopes present (1.0 for a full segment).
    pub coverage: f64,
    /// Mean RS, m/km.
    pub iri_m_per_km: f64,
    /// Standard deviation of RS inside the segment, m/km.
    pub rs_std_m_per_km: f64,
}

/// Splits `rs` (one value per trailing sample, interval `dx_m`) into segments of `length_m`,
/// labelled from `origin_m` and clipped at `end_m` (the profile end).
pub fn segments(
    rs: &[f64],
    dx_m: f64,
    length_m: f64,
    origin_m: f64,
    end_m: f64,
) -> Result<Vec<Segment>, IriError> {
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(IriError::BadSegmentLength { length_m });
    }
    if !(dx_m.is_finite() && dx_m > 0.0) {
        return Err(IriError::BadInterval { interval_m: dx_m });
    }
    if length_m < dx_m {
        return Err(IriError::SegmentShorterThanInterval {
            length_m,
            interval_m: dx_m,
        });
    }
    let per_segment = length_m / dx_m;
    let mut out = Vec::new();
    let mut first = 0usize;
    let mut j = 0usize;
    while first < rs.len() {
        // First index of segment j+1: smallest i with i·dx ≥ (j+1)·L.
        let next = (((j + 1) as f64 * per_segment) - BOUNDARY_SLACK)
            .ceil()
            .max(0.0) as usize;
        let last = next.min(rs.len());
        if last > first {
            let values = &rs[first..last];
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let var = values.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / n;
            let start = origin_m + j as f64 * length_m;
            out.push(Segment {
                number: j + 1,
                start_m: start,
                end_m: (origin_m + (j + 1) as f64 * length_m).min(end_m.max(start)),
                slopes: values.len(),
                coverage: n / per_segment.round().max(1.0),
                iri_m_per_km: mean,
                rs_std_m_per_km: var.sqrt(),
            });
        }
        first = first.max(last);
        j += 1;
    }
    Ok(out)
}

/// Running IRI: element i is the mean of RS[0..=i] (the World Bank TP-46 cumulative table).
#[must_use]
pub fn cumulative(rs: &[f64]) -> Vec<f64> {
    let mut sum = 0.0;
    rs.iter()
        .enumerate()
        .map(|(i, r)| {
            sum += r;
            sum / (i + 1) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_metre_segments_of_the_en_layout() {
        // 20000 samples at 0.05 m, k = 5 → 19995 slopes; 50 segments, the last with 395.
        let rs: Vec<f64> = (0..19995).map(|i| (i / 400) as f64).collect();
        let seg = segments(&rs, 0.05, 20.0, 0.0, 1000.0).unwrap();
        assert_eq!(seg.len(), 50);
        assert!(seg[..49]
            .iter()
            .all(|s| s.slopes == 400 && s.rs_std_m_per_km == 0.0));
        assert_eq!(seg[49].slopes, 395);
        for (j, s) in seg.iter().enumerate() {
            assert_eq!(s.iri_m_per_km, j as f64);
            assert!((s.end_m - 20.0 * (j + 1) as f64).abs() < 1e-9);
        }
    }

    #[test]
    fn partial_last_segment_is_clipped_and_tenth_mile_works() {
        let rs = vec![1.0; 1000];
        let seg = segments(&rs, 0.25, TENTH_MILE_M, 100.0, 350.0).unwrap();
        assert_eq!(seg.len(), 2);
        assert_eq!(seg[0].slopes, 644); // ceil(160.9344/0.25)
        assert_eq!(seg[1].slopes, 356);
        assert_eq!(seg[1].end_m, 350.0);
        assert!(segments(&rs, 0.25, 0.0, 0.0, 1.0).is_err());
        assert!(matches!(
            segments(&rs, 0.25, 1e-300, 0.0, 1.0),
            Err(IriError::SegmentShorterThanInterval { .. })
        ));
    }

    #[test]
    fn cumulative_is_running_mean() {
        assert_eq!(cumulative(&[2.0, 4.0, 0.0]), vec![2.0, 3.0, 2.0]);
    }
}
