//! The package's integration tests as one binary: each file beside this one is a module, so
//! the suite links the package and its dependencies once rather than once per file (a cold
//! build's disk and link time; `cargo test --test integration NAME` runs one file's tests).

mod common;
mod record_support;

mod camera_mjpeg;
mod capture_pcapng;
mod cli_truthfulness;
mod console_tmux;
mod damaged_runs;
mod decode_cli;
mod decode_nav_cli;
mod demo_cli;
mod demo_survey;
mod lms_captures;
mod lms_cli;
mod lms_loopback;
mod lms_roundtrip;
mod mtdata2_roundtrip;
mod nav_streaming;
mod nmea_crate_crosscheck;
mod nmea_gpsd;
mod odometer_chainage;
mod product_layering;
mod record_e2e;
mod record_faults;
mod record_sim_live;
mod record_sim_loop;
mod run_file;
mod sim_camera;
mod sim_live;
mod sim_mount;
mod sim_out;
mod sim_scenes;
mod sim_sensors;
mod survey_rates;
mod ubx_gpsd;
