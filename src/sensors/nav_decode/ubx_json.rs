//! UBX messages as JSON objects.

use serde_json::{json, Value};

use super::NavDecodeSummary;
use crate::sensors::odo::ubx::esf::{Axis, EsfValue};
use crate::sensors::odo::ubx::{self, message_name, UbxFramer, UbxFramingError, UbxMessage};

pub(super) fn decode(
    input: &[u8],
    summary: &mut NavDecodeSummary,
    emit: &mut impl FnMut(Value) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut framer = UbxFramer::new();
    framer.push(input);
    while let Some(result) = framer.try_read() {
        let value = match result {
            Err(e) => {
                let kind = match e {
                    UbxFramingError::ChecksumMismatch { .. } => "checksum",
                    UbxFramingError::TooLong { .. } => "framing",
                };
                json!({"type": "error", "kind": kind, "error": e.to_string()})
            }
            Ok(frame) => {
                let name = message_name(frame.class, frame.id);
                match ubx::decode(&frame) {
                    Ok(message) => {
                        summary.count(&name);
                        message_json(&name, &message)
                    }
                    Err(e) => {
                        summary.decode_errors += 1;
                        json!({"type": "error", "kind": "decode", "message": name,
                               "error": e.to_string(), "offset": frame.offset})
                    }
                }
            }
        };
        emit(value)?;
    }
    framer.finish();
    let stats = framer.stats();
    summary.checksum_errors = stats.checksum_errors;
    summary.framing_errors = stats.too_long;
    summary.bytes_skipped = stats.bytes_skipped;
    Ok(())
}

fn axis(a: Axis) -> &'static str {
    match a {
        Axis::X => "x",
        Axis::Y => "y",
        Axis::Z => "z",
    }
}

/// One ESF measurement: `data_type` plus a key named after quantity and unit.
pub fn esf_value_json(data_type: u8, v: &EsfValue) -> Value {
    let mut m = serde_json::Map::new();
    m.insert("data_type".into(), data_type.into());
    match *v {
        EsfValue::GyroDegS { axis: a, deg_s } => {
            m.insert(format!("gyro_{}_deg_s", axis(a)), deg_s.into());
        }
        EsfValue::AccelMps2 { axis: a, mps2 } => {
            m.insert(format!("acc_{}_mps2", axis(a)), mps2.into());
        }
        EsfValue::GyroTempDegC(c) => {
            m.insert("gyro_temp_deg_c".into(), c.into());
        }
        EsfValue::WheelTicks {
            wheel,
            ticks,
            backward,
        } => {
            m.insert("wheel".into(), wheel.name().into());
            m.insert("ticks".into(), ticks.into());
            m.insert("backward".into(), backward.into());
        }
        EsfValue::SpeedMps(s) => {
            m.insert("speed_mps".into(), s.into());
        }
        EsfValue::Unknown { field, .. } => {
            m.insert("raw_field".into(), field.into());
        }
    }
    Value::Object(m)
}

fn data_type_of(word_value: &EsfValue, fallback: u8) -> u8 {
    match *word_value {
        EsfValue::GyroDegS { axis: Axis::Z, .. } => 5,
        EsfValue::GyroDegS { axis: Axis::Y, .. } => 13,
        EsfValue::GyroDegS { axis: Axis::X, .. } => 14,
        EsfValue::AccelMps2 { axis: Axis::X, .. } => 16,
        EsfValue::AccelMps2 { axis: Axis::Y, .. } => 17,
        EsfValue::AccelMps2 { axis: Axis::Z, .. } => 18,
        EsfValue::GyroTempDegC(_) => 12,
        EsfValue::WheelTicks { wheel, .. } => match wheel {
            ubx::esf::Wheel::FrontLeft => 6,
            ubx::esf::Wheel::FrontRight => 7,
            ubx::esf::Wheel::RearLeft => 8,
            ubx::esf::Wheel::RearRight => 9,
            ubx::esf::Wheel::Single => 10,
        },
        EsfValue::SpeedMps(_) => 11,
        EsfValue::Unknown { data_type, .. } => data_type.max(fallback),
    }
}

pub fn message_json(name: &str, message: &UbxMessage) -> Value {
    match message {
        UbxMessage::EsfMeas(m) => {
            let values: Vec<Value> = m
                .values
                .iter()
                .map(|v| esf_value_json(data_type_of(v, 0), v))
                .collect();
            json!({"type": "ubx", "message": name, "time_tag_ms": m.time_tag_ms,
                   "flags": m.flags, "provider_id": m.provider_id,
                   "calib_ttag": m.calib_ttag, "measurements": values})
        }
        UbxMessage::EsfRaw(samples) => {
            let values: Vec<Value> = samples
                .iter()
                .map(|s| {
                    let mut v = esf_value_json(data_type_of(&s.value, 0), &s.value);
                    if let Value::Object(o) = &mut v {
                        o.insert("sensor_time_tag".into(), s.sensor_time_tag.into());
                    }
                    v
                })
                .collect();
            json!({"type": "ubx", "message": name, "samples": values})
        }
        UbxMessage::EsfStatus(st) => {
            let sensors: Vec<Value> = st
                .sensors
                .iter()
                .map(|x| {
                    json!({"data_type": x.data_type, "used": x.used, "ready": x.ready,
                           "calib_status": x.calib_status, "time_status": x.time_status,
                           "freq_hz": x.freq_hz, "faults": x.faults})
                })
                .collect();
            json!({"type": "ubx", "message": name, "itow_ms": st.itow_ms, "version": st.version,
                   "fusion_mode": st.fusion_mode, "sensors": sensors})
        }
        UbxMessage::NavPvt(p) => json!({
            "type": "ubx", "message": name, "itow_ms": p.itow_ms, "utc": p.utc_iso(),
            "fix_type": p.fix_type, "satellites": p.num_sv,
            "lat_deg": p.lat_deg, "lon_deg": p.lon_deg,
            "alt_m": p.height_msl_m, "height_ellipsoid_m": p.height_ellipsoid_m,
            "h_acc_m": p.h_acc_m, "v_acc_m": p.v_acc_m,
            "vel_n_mps": p.vel_ned_mps[0], "vel_e_mps": p.vel_ned_mps[1], "vel_d_mps": p.vel_ned_mps[2],
            "speed_mps": p.ground_speed_mps, "course_deg": p.heading_motion_deg, "pdop": p.pdop,
        }),
        UbxMessage::Other { class, id, len } => {
            json!({"type": "ubx", "message": name, "class": class, "id": id, "len": len})
        }
    }
}
