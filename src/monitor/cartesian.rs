//! Algorithm 1 of the thesis: polar scanner measurements to Cartesian points of the vehicle.
//!
//! The scanner measures a range `r` at device angle `α`; in its own plane the point is
//! `(r cos α, r sin α)` [thesis §4.2, Algorithm 1]. The mounting (from configuration, never
//! code) turns and shifts that into the vehicle's cross-section frame:
//!
//! ```text
//!        z (up, m above the road surface under the vehicle at rest)
//!        ▲
//!        │   scanner at (lateral_m, height_m), its 0° beam turned rotation_deg from +y
//!  ──────┼──────► y (lateral, m, positive to the vehicle's left: ISO 8855 vehicle axes)
//! ```
//!
//! A scanner whose angles run clockwise in this frame (mounted looking the other way along the
//! road) is `mirrored`: its device angle `α` becomes `−α` before the rotation.

use serde::{Deserialize, Serialize};

use super::beams::{self, Beam, BeamTable};

/// Where a scanner sits on the vehicle and how it is turned (scan plane = cross-section).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mounting {
    /// Lateral position of the optical centre, m.
    pub lateral_m: f64,
    /// Height of the optical centre above the road at rest, m.
    pub height_m: f64,
    /// Vehicle-frame angle of the device's 0° beam, degrees from +y towards +z (0 = upright).
    pub rotation_deg: f64,
    /// Device angles run clockwise in the vehicle frame (scanner looking the other way).
    #[serde(default)]
    pub mirrored: bool,
}

/// A scanner's mounting from its calibration (docs/mounting.md): optical centre at `y_m` (left
/// of the vehicle's centre line) and `z_m` (above the road), rolled `roll_deg` about the
/// direction of travel (right-handed about +x forward, so positive turns the scanner's top to
/// the vehicle's right; 0 = device 90° straight up). A SICK scanner sweeps counter-clockwise
/// seen from its connector side; mounted as on the frame (connector to the rear) upright, its
/// device 0° points to the vehicle's right and its angles run clockwise in this frame: the
/// mount is `mirrored` with its 0° beam at 180° + roll.
pub fn mounting_from_roll(y_m: f64, z_m: f64, roll_deg: f64) -> Mounting {
    Mounting {
        lateral_m: y_m,
        height_m: z_m,
        rotation_deg: (180.0 + roll_deg).rem_euclid(360.0),
        mirrored: true,
    }
}

/// A rigid 2-D transform of the cross-section: rotation then translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform2 {
    cos: f64,
    sin: f64,
    /// Vehicle-frame angle of the device's 0° beam, degrees.
    rotation_deg: f64,
    /// −1 for a mirrored scanner, else +1.
    handedness: f64,
    ty_m: f64,
    tz_m: f64,
}

impl Transform2 {
    /// `point_in_vehicle = vehicle_from_scanner * point_in_scanner`.
    pub fn apply(&self, y_m: f64, z_m: f64) -> (f64, f64) {
        let z_m = z_m * self.handedness;
        (
            self.cos * y_m - self.sin * z_m + self.ty_m,
            self.sin * y_m + self.cos * z_m + self.tz_m,
        )
    }

    /// Vehicle-frame direction of a beam at `device_deg`, degrees in [0, 360).
    pub fn beam_direction_deg(&self, device_deg: f64) -> f64 {
        (self.rotation_deg + self.handedness * device_deg).rem_euclid(360.0)
    }

    /// The scanner's optical centre in the vehicle frame, m.
    pub fn origin(&self) -> (f64, f64) {
        (self.ty_m, self.tz_m)
    }
}

/// The transform from the scanner's plane to the vehicle's cross-section.
pub fn vehicle_from_scanner(mounting: &Mounting) -> Transform2 {
    let (sin, cos) = mounting.rotation_deg.to_radians().sin_cos();
    Transform2 {
        cos,
        sin,
        rotation_deg: mounting.rotation_deg,
        handedness: if mounting.mirrored { -1.0 } else { 1.0 },
        ty_m: mounting.lateral_m,
        tz_m: mounting.height_m,
    }
}

/// One scan in polar form, as the scanner sent it (ranges in m, `None`-like when ≤ 0).
#[derive(Debug, Clone, Copy)]
pub struct PolarScan<'a> {
    /// Device angle of the first beam, degrees.
    pub start_angle_deg: f64,
    /// Angle between beams, degrees.
    pub step_deg: f64,
    /// Range per beam, m; 0 or negative means no echo (LMS1xx sends 0) [SICK telegram listing].
    pub ranges_m: &'a [f32],
    /// Remission per beam, 0…1 (raw value over the channel's full scale); may be empty.
    pub remission: &'a [f32],
}

/// One valid measurement in the vehicle frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    /// Beam index in the scan.
    pub index: u32,
    /// Lateral position, m.
    pub y_m: f64,
    /// Height, m.
    pub z_m: f64,
    /// Remission 0…1; `NaN` when the scan has no remission channel.
    pub remission: f32,
    /// Range, m.
    pub range_m: f32,
    /// Vehicle-frame beam direction, degrees in [0, 360) (270 = straight down).
    pub direction_deg: f32,
    /// `cos`, `sin` of `direction_deg` (from the beam table, [`super::beams`]): the unit
    /// vector along the beam, needed per point by the spot and stripe corrections.
    pub direction_cos: f64,
    pub direction_sin: f64,
}

impl Default for ScanPoint {
    fn default() -> Self {
        Self {
            index: 0,
            y_m: 0.0,
            z_m: 0.0,
            remission: 0.0,
            range_m: 0.0,
            direction_deg: 0.0,
            direction_cos: 1.0,
            direction_sin: 0.0,
        }
    }
}

impl ScanPoint {
    /// The point of beam `index` at `range_m` along `beam` from the scanner mounted as `t`.
    pub fn on_beam(index: u32, range_m: f32, remission: f32, beam: &Beam, t: &Transform2) -> Self {
        let r64 = f64::from(range_m);
        let (y_m, z_m) = t.apply(r64 * beam.device_cos, r64 * beam.device_sin);
        Self {
            index,
            y_m,
            z_m,
            remission,
            range_m,
            direction_deg: beam.direction_deg,
            direction_cos: beam.direction_cos,
            direction_sin: beam.direction_sin,
        }
    }
}

/// Algorithm 1: every beam with an echo, in the vehicle frame, appended to `out` (cleared
/// first, so a caller's buffer is reused and nothing is allocated once it is warm). Computes
/// each beam's trigonometry; [`to_vehicle_with`] takes it from a table instead.
pub fn to_vehicle(
    scan: &PolarScan<'_>,
    vehicle_from_scanner: &Transform2,
    out: &mut Vec<ScanPoint>,
) {
    out.clear();
    for (i, &r) in scan.ranges_m.iter().enumerate() {
        if !(r > 0.0 && r.is_finite()) {
            continue;
        }
        let b = beams::beam(
            vehicle_from_scanner,
            beams::device_deg(scan.start_angle_deg, scan.step_deg, i),
        );
        let rem = scan.remission.get(i).copied().unwrap_or(f32::NAN);
        out.push(ScanPoint::on_beam(
            i as u32,
            r,
            rem,
            &b,
            vehicle_from_scanner,
        ));
    }
}

/// [`to_vehicle`] with the beams' trigonometry from `table` (computed once per scanner
/// layout): the same points, bit for bit.
pub fn to_vehicle_with(
    scan: &PolarScan<'_>,
    vehicle_from_scanner: &Transform2,
    table: &mut BeamTable,
    out: &mut Vec<ScanPoint>,
) {
    out.clear();
    let n = scan.ranges_m.len();
    let beams = table.get(vehicle_from_scanner, scan.start_angle_deg, scan.step_deg, n);
    for (i, (&r, b)) in scan.ranges_m.iter().zip(beams).enumerate() {
        if !(r > 0.0 && r.is_finite()) {
            continue;
        }
        let rem = scan.remission.get(i).copied().unwrap_or(f32::NAN);
        out.push(ScanPoint::on_beam(
            i as u32,
            r,
            rem,
            b,
            vehicle_from_scanner,
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UPRIGHT: Mounting = Mounting {
        lateral_m: 0.0,
        height_m: 2.3,
        rotation_deg: 0.0,
        mirrored: false,
    };

    #[test]
    fn algorithm_1_polar_to_cartesian_in_the_scanner_plane() {
        let t = vehicle_from_scanner(&Mounting {
            lateral_m: 0.0,
            height_m: 0.0,
            rotation_deg: 0.0,
            mirrored: false,
        });
        let ranges = [2.0_f32, 2.0, 2.0];
        let scan = PolarScan {
            start_angle_deg: -45.0,
            step_deg: 135.0,
            ranges_m: &ranges,
            remission: &[],
        };
        let mut out = Vec::new();
        to_vehicle(&scan, &t, &mut out);
        let s = std::f64::consts::FRAC_1_SQRT_2 * 2.0;
        assert!((out[0].y_m - s).abs() < 1e-9 && (out[0].z_m + s).abs() < 1e-9);
        assert!(out[1].y_m.abs() < 1e-9 && (out[1].z_m - 2.0).abs() < 1e-9);
        assert!((out[2].y_m + s).abs() < 1e-9 && (out[2].z_m + s).abs() < 1e-9);
        assert!(out[0].remission.is_nan());
    }

    #[test]
    fn upright_scanner_beam_at_minus_45_meets_the_road_2_3_m_aside() {
        let t = vehicle_from_scanner(&UPRIGHT);
        let r = (2.3_f64 * std::f64::consts::SQRT_2) as f32;
        let ranges = [r, 0.0];
        let rem = [0.5_f32, 0.9];
        let scan = PolarScan {
            start_angle_deg: -45.0,
            step_deg: 0.5,
            ranges_m: &ranges,
            remission: &rem,
        };
        let mut out = Vec::new();
        to_vehicle(&scan, &t, &mut out);
        assert_eq!(out.len(), 1, "the beam without echo is dropped");
        assert!((out[0].y_m - 2.3).abs() < 1e-6);
        assert!(out[0].z_m.abs() < 1e-6);
        assert_eq!(out[0].remission, 0.5);
        assert!((out[0].direction_deg - 315.0).abs() < 1e-4);
    }

    #[test]
    fn a_turned_and_shifted_mount_moves_points_rigidly() {
        let m = Mounting {
            lateral_m: 0.648,
            height_m: 2.2665,
            rotation_deg: 180.0,
            mirrored: false,
        };
        let t = vehicle_from_scanner(&m);
        // Turned upside down, device 90° points straight down: the road at 2.2665 m.
        let (y, z) = t.apply(0.0, 2.2665);
        assert!((y - 0.648).abs() < 1e-9 && z.abs() < 1e-9);
        assert_eq!(t.origin(), (0.648, 2.2665));
        assert!((t.beam_direction_deg(90.0) - 270.0).abs() < 1e-9);
    }

    #[test]
    fn rolled_98_deg_the_blind_sector_faces_left_and_device_0_looks_down() {
        let t = vehicle_from_scanner(&mounting_from_roll(0.324, 2.3, 98.0));
        // Roll 0 would put device 90° straight up; rolled 98° about +x it leans 98° right.
        assert!((t.beam_direction_deg(90.0) - 188.0).abs() < 1e-9);
        // Centre of the blind sector (device 270°): 8° above the horizontal, to the left.
        assert!((t.beam_direction_deg(270.0) - 8.0).abs() < 1e-9);
        // Device 8° points straight down: the road 2.3 m below the scanner.
        let (s, c) = 8f64.to_radians().sin_cos();
        let (y, z) = t.apply(2.3 * c, 2.3 * s);
        assert!((y - 0.324).abs() < 1e-9 && z.abs() < 1e-9, "{y} {z}");
        // Upright (roll 0): device 0° to the right (−y), as the emulator's Facing::Up.
        let up = vehicle_from_scanner(&mounting_from_roll(0.0, 2.3, 0.0));
        let (y, z) = up.apply(1.0, 0.0);
        assert!((y + 1.0).abs() < 1e-9 && (z - 2.3).abs() < 1e-9);
    }

    #[test]
    fn a_mirrored_scanner_sweeps_the_other_way() {
        let t = vehicle_from_scanner(&Mounting {
            mirrored: true,
            ..UPRIGHT
        });
        // Device −45° of a mirrored upright scanner points up-right: +45° in the vehicle.
        let (s, c) = (-45.0_f64).to_radians().sin_cos();
        let (y, z) = t.apply(c, s);
        assert!((y - c).abs() < 1e-9 && (z - 2.3 - c).abs() < 1e-9);
        assert!((t.beam_direction_deg(-45.0) - 45.0).abs() < 1e-9);
    }
}
