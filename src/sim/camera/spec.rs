//! The scene's `[camera]` table: image size, rate, pinhole intrinsics and the mount.

use serde::Deserialize;

use crate::calibration::{Camera, Mount};
use crate::sim::scene::{Scene, SceneError};

/// Default image width, px (the 800×600, an SVGA survey camera).
pub const DEFAULT_WIDTH_PX: u32 = 800;
/// Default image height, px.
pub const DEFAULT_HEIGHT_PX: u32 = 600;
/// Default frame rate, Hz (the lower end of the 10–24 Hz).
pub const DEFAULT_RATE_HZ: f64 = 10.0;
/// Default focal length, px: 560 px over 800 px is a 71° horizontal field of view (a
/// 4–6 mm lens on a 1/2.5" sensor), wide enough to see both lane lines from 3 m ahead.
pub const DEFAULT_FOCAL_PX: f64 = 560.0;
/// Default optical centre 1.8 m ahead of the vehicle's reference point (behind the
/// windscreen of a survey van whose reference point is mid-wheelbase), on the centre line.
pub const DEFAULT_X_M: f64 = 1.8;
/// Default height of the optical centre above the road, m (roof-line of a van's cab).
pub const DEFAULT_Z_M: f64 = 1.5;
/// Default down tilt, degrees: 15° puts the horizon 150 px below the top of a 600 px
/// image at 560 px focal length, so three quarters of the frame is road (features for VO).
pub const DEFAULT_PITCH_DEG: f64 = 15.0;
/// Frame rates the emulated camera runs at, Hz (issue 14: 10–24 Hz).
pub const RATE_RANGE_HZ: (f64, f64) = (10.0, 24.0);
/// Image sizes the renderer accepts, px per side (a 16×16 thumbnail … 4K UHD).
pub const SIZE_RANGE_PX: (u32, u32) = (16, 4096);

/// A scene's emulated camera. Every key is optional; an empty `[camera]` table is the
/// default 800×600, 10 Hz camera looking 15° down the road from 1.5 m up.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSpec {
    pub width_px: u32,
    pub height_px: u32,
    pub rate_hz: f64,
    /// Focal lengths, px.
    pub fx_px: f64,
    pub fy_px: f64,
    /// Principal point, px from the top-left pixel's corner; default the image centre.
    pub cx_px: Option<f64>,
    pub cy_px: Option<f64>,
    /// Optical centre in the vehicle frame (x forward, y left, z up), m.
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    /// Mount angles (docs/mounting.md, the camera contract): pitch > 0 looks down.
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            width_px: DEFAULT_WIDTH_PX,
            height_px: DEFAULT_HEIGHT_PX,
            rate_hz: DEFAULT_RATE_HZ,
            fx_px: DEFAULT_FOCAL_PX,
            fy_px: DEFAULT_FOCAL_PX,
            cx_px: None,
            cy_px: None,
            x_m: DEFAULT_X_M,
            y_m: 0.0,
            z_m: DEFAULT_Z_M,
            roll_deg: 0.0,
            pitch_deg: DEFAULT_PITCH_DEG,
            yaw_deg: 0.0,
        }
    }
}

impl CameraSpec {
    /// Principal point x, px.
    pub fn cx(&self) -> f64 {
        self.cx_px.unwrap_or(f64::from(self.width_px) / 2.0)
    }

    /// Principal point y, px.
    pub fn cy(&self) -> f64 {
        self.cy_px.unwrap_or(f64::from(self.height_px) / 2.0)
    }

    /// The mount as the calibration record holds it.
    pub fn mount(&self) -> Mount {
        Mount {
            x_m: self.x_m,
            y_m: self.y_m,
            z_m: self.z_m,
            roll_deg: self.roll_deg,
            pitch_deg: self.pitch_deg,
            yaw_deg: self.yaw_deg,
        }
    }

    /// The camera as the run's calibration records it (an ideal pinhole: no distortion).
    pub fn calibration(&self) -> Camera {
        Camera {
            width_px: Some(self.width_px),
            height_px: Some(self.height_px),
            fx_px: Some(self.fx_px),
            fy_px: Some(self.fy_px),
            cx_px: Some(self.cx()),
            cy_px: Some(self.cy()),
            distortion: Vec::new(),
            mount: Some(self.mount()),
        }
    }

    /// Checks the ranges; errors name `camera.<key>`.
    pub(crate) fn validate(&self, scene: &Scene) -> Result<(), SceneError> {
        let f = |k: &str| format!("camera.{k}");
        for (k, v) in [("width_px", self.width_px), ("height_px", self.height_px)] {
            if !(SIZE_RANGE_PX.0..=SIZE_RANGE_PX.1).contains(&v) {
                return Err(scene.invalid(f(k), "16…4096 px", v));
            }
        }
        if !(RATE_RANGE_HZ.0..=RATE_RANGE_HZ.1).contains(&self.rate_hz) {
            return Err(scene.invalid(f("rate_hz"), "10…24 Hz", self.rate_hz));
        }
        for (k, v) in [("fx_px", self.fx_px), ("fy_px", self.fy_px)] {
            if !(v.is_finite() && v > 1.0) {
                return Err(scene.invalid(f(k), "a focal length > 1 px", v));
            }
        }
        for (k, v, size) in [
            ("cx_px", self.cx(), self.width_px),
            ("cy_px", self.cy(), self.height_px),
        ] {
            if !(v.is_finite() && (0.0..=f64::from(size)).contains(&v)) {
                return Err(scene.invalid(f(k), "a point inside the image", v));
            }
        }
        for (k, v) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if !(v.is_finite() && v.abs() <= 10.0) {
                return Err(scene.invalid(f(k), "−10…10 m", v));
            }
        }
        if !(self.z_m.is_finite() && self.z_m > 0.1 && self.z_m <= 10.0) {
            return Err(scene.invalid(f("z_m"), "0.1…10 m above the road", self.z_m));
        }
        for (k, v) in [
            ("roll_deg", self.roll_deg),
            ("pitch_deg", self.pitch_deg),
            ("yaw_deg", self.yaw_deg),
        ] {
            if !(v.is_finite() && v.abs() <= 180.0) {
                return Err(scene.invalid(f(k), "−180…180°", v));
            }
        }
        Ok(())
    }
}
