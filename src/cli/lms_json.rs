//! JSON views of scans for `roadscan lms scan`, in the shape `roadscan decode` prints
//! (`cli/decode/json.rs`, private to that verb): `type`, `kind`, `name`, the header fields,
//! and `channels` with `name`, `bits`, scaling, angles and `values`. The LMS400 legacy frame
//! gets the decode verb's fields plus `channels` (`DIST1`, `RSSI1`) like an LMDscandata.

use roadscan::sensors::lms::client::Scan;
use roadscan::sensors::lms::lms400::Lms400Scan;
use roadscan::sensors::lms::scandata::{Channel, ScanData};
use serde_json::{json, Value};

/// Angles in telegrams are in 1/10000° (reference §3, §8).
const UNITS_PER_DEG: f64 = 10_000.0;

/// One scan as a JSON object, values included.
pub fn scan_json(scan: &Scan) -> Value {
    match scan {
        Scan::Lmd(s) => lmd_json(s),
        Scan::Lms400(s) => lms400_json(s),
    }
}

fn channel_json<T: Copy + Into<f64> + serde::Serialize>(ch: &Channel<T>, bits: u8) -> Value {
    json!({
        "name": ch.name_str(),
        "bits": bits,
        "scale_factor": f64::from(ch.scale_factor),
        "scale_offset": f64::from(ch.scale_offset),
        "start_angle_deg": ch.start_angle_deg(),
        "angular_step_deg": ch.angular_step_deg(),
        "start_angle_1e4deg": ch.start_angle_1e4deg,
        "angular_step_1e4deg": ch.angular_step_1e4deg,
        "num_values": ch.values.len(),
        "values": ch.values,
    })
}

fn lmd_json(s: &ScanData) -> Value {
    let channels: Vec<Value> = s
        .channels_16bit
        .iter()
        .map(|c| channel_json(c, 16))
        .chain(s.channels_8bit.iter().map(|c| channel_json(c, 8)))
        .collect();
    json!({
        "type": "LMDscandata",
        "kind": "sRA",
        "name": "LMDscandata",
        "version": s.version,
        "device_number": s.device_number,
        "serial_number": s.serial_number,
        "device_status": s.device_status,
        "telegram_counter": s.telegram_counter,
        "scan_counter": s.scan_counter,
        "time_since_startup_us": s.time_since_startup_us,
        "time_of_transmission_us": s.time_of_transmission_us,
        "scan_frequency_hz": s.scan_frequency_hz(),
        "scan_frequency_centihz": s.scan_frequency_centihz,
        "measurement_frequency_hz": s.measurement_frequency_hz(),
        "measurement_frequency_100hz": s.measurement_frequency_100hz,
        "channels": channels,
        "device_name": s.device_name,
        "comment": s.comment,
        "timestamp": s.timestamp.map(|t| json!({
            "year": t.year, "month": t.month, "day": t.day, "hour": t.hour,
            "minute": t.minute, "second": t.second, "microsecond": t.microsecond,
        })),
    })
}

/// Range mm = raw · distance scaling (reference §8, scaling 1 = mm).
fn lms400_json(s: &Lms400Scan) -> Value {
    let start = f64::from(s.start_angle_1e4deg) / UNITS_PER_DEG;
    let step = f64::from(s.angular_step_1e4deg) / UNITS_PER_DEG;
    let channel = |name: &str, bits: u8, scale: u16, values: Value, n: usize| {
        json!({
            "name": name, "bits": bits, "scale_factor": f64::from(scale), "scale_offset": 0.0,
            "start_angle_deg": start, "angular_step_deg": step,
            "start_angle_1e4deg": s.start_angle_1e4deg, "angular_step_1e4deg": s.angular_step_1e4deg,
            "num_values": n, "values": values,
        })
    };
    let mut channels = Vec::new();
    if s.format.has_distance() {
        channels.push(channel(
            "DIST1",
            16,
            s.distance_scaling,
            json!(s.distances),
            s.distances.len(),
        ));
    }
    if s.format.has_remission() {
        channels.push(channel(
            "RSSI1",
            8,
            s.remission_scaling,
            json!(s.remissions),
            s.remissions.len(),
        ));
    }
    json!({
        "type": "LMS400scan",
        "kind": "measurement",
        "name": "LMS400scan",
        "format": s.format.code(),
        "distance_scaling": s.distance_scaling,
        "start_angle_deg": start,
        "angular_step_deg": step,
        "num_values": s.len(),
        "scan_frequency": s.scan_frequency,
        "remission_scaling": s.remission_scaling,
        "scan_counter": s.scan_counter(),
        "telegram_counter": s.scan_counter(),
        "encoder_position": s.encoder_position(),
        "channels": channels,
    })
}
