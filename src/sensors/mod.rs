//! Sensor protocols: one folder per sensor family, codecs without I/O, clients at the edge.

pub mod camera;
pub mod gps;
pub mod imu;
pub mod lms;
pub mod nav_decode;
pub mod odo;
pub mod stream_buffer;
