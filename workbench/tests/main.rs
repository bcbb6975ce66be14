//! The package's integration tests as one binary: each file beside this one is a module, so
//! the suite links the package and its dependencies once rather than once per file (a cold
//! build's disk and link time; `cargo test --test integration NAME` runs one file's tests).

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
mod fmatrix_support;
#[allow(dead_code)]
mod nav_synthetic;
mod nav_vo_aid;

mod batch;
mod calibrate_truth;
mod clearance_cli;
mod clearance_truth;
mod cli_iri;
mod cli_truthfulness;
mod cloud_las;
mod export_erd;
mod export_maps;
mod fmatrix_cli;
mod fmatrix_images;
mod fmatrix_labelled;
mod fmatrix_synthetic;
mod inventory_truth;
mod iri_reference;
mod iri_run;
mod lane_numbering;
mod nav_analytic;
mod nav_cli;
mod nav_comma2k19;
mod nav_emulated;
mod nav_real;
mod operator_events;
mod parser_robustness;
mod process_cli;
mod profile_formats;
mod random_scenes;
mod report;
mod roof_mount;
mod scene3d;
mod survey_batches;
mod view_xvfb;
mod vo_essential;
mod vo_frames;
mod vo_run;
