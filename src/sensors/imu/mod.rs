//! IMU protocols: Xsens Xbus framing ([`xbus`]) and the MTData2 payload ([`mtdata2`]).

pub mod mtdata2;
pub mod xbus;
