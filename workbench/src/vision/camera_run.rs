//! A run's camera for visual odometry: its calibration (`cameras.<name>` of the run's
//! `roadscan.calibration` record: intrinsics and mount) and its frames (topic `/<name>`,
//! message encoding `jpeg`, one whole JPEG a message; publish time = exposure time, UTC ns),
//! read in file order without keeping them (docs/run-format.md, the camera contract).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use roadscan::calibration::{Calibration, Mount};
use roadscan::run::schema::Protocol;
use roadscan::run::{read_run, RunItem};

use super::odometry::Intrinsics;

#[derive(Debug, thiserror::Error)]
pub enum CameraRunError {
    #[error(transparent)]
    Reader(#[from] roadscan::run::ReaderError),
    #[error("{path}: the run has no calibration record (roadscan.calibration)")]
    NoCalibration { path: PathBuf },
    #[error("{path}: calibration has no cameras (key `cameras`); visual odometry needs one")]
    NoCameras { path: PathBuf },
    #[error("{path}: calibration has no `cameras.{name}` (cameras: {available})")]
    NoSuchCamera {
        path: PathBuf,
        name: String,
        available: String,
    },
    #[error("{path}: calibration has several cameras ({available}); choose one with --camera")]
    Ambiguous { path: PathBuf, available: String },
    #[error("{path}: calibration key `cameras.{name}.{key}` missing or not positive")]
    MissingKey {
        path: PathBuf,
        name: String,
        key: &'static str,
    },
    #[error("{path}: no channel {topic} with encoding jpeg (topics: {topics})")]
    NoChannel {
        path: PathBuf,
        topic: String,
        topics: String,
    },
}

/// One camera of the run, as calibrated.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSetup {
    pub name: String,
    pub intrinsics: Intrinsics,
    /// R_vehicle_from_camera (the mount convention below).
    pub r_vehicle_from_camera: Matrix3<f64>,
    /// The optical centre in the vehicle frame (x forward, y left, z up), m.
    pub position_m: Vector3<f64>,
}

impl CameraSetup {
    /// Topic of the camera's channel: `/<name>`.
    #[must_use]
    pub fn topic(&self) -> String {
        format!("/{}", self.name)
    }
}

/// C0 of the camera contract: at zero mount angles the optical frame (x right, y down,
/// z forward, HZ §6.1) has x = vehicle −y, y = vehicle −z, z = vehicle +x (docs/mounting.md).
/// Columns are the camera axes in vehicle coordinates.
#[must_use]
pub fn zero_mount() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

/// R_vehicle_from_camera = Rz(yaw)·Ry(pitch)·Rx(roll)·C0 (the camera contract; right-handed
/// rotations, so pitch > 0 about the vehicle's left axis tilts the view down).
#[must_use]
pub fn r_vehicle_from_camera(m: &Mount) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), m.yaw_deg.to_radians());
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), m.pitch_deg.to_radians());
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), m.roll_deg.to_radians());
    (rz * ry * rx).matrix() * zero_mount()
}

/// The camera `name` of `cal` (or its only camera when `name` is `None`); errors name the
/// calibration key that is missing.
pub fn setup_of(
    cal: &Calibration,
    name: Option<&str>,
    path: &Path,
) -> Result<CameraSetup, CameraRunError> {
    let available = || cal.cameras.keys().cloned().collect::<Vec<_>>().join(", ");
    let (name, cam) = match name {
        Some(n) => match cal.cameras.get(n) {
            Some(c) => (n.to_owned(), c),
            None if cal.cameras.is_empty() => {
                return Err(CameraRunError::NoCameras { path: path.into() })
            }
            None => {
                return Err(CameraRunError::NoSuchCamera {
                    path: path.into(),
                    name: n.to_owned(),
                    available: available(),
                })
            }
        },
        None => {
            let mut it = cal.cameras.iter();
            match (it.next(), it.next()) {
                (Some((n, c)), None) => (n.clone(), c),
                (None, _) => return Err(CameraRunError::NoCameras { path: path.into() }),
                (Some(_), Some(_)) => {
                    return Err(CameraRunError::Ambiguous {
                        path: path.into(),
                        available: available(),
                    })
                }
            }
        }
    };
    let missing = |key: &'static str| CameraRunError::MissingKey {
        path: path.into(),
        name: name.clone(),
        key,
    };
    let positive = |v: Option<f64>, key: &'static str| {
        v.filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| missing(key))
    };
    let finite =
        |v: Option<f64>, key: &'static str| v.filter(|x| x.is_finite()).ok_or_else(|| missing(key));
    let intrinsics = Intrinsics {
        fx: positive(cam.fx_px, "fx_px")?,
        fy: positive(cam.fy_px, "fy_px")?,
        cx: finite(cam.cx_px, "cx_px")?,
        cy: finite(cam.cy_px, "cy_px")?,
    };
    let mount = cam.mount.as_ref().ok_or_else(|| missing("mount"))?;
    Ok(CameraSetup {
        intrinsics,
        r_vehicle_from_camera: r_vehicle_from_camera(mount),
        position_m: Vector3::new(mount.x_m, mount.y_m, mount.z_m),
        name,
    })
}

/// One frame of the camera channel.
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame<'a> {
    /// Exposure time (publish time; the log time where the publish time is 0), UTC ns.
    pub exposure_ns: u64,
    pub sequence: u32,
    /// The JPEG image.
    pub jpeg: &'a [u8],
}

/// What reading the camera channel saw.
#[derive(Debug, Clone, Copy, Default)]
pub struct CameraReadSummary {
    pub frames: u64,
    /// The run was closed properly (a summary and footer).
    pub complete: bool,
}

/// Calls `visit` for every message of the jpeg channel `topic` of `path`, in file order.
pub fn read_camera(
    path: &Path,
    topic: &str,
    mut visit: impl FnMut(CameraFrame<'_>),
) -> Result<CameraReadSummary, CameraRunError> {
    let mut topics = Vec::new();
    let mut seen = false;
    let mut frames = 0;
    let jpeg = Protocol::Jpeg.encoding();
    let outcome = read_run(path, |item| match item {
        RunItem::Channel(c) => {
            topics.push(c.topic.clone());
            seen |= c.topic == topic && c.encoding == jpeg;
        }
        RunItem::Message {
            channel,
            sequence,
            log_time_ns,
            publish_time_ns,
            data,
        } if channel.topic == topic && channel.encoding == jpeg => {
            frames += 1;
            visit(CameraFrame {
                exposure_ns: if publish_time_ns > 0 {
                    publish_time_ns
                } else {
                    log_time_ns
                },
                sequence,
                jpeg: data,
            });
        }
        _ => {}
    })?;
    if !seen {
        return Err(CameraRunError::NoChannel {
            path: path.into(),
            topic: topic.to_owned(),
            topics: topics.join(", "),
        });
    }
    Ok(CameraReadSummary {
        frames,
        complete: outcome.complete,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mount(roll: f64, pitch: f64, yaw: f64) -> Mount {
        Mount {
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.0,
            roll_deg: roll,
            pitch_deg: pitch,
            yaw_deg: yaw,
        }
    }

    #[test]
    fn zero_mount_looks_forward() {
        let r = r_vehicle_from_camera(&mount(0.0, 0.0, 0.0));
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-12);
        assert!((r * Vector3::x() + Vector3::y()).norm() < 1e-12);
        assert!((r * Vector3::y() + Vector3::z()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn positive_pitch_looks_down_and_yaw_left() {
        let down = r_vehicle_from_camera(&mount(0.0, 10.0, 0.0)) * Vector3::z();
        assert!(down.z < 0.0 && (down.z + 10f64.to_radians().sin()).abs() < 1e-12);
        // Yaw about +z (up) turns the view to the left (+y).
        let left = r_vehicle_from_camera(&mount(0.0, 0.0, 90.0)) * Vector3::z();
        assert!((left - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn missing_keys_are_named() {
        let mut cal = Calibration::default();
        let p = Path::new("run.mcap");
        let e = setup_of(&cal, None, p).unwrap_err().to_string();
        assert!(e.contains("cameras"), "{e}");
        cal.cameras.insert(
            "camera".into(),
            roadscan::calibration::Camera {
                fx_px: Some(500.0),
                fy_px: Some(500.0),
                cx_px: Some(400.0),
                ..Default::default()
            },
        );
        let e = setup_of(&cal, None, p).unwrap_err().to_string();
        assert!(e.contains("cameras.camera.cy_px"), "{e}");
        let e = setup_of(&cal, Some("front"), p).unwrap_err().to_string();
        assert!(e.contains("cameras.front") && e.contains("camera"), "{e}");
        if let Some(c) = cal.cameras.get_mut("camera") {
            c.cy_px = Some(300.0);
        }
        let e = setup_of(&cal, None, p).unwrap_err().to_string();
        assert!(e.contains("cameras.camera.mount"), "{e}");
    }
}
