//! UBX-NAV-PVT (0x01 0x07): navigation position, velocity, time solution.
//!
//! Offsets and scales from the u-blox 8 / M8 receiver description (UBX-13003221), section
//! UBX-NAV-PVT; the 84-byte form of protocol < 15 lacks headVeh/magDec/magAcc.
//!
//! ```text
//!  0 iTOW u32 ms   4 year u16  6 month 7 day 8 hour 9 min 10 sec u8  11 valid X1
//! 12 tAcc u32 ns  16 nano i32 ns  20 fixType u8  21 flags X1  22 flags2 X1  23 numSV u8
//! 24 lon i32 1e-7°  28 lat i32 1e-7°  32 height i32 mm (ellipsoid)  36 hMSL i32 mm
//! 40 hAcc u32 mm  44 vAcc u32 mm  48 velN 52 velE 56 velD i32 mm/s  60 gSpeed i32 mm/s
//! 64 headMot i32 1e-5°  68 sAcc u32 mm/s  72 headAcc u32 1e-5°  76 pDOP u16 0.01
//! ```

use super::{read_u16, read_u32, UbxMessageError};
use crate::civil_time::{self, civil_from_days};

/// Latitude/longitude scale, degrees per LSB (NAV-PVT lon/lat).
pub const DEG_PER_LSB_1E7: f64 = 1e-7;
/// Heading scale, degrees per LSB (NAV-PVT headMot/headAcc).
pub const HEADING_DEG_PER_LSB: f64 = 1e-5;
/// pDOP scale per LSB.
pub const DOP_PER_LSB: f64 = 0.01;
/// Payload length without the protocol-15 tail.
pub const NAV_PVT_MIN_BYTES: usize = 84;

#[derive(Debug, Clone, PartialEq)]
pub struct NavPvt {
    pub itow_ms: u32,
    pub year: u16,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
    pub valid: u8,
    /// Fraction of second, may be negative (−1e9…1e9 ns).
    pub nano_ns: i32,
    /// 0 none, 1 DR only, 2 2-D, 3 3-D, 4 GNSS+DR, 5 time only.
    pub fix_type: u8,
    pub flags: u8,
    pub num_sv: u8,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub height_ellipsoid_m: f64,
    pub height_msl_m: f64,
    pub h_acc_m: f64,
    pub v_acc_m: f64,
    pub vel_ned_mps: [f64; 3],
    pub ground_speed_mps: f64,
    pub heading_motion_deg: f64,
    pub pdop: f64,
}

fn i32_at(p: &[u8], off: usize) -> Result<i32, UbxMessageError> {
    read_u32("NAV-PVT", p, off).map(|v| v as i32)
}

fn byte(p: &[u8], off: usize) -> Result<u8, UbxMessageError> {
    p.get(off).copied().ok_or(UbxMessageError::Length {
        message: "NAV-PVT",
        expected: NAV_PVT_MIN_BYTES,
        got: p.len(),
    })
}

/// NAV-PVT `valid` bits 0–1: validDate, validTime.
pub const VALID_DATE_AND_TIME: u8 = 0b11;

impl NavPvt {
    /// UTC as ISO 8601 with milliseconds, when the receiver flags date and time valid.
    /// `nano` may be negative, so the instant is built from the civil date and re-split.
    pub fn utc_iso(&self) -> Option<String> {
        if self.valid & VALID_DATE_AND_TIME != VALID_DATE_AND_TIME {
            return None;
        }
        let days = days_from_civil(i64::from(self.year), self.month, self.day)?;
        let seconds = days * 86_400
            + i64::from(self.hour) * 3600
            + i64::from(self.minute) * 60
            + i64::from(self.second);
        let total_ms = seconds * 1000 + (i64::from(self.nano_ns) as f64 / 1e6).round() as i64;
        let (day_index, ms_of_day) = (
            total_ms.div_euclid(86_400_000),
            total_ms.rem_euclid(86_400_000),
        );
        let (y, m, d) = civil_from_days(day_index);
        Some(format!(
            "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{:03}Z",
            ms_of_day / 3_600_000,
            ms_of_day / 60_000 % 60,
            ms_of_day / 1000 % 60,
            ms_of_day % 1000
        ))
    }
}

/// Days since 1970-01-01 of a date; `None` for a month or day out of range.
fn days_from_civil(year: i64, month: u8, day: u8) -> Option<i64> {
    ((1..=12).contains(&month) && (1..=31).contains(&day))
        .then(|| civil_time::days_from_civil(year, i64::from(month), i64::from(day)))
}

pub fn parse(p: &[u8]) -> Result<NavPvt, UbxMessageError> {
    if p.len() < NAV_PVT_MIN_BYTES {
        return Err(UbxMessageError::Length {
            message: "NAV-PVT",
            expected: NAV_PVT_MIN_BYTES,
            got: p.len(),
        });
    }
    let mm = |off| i32_at(p, off).map(|v| f64::from(v) * 1e-3);
    Ok(NavPvt {
        itow_ms: read_u32("NAV-PVT", p, 0)?,
        year: read_u16("NAV-PVT", p, 4)?,
        month: byte(p, 6)?,
        day: byte(p, 7)?,
        hour: byte(p, 8)?,
        minute: byte(p, 9)?,
        second: byte(p, 10)?,
        valid: byte(p, 11)?,
        nano_ns: i32_at(p, 16)?,
        fix_type: byte(p, 20)?,
        flags: byte(p, 21)?,
        num_sv: byte(p, 23)?,
        lon_deg: f64::from(i32_at(p, 24)?) * DEG_PER_LSB_1E7,
        lat_deg: f64::from(i32_at(p, 28)?) * DEG_PER_LSB_1E7,
        height_ellipsoid_m: mm(32)?,
        height_msl_m: mm(36)?,
        h_acc_m: f64::from(read_u32("NAV-PVT", p, 40)?) * 1e-3,
        v_acc_m: f64::from(read_u32("NAV-PVT", p, 44)?) * 1e-3,
        vel_ned_mps: [mm(48)?, mm(52)?, mm(56)?],
        ground_speed_mps: mm(60)?,
        heading_motion_deg: f64::from(i32_at(p, 64)?) * HEADING_DEG_PER_LSB,
        pdop: f64::from(read_u16("NAV-PVT", p, 76)?) * DOP_PER_LSB,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates_round_trip_and_negative_nano_borrows() {
        assert_eq!(days_from_civil(1970, 1, 1), Some(0));
        assert_eq!(days_from_civil(2000, 3, 1), Some(11_017));
        for z in [-1, 0, 11_016, 11_017, 19_752, 40_000] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m as u8, d as u8), Some(z));
        }
        let mut p = vec![0u8; 92];
        p[4..6].copy_from_slice(&2024u16.to_le_bytes());
        p[6] = 1;
        p[7] = 1;
        p[11] = VALID_DATE_AND_TIME;
        p[16..20].copy_from_slice(&(-1_000_000i32).to_le_bytes());
        let pvt = parse(&p).unwrap();
        assert_eq!(pvt.utc_iso().as_deref(), Some("2023-12-31T23:59:59.999Z"));
        assert!(parse(&p[..80]).is_err());
    }
}
