//! NMEA 0183 sentences: framing and checksum in [`framing`], one file per sentence type.
//!
//! [`parse`] turns a checked [`NmeaFrame`] into a [`Sentence`]; types it does not know
//! (proprietary `P…`, `TXT`, `GBS`, …) pass through as [`SentenceData::Other`] with their fields.

pub mod encode;
pub mod fields;
pub mod framing;
pub mod gga;
pub mod gll;
pub mod gsa;
pub mod gst;
pub mod gsv;
pub mod rmc;
pub mod vtg;
pub mod zda;

use thiserror::Error;

pub use fields::{iso_datetime, UtcDate, UtcTimeOfDay};
pub use framing::{FramingError, FramingStats, NmeaFrame, NmeaFramer};

/// A sentence whose frame was sound but whose content is not.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SentenceError {
    #[error("{sentence} field {index} ({field}): expected {expected}, got {got:?}")]
    BadField {
        sentence: &'static str,
        field: &'static str,
        index: usize,
        expected: &'static str,
        got: String,
    },
    #[error("address field {got:?}: expected a talker and a sentence type (e.g. GPGGA)")]
    BadAddress { got: String },
}

/// One decoded sentence.
#[derive(Debug, Clone, PartialEq)]
pub struct Sentence {
    /// Talker ID (`GP`, `GN`, `GL`, `GA`, `GB`, `BD`, `QZ`, `GI`, …), or `P` for proprietary.
    pub talker: String,
    /// Sentence type (`GGA`) or, for proprietary sentences, the rest of the address (`GRME`).
    pub kind: String,
    pub data: SentenceData,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SentenceData {
    Gga(gga::Gga),
    Gll(gll::Gll),
    Gsa(gsa::Gsa),
    Gst(gst::Gst),
    Gsv(gsv::Gsv),
    Rmc(rmc::Rmc),
    Vtg(vtg::Vtg),
    Zda(zda::Zda),
    /// Any other sentence, fields kept as text.
    Other {
        fields: Vec<String>,
    },
}

/// Split the address field into talker and type [reference §1: 2-char talker, 3-char type;
/// `P` + manufacturer for proprietary sentences].
pub fn split_address(address: &str) -> Result<(&str, &str), SentenceError> {
    let bad = || SentenceError::BadAddress {
        got: address.to_owned(),
    };
    if !address.is_ascii() || !address.bytes().all(|c| c.is_ascii_alphanumeric()) {
        return Err(bad());
    }
    if address.starts_with('P') && address.len() >= 2 {
        return Ok(address.split_at(1));
    }
    if address.len() < 3 {
        return Err(bad());
    }
    Ok(address.split_at(2))
}

/// One recorded line (CR LF optional) checked and decoded: the one way the recorder's stamps,
/// its live status and the workbench read a recorded sentence. `None` when it does not
/// frame or decode (the bytes stay in the run).
pub fn parse_line(line: &[u8]) -> Option<Sentence> {
    let mut end = line.len();
    while end > 0 && matches!(line.get(end - 1), Some(b'\r' | b'\n')) {
        end -= 1;
    }
    parse(&framing::check(line.get(..end)?).ok()?).ok()
}

/// Decode a checked frame.
pub fn parse(frame: &NmeaFrame) -> Result<Sentence, SentenceError> {
    let (address, data) = frame.body.split_once(',').unwrap_or((&frame.body, ""));
    let (talker, kind) = split_address(address)?;
    let data = match (talker == "P", kind) {
        (false, "GGA") => SentenceData::Gga(gga::parse(data)?),
        (false, "GLL") => SentenceData::Gll(gll::parse(data)?),
        (false, "GSA") => SentenceData::Gsa(gsa::parse(data)?),
        (false, "GST") => SentenceData::Gst(gst::parse(data)?),
        (false, "GSV") => SentenceData::Gsv(gsv::parse(data)?),
        (false, "RMC") => SentenceData::Rmc(rmc::parse(data)?),
        (false, "VTG") => SentenceData::Vtg(vtg::parse(data)?),
        (false, "ZDA") => SentenceData::Zda(zda::parse(data)?),
        _ => SentenceData::Other {
            fields: data.split(',').map(str::to_owned).collect(),
        },
    };
    Ok(Sentence {
        talker: talker.to_owned(),
        kind: kind.to_owned(),
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(body: &str) -> NmeaFrame {
        NmeaFrame {
            start: b'$',
            body: body.to_owned(),
        }
    }

    #[test]
    fn talkers_and_proprietary() {
        let s = parse(&frame("GNGGA,,,,,,0,00,,,,,,,")).unwrap();
        assert_eq!((s.talker.as_str(), s.kind.as_str()), ("GN", "GGA"));
        let s = parse(&frame("BDGSA,A,1,,,,,,,,,,,,,,,")).unwrap();
        assert_eq!(s.talker, "BD");
        let s = parse(&frame("PGRME,15.0,M,45.0,M,25.0,M")).unwrap();
        assert_eq!((s.talker.as_str(), s.kind.as_str()), ("P", "GRME"));
        assert!(matches!(s.data, SentenceData::Other { ref fields } if fields.len() == 6));
        assert!(parse(&frame("G,1")).is_err());
        assert!(parse(&frame("GP GGA,1")).is_err());
    }
}
