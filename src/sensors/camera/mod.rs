//! IP cameras serving MJPEG over HTTP (`multipart/x-mixed-replace`, the usual survey-camera
//! interface, mjpg-streamer's `?action=stream`): each part one JPEG frame, recorded byte for
//! byte. `http` and `multipart` are pure codecs, `client` the only file with a socket.
//! With the `v4l2` feature, `v4l2` reads local V4L2 devices' Motion-JPEG into the same
//! pieces.

pub mod chunked;
pub mod client;
pub mod drops;
pub mod http;
pub mod multipart;
#[cfg(feature = "v4l2")]
pub mod v4l2;

pub use client::{ClientError, ClientOptions, MjpegStream, Received};
pub use drops::FrameGaps;
pub use http::CameraUrl;
pub use multipart::{Frame, NotFrame, PartParser, Piece};
