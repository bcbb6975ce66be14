//! Xbus frames (MTData2 decoded) as JSON objects.

use serde_json::{json, Map, Value};

use super::NavDecodeSummary;
use crate::sensors::imu::mtdata2::{
    self, vector_quantity, CoordinateFrame, Mtdata2Packet, Precision,
};
use crate::sensors::imu::xbus::{XbusError, XbusFramer, MID_MTDATA2};

pub(super) fn decode(
    input: &[u8],
    summary: &mut NavDecodeSummary,
    emit: &mut impl FnMut(Value) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut framer = XbusFramer::new();
    framer.push(input);
    while let Some(result) = framer.try_read() {
        let value = match result {
            Err(e) => {
                let kind = match e {
                    XbusError::ChecksumMismatch { .. } => "checksum",
                    _ => "framing",
                };
                json!({"type": "error", "kind": kind, "error": e.to_string()})
            }
            Ok(frame) if frame.mid == MID_MTDATA2 => match mtdata2::decode(&frame.data) {
                Ok(packets) => {
                    summary.count("MTData2");
                    packets_json(&packets)
                }
                Err(e) => {
                    summary.decode_errors += 1;
                    json!({"type": "error", "kind": "decode", "error": e.to_string(), "offset": frame.offset})
                }
            },
            Ok(frame) => {
                summary.count(&format!("MID {:#04x}", frame.mid));
                json!({"type": "xbus", "mid": frame.mid, "bus_id": frame.bus_id, "len": frame.data.len()})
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

/// One MTData2 message: one key per packet (`acc_mps2`, `packet_counter`, …); vector
/// quantities carry their frame and precision in `<name>_frame` / `<name>_precision`.
pub fn packets_json(packets: &[Mtdata2Packet]) -> Value {
    let mut m = Map::new();
    m.insert("type".into(), "mtdata2".into());
    for p in packets {
        match p {
            Mtdata2Packet::PacketCounter(v) => {
                m.insert("packet_counter".into(), (*v).into());
            }
            Mtdata2Packet::SampleTimeFine(v) => {
                m.insert("sample_time_fine".into(), (*v).into());
            }
            Mtdata2Packet::SampleTimeCoarse(v) => {
                m.insert("sample_time_coarse_s".into(), (*v).into());
            }
            Mtdata2Packet::StatusByte(v) => {
                m.insert("status_byte".into(), (*v).into());
            }
            Mtdata2Packet::StatusWord(v) => {
                m.insert("status_word".into(), (*v).into());
            }
            Mtdata2Packet::UtcTime(u) => {
                let iso = format!(
                    "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:09}Z",
                    u.year, u.month, u.day, u.hour, u.minute, u.second, u.nanosecond
                );
                m.insert("utc".into(), iso.into());
                m.insert("utc_flags".into(), u.flags.into());
            }
            Mtdata2Packet::Vector { id, values } => {
                let name = vector_quantity(*id).map_or("unknown", |(n, _)| n);
                m.insert(name.into(), values.clone().into());
                m.insert(
                    format!("{name}_frame"),
                    CoordinateFrame::of(*id).name().into(),
                );
                m.insert(
                    format!("{name}_precision"),
                    Precision::of(*id).name().into(),
                );
            }
            Mtdata2Packet::Unknown { id, data } => {
                let hex: String = data.iter().map(|b| format!("{b:02x}")).collect();
                m.insert(format!("{id:#06x}"), hex.into());
            }
        }
    }
    Value::Object(m)
}
