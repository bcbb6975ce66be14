//! One IMU sample from one recorded Xbus frame: what the recorder's stamps, its live status
//! and the workbench read from an MTData2 message, decoded here once for all of them.

use super::mtdata2::{self, Mtdata2Packet};
use super::xbus::{XbusFramer, MID_MTDATA2};

/// MTData2 identifiers (frame and precision bits clear) of the vectors read here
/// [Xsens MT Low-Level Communication Protocol: EulerAngles 0x203y, Acceleration 0x402y,
/// RateOfTurn 0x802y; `mtdata2::VECTOR_QUANTITIES`].
const ID_EULER: u16 = 0x2030;
const ID_ACCELERATION: u16 = 0x4020;
const ID_RATE_OF_TURN: u16 = 0x8020;

/// The values of one MTData2 message; absent ones are `None`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ImuSample {
    /// PacketCounter: +1 per message, for loss counting.
    pub counter: Option<u16>,
    /// SampleTimeFine: ticks of the IMU's 10 kHz clock (u32, wraps).
    pub sample_time_fine: Option<u32>,
    /// Roll, pitch, yaw, degrees (Xsens ENU convention).
    pub euler_deg: Option<[f64; 3]>,
    /// Specific force, m/s².
    pub acc_mps2: Option<[f64; 3]>,
    /// Rate of turn, rad/s.
    pub rate_of_turn_rad_s: Option<[f64; 3]>,
}

/// The sample in one Xbus frame as recorded; `None` unless it is a sound MTData2 message.
pub fn decode(frame: &[u8]) -> Option<ImuSample> {
    let mut framer = XbusFramer::new();
    framer.push(frame);
    let frame = framer.try_read()?.ok()?;
    if frame.mid != MID_MTDATA2 {
        return None;
    }
    let mut s = ImuSample::default();
    for p in mtdata2::decode(&frame.data).ok()? {
        match p {
            Mtdata2Packet::PacketCounter(c) => s.counter = Some(c),
            Mtdata2Packet::SampleTimeFine(t) => s.sample_time_fine = Some(t),
            Mtdata2Packet::Vector { id, values } => {
                let v: Option<[f64; 3]> = values.get(..3).and_then(|v| v.try_into().ok());
                match id & mtdata2::TYPE_MASK {
                    ID_EULER => s.euler_deg = v,
                    ID_ACCELERATION => s.acc_mps2 = v,
                    ID_RATE_OF_TURN => s.rate_of_turn_rad_s = v,
                    _ => {}
                }
            }
            _ => {}
        }
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::imu::xbus;

    #[test]
    fn an_mtdata2_frame_gives_its_counter_clock_and_vectors() {
        let packets = [
            Mtdata2Packet::PacketCounter(7),
            Mtdata2Packet::SampleTimeFine(123_456),
            Mtdata2Packet::Vector {
                id: ID_EULER,
                values: vec![1.5, -2.0, 170.25],
            },
            Mtdata2Packet::Vector {
                id: ID_ACCELERATION,
                values: vec![0.0, 0.5, 9.75],
            },
        ];
        let payload = mtdata2::encode(&packets).unwrap();
        let frame = xbus::encode(xbus::BUS_ID_MASTER, MID_MTDATA2, &payload).unwrap();
        let s = decode(&frame).unwrap();
        assert_eq!(s.counter, Some(7));
        assert_eq!(s.sample_time_fine, Some(123_456));
        assert_eq!(s.euler_deg, Some([1.5, -2.0, 170.25]));
        assert_eq!(s.acc_mps2, Some([0.0, 0.5, 9.75]));
        assert_eq!(s.rate_of_turn_rad_s, None);
        let mut bad = frame.clone();
        if let Some(b) = bad.last_mut() {
            *b ^= 0xFF;
        }
        assert_eq!(decode(&bad), None);
        assert_eq!(decode(b"junk"), None);
    }
}
