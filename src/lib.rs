//! roadscan: the field side of a mobile road-survey system.
//!
//! Sensors (SICK LMS111/LMS400, GPS, IMU, odometer), their emulator, the recorder and the
//! console live here; heavy office analyses live in the `roadscan-workbench` package.

pub mod calibration;
pub mod capture;
pub mod civil_time;
pub mod console;
pub mod control;
pub mod iri;
pub mod logging;
pub mod monitor;
pub mod output;
pub mod profile;
pub mod record;
pub mod run;
pub mod sensors;
pub mod sim;
pub mod stats;
pub mod survey;
pub mod timesync;
