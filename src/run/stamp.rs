//! What a message's raw bytes say about its order and time: the sensor's counter and clock.
//!
//! Shared by the recorder (publish time, loss counting, time alignment) and by `info`
//! (lost telegrams re-counted from the file), so both read the same bytes the same way.

use crate::civil_time::{self, CivilTime};
use crate::sensors::gps::nmea::{self, SentenceData, UtcDate, UtcTimeOfDay};
use crate::sensors::imu::mtdata2::SAMPLE_TIME_FINE_HZ;
use crate::sensors::imu::sample as imu_sample;
use crate::sensors::lms::framing::FrameDecoder;
use crate::sensors::lms::lms400::Lms400Scan;
use crate::sensors::lms::scandata::ScanData;
use crate::sensors::odo::counter_line;
use crate::sensors::odo::ubx::{self, UbxMessage};

/// Counter and clock of one message. Absent values are `None`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stamp {
    /// Counter that goes up by one per message (LMS telegram/scan counter, MTData2
    /// PacketCounter), for loss counting.
    pub counter: Option<u16>,
    /// The sensor's own clock in ns, on its own epoch (power-up for the LMS, the IMU's
    /// SampleTimeFine, the odometer's ms counter), not yet aligned.
    pub sensor_clock_ns: Option<u64>,
    /// UTC the message itself names, ns since 1970 (RMC/ZDA; GGA with a known date).
    pub utc_ns: Option<u64>,
}

/// LMS telegram as on the wire (framing included).
pub fn lms(wire: &[u8]) -> Stamp {
    let mut dec = FrameDecoder::new();
    dec.push(wire);
    let Some(frame) = dec.next_frame() else {
        return Stamp::default();
    };
    if frame.is_lms400_measurement() {
        return match Lms400Scan::decode(&frame.payload) {
            Ok(s) => Stamp {
                counter: Some(s.scan_counter()),
                ..Stamp::default()
            },
            Err(_) => Stamp::default(),
        };
    }
    match ScanData::decode(&frame.payload, frame.dialect) {
        Ok(s) => Stamp {
            counter: Some(s.telegram_counter),
            sensor_clock_ns: Some(u64::from(s.time_since_startup_us) * NS_PER_US),
            utc_ns: None,
        },
        Err(_) => Stamp::default(),
    }
}

const NS_PER_US: u64 = 1_000;
const NS_PER_MS: u64 = 1_000_000;
const NS_PER_S: u64 = 1_000_000_000;

/// Xbus frame carrying MTData2.
pub fn mtdata2(wire: &[u8]) -> Stamp {
    let Some(s) = imu_sample::decode(wire) else {
        return Stamp::default();
    };
    Stamp {
        counter: s.counter,
        sensor_clock_ns: s
            .sample_time_fine
            .map(|t| u64::from(t) * NS_PER_S / u64::from(SAMPLE_TIME_FINE_HZ)),
        utc_ns: None,
    }
}

/// UBX frame: ESF-MEAS carries the sensor time tag (ms).
pub fn ubx(wire: &[u8]) -> Stamp {
    match ubx::decode_recorded(wire) {
        Some(UbxMessage::EsfMeas(m)) => Stamp {
            sensor_clock_ns: Some(u64::from(m.time_tag_ms) * NS_PER_MS),
            ..Stamp::default()
        },
        _ => Stamp::default(),
    }
}

/// One NMEA line (counter line included). `date` is the last date seen on the line, kept
/// by the caller, so GGA (time of day only) can be placed; RMC and ZDA update it.
pub fn nmea_line(line: &[u8], date: &mut Option<UtcDate>) -> Stamp {
    let Some(sentence) = nmea::parse_line(line) else {
        return Stamp::default();
    };
    if let Some(Ok(c)) = counter_line::from_sentence(&sentence) {
        return Stamp {
            sensor_clock_ns: Some(c.time_ms.saturating_mul(NS_PER_MS)),
            ..Stamp::default()
        };
    }
    let (time, day) = match &sentence.data {
        SentenceData::Rmc(r) => (r.utc_time, r.date),
        SentenceData::Zda(z) => (z.utc_time, z.date),
        SentenceData::Gga(g) => (g.utc_time, None),
        _ => (None, None),
    };
    if day.is_some() {
        *date = day;
    }
    Stamp {
        utc_ns: time.zip(day.or(*date)).and_then(|(t, d)| utc_ns(d, t)),
        ..Stamp::default()
    }
}

/// UTC date and time to ns since 1970-01-01 (proleptic Gregorian, no leap seconds: the
/// POSIX time scale the host clock uses). `None` before 1970 or with a field out of range.
pub fn utc_ns(date: UtcDate, time: UtcTimeOfDay) -> Option<u64> {
    let secs = civil_time::unix_seconds(CivilTime {
        year: i64::from(date.year),
        month: date.month,
        day: date.day,
        hour: time.hour,
        minute: time.minute,
        second: time.second,
    })?;
    let secs = u64::try_from(secs).ok()?;
    Some(secs * NS_PER_S + u64::from(time.nanosecond))
}

/// The calendar conversion lives in [`crate::civil_time`]; re-exported for its callers here.
pub use crate::civil_time::civil_from_days;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmc_names_utc_and_gga_reuses_its_date() {
        let mut date = None;
        let rmc = b"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n";
        let s = nmea_line(rmc, &mut date);
        // 1994-03-23T12:35:19Z = 764426119 s (POSIX).
        assert_eq!(s.utc_ns, Some(764_426_119 * NS_PER_S));
        let gga = b"$GPGGA,123520,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*4D\r\n";
        let s = nmea_line(gga, &mut date);
        assert_eq!(s.utc_ns, Some(764_426_120 * NS_PER_S));
    }

    #[test]
    fn garbage_gives_no_stamp() {
        let mut date = None;
        assert_eq!(nmea_line(b"\x00\xffjunk\r\n", &mut date), Stamp::default());
        assert_eq!(lms(b"junk"), Stamp::default());
        assert_eq!(mtdata2(b""), Stamp::default());
    }
}
