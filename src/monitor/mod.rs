//! The real-time road monitor: per LMS111 scan, road surface, curbs, painted lines, lanes and
//! surface-marking remission [thesis ch. 4].
//!
//! Pure functions over slices and configuration, plus [`Monitor`], which owns the reusable
//! buffers (no allocation per scan once warm) and a short memory of recent lines.

pub mod cartesian;
pub mod curbs;
pub mod fade;
pub mod fuzzy;
pub mod ground;
pub mod lines;

#[cfg(test)]
mod testscan;
