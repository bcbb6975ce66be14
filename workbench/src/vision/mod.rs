//! Two-view geometry for the camera (issue 14): ORB features and matching, the fundamental
//! matrix and its robust estimation (RANSAC, MLESAC, PROSAC, PURSAC in one consensus loop),
//! and relative pose from it or from the 5-point essential matrix.
//!
//! [`features`] and [`matching`] make correspondences from images; [`points`] reads them from
//! files; [`fundamental`] holds the solvers and the Sampson distance; [`sampling`] and
//! [`scoring`] are the pluggable halves of the loop in [`consensus`]; [`methods`] assembles the
//! four estimators; [`essential`] is the 5-point solver of calibrated pairs; [`pose`]
//! recovers R, t from F and K; [`odometry`] chains poses of frames; [`camera_run`] reads a
//! run's camera, [`run_steps`] estimates its consecutive pairs, and [`track`] turns their
//! poses, scaled by the odometer, into east/north/up.

pub mod camera_run;
pub mod consensus;
pub mod essential;
pub mod features;
pub mod fundamental;
pub mod matching;
pub mod methods;
pub mod odometry;
pub mod points;
pub mod pose;
pub mod rng;
pub mod run_steps;
pub mod sampling;
pub mod scoring;
pub mod track;
