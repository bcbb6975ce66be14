//! JSON views of decoded telegrams for `roadscan decode` (one object per telegram).

use serde_json::{json, Map, Value};

use roadscan::sensors::lms::lms400::Lms400Scan;
use roadscan::sensors::lms::{
    Channel, OutputRange, Reply, Request, ScanConfig, ScanData, ScanDataConfig,
};

/// Hex of raw bytes, for pass-through telegrams.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `type` names what the object holds, `name` is the telegram's name on the wire; they differ
/// only where one name carries two things (`sEA LMDscandata` is not a scan).
fn obj(kind: &str, name: &str) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("type".into(), json!(name));
    m.insert("kind".into(), json!(kind));
    m.insert("name".into(), json!(name));
    m
}

fn extend(m: &mut Map<String, Value>, v: Value) {
    if let Value::Object(o) = v {
        m.extend(o);
    }
}

fn deg(v: impl Into<f64>) -> f64 {
    v.into() / 10_000.0
}

fn scan_config(c: &ScanConfig) -> Value {
    json!({
        "scan_frequency_hz": f64::from(c.scan_frequency_centihz) / 100.0,
        "scan_frequency_centihz": c.scan_frequency_centihz,
        "sectors": c.sectors,
        "angular_step_deg": deg(c.angular_step_1e4deg),
        "start_angle_deg": deg(c.start_angle_1e4deg),
        "stop_angle_deg": deg(c.stop_angle_1e4deg),
        "angular_step_1e4deg": c.angular_step_1e4deg,
        "start_angle_1e4deg": c.start_angle_1e4deg,
        "stop_angle_1e4deg": c.stop_angle_1e4deg,
    })
}

fn output_range(r: &OutputRange) -> Value {
    json!({
        "sectors": r.sectors,
        "angular_step_deg": deg(r.angular_step_1e4deg),
        "start_angle_deg": deg(r.start_angle_1e4deg),
        "stop_angle_deg": deg(r.stop_angle_1e4deg),
        "angular_step_1e4deg": r.angular_step_1e4deg,
        "start_angle_1e4deg": r.start_angle_1e4deg,
        "stop_angle_1e4deg": r.stop_angle_1e4deg,
    })
}

fn scan_data_config(c: &ScanDataConfig) -> Value {
    json!({
        "output_channel": c.output_channel,
        "remission": c.remission,
        "remission_16bit": c.remission_16bit,
        "unit": c.unit,
        "encoder": c.encoder,
        "position": c.position,
        "device_name": c.device_name,
        "comment": c.comment,
        "time": c.time,
        "output_rate": c.output_rate,
    })
}

fn channel<T: Copy + Into<f64> + serde::Serialize>(
    c: &Channel<T>,
    bits: u8,
    values: bool,
) -> Value {
    let mut v = json!({
        "name": c.name_str(),
        "bits": bits,
        "scale_factor": f64::from(c.scale_factor),
        "scale_offset": f64::from(c.scale_offset),
        "start_angle_deg": c.start_angle_deg(),
        "angular_step_deg": c.angular_step_deg(),
        "start_angle_1e4deg": c.start_angle_1e4deg,
        "angular_step_1e4deg": c.angular_step_1e4deg,
        "num_values": c.values.len(),
    });
    if values {
        if let Value::Object(m) = &mut v {
            m.insert("values".into(), json!(c.values));
        }
    }
    v
}

/// `LMDscandata` with every field.
pub fn scan(kind: &str, s: &ScanData, values: bool) -> Map<String, Value> {
    let mut m = obj(kind, "LMDscandata");
    let channels: Vec<Value> = s
        .channels_16bit
        .iter()
        .map(|c| channel(c, 16, values))
        .chain(s.channels_8bit.iter().map(|c| channel(c, 8, values)))
        .collect();
    extend(
        &mut m,
        json!({
            "version": s.version,
            "device_number": s.device_number,
            "serial_number": s.serial_number,
            "device_status": s.device_status,
            "telegram_counter": s.telegram_counter,
            "scan_counter": s.scan_counter,
            "time_since_startup_us": s.time_since_startup_us,
            "time_of_transmission_us": s.time_of_transmission_us,
            "digital_inputs": s.digital_inputs,
            "digital_outputs": s.digital_outputs,
            "layer_angle": s.layer_angle,
            "scan_frequency_hz": s.scan_frequency_hz(),
            "scan_frequency_centihz": s.scan_frequency_centihz,
            "measurement_frequency_hz": s.measurement_frequency_hz(),
            "measurement_frequency_100hz": s.measurement_frequency_100hz,
            "encoders": s.encoders.iter().map(|e| json!({
                "position_ticks": e.position_ticks,
                "speed_ticks_per_mm": e.speed_ticks_per_mm,
            })).collect::<Vec<_>>(),
            "channels": channels,
            "position": s.position.map(|p| json!({
                "x": p.x, "y": p.y, "z": p.z,
                "x_rotation": p.x_rotation, "y_rotation": p.y_rotation, "z_rotation": p.z_rotation,
                "rotation_type": p.rotation_type,
            })),
            "device_name": s.device_name,
            "comment": s.comment,
            "timestamp": s.timestamp.map(|t| json!({
                "year": t.year, "month": t.month, "day": t.day, "hour": t.hour,
                "minute": t.minute, "second": t.second, "microsecond": t.microsecond,
            })),
            "event": s.event.map(|e| json!({
                "event_type": String::from_utf8_lossy(&e.event_type),
                "encoder_position_ticks": e.encoder_position_ticks,
                "time_us": e.time_us,
                "angle_deg": deg(e.angle_1e4deg),
            })),
        }),
    );
    m
}

pub fn lms400_scan(s: &Lms400Scan, values: bool) -> Map<String, Value> {
    let mut m = obj("measurement", "LMS400scan");
    extend(
        &mut m,
        json!({
            "format": s.format.code(),
            "distance_scaling": s.distance_scaling,
            "start_angle_deg": deg(s.start_angle_1e4deg),
            "angular_step_deg": deg(s.angular_step_1e4deg),
            "num_values": s.len(),
            "scan_frequency": s.scan_frequency,
            "remission_scaling": s.remission_scaling,
            "remission_start": s.remission_start,
            "remission_end": s.remission_end,
            "scan_counter": s.scan_counter(),
            "encoder_position": s.encoder_position(),
            "trailer_hex": hex(&s.trailer),
        }),
    );
    m.insert("telegram_counter".into(), json!(s.scan_counter()));
    // The same `channels` shape as an LMDscandata, so one reader serves both scanners:
    // range mm = raw · distance scaling (reference §8, scaling 1 = mm).
    let channel = |name: &str, bits: u8, scale: u16, n: usize, data: Value| {
        let mut c = json!({
            "name": name, "bits": bits, "scale_factor": f64::from(scale), "scale_offset": 0.0,
            "start_angle_deg": deg(s.start_angle_1e4deg), "angular_step_deg": deg(s.angular_step_1e4deg),
            "start_angle_1e4deg": s.start_angle_1e4deg, "angular_step_1e4deg": s.angular_step_1e4deg,
            "num_values": n,
        });
        if values {
            if let Value::Object(m) = &mut c {
                m.insert("values".into(), data);
            }
        }
        c
    };
    let mut channels = Vec::new();
    if s.format.has_distance() {
        let n = s.distances.len();
        channels.push(channel(
            "DIST1",
            16,
            s.distance_scaling,
            n,
            json!(s.distances),
        ));
    }
    if s.format.has_remission() {
        let n = s.remissions.len();
        channels.push(channel(
            "RSSI1",
            8,
            s.remission_scaling,
            n,
            json!(s.remissions),
        ));
    }
    m.insert("channels".into(), Value::Array(channels));
    m
}

/// One answer as a JSON object (without offset, which the caller adds).
pub fn reply(r: &Reply, values: bool) -> Map<String, Value> {
    let (kind, name) = r.kind_and_name();
    let kind = kind.code();
    let mut m = obj(kind, name);
    let fields = match r {
        Reply::Scan { scan: s, .. } => return scan(kind, s, values),
        Reply::Lms400Scan(s) => return lms400_scan(s, values),
        Reply::Error(e) => {
            let mut m = obj(kind, "sFA");
            m.insert("name".into(), json!(""));
            extend(&mut m, json!({"code": e.code(), "meaning": e.meaning()}));
            return m;
        }
        Reply::AccessMode { granted } => json!({ "granted": granted }),
        Reply::ScanConfigSet { status, config } => {
            let mut v = scan_config(config);
            if let Value::Object(o) = &mut v {
                o.insert("status".into(), json!(status.code()));
                o.insert("status_name".into(), json!(format!("{status:?}")));
            }
            v
        }
        Reply::ScanConfig(c) => scan_config(c),
        Reply::ScanDataConfig(c) => scan_data_config(c),
        Reply::OutputRange(o) => output_range(o),
        Reply::EepromWritten { ok } | Reply::Run { ok } => json!({ "ok": ok }),
        Reply::MeasurementStarted { status } | Reply::MeasurementStopped { status } => {
            json!({ "status": status, "ok": *status == 0 })
        }
        Reply::ScanDataSubscription { enabled } => {
            json!({ "type": "LMDscandataSubscription", "enabled": enabled })
        }
        Reply::DeviceIdent { name, version } => json!({ "name": name, "version": version }),
        Reply::FirmwareVersion(v) => json!({ "version": v }),
        Reply::DeviceState(s) => json!({ "state": s.code(), "state_name": format!("{s:?}") }),
        Reply::Lms400DataRequested { status } | Reply::Lms400DataStopped { status } => {
            json!({ "status": status })
        }
        Reply::Lms400ScanConfigSet {
            status,
            frequency,
            resolution,
            quality,
        } => json!({
            "status": status, "frequency": frequency, "resolution": resolution, "quality": quality,
        }),
        Reply::Unknown { args, .. } => unknown_args(args),
        Reply::HostDialectSet
        | Reply::ScanDataConfigWritten
        | Reply::OutputRangeWritten
        | Reply::MethodAccepted { .. } => json!({}),
    };
    extend(&mut m, fields);
    m
}

fn unknown_args(args: &[u8]) -> Value {
    let printable = args.iter().all(|b| (0x20..0x7F).contains(b));
    if printable {
        json!({ "args_hex": hex(args), "args_text": String::from_utf8_lossy(args) })
    } else {
        json!({ "args_hex": hex(args) })
    }
}

/// One request (host → device frames in a capture) as a JSON object.
pub fn request(r: &Request) -> Map<String, Value> {
    let (kind, name) = r.kind_and_name();
    let mut m = obj(kind.code(), name);
    let fields = match r {
        Request::SetAccessMode {
            level,
            password_hash,
        } => json!({ "level": level, "password_hash": format!("{password_hash:08X}") }),
        Request::SetHostDialect(d) => json!({ "dialect": d.name() }),
        Request::SetScanConfig(c) => scan_config(c),
        Request::WriteScanDataConfig(c) => scan_data_config(c),
        Request::WriteOutputRange(o) => output_range(o),
        Request::SubscribeScanData { enabled } => {
            json!({ "type": "LMDscandataSubscription", "enabled": enabled })
        }
        Request::Lms400RequestData { format } => json!({ "format": format.code() }),
        Request::Lms400SetScanConfig {
            frequency_hz,
            angular_step_deg,
            start_angle_deg,
            span_deg,
        } => json!({
            "frequency_hz": frequency_hz, "angular_step_deg": angular_step_deg,
            "start_angle_deg": start_angle_deg, "span_deg": span_deg,
        }),
        Request::Unknown { args, .. } => unknown_args(args),
        _ => json!({}),
    };
    extend(&mut m, fields);
    m.insert("direction".into(), json!("host->sensor"));
    m
}
