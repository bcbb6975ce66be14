//! Odometer protocols: u-blox UBX (ESF-MEAS wheel ticks) and the plain counter line `$PRSODO`.

pub mod counter_line;
pub mod ubx;
