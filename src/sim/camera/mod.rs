//! The emulated camera: what a forward/down-looking pinhole camera on the vehicle sees of
//! the scene, rendered by ray casting ([`render`]) and encoded as JPEG ([`jpeg`]).
//!
//! A scene opts in with a `[camera]` table ([`CameraSpec`]); [`CameraRig`] then renders
//! the view at any emulator time:
//!
//! ```no_run
//! use std::sync::Arc;
//! use roadscan::sim::camera::CameraRig;
//! use roadscan::sim::{Scene, SimSettings, WorldModel};
//! let scene = Scene::load("samples/scenes/urban-street.toml".as_ref()).unwrap();
//! let model = Arc::new(WorldModel::new(scene, &SimSettings::default(), 1).unwrap());
//! let rig = CameraRig::of_scene(&model).expect("the scene has a [camera]");
//! for k in 0..rig.frame_count() {
//!     let t_s = rig.frame_time_ns(k) as f64 * 1e-9;
//!     let jpeg: Vec<u8> = rig.frame_jpeg(t_s).unwrap(); // SOI … EOI
//! }
//! ```
//!
//! Frames are exposed at `k / rate_hz` s after the survey start (`k = 0, 1, …` while within
//! the route), globally and instantly (no rolling shutter, no motion blur, no noise): the
//! same time always gives the same bytes.

pub mod jpeg;
pub mod pose;
pub mod render;
pub mod road;
pub mod spec;
pub mod texture;

use std::sync::Arc;

use serde::Serialize;
use thiserror::Error;

pub use pose::CameraPose;
pub use render::{RayHit, Surface};
pub use spec::CameraSpec;

use crate::calibration::Mount;
use crate::sim::scene::{Layout, Marking, Structure};
use crate::sim::world::WorldModel;
use render::{Gamma, View};
use road::Strip;

/// The emulated camera's sensor name (its run channel is `/camera`).
pub const CAMERA_NAME: &str = "camera";
/// JPEG quality of the emulated frames (libjpeg scale; 85 is the usual IP-camera setting,
/// ~60–120 kB a frame at 800×600 here).
pub const JPEG_QUALITY: u8 = 85;
/// Road behind the camera kept in the knot table, m (a forward camera sees none of it;
/// kerbs and walls beside it need a little).
const BEHIND_M: f64 = 20.0;

/// Why a frame could not be made.
#[derive(Debug, Error)]
pub enum CameraError {
    #[error("camera frame at t = {t_s} s: JPEG encoding of {width_px}×{height_px}: {source}")]
    Encode {
        t_s: f64,
        width_px: u32,
        height_px: u32,
        source: Box<image::ImageError>,
    },
    #[error("camera frame at t = {t_s} s: outside the survey (0…{duration_s} s)")]
    Time { t_s: f64, duration_s: f64 },
}

/// The camera on the emulated vehicle: the scene, the settings, and what stays fixed
/// between frames.
#[derive(Debug, Clone)]
pub struct CameraRig {
    model: Arc<WorldModel>,
    spec: CameraSpec,
    /// Resolved layout of every cross-section (indexed as `scene.cross_section`).
    layouts: Vec<Layout>,
    /// Markings with their bounds and polygons.
    markings: Vec<PlacedMarking>,
    gamma: Gamma,
}

/// A marking, its bounds `(s0, s1, u0, u1)` and its polygons of `(s, u)` vertices.
type PlacedMarking = (Marking, (f64, f64, f64, f64), Vec<Vec<(f64, f64)>>);

/// The camera in the emulator's truth (`--truth`): intrinsics, mount, and one pose per
/// emitted frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraTruth {
    pub name: String,
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    pub rate_hz: f64,
    pub mount: Mount,
    pub frames: Vec<CameraFrameTruth>,
}

/// The camera's pose at one frame: its optical centre (local ENU, the truth trajectory's
/// frame) and attitude (`enu_from_camera = Rz(90° − heading)·Ry(pitch)·Rx(roll)·C0`, the
/// mount's convention: heading clockwise from north of the optical axis, pitch > 0 down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CameraFrameTruth {
    /// Exposure time, UTC ns (the frame's publish time in the run).
    pub t_ns: u64,
    pub east_m: f64,
    pub north_m: f64,
    pub up_m: f64,
    pub heading_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
}

/// Frames a camera at `rate_hz` exposes over a survey of `duration_s`: `k / rate_hz` for
/// every `k` with that time within the survey.
pub fn frame_count(duration_s: f64, rate_hz: f64) -> u64 {
    (duration_s * rate_hz + 1e-9).floor().max(0.0) as u64 + 1
}

/// Exposure time of frame `k` since the survey start, ns (as every emulated sensor's
/// schedule: `round(k·10⁹/rate)`).
pub fn frame_time_ns(k: u64, rate_hz: f64) -> u64 {
    (k as f64 * 1e9 / rate_hz).round() as u64
}

/// The truth of camera `spec` on the vehicle of `model`.
pub fn camera_truth(model: &WorldModel, spec: &CameraSpec) -> CameraTruth {
    let frames = (0..frame_count(model.duration_s(), spec.rate_hz))
        .map(|k| {
            let t_rel = frame_time_ns(k, spec.rate_hz);
            let p = pose::camera_pose(&model.trajectory.at(t_rel as f64 * 1e-9), spec);
            let (heading_deg, pitch_deg, roll_deg) = pose::heading_pitch_roll_deg(&p);
            CameraFrameTruth {
                t_ns: model.t0_ns + t_rel,
                east_m: p.position_enu_m[0],
                north_m: p.position_enu_m[1],
                up_m: p.position_enu_m[2],
                heading_deg,
                pitch_deg,
                roll_deg,
            }
        })
        .collect();
    CameraTruth {
        name: CAMERA_NAME.to_owned(),
        width_px: spec.width_px,
        height_px: spec.height_px,
        fx_px: spec.fx_px,
        fy_px: spec.fy_px,
        cx_px: spec.cx(),
        cy_px: spec.cy(),
        rate_hz: spec.rate_hz,
        mount: spec.mount(),
        frames,
    }
}

impl CameraRig {
    /// The rig of `spec` on the vehicle of `model`.
    pub fn new(model: Arc<WorldModel>, spec: CameraSpec) -> CameraRig {
        let layouts = model
            .scene
            .cross_section
            .iter()
            .map(|cs| cs.layout())
            .collect();
        let markings = model
            .scene
            .markings
            .iter()
            .map(|m| (m.clone(), m.bounds(), m.polygons()))
            .collect();
        CameraRig {
            model,
            spec,
            layouts,
            markings,
            gamma: Gamma::default(),
        }
    }

    /// The rig of the scene's `[camera]`, `None` when it has none.
    pub fn of_scene(model: &Arc<WorldModel>) -> Option<CameraRig> {
        let spec = model.scene.camera.clone()?;
        Some(CameraRig::new(Arc::clone(model), spec))
    }

    pub fn spec(&self) -> &CameraSpec {
        &self.spec
    }

    pub fn name(&self) -> &'static str {
        CAMERA_NAME
    }

    /// Frames over the survey: `k / rate_hz` for every `k` with that time within the route.
    pub fn frame_count(&self) -> u64 {
        frame_count(self.model.duration_s(), self.spec.rate_hz)
    }

    /// Exposure time of frame `k` since the survey start, ns.
    pub fn frame_time_ns(&self, k: u64) -> u64 {
        frame_time_ns(k, self.spec.rate_hz)
    }

    /// The camera's pose at `t_s` since the survey start.
    pub fn pose_at(&self, t_s: f64) -> CameraPose {
        pose::camera_pose(&self.model.trajectory.at(t_s), &self.spec)
    }

    /// Frame at `t_s` as RGB8, row-major, `width_px × height_px × 3` bytes.
    pub fn frame_rgb(&self, t_s: f64) -> Result<Vec<u8>, CameraError> {
        Ok(self.view(t_s)?.render())
    }

    /// Frame at `t_s` as a JPEG image (baseline, quality [`JPEG_QUALITY`]).
    pub fn frame_jpeg(&self, t_s: f64) -> Result<Vec<u8>, CameraError> {
        let rgb = self.frame_rgb(t_s)?;
        jpeg::encode(&rgb, self.spec.width_px, self.spec.height_px, JPEG_QUALITY).map_err(
            |source| CameraError::Encode {
                t_s,
                width_px: self.spec.width_px,
                height_px: self.spec.height_px,
                source: Box::new(source),
            },
        )
    }

    /// What the ray through pixel `(x, y)` (pixel centres at integer coordinates, OpenCV's
    /// convention) meets at `t_s`.
    pub fn pixel_hit(&self, t_s: f64, x: f64, y: f64) -> Result<RayHit, CameraError> {
        let view = self.view(t_s)?;
        let mut hint = view.camera.k;
        Ok(view.cast(view.ray(x, y), &mut hint))
    }

    /// The truth of this camera: intrinsics, mount, the pose at every frame.
    pub fn truth(&self) -> CameraTruth {
        camera_truth(&self.model, &self.spec)
    }

    /// Lowest any part of `st` hangs over the road (a bound for the ray march), m.
    fn lowest_underside(&self, st: &Structure) -> f64 {
        let mut z = f64::INFINITY;
        let extent = self
            .layouts
            .iter()
            .map(|l| st.extent(l.extent_m))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
                (a.0.min(b.0), a.1.max(b.1))
            });
        for i in 0..=32 {
            let u = extent.0 + (extent.1 - extent.0) * f64::from(i) / 32.0;
            if let Some(b) = st.base(u) {
                z = z.min(b);
            }
        }
        if let Some(l) = &st.lights {
            z = z.min(l.bottom_m);
        }
        for g in &st.girders {
            z = z.min(g.bottom_m);
        }
        for p in &st.poles {
            z = z.min(p.bottom_m);
        }
        for b in &st.bulges {
            z = z.min(b.bottom_m);
        }
        if let Some(cb) = &st.cross_beams {
            for p in &cb.bottom {
                z = z.min(p[1]);
            }
        }
        let camber = st.camber_m.min(0.0);
        if z.is_finite() {
            z + camber - 0.05
        } else {
            0.0
        }
    }

    /// The fixed quantities of the frame at `t_s`.
    fn view(&self, t_s: f64) -> Result<View<'_>, CameraError> {
        let duration_s = self.model.duration_s();
        if !(t_s.is_finite() && (-1e-9..=duration_s + 1e-6).contains(&t_s)) {
            return Err(CameraError::Time { t_s, duration_s });
        }
        let state = self.model.trajectory.at(t_s);
        let pose = pose::camera_pose(&state, &self.spec);
        let backward = self.spec.yaw_deg.abs() > 60.0;
        let behind = if backward {
            render::MAX_RANGE_M
        } else {
            BEHIND_M
        };
        let ahead = if self.spec.yaw_deg.abs() > 120.0 {
            BEHIND_M
        } else {
            render::MAX_RANGE_M
        };
        let (lo, hi) = (state.s_m - behind, state.s_m + ahead);
        let strip = Strip::new(&self.model, &self.layouts, lo, hi);
        let p = pose.position_enu_m;
        let camera = strip
            .locate(p[0], p[1], strip.knot_at(state.s_m))
            .unwrap_or(road::RoadPoint {
                s_m: state.s_m,
                u_m: state.u_m,
                k: 0,
                up_m: p[2],
            });
        let camera_z_m = p[2] - strip.ground_up_m(&self.model.ground, &camera);
        let structures: Vec<(&Structure, f64)> = self
            .model
            .scene
            .structures
            .iter()
            .filter(|st| st.from_m <= hi && st.from_m + st.length_m >= lo)
            .map(|st| (st, self.lowest_underside(st)))
            .collect();
        let walls = !structures.is_empty() || self.layouts.iter().any(|l| !l.walls.is_empty());
        Ok(View {
            rig: self,
            pose,
            strip,
            camera,
            camera_z_m,
            walls,
            structures,
        })
    }
}
