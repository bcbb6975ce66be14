//! Where the camera is and which way it looks: the vehicle's pose composed with the mount.
//!
//! Camera optical frame (pinhole, Hartley & Zisserman §6.1): x right, y down, z forward.
//! `vehicle_from_camera = Rz(yaw)·Ry(pitch)·Rx(roll)·C0` (the camera contract), where C0 maps
//! the optical axes onto the vehicle's at zero angles: camera x = vehicle −y, camera y =
//! vehicle −z, camera z = vehicle +x. `enu_from_vehicle` is the trajectory's
//! `Rz(yaw)·Ry(pitch)·Rx(roll)` (`sim::vehicle`).

use super::spec::CameraSpec;
use crate::sim::vehicle::{rotation, VehicleState};

/// Row-major 3×3 rotation.
pub type Mat3 = [[f64; 3]; 3];

/// C0: the optical axes in the vehicle frame at zero mount angles (columns: camera x, y, z).
pub const VEHICLE_FROM_OPTICAL_ZERO: Mat3 = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];

/// The camera's pose in the local ENU frame at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Optical centre, east/north/up, m (the truth trajectory's frame).
    pub position_enu_m: [f64; 3],
    /// `enu_from_camera` (columns: the optical x, y, z axes in ENU).
    pub enu_from_camera: Mat3,
}

/// `a·b`.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// `m·v`.
pub fn apply(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `mᵀ`.
pub fn transpose(m: &Mat3) -> Mat3 {
    [0, 1, 2].map(|i| [m[0][i], m[1][i], m[2][i]])
}

/// `vehicle_from_camera` of the mount.
pub fn vehicle_from_camera(spec: &CameraSpec) -> Mat3 {
    let r = rotation(
        spec.roll_deg.to_radians(),
        spec.pitch_deg.to_radians(),
        spec.yaw_deg.to_radians(),
    );
    mul(&r, &VEHICLE_FROM_OPTICAL_ZERO)
}

/// The camera's pose when the vehicle is at `state`.
pub fn camera_pose(state: &VehicleState, spec: &CameraSpec) -> CameraPose {
    let enu_from_vehicle = state.world_from_vehicle();
    let lever = apply(&enu_from_vehicle, [spec.x_m, spec.y_m, spec.z_m]);
    let p = state.position_enu_m;
    CameraPose {
        position_enu_m: [p[0] + lever[0], p[1] + lever[1], p[2] + lever[2]],
        enu_from_camera: mul(&enu_from_vehicle, &vehicle_from_camera(spec)),
    }
}

/// The camera's attitude in the mount's convention against the local level frame:
/// `enu_from_camera = Rz(90° − heading)·Ry(pitch)·Rx(roll)·C0`. Returns `(heading_deg
/// clockwise from north of the optical axis in [0, 360), pitch_deg (> 0 looks down),
/// roll_deg)`.
pub fn heading_pitch_roll_deg(pose: &CameraPose) -> (f64, f64, f64) {
    // M = enu_from_camera·C0ᵀ = Rz·Ry·Rx: the ZYX Euler angles of a vehicle-like frame.
    let m = mul(
        &pose.enu_from_camera,
        &transpose(&VEHICLE_FROM_OPTICAL_ZERO),
    );
    let pitch = (-m[2][0]).clamp(-1.0, 1.0).asin();
    let roll = m[2][1].atan2(m[2][2]);
    let yaw = m[1][0].atan2(m[0][0]);
    let heading = (90.0 - yaw.to_degrees()).rem_euclid(360.0);
    (heading, pitch.to_degrees(), roll.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_level_vehicle_heading_north_with_a_15_degree_camera_looks_north_and_down() {
        let spec = CameraSpec::default();
        // ENU yaw 90° = heading north.
        let state = VehicleState {
            yaw_rad: std::f64::consts::FRAC_PI_2,
            ..VehicleState::default()
        };
        let pose = camera_pose(&state, &spec);
        // The optical axis (camera z) points north and 15° down.
        let z = [0, 1, 2].map(|i| pose.enu_from_camera[i][2]);
        let p = 15.0_f64.to_radians();
        assert!(z[0].abs() < 1e-12 && (z[1] - p.cos()).abs() < 1e-12);
        assert!((z[2] + p.sin()).abs() < 1e-12);
        // Camera x (image right) points east, the mount 1.8 m ahead puts it 1.8 m north.
        assert!((pose.enu_from_camera[0][0] - 1.0).abs() < 1e-12);
        assert!((pose.position_enu_m[1] - 1.8).abs() < 1e-12);
        assert!((pose.position_enu_m[2] - 1.5).abs() < 1e-12);
        let (h, pitch, roll) = heading_pitch_roll_deg(&pose);
        assert!((h - 0.0).abs() < 1e-9 || (h - 360.0).abs() < 1e-9, "{h}");
        assert!((pitch - 15.0).abs() < 1e-9 && roll.abs() < 1e-9);
    }
}
