//! Sensor emulator: stands in for the vehicle's sensors over real sockets.

pub mod config;
pub mod lms_device;
pub mod lms_state;
pub mod lms_telegrams;
pub mod noise;
pub mod pacing;
pub mod raycast;
pub mod scene;
pub mod server;
