//! The scanners' data-sheet values, in one table: the product's uncertainties and spot model
//! read them, and so do the emulator's settings, so the two cannot drift apart.

use serde::{Deserialize, Serialize};

/// What a scanner model's data sheet promises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Datasheet {
    /// Bound of the systematic range error, mm.
    pub systematic_mm: f64,
    /// Statistical range error, 1σ, mm.
    pub sigma_mm: f64,
    /// Full beam divergence, rad (spot = distance · divergence + exit diameter).
    pub divergence_rad: f64,
    /// Spot diameter at the exit window, mm.
    pub exit_diameter_mm: f64,
    /// Working range, m.
    pub min_range_m: f64,
    pub max_range_m: f64,
    /// Range reached at 10 % remission, m; `None`: the data sheet gives no remission limit.
    pub range_at_10pct_m: Option<f64>,
}

/// LMS111-10100 (SICK product page p109842; thesis §3.7, eq. 3.1): systematic ±30 mm,
/// statistical 12 mm, working range 0.5–20 m, 18 m at 10 % remission (20 m at 90 %); beam
/// divergence 15 mrad with an 8 mm exit spot.
pub const LMS111: Datasheet = Datasheet {
    systematic_mm: 30.0,
    sigma_mm: 12.0,
    divergence_rad: 0.015,
    exit_diameter_mm: 8.0,
    min_range_m: 0.5,
    max_range_m: 20.0,
    range_at_10pct_m: Some(18.0),
};

/// LMS400 (reference sheet §7; thesis §3.7): systematic ±4 mm, statistical 3 mm, working
/// range 0.7–3 m; its spot is millimetre-sized (no divergence modelled).
pub const LMS400: Datasheet = Datasheet {
    systematic_mm: 4.0,
    sigma_mm: 3.0,
    divergence_rad: 0.0,
    exit_diameter_mm: 0.0,
    min_range_m: 0.7,
    max_range_m: 3.0,
    range_at_10pct_m: None,
};
