//! The LMS400's overhead echoes of one scan, kept as the scanner gave them.
//!
//! Under structures every LMS400 scan returns hundreds of overhead echoes (a 10-minute run
//! with 40 structures: 19 million). In the vehicle frame an echo takes 12 bytes (`y`, `h`,
//! beam); as the scanner gave it — beam index and raw range, 4 bytes — plus one shared table
//! of the scan's beam directions, a third. The vehicle-frame point is recomputed on demand by
//! the same arithmetic that selected it, so it is bit for bit the point it was.

use std::sync::Arc;

use roadscan::monitor::beams::{Beam, BeamTable};
use roadscan::monitor::cartesian::Transform2;
use roadscan::sensors::lms::lms400::LMS400_DISTANCE_SCALING_PER_M;
use roadscan::sensors::lms::Lms400Scan;

use crate::survey::{OverheadPoint, MIN_OVERHEAD_M};

/// How the scans of one scanner layout map to the vehicle frame: range scale, beam
/// directions and mount. Shared by every scan with that layout.
#[derive(Debug, PartialEq)]
pub struct ScanLayout {
    /// Metres per raw range unit (the telegram's distance scaling over
    /// [`LMS400_DISTANCE_SCALING_PER_M`]).
    scale_m: f64,
    beams: Vec<Beam>,
    /// Per beam, the vehicle-frame height gained per metre of range: the overhead test is
    /// one multiplication a beam, not the whole transform.
    rise: Vec<f64>,
    /// The height of the scanner's origin, m.
    origin_z_m: f64,
    vehicle_from_scanner: Transform2,
}

impl ScanLayout {
    /// The vehicle-frame `(y, z)` of beam `beam` at raw range `raw` (double precision, as
    /// the selection sees it); `None` without a valid range or for a beam the scan lacks.
    fn vehicle(&self, beam: u16, raw: u16) -> Option<(f64, f64)> {
        let b = self.beams.get(usize::from(beam))?;
        let r = (f64::from(raw) * self.scale_m) as f32;
        if !(r > 0.0 && r.is_finite()) {
            return None;
        }
        let r64 = f64::from(r);
        Some(
            self.vehicle_from_scanner
                .apply(r64 * b.device_cos, r64 * b.device_sin),
        )
    }

    /// Whether beam `beam` at raw range `raw` is an overhead echo (above [`MIN_OVERHEAD_M`]):
    /// the height as [`Self::vehicle`] gives it to within rounding, from the beam's rise.
    fn is_overhead(&self, beam: u16, raw: u16) -> bool {
        let Some(&rise) = self.rise.get(usize::from(beam)) else {
            return false;
        };
        let r = (f64::from(raw) * self.scale_m) as f32;
        r > 0.0 && r.is_finite() && self.origin_z_m + f64::from(r) * rise > MIN_OVERHEAD_M
    }

    /// The stored form of that point.
    fn point(&self, beam: u16, raw: u16) -> Option<OverheadPoint> {
        let (y_m, h_m) = self.vehicle(beam, raw)?;
        Some(OverheadPoint {
            y_m: y_m as f32,
            h_m: h_m as f32,
            beam,
        })
    }
}

/// The layouts met while reducing a batch: the scanner's angles and scaling do not change
/// within a run, so the beam table is computed once, not per scan.
#[derive(Debug, Default)]
pub struct LayoutCache {
    table: BeamTable,
    current: Option<Arc<ScanLayout>>,
}

impl LayoutCache {
    fn layout(&mut self, scan: &Lms400Scan, t: &Transform2) -> Arc<ScanLayout> {
        let scale_m = f64::from(scan.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M;
        let start_deg = f64::from(scan.start_angle_1e4deg) / 1e4;
        let step_deg = f64::from(scan.angular_step_1e4deg) / 1e4;
        let n = scan.distances.len();
        let before = self.table.rebuilds();
        self.table.get(t, start_deg, step_deg, n);
        let unchanged = self.table.rebuilds() == before;
        if let Some(c) = self
            .current
            .as_ref()
            .filter(|c| unchanged && c.scale_m.to_bits() == scale_m.to_bits() && c.beams.len() == n)
        {
            return Arc::clone(c);
        }
        let beams = self.table.get(t, start_deg, step_deg, n).to_vec();
        let origin_z_m = t.origin().1;
        let rise = beams
            .iter()
            .map(|b| t.apply(b.device_cos, b.device_sin).1 - origin_z_m)
            .collect();
        let layout = Arc::new(ScanLayout {
            scale_m,
            beams,
            rise,
            origin_z_m,
            vehicle_from_scanner: *t,
        });
        self.current = Some(Arc::clone(&layout));
        layout
    }
}

/// One scan's overhead echoes (Algorithm 1 with the beam directions of its layout).
#[derive(Debug, Clone, PartialEq)]
pub struct Echoes400 {
    layout: Arc<ScanLayout>,
    /// The first echo's beam, then the raw range of every beam from it to the last echo,
    /// 0 for a beam that is not one (a raw 0 is no echo, so never an overhead one). Under
    /// a structure the overhead echoes are one run of beams: 2 bytes an echo.
    span: Box<[u16]>,
}

impl Echoes400 {
    /// The echoes of `scan` above [`MIN_OVERHEAD_M`] for a scanner mounted as `t`.
    pub fn of_scan(scan: &Lms400Scan, cache: &mut LayoutCache, t: &Transform2) -> Self {
        let layout = cache.layout(scan, t);
        let d = &scan.distances;
        let overhead = |i: usize| layout.is_overhead(i as u16, d[i]);
        // Most scans of a run see no structure: find the span first, allocate only for it.
        let span = match (0..d.len()).find(|&i| overhead(i)) {
            Some(first) => {
                let last = (first..d.len())
                    .rev()
                    .find(|&i| overhead(i))
                    .unwrap_or(first);
                std::iter::once(first as u16)
                    .chain((first..=last).map(|i| if overhead(i) { d[i] } else { 0 }))
                    .collect()
            }
            None => Box::default(),
        };
        Self { layout, span }
    }

    /// Number of echoes.
    pub fn len(&self) -> usize {
        self.ranges().filter(|&(_, d)| d != 0).count()
    }

    pub fn is_empty(&self) -> bool {
        self.span.len() < 2
    }

    /// `(beam, raw range)` over the span.
    fn ranges(&self) -> impl Iterator<Item = (u16, u16)> + '_ {
        let first = self.span.first().copied().unwrap_or(0);
        let ranges = self.span.get(1..).unwrap_or_default();
        (first..).zip(ranges.iter().copied())
    }

    /// The echoes in the vehicle frame, in beam order.
    pub fn points(&self) -> impl Iterator<Item = OverheadPoint> + '_ {
        self.ranges()
            .filter(|&(_, d)| d != 0)
            .filter_map(|(beam, d)| self.layout.point(beam, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::monitor::cartesian::{
        mounting_from_roll, to_vehicle, vehicle_from_scanner, PolarScan,
    };

    fn scan(scaling: u16, start_1e4deg: i32, step_1e4deg: u16, n: u16) -> Lms400Scan {
        Lms400Scan {
            distance_scaling: scaling,
            start_angle_1e4deg: start_1e4deg,
            angular_step_1e4deg: step_1e4deg,
            format: roadscan::sensors::lms::Lms400Format::Distance,
            scan_frequency: 500,
            remission_scaling: 1,
            remission_start: 0,
            remission_end: 0,
            // Some zero ranges (no echo) among them.
            // Some zero ranges (no echo) and short ones (below the overhead: a sign passing
            // under) among them.
            distances: (0..n)
                .map(|i| match (i % 17, i % 23) {
                    (5, _) => 0,
                    (_, 7) => 150,
                    _ => 1_000 + 3 * i,
                })
                .collect(),
            remissions: Vec::new(),
            trailer: vec![0; 16],
        }
    }

    /// Algorithm 1 by direct trigonometry (`to_vehicle`), then the overhead selection.
    fn direct(scan: &Lms400Scan, t: &Transform2) -> Vec<OverheadPoint> {
        let scale = f64::from(scan.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M;
        let ranges: Vec<f32> = scan
            .distances
            .iter()
            .map(|&d| (f64::from(d) * scale) as f32)
            .collect();
        let mut pts = Vec::new();
        to_vehicle(
            &PolarScan {
                start_angle_deg: f64::from(scan.start_angle_1e4deg) / 1e4,
                step_deg: f64::from(scan.angular_step_1e4deg) / 1e4,
                ranges_m: &ranges,
                remission: &[],
            },
            t,
            &mut pts,
        );
        pts.iter()
            .filter(|p| p.z_m > MIN_OVERHEAD_M)
            .map(|p| OverheadPoint {
                y_m: p.y_m as f32,
                h_m: p.z_m as f32,
                beam: p.index as u16,
            })
            .collect()
    }

    #[test]
    fn stored_echoes_give_algorithm_1_exactly_across_layout_changes() {
        let mut cache = LayoutCache::default();
        let cases = [
            (-0.324, 2.2665, 1, 550_000, 2_500, 280),
            (-0.324, 2.2665, 1, 550_000, 2_500, 280),
            // Another scaling with the same angles: the cached layout must not be reused.
            (-0.324, 2.2665, 2, 550_000, 2_500, 280),
            (0.1, 1.9, 1, 600_000, 1_000, 600),
            (0.1, 1.9, 1, 600_000, 1_000, 599),
        ];
        for (lateral, height, scaling, start, step, n) in cases {
            let t = vehicle_from_scanner(&mounting_from_roll(lateral, height, 0.0));
            let s = scan(scaling, start, step, n);
            let want = direct(&s, &t);
            let got = Echoes400::of_scan(&s, &mut cache, &t);
            assert!(!want.is_empty());
            assert_eq!(got.len(), want.len());
            assert_eq!(got.points().collect::<Vec<_>>(), want);
        }
    }
}
