//! Decode a raw GPS / odometer / IMU capture into JSON lines: one object per sentence or
//! message, then one `{"type":"summary",…}` object with the counts.
//!
//! This is the library side of `roadscan decode FILE --format nmea|ubx|mtdata2`; it does no
//! file I/O of its own, so the CLI, tests and tools share it.

mod mtdata2_json;
mod nmea_json;
mod ubx_json;

use std::collections::BTreeMap;
use std::io::Write;

use serde_json::{Map, Value};

/// Which protocol the capture holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavFormat {
    /// NMEA 0183 text (also the odometer counter line `$PRSODO`).
    Nmea,
    /// u-blox UBX binary (NMEA interleaved in the same stream is counted as skipped bytes).
    Ubx,
    /// Xsens Xbus frames carrying MTData2.
    Mtdata2,
}

impl NavFormat {
    pub fn name(self) -> &'static str {
        match self {
            NavFormat::Nmea => "nmea",
            NavFormat::Ubx => "ubx",
            NavFormat::Mtdata2 => "mtdata2",
        }
    }
}

/// What a decode run saw; also printed as the last JSON line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NavDecodeSummary {
    pub format: &'static str,
    pub bytes: u64,
    /// Sentences/messages decoded without error.
    pub messages: u64,
    /// Decoded messages per type (`GGA`, `ESF-MEAS`, `MTData2`, …).
    pub by_type: BTreeMap<String, u64>,
    pub checksum_errors: u64,
    /// Framing faults other than checksum (truncated, too long, missing checksum).
    pub framing_errors: u64,
    /// Frames whose checksum was right but whose content did not decode.
    pub decode_errors: u64,
    /// Bytes outside any valid frame (comment lines, junk, rejected frames).
    pub bytes_skipped: u64,
    /// Lines starting with `#` (NMEA only).
    pub comment_lines: u64,
    /// Lines not starting with `$`/`!`, comments included (NMEA only): skipped, not errors.
    pub lines_skipped: u64,
}

impl NavDecodeSummary {
    fn to_json(&self) -> Value {
        let mut m = Map::new();
        m.insert("type".into(), "summary".into());
        m.insert("format".into(), self.format.into());
        m.insert("bytes".into(), self.bytes.into());
        m.insert("messages".into(), self.messages.into());
        let by_type: Map<String, Value> = self
            .by_type
            .iter()
            .map(|(k, v)| (k.clone(), Value::from(*v)))
            .collect();
        m.insert("by_type".into(), by_type.into());
        m.insert("checksum_errors".into(), self.checksum_errors.into());
        m.insert("framing_errors".into(), self.framing_errors.into());
        m.insert("decode_errors".into(), self.decode_errors.into());
        m.insert("bytes_skipped".into(), self.bytes_skipped.into());
        m.insert("comment_lines".into(), self.comment_lines.into());
        m.insert("lines_skipped".into(), self.lines_skipped.into());
        Value::Object(m)
    }

    fn count(&mut self, kind: &str) {
        self.messages += 1;
        *self.by_type.entry(kind.to_owned()).or_default() += 1;
    }
}

/// Decode `input` as `format`, writing one JSON object per line to `out`, the summary last.
///
/// Bad frames become `{"type":"error",…}` lines with the raw bytes and never stop the run;
/// only a failing `out` returns `Err`.
pub fn decode_nav_to_json_lines(
    format: NavFormat,
    input: &[u8],
    out: &mut impl Write,
) -> std::io::Result<NavDecodeSummary> {
    let mut summary = NavDecodeSummary {
        format: format.name(),
        bytes: input.len() as u64,
        ..NavDecodeSummary::default()
    };
    let mut emit = |value: Value| -> std::io::Result<()> {
        serde_json::to_writer(&mut *out, &value)?;
        out.write_all(b"\n")
    };
    match format {
        NavFormat::Nmea => nmea_json::decode(input, &mut summary, &mut emit)?,
        NavFormat::Ubx => ubx_json::decode(input, &mut summary, &mut emit)?,
        NavFormat::Mtdata2 => mtdata2_json::decode(input, &mut summary, &mut emit)?,
    }
    emit(summary.to_json())?;
    Ok(summary)
}

/// `Some(x)` → number, `None` → `null`.
fn opt<T: Into<Value>>(v: Option<T>) -> Value {
    v.map_or(Value::Null, Into::into)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::odo::counter_line::{encode, CounterLine, Direction};

    fn lines(format: NavFormat, input: &[u8]) -> (Vec<Value>, NavDecodeSummary) {
        let mut out = Vec::new();
        let summary = decode_nav_to_json_lines(format, input, &mut out).unwrap();
        let values = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (values, summary)
    }

    #[test]
    fn odometer_line_and_summary() {
        let line = CounterLine {
            time_ms: 5000,
            ticks: 1234,
            direction: Some(Direction::Forward),
        };
        let mut input = b"# odometer capture\r\nnoise\r\n".to_vec();
        input.extend_from_slice(encode(&line).as_bytes());
        input.extend_from_slice(b"$PRSODO,5100,x,F*00\r\n");
        let (values, summary) = lines(NavFormat::Nmea, &input);
        assert_eq!(values[0]["type"], "odometer");
        assert_eq!(values[0]["ticks"], 1234);
        assert_eq!(values[0]["direction"], "forward");
        assert_eq!(values[1]["kind"], "checksum");
        let last = values.last().unwrap();
        assert_eq!(last["type"], "summary");
        assert_eq!(last["lines_skipped"], 2);
        assert_eq!(last["checksum_errors"], 1);
        assert_eq!(summary.by_type.get("RSODO"), Some(&1));
    }

    #[test]
    fn gga_alone_gives_time_of_day_not_utc() {
        let gga = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
        let (values, _) = lines(NavFormat::Nmea, gga);
        assert_eq!(values[0]["utc_time"], "12:35:19.000");
        assert!(values[0].get("utc").is_none());
        assert_eq!(values[0]["alt_m"], 545.4);
    }

    #[test]
    fn empty_input_gives_only_a_summary() {
        for format in [NavFormat::Nmea, NavFormat::Ubx, NavFormat::Mtdata2] {
            let (values, summary) = lines(format, b"");
            assert_eq!(values.len(), 1);
            assert_eq!(summary.messages, 0);
            assert_eq!(values[0]["format"], format.name());
        }
    }
}
