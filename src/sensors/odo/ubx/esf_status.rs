//! UBX-ESF-STATUS (0x10 0x10): fusion mode and the state of each external sensor.
//!
//! Layout from the u-blox 8 / M8 receiver description (UBX-13003221), UBX-ESF-STATUS
//! (version 2); it matches both gpsd dead-reckoning logs byte for byte (16 + 4·numSens).
//!
//! ```text
//!  0 iTOW u32 ms | 4 version u8 | 5 reserved [7] | 12 fusionMode u8 | 13 reserved [2]
//! 15 numSens u8  | 16+4i sensStatus1 X1 (bits 0–5 type, 6 used, 7 ready)
//!                        sensStatus2 X1 (bits 0–1 calibStatus, 2–3 timeStatus)
//!                        freq u8 Hz | faults X1
//! ```

use super::{read_u32, UbxMessageError};

/// Bytes before the per-sensor blocks.
pub const ESF_STATUS_HEADER_BYTES: usize = 16;
/// Bytes per sensor block.
pub const ESF_STATUS_SENSOR_BYTES: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EsfSensorStatus {
    /// Same numbering as ESF-MEAS data types (5 gyro z, 10 single tick, 16 accel x, …).
    pub data_type: u8,
    pub used: bool,
    pub ready: bool,
    /// 0 not calibrated, 1 calibrating, 2/3 calibrated.
    pub calib_status: u8,
    /// 0 no data, 1 first byte used as time, 2 event input, 3 time tag in data.
    pub time_status: u8,
    pub freq_hz: u8,
    pub faults: u8,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EsfStatus {
    pub itow_ms: u32,
    pub version: u8,
    /// 0 initialising, 1 fusion, 2 suspended, 3 disabled.
    pub fusion_mode: u8,
    pub sensors: Vec<EsfSensorStatus>,
}

pub fn parse(p: &[u8]) -> Result<EsfStatus, UbxMessageError> {
    const NAME: &str = "ESF-STATUS";
    let (Some(&version), Some(&fusion_mode), Some(&num)) = (p.get(4), p.get(12), p.get(15)) else {
        return Err(UbxMessageError::Length {
            message: NAME,
            expected: ESF_STATUS_HEADER_BYTES,
            got: p.len(),
        });
    };
    let expected = ESF_STATUS_HEADER_BYTES + ESF_STATUS_SENSOR_BYTES * usize::from(num);
    if p.len() != expected {
        return Err(UbxMessageError::Length {
            message: NAME,
            expected,
            got: p.len(),
        });
    }
    let sensors = p
        .get(ESF_STATUS_HEADER_BYTES..)
        .unwrap_or_default()
        .chunks_exact(ESF_STATUS_SENSOR_BYTES)
        .map(|c| {
            let (s1, s2, freq_hz, faults) = match *c {
                [a, b, f, x] => (a, b, f, x),
                _ => (0, 0, 0, 0),
            };
            EsfSensorStatus {
                data_type: s1 & 0x3F,
                used: s1 & 0x40 != 0,
                ready: s1 & 0x80 != 0,
                calib_status: s2 & 0x03,
                time_status: (s2 >> 2) & 0x03,
                freq_hz,
                faults,
            }
        })
        .collect();
    Ok(EsfStatus {
        itow_ms: read_u32(NAME, p, 0)?,
        version,
        fusion_mode,
        sensors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neo_m8l_status_payload() {
        // First ESF-STATUS payload of gpsd's ublox-neo-m8l.log (tests/data/gpsd-ubx-dr).
        let hex =
            "9024a20d024002000000000001000006c5070b00cd070b00ce070b00d0060b00d1060b00d2060b00";
        let p: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let s = parse(&p).unwrap();
        assert_eq!((s.version, s.fusion_mode, s.sensors.len()), (2, 1, 6));
        let types: Vec<u8> = s.sensors.iter().map(|x| x.data_type).collect();
        assert_eq!(types, [5, 13, 14, 16, 17, 18]);
        assert!(s
            .sensors
            .iter()
            .all(|x| x.used && x.ready && x.freq_hz == 11));
        assert!(parse(&p[..39]).is_err());
        assert!(parse(&p[..10]).is_err());
    }
}
