//! Continuous IRI over a sliding base length, and localised-roughness spans above a threshold.
//!
//! ProVAL "Short Continuous" / FHWA smoothness specifications (shared/reference/iri.md §8): the
//! RS series of the one continuous run is averaged over a window of fixed length that slides
//! along the profile; stretches where that average exceeds a threshold are flagged.

use super::IriError;

/// Base length of short-continuous IRI, m: 25 ft (FHWA HMA specification, Iowa ALR).
pub const SHORT_CONTINUOUS_BASE_M: f64 = 7.62;
/// Example localised-roughness threshold, in/mi (ProVAL Smoothness Assurance example).
pub const EXAMPLE_THRESHOLD_IN_PER_MI: f64 = 90.0;

/// Mean RS of one window position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Window start, m.
    pub start_m: f64,
    /// Window end, m.
    pub end_m: f64,
    /// Mean RS over the window, m/km.
    pub iri_m_per_km: f64,
}

/// A stretch whose continuous IRI is above the threshold throughout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoughSpan {
    /// Start of the first window above the threshold, m.
    pub start_m: f64,
    /// End of the last window above the threshold, m.
    pub end_m: f64,
    /// Highest continuous IRI inside the span, m/km.
    pub peak_m_per_km: f64,
}

/// Continuous IRI: mean RS over `base_m`, evaluated every `step_m` (rounded to whole samples,
/// at least one). Window positions are labelled from `origin_m` by their trailing samples.
pub fn continuous(
    rs: &[f64],
    dx_m: f64,
    base_m: f64,
    step_m: f64,
    origin_m: f64,
) -> Result<Vec<Window>, IriError> {
    if !(base_m.is_finite() && base_m > 0.0 && step_m.is_finite() && step_m > 0.0) {
        return Err(IriError::BadSegmentLength {
            length_m: if base_m > 0.0 { step_m } else { base_m },
        });
    }
    let w = ((base_m / dx_m).round() as usize).max(1);
    let step = ((step_m / dx_m).round() as usize).max(1);
    if rs.len() < w {
        return Ok(Vec::new());
    }
    // Prefix sums keep every window O(1).
    let mut prefix = Vec::with_capacity(rs.len() + 1);
    prefix.push(0.0);
    let mut acc = 0.0;
    for r in rs {
        acc += r;
        prefix.push(acc);
    }
    Ok((0..=rs.len() - w)
        .step_by(step)
        .filter_map(|i| {
            let sum = prefix.get(i + w)? - prefix.get(i)?;
            Some(Window {
                start_m: origin_m + i as f64 * dx_m,
                end_m: origin_m + (i + w) as f64 * dx_m,
                iri_m_per_km: sum / w as f64,
            })
        })
        .collect())
}

/// Merges consecutive windows above `threshold_m_per_km` into spans.
#[must_use]
pub fn localised_roughness(windows: &[Window], threshold_m_per_km: f64) -> Vec<RoughSpan> {
    let mut spans: Vec<RoughSpan> = Vec::new();
    let mut open = false;
    for w in windows {
        if w.iri_m_per_km > threshold_m_per_km {
            match spans.last_mut() {
                Some(span) if open => {
                    span.end_m = w.end_m;
                    span.peak_m_per_km = span.peak_m_per_km.max(w.iri_m_per_km);
                }
                _ => spans.push(RoughSpan {
                    start_m: w.start_m,
                    end_m: w.end_m,
                    peak_m_per_km: w.iri_m_per_km,
                }),
            }
            open = true;
        } else {
            open = false;
        }
    }
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_mean_and_flags() {
        let mut rs = vec![1.0; 100];
        for r in &mut rs[40..50] {
            *r = 11.0;
        }
        let win = continuous(&rs, 0.5, 5.0, 0.5, 0.0).unwrap();
        assert_eq!(win.len(), 91);
        assert_eq!(win[0].iri_m_per_km, 1.0);
        assert_eq!(win[40].iri_m_per_km, 11.0);
        assert_eq!(win[35].iri_m_per_km, 6.0);
        let spans = localised_roughness(&win, 5.0);
        assert_eq!(spans.len(), 1);
        assert_eq!(spans[0].start_m, 0.5 * 35.0);
        assert_eq!(spans[0].end_m, 0.5 * (45.0 + 10.0));
        assert_eq!(spans[0].peak_m_per_km, 11.0);
        assert!(continuous(&rs, 0.5, 0.0, 1.0, 0.0).is_err());
        assert!(continuous(&rs[..3], 0.5, 5.0, 1.0, 0.0).unwrap().is_empty());
    }
}
