//! Irregularly spaced profile points to uniformly spaced pieces: points are averaged in bins
//! of one interval around each grid node (`x_j = j·dx` from the distance origin, so every
//! piece and every path share one grid); a bin left empty between two points no further apart
//! than `max_gap_m` is interpolated linearly and counted; a longer stretch without points
//! ends the piece (a gap, reported), so a dropout is never bridged silently.

/// One continuous stretch of a uniformly sampled profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Distance of the first sample, m.
    pub start_m: f64,
    pub interval_m: f64,
    pub heights_m: Vec<f64>,
    /// Samples interpolated across short holes (≤ `max_gap_m`), not measured.
    pub filled: usize,
}

impl Piece {
    pub fn end_m(&self) -> f64 {
        self.start_m + self.heights_m.len().saturating_sub(1) as f64 * self.interval_m
    }
}

/// A stretch without usable points longer than the allowed gap, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    pub from_m: f64,
    pub to_m: f64,
}

/// Splits `points` (distance m, height m, in distance order; `None` = dropout) into pieces at
/// every gap longer than `max_gap_m` and resamples each to `interval_m`.
pub fn resample(
    points: &[(f64, Option<f64>)],
    interval_m: f64,
    max_gap_m: f64,
) -> (Vec<Piece>, Vec<Gap>) {
    let (mut pieces, mut gaps) = (Vec::new(), Vec::new());
    // Bins of the current piece: (grid index, sum, count).
    let mut bins: Vec<(i64, f64, usize)> = Vec::new();
    let mut last_x: Option<f64> = None;
    for &(x, z) in points {
        let Some(z) = z.filter(|z| z.is_finite()) else {
            continue;
        };
        if !x.is_finite() {
            continue;
        }
        if let Some(lx) = last_x {
            if x - lx > max_gap_m {
                gaps.push(Gap {
                    from_m: lx,
                    to_m: x,
                });
                pieces.extend(finish(&bins, interval_m));
                bins.clear();
            }
        }
        last_x = Some(x);
        let j = (x / interval_m + 0.5).floor() as i64;
        match bins.last_mut() {
            Some(b) if b.0 == j => {
                b.1 += z;
                b.2 += 1;
            }
            // Distance standing still or stepping back by a tick: same or earlier bin.
            Some(b) if b.0 > j => {
                b.1 += z;
                b.2 += 1;
            }
            _ => bins.push((j, z, 1)),
        }
    }
    pieces.extend(finish(&bins, interval_m));
    (pieces, gaps)
}

fn finish(bins: &[(i64, f64, usize)], dx: f64) -> Option<Piece> {
    let (first, last) = (bins.first()?, bins.last()?);
    let mut heights = Vec::with_capacity((last.0 - first.0 + 1) as usize);
    let mut filled = 0;
    for w in bins.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (za, zb) = (a.1 / a.2 as f64, b.1 / b.2 as f64);
        heights.push(za);
        let steps = b.0 - a.0;
        for k in 1..steps {
            heights.push(za + (zb - za) * k as f64 / steps as f64);
            filled += 1;
        }
    }
    heights.push(last.1 / last.2 as f64);
    Some(Piece {
        start_m: first.0 as f64 * dx,
        interval_m: dx,
        heights_m: heights,
        filled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn irregular_points_on_a_line_resample_onto_the_line() {
        // Spacings cycling 0.084, 0.12, 0.174 m (the thesis' range) on z = 0.01·x.
        let mut x = 0.0;
        let mut pts = Vec::new();
        for i in 0..600 {
            pts.push((x, Some(0.01 * x)));
            x += [0.084, 0.12, 0.174][i % 3];
        }
        let (pieces, gaps) = resample(&pts, 0.1, 0.25);
        assert!(gaps.is_empty());
        assert_eq!(pieces.len(), 1);
        let p = &pieces[0];
        assert!(p.filled > 0, "0.174 m steps leave empty 0.1 m bins");
        // Bin means are within half an interval of the node; the line stays within 0.01·0.05.
        for (j, z) in p.heights_m.iter().enumerate() {
            let xj = p.start_m + j as f64 * 0.1;
            assert!(
                (z - 0.01 * xj).abs() <= 0.01 * 0.05 + 1e-12,
                "{j}: {z} vs {xj}"
            );
        }
    }

    #[test]
    fn bins_average_their_points() {
        let pts = [
            (0.0, Some(1.0)),
            (0.04, Some(3.0)),
            (0.1, Some(5.0)),
            (0.12, Some(7.0)),
        ];
        let (p, _) = resample(&pts, 0.1, 1.0);
        assert_eq!(p[0].heights_m, vec![2.0, 6.0]);
        assert_eq!(p[0].start_m, 0.0);
    }

    #[test]
    fn a_dropout_longer_than_the_gap_splits_and_is_reported() {
        let mut pts: Vec<(f64, Option<f64>)> =
            (0..100).map(|i| (i as f64 * 0.05, Some(0.0))).collect();
        // 5.0 … 6.0 m: the band saw nothing (dropouts), then the road again.
        pts.extend((100..120).map(|i| (i as f64 * 0.05, None)));
        pts.extend((120..200).map(|i| (i as f64 * 0.05, Some(1.0))));
        let (pieces, gaps) = resample(&pts, 0.1, 0.3);
        assert_eq!(pieces.len(), 2);
        assert_eq!(gaps.len(), 1);
        assert!((gaps[0].from_m - 4.95).abs() < 1e-9 && (gaps[0].to_m - 6.0).abs() < 1e-9);
        // Never bridged: the second piece starts after the gap, at its own height.
        assert!((pieces[1].start_m - 6.0).abs() < 1e-9);
        assert!(pieces[0].heights_m.iter().all(|&z| z == 0.0));
        assert!(pieces[1].heights_m.iter().all(|&z| z == 1.0));
        // A short hole is filled and counted instead.
        let (p, g) = resample(&pts, 0.1, 2.0);
        assert_eq!((p.len(), g.len()), (1, 0));
        assert!(p[0].filled >= 9);
    }
}
