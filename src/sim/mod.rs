//! Sensor emulator: stands in for the vehicle's sensors over real sockets.

pub mod noise;
pub mod raycast;
pub mod scene;
