//! GNSS receiver protocols: NMEA 0183 sentences (u-blox UBX lives in `sensors::odo::ubx`,
//! since the ESF wheel-tick messages are what roadscan reads from it).

pub mod nmea;
