//! ESF (external sensor fusion) messages: ESF-MEAS (0x10 0x02) and ESF-RAW (0x10 0x03).
//!
//! Each measurement is one u32: bits 0–23 data field, bits 24–29 data type
//! [reference/gnss-imu-odometer.md §2, from gpsd driver_ubx.c and ublox-rs esf_meas.rs].
//!
//! ```text
//! ESF-MEAS  0 timeTag u32 ms | 4 flags u16 | 6 id u16 | 8+4i data[i] u32 | [calibTtag u32]
//!           flags bits 11–15 numMeas, bit 3 calibTtagValid
//! ESF-RAW   0 reserved [4]   | 4+8i data[i] u32, sTtag[i] u32
//! ```

use super::{read_u16, read_u32, UbxMessageError};

/// Gyro angular rate: signed 24-bit × 2⁻¹² deg/s (data types 5, 13, 14) [reference §2].
pub const GYRO_DEG_S_PER_LSB: f64 = 1.0 / 4096.0;
/// Acceleration: signed 24-bit × 2⁻¹⁰ m/s² (data types 16, 17, 18) [reference §2].
pub const ACCEL_MPS2_PER_LSB: f64 = 1.0 / 1024.0;
/// Gyro temperature: signed 24-bit × 0.01 °C (data type 12) [reference §2].
pub const GYRO_TEMP_DEG_C_PER_LSB: f64 = 0.01;
/// Speed: bits 0–22 × 1e-3 m/s, bit 23 direction (data type 11) [reference §2, ublox-rs].
pub const SPEED_MPS_PER_LSB: f64 = 1e-3;
/// Wheel-tick count field: bits 0–22 [reference §2, ublox-rs].
pub const TICK_COUNT_MASK: u32 = 0x7F_FFFF;
/// Direction bit of tick and speed fields: 1 = backward [reference §2, ublox-rs].
pub const DIRECTION_BACKWARD_BIT: u32 = 1 << 23;
/// ESF-MEAS flags bit 3: a calibTtag word follows the measurements.
pub const FLAG_CALIB_TTAG_VALID: u16 = 1 << 3;
/// ESF-MEAS flags bits 11–15: number of measurements.
pub const NUM_MEAS_SHIFT: u16 = 11;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wheel {
    FrontLeft,
    FrontRight,
    RearLeft,
    RearRight,
    /// Data type 10: one tick input for the whole vehicle.
    Single,
}

impl Wheel {
    pub fn name(self) -> &'static str {
        match self {
            Wheel::FrontLeft => "front_left",
            Wheel::FrontRight => "front_right",
            Wheel::RearLeft => "rear_left",
            Wheel::RearRight => "rear_right",
            Wheel::Single => "single",
        }
    }
}

/// One decoded measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EsfValue {
    GyroDegS {
        axis: Axis,
        deg_s: f64,
    },
    AccelMps2 {
        axis: Axis,
        mps2: f64,
    },
    GyroTempDegC(f64),
    /// Tick count as sent (23 bits; whether cumulative is not stated by the sources).
    WheelTicks {
        wheel: Wheel,
        ticks: u32,
        backward: bool,
    },
    /// Signed by the direction bit (negative = backward).
    SpeedMps(f64),
    /// Data type this decoder does not know; raw 24-bit field kept.
    Unknown {
        data_type: u8,
        field: u32,
    },
}

/// Sign-extend a 24-bit two's-complement field. The NEO-M8L log settles two's complement
/// over sign-magnitude: see `tests/ubx_gpsd.rs` (gpsd's values, physically plausible rates).
pub fn signed24(field: u32) -> i32 {
    ((field << 8) as i32) >> 8
}

/// Decode one ESF data word (bits 0–23 field, 24–29 type).
pub fn decode_word(word: u32) -> EsfValue {
    let field = word & 0xFF_FFFF;
    let data_type = ((word >> 24) & 0x3F) as u8;
    let s = f64::from(signed24(field));
    let backward = field & DIRECTION_BACKWARD_BIT != 0;
    let ticks = |wheel| EsfValue::WheelTicks {
        wheel,
        ticks: field & TICK_COUNT_MASK,
        backward,
    };
    match data_type {
        5 => EsfValue::GyroDegS {
            axis: Axis::Z,
            deg_s: s * GYRO_DEG_S_PER_LSB,
        },
        13 => EsfValue::GyroDegS {
            axis: Axis::Y,
            deg_s: s * GYRO_DEG_S_PER_LSB,
        },
        14 => EsfValue::GyroDegS {
            axis: Axis::X,
            deg_s: s * GYRO_DEG_S_PER_LSB,
        },
        16 => EsfValue::AccelMps2 {
            axis: Axis::X,
            mps2: s * ACCEL_MPS2_PER_LSB,
        },
        17 => EsfValue::AccelMps2 {
            axis: Axis::Y,
            mps2: s * ACCEL_MPS2_PER_LSB,
        },
        18 => EsfValue::AccelMps2 {
            axis: Axis::Z,
            mps2: s * ACCEL_MPS2_PER_LSB,
        },
        12 => EsfValue::GyroTempDegC(s * GYRO_TEMP_DEG_C_PER_LSB),
        6 => ticks(Wheel::FrontLeft),
        7 => ticks(Wheel::FrontRight),
        8 => ticks(Wheel::RearLeft),
        9 => ticks(Wheel::RearRight),
        10 => ticks(Wheel::Single),
        11 => {
            let magnitude = f64::from(field & TICK_COUNT_MASK) * SPEED_MPS_PER_LSB;
            EsfValue::SpeedMps(if backward { -magnitude } else { magnitude })
        }
        _ => EsfValue::Unknown { data_type, field },
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct EsfMeas {
    /// Sensor time tag, ms.
    pub time_tag_ms: u32,
    pub flags: u16,
    /// Data provider.
    pub provider_id: u16,
    pub values: Vec<EsfValue>,
    pub calib_ttag: Option<u32>,
}

pub fn parse_meas(p: &[u8]) -> Result<EsfMeas, UbxMessageError> {
    const NAME: &str = "ESF-MEAS";
    let flags = read_u16(NAME, p, 4)?;
    let n = usize::from(flags >> NUM_MEAS_SHIFT);
    let calib = flags & FLAG_CALIB_TTAG_VALID != 0;
    let expected = 8 + 4 * n + if calib { 4 } else { 0 };
    if p.len() != expected {
        return Err(UbxMessageError::Length {
            message: NAME,
            expected,
            got: p.len(),
        });
    }
    let values = (0..n)
        .map(|i| read_u32(NAME, p, 8 + 4 * i).map(decode_word))
        .collect::<Result<_, _>>()?;
    Ok(EsfMeas {
        time_tag_ms: read_u32(NAME, p, 0)?,
        flags,
        provider_id: read_u16(NAME, p, 6)?,
        values,
        calib_ttag: if calib {
            Some(read_u32(NAME, p, 8 + 4 * n)?)
        } else {
            None
        },
    })
}

/// One ESF-RAW sample: a measurement and its sensor time tag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EsfRawSample {
    pub value: EsfValue,
    /// Sensor time tag (raw units, as gpsd reports it).
    pub sensor_time_tag: u32,
}

pub fn parse_raw(p: &[u8]) -> Result<Vec<EsfRawSample>, UbxMessageError> {
    const NAME: &str = "ESF-RAW";
    if p.len() < 4 || !(p.len() - 4).is_multiple_of(8) {
        return Err(UbxMessageError::Length {
            message: NAME,
            expected: 4 + 8 * (p.len().saturating_sub(4) / 8),
            got: p.len(),
        });
    }
    (0..(p.len() - 4) / 8)
        .map(|i| {
            Ok(EsfRawSample {
                value: decode_word(read_u32(NAME, p, 4 + 8 * i)?),
                sensor_time_tag: read_u32(NAME, p, 8 + 8 * i)?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn word(data_type: u32, field: u32) -> u32 {
        data_type << 24 | (field & 0xFF_FFFF)
    }

    #[test]
    fn scales_and_signs() {
        // -1 LSB gyro z = -2^-12 deg/s; 1024 LSB accel = 1 m/s^2; 3121 LSB temp = 31.21 °C.
        assert_eq!(
            decode_word(word(5, 0xFF_FFFF)),
            EsfValue::GyroDegS {
                axis: Axis::Z,
                deg_s: -1.0 / 4096.0
            }
        );
        assert_eq!(
            decode_word(word(18, 1024)),
            EsfValue::AccelMps2 {
                axis: Axis::Z,
                mps2: 1.0
            }
        );
        assert_eq!(
            decode_word(word(12, 3121)),
            EsfValue::GyroTempDegC(3121.0 * 0.01)
        );
        assert_eq!(
            decode_word(word(10, (1 << 23) | 77)),
            EsfValue::WheelTicks {
                wheel: Wheel::Single,
                ticks: 77,
                backward: true
            }
        );
        assert_eq!(
            decode_word(word(11, (1 << 23) | 1500)),
            EsfValue::SpeedMps(-1.5)
        );
        assert_eq!(
            decode_word(word(33, 5)),
            EsfValue::Unknown {
                data_type: 33,
                field: 5
            }
        );
    }

    #[test]
    fn meas_length_follows_flags() {
        let mut p = vec![0u8; 8];
        p[5] = 2 << 3; // numMeas = 2 (flags bits 11-15 → high byte bits 3-7)
        p.extend_from_slice(&word(10, 5).to_le_bytes());
        assert!(matches!(
            parse_meas(&p),
            Err(UbxMessageError::Length {
                expected: 16,
                got: 12,
                ..
            })
        ));
        p.extend_from_slice(&word(6, 9).to_le_bytes());
        let m = parse_meas(&p).unwrap();
        assert_eq!(m.values.len(), 2);
        assert_eq!(m.calib_ttag, None);
        assert!(parse_raw(&[0; 7]).is_err());
        assert_eq!(parse_raw(&[0; 12]).unwrap().len(), 1);
    }
}
