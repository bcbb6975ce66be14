//! Sensor emulator: a simulated survey vehicle in a described scene ([`World`]), and the
//! servers that stand in for its sensors over real sockets and pseudo-terminals.

pub mod camera;
pub mod config;
pub mod lms_device;
pub mod lms_state;
pub mod lms_telegrams;
pub mod noise;
pub mod pacing;
pub mod pty;
pub mod raycast;
pub mod run_file;
pub mod scene;
pub mod sensors;
pub mod server;
pub mod settings;
pub mod slice;
pub mod truth;
pub mod vehicle;
pub mod world;
pub mod world_source;

pub use scene::{Scene, SceneError};
pub use settings::SimSettings;
pub use truth::Truth;
pub use world::{SensorBytes, SimSensor, World, WorldModel};
