//! SICK LMS111 (LMS1xx family, CoLa-A/CoLa-B) and LMS400 (legacy protocol) telegrams.
