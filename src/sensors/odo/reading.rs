//! One odometer reading from one recorded frame, whichever protocol carried it: a `$PRSODO`
//! counter line or a u-blox UBX ESF-MEAS with a single-tick word. The recorder's live status
//! and every workbench verb decode odometer frames here and nowhere else.

use crate::sensors::gps::nmea;
use crate::sensors::odo::counter_line::{self, CounterLine, Direction};
use crate::sensors::odo::ubx::esf::{EsfValue, Wheel, TICK_COUNT_MASK};
use crate::sensors::odo::ubx::{self, UbxMessage};

/// Which odometer protocol a reading came from; each has its own counter width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OdometerSource {
    /// `$PRSODO` cumulative count, u32 (src/sensors/odo/counter_line.rs).
    CounterLine,
    /// UBX ESF-MEAS data type 10 ("single tick"), 23-bit count [reference/gnss-imu-odometer.md §2].
    UbxSingleTick,
}

impl OdometerSource {
    /// Number of states of the counter: it wraps to 0 after `modulus − 1`.
    pub fn modulus(self) -> u64 {
        match self {
            OdometerSource::CounterLine => 1 << 32,
            OdometerSource::UbxSingleTick => u64::from(TICK_COUNT_MASK) + 1,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            OdometerSource::CounterLine => "counter_line",
            OdometerSource::UbxSingleTick => "ubx_single_tick",
        }
    }
}

/// A cumulative tick count as the odometer sent it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OdometerReading {
    pub source: OdometerSource,
    /// Cumulative count, below `source.modulus()`.
    pub count: u32,
    /// The odometer's own clock, ms (counter line `time_ms`, ESF-MEAS `timeTag`).
    pub sensor_time_ms: u64,
    pub direction: Option<Direction>,
}

impl OdometerReading {
    pub fn from_counter_line(c: &CounterLine) -> Self {
        Self {
            source: OdometerSource::CounterLine,
            count: c.ticks,
            sensor_time_ms: c.time_ms,
            direction: c.direction,
        }
    }
}

/// The counter line in one recorded NMEA line (CR LF optional); `None` for anything else.
pub fn counter_line_of(line: &[u8]) -> Option<CounterLine> {
    counter_line::from_sentence(&nmea::parse_line(line)?)?.ok()
}

/// The reading in one recorded odometer frame (a counter line or a UBX frame, as the
/// recorder's splitter cut them); `None` for any other frame or a corrupt one.
pub fn decode(frame: &[u8]) -> Option<OdometerReading> {
    if frame.starts_with(&[ubx::framing::SYNC_1, ubx::framing::SYNC_2]) {
        return ubx_single_tick(frame);
    }
    counter_line_of(frame).map(|c| OdometerReading::from_counter_line(&c))
}

fn ubx_single_tick(frame: &[u8]) -> Option<OdometerReading> {
    let UbxMessage::EsfMeas(m) = ubx::decode_recorded(frame)? else {
        return None;
    };
    m.values.iter().find_map(|v| match *v {
        EsfValue::WheelTicks {
            wheel: Wheel::Single,
            ticks,
            backward,
        } => Some(OdometerReading {
            source: OdometerSource::UbxSingleTick,
            count: ticks,
            sensor_time_ms: u64::from(m.time_tag_ms),
            direction: Some(if backward {
                Direction::Backward
            } else {
                Direction::Forward
            }),
        }),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counter_lines_and_esf_single_ticks_decode_and_other_frames_do_not() {
        let line = counter_line::encode(&CounterLine {
            time_ms: 7,
            ticks: 4_000_000_000,
            direction: None,
        });
        let r = decode(line.as_bytes()).unwrap();
        assert_eq!(
            (r.source, r.count, r.sensor_time_ms),
            (OdometerSource::CounterLine, 4_000_000_000, 7)
        );
        // ESF-MEAS by hand: timeTag 1234, numMeas 1, one word type 10 count 0x12345.
        let mut p = 1234u32.to_le_bytes().to_vec();
        p.extend_from_slice(&(1u16 << 11).to_le_bytes());
        p.extend_from_slice(&0u16.to_le_bytes());
        p.extend_from_slice(&((10u32 << 24) | 0x12345).to_le_bytes());
        let frame = ubx::framing::encode(ubx::CLASS_ESF, 0x02, &p);
        let r = decode(&frame).unwrap();
        assert_eq!(
            (r.source, r.count, r.sensor_time_ms, r.direction),
            (
                OdometerSource::UbxSingleTick,
                0x12345,
                1234,
                Some(Direction::Forward)
            )
        );
        assert_eq!(r.source.modulus(), 1 << 23);
        let gga = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
        assert_eq!(decode(gga), None);
        let mut bad = frame.clone();
        if let Some(b) = bad.get_mut(10) {
            *b ^= 1;
        }
        assert_eq!(decode(&bad), None);
        assert_eq!(decode(b""), None);
    }
}
