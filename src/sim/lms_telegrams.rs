//! The scan telegrams an emulated scanner sends: LMDscandata (LMS1xx) and the legacy LMS400
//! measurement frame, built from one measured scan and the device state.

use std::time::{Instant, SystemTime};

use super::lms_device::LMS111_IDENT;
use super::lms_state::{self, remission_u16, remission_u8, BeamValues, Device};
use crate::sensors::lms::lms400::{Lms400Format, Lms400Scan};
use crate::sensors::lms::scandata::{
    Channel, ScanData, Timestamp, MEASUREMENT_FREQUENCY_HZ_PER_UNIT,
};

/// The real LMS111 reports `device_status` `01 00` for its first 7 scans of a measurement,
/// then `00 00` (reference §10, capture); the emulator counts from the last configuration.
const SETTLING_SCANS: u64 = 7;
const STATUS_SETTLING: [u8; 2] = [1, 0];
const STATUS_OK: [u8; 2] = [0, 0];

/// Angular units per full turn: 360° in 1/10000° (reference §3).
const TURN_1E4DEG: f64 = 3_600_000.0;

/// The LMDscandata telegram of one measured scan.
pub fn lmd_scan(
    dev: &Device,
    beams: &BeamValues,
    counter: u16,
    due: Instant,
    now: Instant,
) -> ScanData {
    let scan = &dev.state.scan;
    let content = &dev.state.content;
    let step = u16::try_from(beams.step_tenmdeg).unwrap_or(u16::MAX);
    let header = |name: &[u8; 5]| (*name, beams.start_angle_1e4deg, step);
    let channel16 = |(name, start, step): ([u8; 5], i32, u16), values: Vec<u16>| Channel {
        name,
        scale_factor: 1.0,
        scale_offset: 0.0,
        start_angle_1e4deg: start,
        angular_step_1e4deg: step,
        values,
    };
    let mut channels_16bit = vec![channel16(header(b"DIST1"), beams.distance_mm.clone())];
    let mut channels_8bit = Vec::new();
    if content.remission && content.remission_16bit {
        let values = beams.remission.iter().map(|&r| remission_u16(r)).collect();
        channels_16bit.push(channel16(header(b"RSSI1"), values));
    } else if content.remission {
        channels_8bit.push(Channel {
            name: *b"RSSI1",
            scale_factor: 1.0,
            scale_offset: 0.0,
            start_angle_1e4deg: beams.start_angle_1e4deg,
            angular_step_1e4deg: step,
            values: beams.remission.iter().map(|&r| remission_u8(r)).collect(),
        });
    }
    // Measurement frequency = beams per second over a full turn, in units of 100 Hz [§3]:
    // 50 Hz at 0.5° → 36 kHz → 360.
    let beams_per_turn = TURN_1E4DEG / f64::from(scan.angular_step_1e4deg.max(1));
    let measurement_100hz = (lms_state::frequency_hz(scan) * beams_per_turn
        / MEASUREMENT_FREQUENCY_HZ_PER_UNIT)
        .round() as u32;
    ScanData {
        version: 1,
        device_number: 1,
        serial_number: dev.serial_number,
        device_status: if dev.scan_index(due) < SETTLING_SCANS {
            STATUS_SETTLING
        } else {
            STATUS_OK
        },
        telegram_counter: counter,
        scan_counter: (dev.scan_index(due) & 0xFFFF) as u16,
        time_since_startup_us: dev.clock_us(due),
        time_of_transmission_us: dev.clock_us(now),
        digital_inputs: [0, 0],
        digital_outputs: [0, 0],
        layer_angle: 0,
        scan_frequency_centihz: scan.scan_frequency_centihz,
        measurement_frequency_100hz: measurement_100hz,
        encoders: Vec::new(),
        channels_16bit,
        channels_8bit,
        position: None,
        device_name: content.device_name.then(|| LMS111_IDENT.to_owned()),
        comment: content.comment.then(|| "roadscan emulator".to_owned()),
        timestamp: content.time.then(|| utc_timestamp(SystemTime::now())),
        event: None,
    }
}

/// The legacy LMS400 frame of one measured scan: mm distances (scaling 1), 8-bit remission.
pub fn lms400_scan(
    dev: &Device,
    beams: &BeamValues,
    format: Lms400Format,
    counter: u16,
) -> Lms400Scan {
    Lms400Scan {
        format,
        distance_scaling: 1,
        start_angle_1e4deg: beams.start_angle_1e4deg,
        angular_step_1e4deg: u16::try_from(beams.step_tenmdeg).unwrap_or(u16::MAX),
        scan_frequency: lms_state::frequency_hz(&dev.state.scan).round() as u16,
        remission_scaling: 1,
        remission_start: 0,
        remission_end: u16::from(u8::MAX),
        distances: if format.has_distance() {
            beams.distance_mm.clone()
        } else {
            Vec::new()
        },
        remissions: if format.has_remission() {
            beams.remission.iter().map(|&r| remission_u8(r)).collect()
        } else {
            Vec::new()
        },
        trailer: Lms400Scan::trailer_with(counter, 0),
    }
}

/// Civil UTC date and time of `t`.
pub fn utc_timestamp(t: SystemTime) -> Timestamp {
    let since = t.duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default();
    let c = crate::civil_time::civil_from_unix_seconds(
        i64::try_from(since.as_secs()).unwrap_or(i64::MAX),
    );
    Timestamp {
        year: c.year.clamp(0, i64::from(u16::MAX)) as u16,
        month: c.month,
        day: c.day,
        hour: c.hour,
        minute: c.minute,
        second: c.second,
        microsecond: since.subsec_micros(),
    }
}
