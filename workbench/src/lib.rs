//! roadscan-workbench: office analyses of roadscan runs.
//!
//! The IRI computation and the profile formats live in the `roadscan` library, because the
//! emulator needs them for its ground truth; they are re-exported here for the office verbs.
//! [`calibration`] takes the mount from the run's metadata. [`survey`] reduces a run (via [`run_input`]) to cross-sections; [`clearance`] and
//! [`inventory`] analyse them; [`table`] turns results into polars DataFrames,
//! [`text_table`] into tables for a terminal.
//! [`wheel_path`] takes longitudinal profiles per wheel path from a run's LMS400 scans.

pub mod calibration;
pub mod clearance;
pub mod inventory;
pub mod normal_equations;
pub mod reduce;
pub mod run_input;
pub mod survey;
pub mod table;
pub mod text_table;
pub mod wheel_path;

pub use roadscan::{iri, profile};
