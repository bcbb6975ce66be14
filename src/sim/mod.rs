//! Sensor emulator: stands in for the vehicle's sensors over real sockets.
