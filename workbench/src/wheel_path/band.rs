//! Scan beams to points in the level cross-section and their average over a wheel path's band.
//!
//! Frames (vehicle x forward, y left, z up; README of samples/scenes; docs/mounting.md): the
//! scanner's calibrated mount turns device angle θ into a body-frame point (a down-facing
//! LMS400 turned 180° about x has its device 90° beam straight down, θ at
//! `(y, z) = (r cos θ, −r sin θ)` from its optical centre). The body rolls by φ (left side up
//! positive) about the reference point (road under the frame centre, plus heave), so a body
//! point `(y_b, z_b)` sits at `(y_b cos φ − z_b sin φ, y_b sin φ + z_b cos φ)` in the level
//! frame that moves with the vehicle.

use roadscan::monitor::cartesian::Transform2;

/// A band along the road in which the points are averaged into one profile line.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSpec {
    pub name: String,
    /// Centre, left of the vehicle centre line, m (left wheel path ≈ +track/2).
    pub offset_m: f64,
    /// Width of the band, m.
    pub width_m: f64,
}

/// The road point a beam hit, in the level frame relative to the reference point, m.
/// `from_scanner` is the scanner's calibrated mount (`vehicle_from_scanner`).
pub fn beam_point(
    range_m: f64,
    device_deg: f64,
    from_scanner: &Transform2,
    roll_rad: f64,
) -> (f64, f64) {
    let (st, ct) = device_deg.to_radians().sin_cos();
    let (yb, zb) = from_scanner.apply(range_m * ct, range_m * st);
    let (sr, cr) = roll_rad.sin_cos();
    (yb * cr - zb * sr, yb * sr + zb * cr)
}

/// Mean height of the points whose lateral position lies in `[centre − w/2, centre + w/2]`,
/// `None` with fewer than `min_points` there (a dropout).
pub fn band_average(points: &[(f64, f64)], path: &PathSpec, min_points: usize) -> Option<f64> {
    let (lo, hi) = (
        path.offset_m - path.width_m / 2.0,
        path.offset_m + path.width_m / 2.0,
    );
    let (mut sum, mut n) = (0.0, 0usize);
    for &(y, z) in points {
        if (lo..=hi).contains(&y) {
            sum += z;
            n += 1;
        }
    }
    (n >= min_points.max(1)).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::monitor::cartesian::{mounting_from_roll, vehicle_from_scanner};

    /// A down-facing LMS400 on the thesis frame.
    const Y_M: f64 = -0.324;
    const Z_M: f64 = 2.2665;

    fn down() -> Transform2 {
        vehicle_from_scanner(&mounting_from_roll(Y_M, Z_M, 180.0))
    }

    #[test]
    fn the_90_degree_beam_hits_the_road_straight_below() {
        let (y, z) = beam_point(2.2665, 90.0, &down(), 0.0);
        assert!((y + 0.324).abs() < 1e-12 && z.abs() < 1e-12);
        // 45° to the left over a flat road at rest: range h·√2, hit h to the left.
        let (y, z) = beam_point(2.2665 * 2f64.sqrt(), 45.0, &down(), 0.0);
        assert!((y - (2.2665 - 0.324)).abs() < 1e-12 && z.abs() < 1e-9);
    }

    #[test]
    fn a_rolled_body_over_a_flat_road_still_sees_height_zero() {
        // Body rolled by φ about the reference point on a flat road: the scanner's centre is
        // at R(φ)·(y, z); a beam that hits the road at level height 0 must come back at 0.
        let phi: f64 = 0.02;
        let (sy, sz) = (
            Y_M * phi.cos() - Z_M * phi.sin(),
            Y_M * phi.sin() + Z_M * phi.cos(),
        );
        for device in [60.0f64, 90.0, 120.0] {
            // Beam direction in the level frame: (cos θ, −sin θ) rotated by φ.
            let t = device.to_radians();
            let (dy, dz) = (
                t.cos() * phi.cos() + t.sin() * phi.sin(),
                t.cos() * phi.sin() - t.sin() * phi.cos(),
            );
            let r = -sz / dz;
            let (y, z) = beam_point(r, device, &down(), phi);
            assert!(z.abs() < 1e-12, "{device}: {z}");
            assert!((y - (sy + r * dy)).abs() < 1e-12);
        }
    }

    #[test]
    fn band_average_takes_only_the_band_and_flags_too_few_points() {
        let pts: Vec<(f64, f64)> = (0..100).map(|i| (i as f64 * 0.02, i as f64)).collect();
        let path = PathSpec {
            name: "l".into(),
            offset_m: 1.0,
            width_m: 0.1,
        };
        // y in [0.95, 1.05]: i = 48…52 (0.96 … 1.04), mean 50.
        assert_eq!(band_average(&pts, &path, 3), Some(50.0));
        assert_eq!(band_average(&pts, &path, 6), None);
        assert_eq!(band_average(&[], &path, 1), None);
    }
}
