//! Beam-direction tables: the trigonometry of Algorithm 1 once per scanner layout, not per scan.
//!
//! A scanner's beams sit at fixed device angles (`start + i·step`, from its configuration
//! [SICK LMS1xx telegram listing, `LMDscandata` start angle and angular step]) and a fixed
//! mount, so the sine and cosine of each beam's device angle and of its vehicle-frame
//! direction are the same for every scan of a run. [`BeamTable`] computes them once per
//! (mount, start angle, step, beam count) and hands them out while these stay the same; a
//! reconfigured scanner (another start, step or resolution) rebuilds it.
//!
//! Every entry is exactly what [`beam`] computes directly, so a table-driven point is
//! bit-for-bit the direct one (the unit tests check both against plain trigonometry).

use super::cartesian::Transform2;

/// One beam's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// `cos α`, `sin α` of the device angle `α`: the point is `(r cos α, r sin α)` in the
    /// scanner's plane [thesis §4.2, Algorithm 1].
    pub device_cos: f64,
    pub device_sin: f64,
    /// Vehicle-frame direction, degrees in [0, 360), as [`super::cartesian::ScanPoint`] keeps
    /// it (single precision).
    pub direction_deg: f32,
    /// `cos`, `sin` of that stored direction (of the `f32` value, so a consumer that starts
    /// from `ScanPoint::direction_deg` gets the same numbers).
    pub direction_cos: f64,
    pub direction_sin: f64,
}

/// The beam at device angle `device_deg` of a scanner mounted as `t`, by direct
/// trigonometry.
pub fn beam(t: &Transform2, device_deg: f64) -> Beam {
    let (device_sin, device_cos) = device_deg.to_radians().sin_cos();
    let direction_deg = t.beam_direction_deg(device_deg) as f32;
    let (direction_sin, direction_cos) = f64::from(direction_deg).to_radians().sin_cos();
    Beam {
        device_cos,
        device_sin,
        direction_deg,
        direction_cos,
        direction_sin,
    }
}

/// Device angle of beam `i`, degrees: `start + i·step`.
pub fn device_deg(start_deg: f64, step_deg: f64, i: usize) -> f64 {
    start_deg + i as f64 * step_deg
}

/// What a table was built for.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout {
    transform: Transform2,
    /// Bit patterns, so that the same configuration is recognised exactly (and NaN is no key).
    start_bits: u64,
    step_bits: u64,
    beams: usize,
}

/// The beams of the last scanner layout asked for; rebuilt when the layout changes.
#[derive(Debug, Clone, Default)]
pub struct BeamTable {
    layout: Option<Layout>,
    beams: Vec<Beam>,
    rebuilds: u64,
}

impl BeamTable {
    /// The `beams` beams from `start_deg` by `step_deg` of a scanner mounted as `t`.
    pub fn get(&mut self, t: &Transform2, start_deg: f64, step_deg: f64, beams: usize) -> &[Beam] {
        let layout = Layout {
            transform: *t,
            start_bits: start_deg.to_bits(),
            step_bits: step_deg.to_bits(),
            beams,
        };
        if self.layout != Some(layout) {
            self.beams.clear();
            self.beams
                .extend((0..beams).map(|i| beam(t, device_deg(start_deg, step_deg, i))));
            self.layout = Some(layout);
            self.rebuilds += 1;
        }
        &self.beams
    }

    /// How often the table was (re)computed: once per layout met.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::cartesian::{
        to_vehicle, to_vehicle_with, vehicle_from_scanner, Mounting, PolarScan,
    };
    use crate::monitor::ground::SplitMix64;

    fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn random_mount(rng: &mut SplitMix64) -> Mounting {
        Mounting {
            lateral_m: uniform(rng, -1.5, 1.5),
            height_m: uniform(rng, 0.3, 3.5),
            rotation_deg: uniform(rng, -400.0, 400.0),
            mirrored: rng.below(2) == 1,
        }
    }

    #[test]
    fn table_driven_points_equal_direct_trigonometry_for_random_mounts_and_angles() {
        let mut rng = SplitMix64::new(0xBEA5);
        let mut table = BeamTable::default();
        let (mut direct, mut tabled) = (Vec::new(), Vec::new());
        for _ in 0..200 {
            let m = random_mount(&mut rng);
            let t = vehicle_from_scanner(&m);
            let start = uniform(&mut rng, -180.0, 180.0);
            let step = [0.1667, 0.25, 0.3333, 0.5, 1.0][rng.below(5)] * [1.0, -1.0][rng.below(2)];
            let n = 1 + rng.below(1200);
            let ranges: Vec<f32> = (0..n)
                .map(|_| match rng.below(8) {
                    0 => 0.0,
                    1 => f32::NAN,
                    _ => uniform(&mut rng, 0.05, 80.0) as f32,
                })
                .collect();
            let rem: Vec<f32> = (0..n).map(|_| uniform(&mut rng, 0.0, 1.0) as f32).collect();
            let scan = PolarScan {
                start_angle_deg: start,
                step_deg: step,
                ranges_m: &ranges,
                remission: &rem,
            };
            to_vehicle(&scan, &t, &mut direct);
            to_vehicle_with(&scan, &t, &mut table, &mut tabled);
            assert_eq!(direct, tabled, "bit for bit");
            // Against the textbook form: rotate (r cos α, ±r sin α) by the mount, shift.
            let rot = m.rotation_deg.to_radians();
            let hand = if m.mirrored { -1.0 } else { 1.0 };
            let (oy, oz) = (m.lateral_m, m.height_m);
            for p in &tabled {
                let a = (start + f64::from(p.index) * step).to_radians();
                let r = f64::from(p.range_m);
                let phi = rot + hand * a;
                assert!((p.y_m - (oy + r * phi.cos())).abs() < 1e-9, "{p:?}");
                assert!((p.z_m - (oz + r * phi.sin())).abs() < 1e-9, "{p:?}");
                let dir = f64::from(p.direction_deg).to_radians();
                assert!((p.direction_cos - dir.cos()).abs() < 1e-15);
                assert!((p.direction_sin - dir.sin()).abs() < 1e-15);
                let want = phi.to_degrees().rem_euclid(360.0);
                let diff = (f64::from(p.direction_deg) - want).abs();
                assert!(diff.min(360.0 - diff) < 1e-4, "{} {want}", p.direction_deg);
            }
        }
    }

    #[test]
    fn the_table_is_built_once_per_layout() {
        let t = vehicle_from_scanner(&Mounting {
            lateral_m: 0.3,
            height_m: 2.3,
            rotation_deg: 188.0,
            mirrored: true,
        });
        let mut table = BeamTable::default();
        for _ in 0..50 {
            assert_eq!(table.get(&t, -45.0, 0.5, 541).len(), 541);
        }
        assert_eq!(table.rebuilds(), 1);
        // A reconfigured scanner (finer step) and another mount each rebuild it.
        assert_eq!(table.get(&t, -45.0, 0.25, 1081).len(), 1081);
        let other = vehicle_from_scanner(&Mounting {
            rotation_deg: 0.0,
            ..Mounting {
                lateral_m: 0.3,
                height_m: 2.3,
                rotation_deg: 188.0,
                mirrored: true,
            }
        });
        let b = table.get(&other, -45.0, 0.25, 1081)[0];
        assert_eq!(table.rebuilds(), 3);
        assert_eq!(b, beam(&other, -45.0));
    }
}
