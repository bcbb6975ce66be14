//! IMU protocols: Xsens Xbus / MTData2.
