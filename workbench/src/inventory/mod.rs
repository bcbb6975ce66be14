//! Road inventory along the run: lanes, lines, curbs and surface markings.

pub mod lanes;
