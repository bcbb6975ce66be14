//! Sensor protocols: one folder per sensor family, codecs without I/O, clients at the edge.

pub mod lms;
