//! MTData2 payload: a sequence of data packets `ID (u16 BE) · size (u8) · values (BE)`.
//!
//! Data identifier bits [reference/gnss-imu-odometer.md §3; Xsens MT SDK
//! `xsdataidentifier.h`]: group `ID & 0xF800`, type `ID & 0x00F0`, coordinate frame
//! `ID & 0x000C` (0 ENU, 4 NED, 8 NWU), precision `ID & 0x0003` (0 float32, 1 fixed 12.20,
//! 2 fixed 16.32, 3 float64 — `XDI_SubFormatFloat/Fp1220/Fp1632/Double`).
//!
//! Both directions live here: the decoder for recorded data and the encoder the IMU emulator
//! writes with.

use thiserror::Error;

/// Mask of the precision bits of a data identifier.
pub const PRECISION_MASK: u16 = 0x0003;
/// Mask of the coordinate-frame bits.
pub const FRAME_MASK: u16 = 0x000C;
/// Identifier without frame and precision (`XDI_FullTypeMask`).
pub const TYPE_MASK: u16 = 0xFFF0;
/// Fixed point 12.20: i32 big-endian / 2^20 (Xsens SDK `XsMessage_getDataF1220`).
pub const FP1220_SCALE: f64 = 1_048_576.0;
/// Fixed point 16.32: u32 fraction then i16 integer, value = int + frac / 2^32
/// (Xsens SDK `XsMessage_getDataFP1632`, 6 bytes).
pub const FP1632_SCALE: f64 = 4_294_967_296.0;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum Mtdata2Error {
    #[error("MTData2 packet {id:#06x} at byte {offset}: size {got} runs past the payload end ({expected} bytes left)")]
    Truncated {
        id: u16,
        offset: usize,
        expected: usize,
        got: usize,
    },
    #[error("MTData2 packet {id:#06x} ({name}): expected {expected} bytes, got {got}")]
    Size {
        id: u16,
        name: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("MTData2 packet header cut at byte {offset}")]
    Header { offset: usize },
    #[error("MTData2 packet {id:#06x}: value {got} does not fit {precision:?}")]
    Unrepresentable {
        id: u16,
        precision: Precision,
        got: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    Float32,
    Fp1220,
    Fp1632,
    Float64,
}

impl Precision {
    pub fn of(id: u16) -> Self {
        match id & PRECISION_MASK {
            0 => Precision::Float32,
            1 => Precision::Fp1220,
            2 => Precision::Fp1632,
            _ => Precision::Float64,
        }
    }

    pub fn bytes(self) -> usize {
        match self {
            Precision::Float32 | Precision::Fp1220 => 4,
            Precision::Fp1632 => 6,
            Precision::Float64 => 8,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Precision::Float32 => "float32",
            Precision::Fp1220 => "fp12.20",
            Precision::Fp1632 => "fp16.32",
            Precision::Float64 => "float64",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateFrame {
    Enu,
    Ned,
    Nwu,
    /// Bits `0x000C` set: not defined.
    Reserved,
}

impl CoordinateFrame {
    pub fn of(id: u16) -> Self {
        match id & FRAME_MASK {
            0x0 => CoordinateFrame::Enu,
            0x4 => CoordinateFrame::Ned,
            0x8 => CoordinateFrame::Nwu,
            _ => CoordinateFrame::Reserved,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            CoordinateFrame::Enu => "ENU",
            CoordinateFrame::Ned => "NED",
            CoordinateFrame::Nwu => "NWU",
            CoordinateFrame::Reserved => "reserved",
        }
    }
}

/// Real-valued quantities: identifier (frame/precision bits clear), name with unit, count.
/// Units per the Xsens MT Low-Level Communication Protocol documentation; the project
/// reference sheet marks several "unverified" (§3).
pub const VECTOR_QUANTITIES: &[(u16, &str, usize)] = &[
    (0x0810, "temperature_deg_c", 1),
    (0x2010, "quaternion", 4),
    (0x2020, "rotation_matrix", 9),
    (0x2030, "euler_deg", 3),
    (0x4010, "delta_v_mps", 3),
    (0x4020, "acc_mps2", 3),
    (0x4030, "free_acc_mps2", 3),
    (0x8020, "rate_of_turn_rad_s", 3),
    (0x8030, "delta_q", 4),
    (0xC020, "mag_au", 3),
    (0xD010, "velocity_mps", 3),
];

/// Identifiers of the integer packets.
pub const ID_UTC_TIME: u16 = 0x1010;
pub const ID_PACKET_COUNTER: u16 = 0x1020;
/// SampleTimeFine: u32 ticks of the 10 kHz IMU clock [reference §3].
pub const ID_SAMPLE_TIME_FINE: u16 = 0x1060;
/// SampleTimeCoarse: u32 seconds [reference §3].
pub const ID_SAMPLE_TIME_COARSE: u16 = 0x1070;
pub const ID_STATUS_BYTE: u16 = 0xE010;
pub const ID_STATUS_WORD: u16 = 0xE020;
/// Ticks per second of SampleTimeFine [reference §3].
pub const SAMPLE_TIME_FINE_HZ: u32 = 10_000;
/// Size of the UtcTime packet: u32 ns, u16 year, u8 month, day, hour, minute, second, flags.
pub const UTC_TIME_BYTES: usize = 12;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct XsensUtc {
    pub nanosecond: u32,
    pub year: u16,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
    pub flags: u8,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Mtdata2Packet {
    PacketCounter(u16),
    SampleTimeFine(u32),
    SampleTimeCoarse(u32),
    UtcTime(XsensUtc),
    StatusByte(u8),
    StatusWord(u32),
    /// A real-valued quantity from [`VECTOR_QUANTITIES`]; `id` keeps frame and precision.
    Vector {
        id: u16,
        values: Vec<f64>,
    },
    /// Identifier this decoder does not know; bytes kept.
    Unknown {
        id: u16,
        data: Vec<u8>,
    },
}

impl Mtdata2Packet {
    pub fn id(&self) -> u16 {
        match self {
            Mtdata2Packet::PacketCounter(_) => ID_PACKET_COUNTER,
            Mtdata2Packet::SampleTimeFine(_) => ID_SAMPLE_TIME_FINE,
            Mtdata2Packet::SampleTimeCoarse(_) => ID_SAMPLE_TIME_COARSE,
            Mtdata2Packet::UtcTime(_) => ID_UTC_TIME,
            Mtdata2Packet::StatusByte(_) => ID_STATUS_BYTE,
            Mtdata2Packet::StatusWord(_) => ID_STATUS_WORD,
            Mtdata2Packet::Vector { id, .. } | Mtdata2Packet::Unknown { id, .. } => *id,
        }
    }
}

/// Name and count of a real-valued quantity identifier (frame/precision ignored).
pub fn vector_quantity(id: u16) -> Option<(&'static str, usize)> {
    VECTOR_QUANTITIES
        .iter()
        .find(|(base, _, _)| *base == id & TYPE_MASK)
        .map(|&(_, name, n)| (name, n))
}

fn be_u32(b: &[u8]) -> u32 {
    b.iter().take(4).fold(0u32, |a, &x| a << 8 | u32::from(x))
}

fn decode_real(precision: Precision, b: &[u8]) -> f64 {
    match (precision, b) {
        (Precision::Float32, &[a, b2, c, d, ..]) => f64::from(f32::from_be_bytes([a, b2, c, d])),
        (Precision::Fp1220, &[a, b2, c, d, ..]) => {
            f64::from(i32::from_be_bytes([a, b2, c, d])) / FP1220_SCALE
        }
        (Precision::Fp1632, &[a, b2, c, d, e, f, ..]) => {
            let frac = u32::from_be_bytes([a, b2, c, d]);
            let int = i16::from_be_bytes([e, f]);
            let fixed = (i64::from(int) << 32) | i64::from(frac);
            fixed as f64 / FP1632_SCALE
        }
        (Precision::Float64, &[a, b2, c, d, e, f, g, h, ..]) => {
            f64::from_be_bytes([a, b2, c, d, e, f, g, h])
        }
        _ => f64::NAN,
    }
}

fn encode_real(
    id: u16,
    precision: Precision,
    v: f64,
    out: &mut Vec<u8>,
) -> Result<(), Mtdata2Error> {
    let bad = || Mtdata2Error::Unrepresentable {
        id,
        precision,
        got: v,
    };
    match precision {
        Precision::Float32 => out.extend_from_slice(&(v as f32).to_be_bytes()),
        Precision::Float64 => out.extend_from_slice(&v.to_be_bytes()),
        Precision::Fp1220 => {
            let scaled = (v * FP1220_SCALE).round();
            if !(f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&scaled) {
                return Err(bad());
            }
            out.extend_from_slice(&(scaled as i32).to_be_bytes());
        }
        Precision::Fp1632 => {
            let scaled = (v * FP1632_SCALE).round();
            let limit = FP1632_SCALE * 32_768.0;
            if !(-limit..limit).contains(&scaled) {
                return Err(bad());
            }
            let fixed = scaled as i64;
            out.extend_from_slice(&((fixed & 0xFFFF_FFFF) as u32).to_be_bytes());
            out.extend_from_slice(&((fixed >> 32) as i16).to_be_bytes());
        }
    }
    Ok(())
}

fn sized<'a>(
    id: u16,
    name: &'static str,
    data: &'a [u8],
    expected: usize,
) -> Result<&'a [u8], Mtdata2Error> {
    if data.len() == expected {
        Ok(data)
    } else {
        Err(Mtdata2Error::Size {
            id,
            name,
            expected,
            got: data.len(),
        })
    }
}

/// Decode one packet's data.
pub fn decode_packet(id: u16, data: &[u8]) -> Result<Mtdata2Packet, Mtdata2Error> {
    Ok(match id {
        ID_PACKET_COUNTER => {
            let d = sized(id, "PacketCounter", data, 2)?;
            Mtdata2Packet::PacketCounter(be_u32(d) as u16)
        }
        ID_SAMPLE_TIME_FINE => {
            Mtdata2Packet::SampleTimeFine(be_u32(sized(id, "SampleTimeFine", data, 4)?))
        }
        ID_SAMPLE_TIME_COARSE => {
            Mtdata2Packet::SampleTimeCoarse(be_u32(sized(id, "SampleTimeCoarse", data, 4)?))
        }
        ID_STATUS_BYTE => {
            Mtdata2Packet::StatusByte(be_u32(sized(id, "StatusByte", data, 1)?) as u8)
        }
        ID_STATUS_WORD => Mtdata2Packet::StatusWord(be_u32(sized(id, "StatusWord", data, 4)?)),
        ID_UTC_TIME => {
            let d = sized(id, "UtcTime", data, UTC_TIME_BYTES)?;
            let &[n0, n1, n2, n3, y0, y1, month, day, hour, minute, second, flags] = d else {
                return Err(Mtdata2Error::Size {
                    id,
                    name: "UtcTime",
                    expected: UTC_TIME_BYTES,
                    got: d.len(),
                });
            };
            Mtdata2Packet::UtcTime(XsensUtc {
                nanosecond: u32::from_be_bytes([n0, n1, n2, n3]),
                year: u16::from_be_bytes([y0, y1]),
                month,
                day,
                hour,
                minute,
                second,
                flags,
            })
        }
        _ => match vector_quantity(id) {
            Some((name, n)) => {
                let precision = Precision::of(id);
                let d = sized(id, name, data, n * precision.bytes())?;
                let values = d
                    .chunks_exact(precision.bytes())
                    .map(|c| decode_real(precision, c))
                    .collect();
                Mtdata2Packet::Vector { id, values }
            }
            None => Mtdata2Packet::Unknown {
                id,
                data: data.to_vec(),
            },
        },
    })
}

/// Decode a whole MTData2 payload.
pub fn decode(payload: &[u8]) -> Result<Vec<Mtdata2Packet>, Mtdata2Error> {
    let mut packets = Vec::new();
    let mut at = 0;
    while at < payload.len() {
        let Some(&[hi, lo, size]) = payload.get(at..at + 3) else {
            return Err(Mtdata2Error::Header { offset: at });
        };
        let id = u16::from_be_bytes([hi, lo]);
        let size = usize::from(size);
        let data = payload
            .get(at + 3..at + 3 + size)
            .ok_or(Mtdata2Error::Truncated {
                id,
                offset: at,
                expected: payload.len() - at - 3,
                got: size,
            })?;
        packets.push(decode_packet(id, data)?);
        at += 3 + size;
    }
    Ok(packets)
}

/// Encode packets into an MTData2 payload (wrap it with `xbus::encode(.., MID_MTDATA2, ..)`).
pub fn encode(packets: &[Mtdata2Packet]) -> Result<Vec<u8>, Mtdata2Error> {
    let mut out = Vec::new();
    for p in packets {
        let mut data = Vec::new();
        match p {
            Mtdata2Packet::PacketCounter(v) => data.extend_from_slice(&v.to_be_bytes()),
            Mtdata2Packet::SampleTimeFine(v)
            | Mtdata2Packet::SampleTimeCoarse(v)
            | Mtdata2Packet::StatusWord(v) => data.extend_from_slice(&v.to_be_bytes()),
            Mtdata2Packet::StatusByte(v) => data.push(*v),
            Mtdata2Packet::UtcTime(u) => {
                data.extend_from_slice(&u.nanosecond.to_be_bytes());
                data.extend_from_slice(&u.year.to_be_bytes());
                data.extend_from_slice(&[u.month, u.day, u.hour, u.minute, u.second, u.flags]);
            }
            Mtdata2Packet::Vector { id, values } => {
                let (name, n) = vector_quantity(*id).unwrap_or(("unknown", values.len()));
                if values.len() != n {
                    return Err(Mtdata2Error::Size {
                        id: *id,
                        name,
                        expected: n,
                        got: values.len(),
                    });
                }
                for &v in values {
                    encode_real(*id, Precision::of(*id), v, &mut data)?;
                }
            }
            Mtdata2Packet::Unknown { data: d, .. } => data.extend_from_slice(d),
        }
        let size = u8::try_from(data.len()).map_err(|_| Mtdata2Error::Size {
            id: p.id(),
            name: "packet",
            expected: usize::from(u8::MAX),
            got: data.len(),
        })?;
        out.extend_from_slice(&p.id().to_be_bytes());
        out.push(size);
        out.extend_from_slice(&data);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_built_payload() {
        // PacketCounter 0x1020 size 2 = 0x0102; SampleTimeFine 0x1060 size 4 = 10000;
        // Acceleration 0x4020 float32 (0.0, 0.0, 9.81) — float32 9.81 is 0x411CF5C3.
        let payload = [
            0x10, 0x20, 0x02, 0x01, 0x02, //
            0x10, 0x60, 0x04, 0x00, 0x00, 0x27, 0x10, //
            0x40, 0x20, 0x0C, 0, 0, 0, 0, 0, 0, 0, 0, 0x41, 0x1C, 0xF5, 0xC3,
        ];
        let p = decode(&payload).unwrap();
        assert_eq!(p[0], Mtdata2Packet::PacketCounter(0x0102));
        assert_eq!(p[1], Mtdata2Packet::SampleTimeFine(10_000));
        assert_eq!(
            p[2],
            Mtdata2Packet::Vector {
                id: 0x4020,
                values: vec![0.0, 0.0, f64::from(9.81f32)]
            }
        );
        assert_eq!(encode(&p).unwrap(), payload);
    }

    #[test]
    fn fixed_point_formats() {
        // 12.20: 1.5 = 0x00180000. 16.32: -1.25 = int -2, frac 0xC0000000.
        assert_eq!(
            decode_real(Precision::Fp1220, &[0x00, 0x18, 0x00, 0x00]),
            1.5
        );
        assert_eq!(
            decode_real(Precision::Fp1632, &[0xC0, 0, 0, 0, 0xFF, 0xFE]),
            -1.25
        );
        let mut out = Vec::new();
        encode_real(0x2031, Precision::Fp1632, -1.25, &mut out).unwrap();
        assert_eq!(out, [0xC0, 0, 0, 0, 0xFF, 0xFE]);
        assert!(encode_real(0x2031, Precision::Fp1220, 5000.0, &mut Vec::new()).is_err());
        assert_eq!(Precision::of(0x2032), Precision::Fp1632);
        assert_eq!(CoordinateFrame::of(0x2014), CoordinateFrame::Ned);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(matches!(
            decode(&[0x10, 0x20, 0x03, 1, 2, 3]),
            Err(Mtdata2Error::Size { expected: 2, .. })
        ));
        assert!(matches!(
            decode(&[0x10, 0x20, 0x05, 1]),
            Err(Mtdata2Error::Truncated { .. })
        ));
        assert!(matches!(
            decode(&[0x10]),
            Err(Mtdata2Error::Header { offset: 0 })
        ));
        assert!(matches!(
            decode(&[0x20, 0x10, 0x0F]),
            Err(Mtdata2Error::Truncated { .. })
        ));
        assert_eq!(
            decode(&[0x99, 0x90, 0x01, 7]).unwrap(),
            vec![Mtdata2Packet::Unknown {
                id: 0x9990,
                data: vec![7]
            }]
        );
    }
}
