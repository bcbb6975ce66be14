//! NMEA sentences as JSON objects (field names carry their units).

use serde_json::{json, Map, Value};

use super::{opt, NavDecodeSummary};
use crate::sensors::gps::nmea::{
    self, iso_datetime, FramingError, NmeaFramer, Sentence, SentenceData, UtcDate, UtcTimeOfDay,
};
use crate::sensors::odo::counter_line;

/// Metres per second in one knot: 1852 m per nautical mile / 3600 s [reference §1].
pub const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;
/// Metres per second in one km/h.
pub const MPS_PER_KMH: f64 = 1.0 / 3.6;

pub(super) fn decode(
    input: &[u8],
    summary: &mut NavDecodeSummary,
    emit: &mut impl FnMut(Value) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut framer = NmeaFramer::new();
    framer.push(input);
    let mut results: Vec<_> = std::iter::from_fn(|| framer.try_read()).collect();
    results.extend(framer.finish());
    for result in results {
        let value = match result {
            Err(e) => framing_error_json(&e),
            Ok(frame) => match nmea::parse(&frame) {
                Ok(sentence) => {
                    summary.count(&sentence.kind);
                    if let Some(odo) = counter_line::from_sentence(&sentence) {
                        match odo {
                            Ok(line) => counter_line_json(&line),
                            Err(e) => {
                                summary.decode_errors += 1;
                                json!({"type": "error", "error": e.to_string(), "raw": frame.text()})
                            }
                        }
                    } else {
                        sentence_json(&sentence)
                    }
                }
                Err(e) => {
                    summary.decode_errors += 1;
                    json!({"type": "error", "error": e.to_string(), "raw": frame.text()})
                }
            },
        };
        emit(value)?;
    }
    let stats = framer.stats();
    summary.checksum_errors = stats.checksum_errors;
    summary.framing_errors = stats.other_faults;
    summary.bytes_skipped = stats.bytes_skipped;
    summary.comment_lines = stats.comment_lines;
    summary.lines_skipped = stats.skipped_lines;
    Ok(())
}

fn framing_error_json(e: &FramingError) -> Value {
    let mut m = Map::new();
    m.insert("type".into(), "error".into());
    m.insert("error".into(), e.to_string().into());
    match e {
        FramingError::ChecksumMismatch {
            expected,
            got,
            text,
        } => {
            m.insert("kind".into(), "checksum".into());
            m.insert("expected".into(), format!("{expected:02X}").into());
            m.insert("got".into(), format!("{got:02X}").into());
            m.insert("raw".into(), text.clone().into());
        }
        FramingError::MissingChecksum { text }
        | FramingError::BadChecksumDigits { text, .. }
        | FramingError::Truncated { text, .. } => {
            m.insert("kind".into(), "framing".into());
            m.insert("raw".into(), text.clone().into());
        }
        FramingError::TooLong { .. } => {
            m.insert("kind".into(), "framing".into());
        }
    }
    Value::Object(m)
}

fn time(t: Option<UtcTimeOfDay>) -> Value {
    opt(t.map(|t| t.iso()))
}

fn date(d: Option<UtcDate>) -> Value {
    opt(d.map(|d| format!("{:04}-{:02}-{:02}", d.year, d.month, d.day)))
}

fn instant(d: Option<UtcDate>, t: Option<UtcTimeOfDay>) -> Value {
    match (d, t) {
        (Some(d), Some(t)) => iso_datetime(d, t).into(),
        _ => Value::Null,
    }
}

fn ch(c: Option<char>) -> Value {
    opt(c.map(String::from))
}

/// One sentence as a JSON object: `type`, `sentence`, `talker`, then the sentence's fields.
pub fn sentence_json(s: &Sentence) -> Value {
    let mut m = Map::new();
    m.insert("type".into(), "nmea".into());
    m.insert("sentence".into(), s.kind.clone().into());
    m.insert("talker".into(), s.talker.clone().into());
    let mut put = |k: &str, v: Value| {
        m.insert(k.to_owned(), v);
    };
    match &s.data {
        SentenceData::Gga(g) => {
            put("utc_time", time(g.utc_time));
            put("lat_deg", opt(g.lat_deg));
            put("lon_deg", opt(g.lon_deg));
            put("fix_quality", opt(g.fix_quality));
            put("satellites", opt(g.satellites));
            put("hdop", opt(g.hdop));
            put("alt_m", opt(g.alt_m));
            put("geoid_sep_m", opt(g.geoid_sep_m));
            put("dgps_age_s", opt(g.dgps_age_s));
            put("dgps_station", opt(g.dgps_station));
        }
        SentenceData::Rmc(r) => {
            put("utc", instant(r.date, r.utc_time));
            put("utc_time", time(r.utc_time));
            put("date", date(r.date));
            put("status", ch(r.status));
            put("lat_deg", opt(r.lat_deg));
            put("lon_deg", opt(r.lon_deg));
            put("speed_kn", opt(r.speed_kn));
            put("speed_mps", opt(r.speed_kn.map(|kn| kn * MPS_PER_KNOT)));
            put("course_deg", opt(r.course_deg));
            put("magvar_deg", opt(r.magvar_deg));
            put("mode", ch(r.mode));
            put("nav_status", ch(r.nav_status));
        }
        SentenceData::Vtg(v) => {
            let speed_mps = v
                .speed_kn
                .map(|kn| kn * MPS_PER_KNOT)
                .or(v.speed_kmh.map(|kmh| kmh * MPS_PER_KMH));
            put("course_deg", opt(v.course_true_deg));
            put("course_magnetic_deg", opt(v.course_magnetic_deg));
            put("speed_kn", opt(v.speed_kn));
            put("speed_kmh", opt(v.speed_kmh));
            put("speed_mps", opt(speed_mps));
            put("mode", ch(v.mode));
        }
        SentenceData::Gsa(g) => {
            put("selection", ch(g.selection));
            put("fix_mode", opt(g.fix_type));
            put("satellite_ids", g.satellite_ids.clone().into());
            put("satellites", (g.satellite_ids.len() as u64).into());
            put("pdop", opt(g.pdop));
            put("hdop", opt(g.hdop));
            put("vdop", opt(g.vdop));
            put("system_id", opt(g.system_id));
        }
        SentenceData::Gsv(g) => {
            put("sentence_count", opt(g.sentence_count));
            put("sentence_index", opt(g.sentence_index));
            put("satellites_in_view", opt(g.satellites_in_view));
            let sats: Vec<Value> = g
                .satellites
                .iter()
                .map(|s| {
                    json!({"id": s.id, "elevation_deg": s.elevation_deg,
                           "azimuth_deg": s.azimuth_deg, "snr_db": s.snr_db})
                })
                .collect();
            put("satellites", sats.into());
            put("signal_id", opt(g.signal_id.clone()));
        }
        SentenceData::Gst(g) => {
            put("utc_time", time(g.utc_time));
            put("rms", opt(g.rms));
            put("sigma_major_m", opt(g.sigma_major_m));
            put("sigma_minor_m", opt(g.sigma_minor_m));
            put("orientation_deg", opt(g.orientation_deg));
            put("sigma_lat_m", opt(g.sigma_lat_m));
            put("sigma_lon_m", opt(g.sigma_lon_m));
            put("sigma_alt_m", opt(g.sigma_alt_m));
        }
        SentenceData::Zda(z) => {
            put("utc", instant(z.date, z.utc_time));
            put("utc_time", time(z.utc_time));
            put("date", date(z.date));
            put("zone_hours", opt(z.zone_hours));
            put("zone_minutes", opt(z.zone_minutes));
        }
        SentenceData::Gll(g) => {
            put("lat_deg", opt(g.lat_deg));
            put("lon_deg", opt(g.lon_deg));
            put("utc_time", time(g.utc_time));
            put("status", ch(g.status));
            put("mode", ch(g.mode));
        }
        SentenceData::Other { fields } => {
            put("fields", fields.clone().into());
        }
    }
    Value::Object(m)
}

fn counter_line_json(line: &counter_line::CounterLine) -> Value {
    json!({
        "type": "odometer",
        "sentence": counter_line::SENTENCE_KIND,
        "time_ms": line.time_ms,
        "ticks": line.ticks,
        "direction": counter_line::Direction::name(line.direction),
    })
}
