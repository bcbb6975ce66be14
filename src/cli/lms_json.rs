//! JSON views of scans for `roadscan lms scan` — the shape `roadscan decode` prints:
//! `{"type":"LMDscandata","telegram_counter":…,"channels":[{"name":"DIST1","bits":16,"values":[…]}],…}`.

use roadscan::sensors::lms::client::Scan;
use roadscan::sensors::lms::lms400::Lms400Scan;
use roadscan::sensors::lms::scandata::{Channel, ScanData};
use serde_json::{json, Value};

/// One scan as a JSON object.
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
        "scale_factor": ch.scale_factor,
        "scale_offset": ch.scale_offset,
        "start_angle_deg": ch.start_angle_deg(),
        "angular_step_deg": ch.angular_step_deg(),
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
    let timestamp = s.timestamp.map(|t| {
        json!({
            "year": t.year, "month": t.month, "day": t.day,
            "hour": t.hour, "minute": t.minute, "second": t.second, "microsecond": t.microsecond,
        })
    });
    json!({
        "type": "LMDscandata",
        "version": s.version,
        "device_number": s.device_number,
        "serial_number": s.serial_number,
        "device_status": s.device_status,
        "telegram_counter": s.telegram_counter,
        "scan_counter": s.scan_counter,
        "time_since_startup_us": s.time_since_startup_us,
        "time_of_transmission_us": s.time_of_transmission_us,
        "scan_frequency_hz": s.scan_frequency_hz(),
        "measurement_frequency_hz": s.measurement_frequency_hz(),
        "encoders": s.encoders.len(),
        "channels": channels,
        "timestamp": timestamp,
    })
}

/// The legacy LMS400 frame with the same channel shape (distances as `DIST1`, remission as
/// `RSSI1`; the frame's distance scaling is the channel's scale factor, range mm = raw·scale).
fn lms400_json(s: &Lms400Scan) -> Value {
    let start = f64::from(s.start_angle_1e4deg) / 10_000.0;
    let step = f64::from(s.angular_step_1e4deg) / 10_000.0;
    let mut channels = Vec::new();
    if s.format.has_distance() {
        channels.push(json!({
            "name": "DIST1", "bits": 16, "scale_factor": s.distance_scaling, "scale_offset": 0,
            "start_angle_deg": start, "angular_step_deg": step, "values": s.distances,
        }));
    }
    if s.format.has_remission() {
        channels.push(json!({
            "name": "RSSI1", "bits": 8, "scale_factor": s.remission_scaling, "scale_offset": 0,
            "start_angle_deg": start, "angular_step_deg": step, "values": s.remissions,
        }));
    }
    json!({
        "type": "LMS400",
        "format": format!("0x{:02X}", s.format.code()),
        "scan_counter": s.scan_counter(),
        "telegram_counter": s.scan_counter(),
        "scan_frequency_hz": s.scan_frequency,
        "encoder_position": s.encoder_position(),
        "channels": channels,
    })
}
