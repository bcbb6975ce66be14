//! Odometer protocols: u-blox UBX (ESF-MEAS wheel ticks) and the plain counter line `$PRSODO`;
//! one reading from either ([`reading`]) and one way from counts to chainage ([`chainage`]).

pub mod chainage;
pub mod counter_line;
pub mod reading;
pub mod ubx;
