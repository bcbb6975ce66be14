//! IMU protocols: Xsens Xbus framing ([`xbus`]) and the MTData2 payload ([`mtdata2`]); one
//! sample from one recorded frame ([`sample`]).

pub mod mtdata2;
pub mod sample;
pub mod xbus;
