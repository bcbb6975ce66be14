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
