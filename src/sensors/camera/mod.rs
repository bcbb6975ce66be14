//! IP cameras serving MJPEG over HTTP (`multipart/x-mixed-replace`, the usual survey-camera
//! interface, mjpg-streamer's `?action=stream`): each part one JPEG frame, recorded byte for
//! byte. `http` and `multipart` are pure codecs, `client` the only file with a socket.

pub mod chunked;
pub mod client;
pub mod drops;
pub mod http;
pub mod multipart;

pub use client::{ClientError, ClientOptions, MjpegStream, Received};
pub use drops::FrameGaps;
pub use http::CameraUrl;
pub use multipart::{Frame, NotFrame, PartParser, Piece};
