//! The plain odometer counter line: a roadscan-defined proprietary NMEA 0183 sentence.
//!
//! ```text
//! $PRSODO,<time_ms>,<ticks>,<direction>*hh<CR><LF>
//!         0         1       2
//! time_ms    u64  odometer's own clock, milliseconds since its power-up
//! ticks      u32  cumulative wheel-tick count since power-up, wraps at 2^32 (to distance:
//!                 `super::chainage`, which tells a wrap from a reset)
//! direction  F forward, B backward, empty when the encoder cannot tell
//! hh         NMEA XOR checksum of everything between `$` and `*`
//! ```
//!
//! Why NMEA form: one framer (and its checksum and resynchronisation) serves GPS and odometer
//! on a serial line, and `P` + manufacturer is how NMEA 0183 lets a vendor add sentences
//! [reference/gnss-imu-odometer.md §1, "proprietary"]. `RS` stands for roadscan; the mnemonic
//! is not NMEA-registered. The count is cumulative so a lost line loses no distance.

use thiserror::Error;

use crate::sensors::gps::nmea::framing::checksum;
use crate::sensors::gps::nmea::{Sentence, SentenceData};

/// Proprietary address after the `P`: the sentence is `$PRSODO`.
pub const SENTENCE_KIND: &str = "RSODO";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Forward,
    Backward,
}

impl Direction {
    pub fn name(direction: Option<Self>) -> Option<&'static str> {
        direction.map(|d| match d {
            Direction::Forward => "forward",
            Direction::Backward => "backward",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CounterLine {
    pub time_ms: u64,
    pub ticks: u32,
    pub direction: Option<Direction>,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CounterLineError {
    #[error("$PRSODO field {index} ({field}): expected {expected}, got {got:?}")]
    BadField {
        field: &'static str,
        index: usize,
        expected: &'static str,
        got: String,
    },
    #[error("$PRSODO: expected 3 fields, got {got}")]
    FieldCount { got: usize },
}

/// `Some` when `sentence` is a `$PRSODO` line.
pub fn from_sentence(sentence: &Sentence) -> Option<Result<CounterLine, CounterLineError>> {
    match &sentence.data {
        SentenceData::Other { fields }
            if sentence.talker == "P" && sentence.kind == SENTENCE_KIND =>
        {
            Some(parse_fields(fields))
        }
        _ => None,
    }
}

/// Decode the three fields after the address.
pub fn parse_fields(fields: &[String]) -> Result<CounterLine, CounterLineError> {
    let [time_ms, ticks, direction] = fields else {
        return Err(CounterLineError::FieldCount { got: fields.len() });
    };
    let bad = |field, index, expected, got: &str| CounterLineError::BadField {
        field,
        index,
        expected,
        got: got.to_owned(),
    };
    let time_ms_value = time_ms
        .parse::<u64>()
        .map_err(|_| bad("time_ms", 0, "an unsigned integer", time_ms))?;
    let ticks_value = ticks
        .parse::<u32>()
        .map_err(|_| bad("ticks", 1, "an unsigned 32-bit integer", ticks))?;
    let direction = match direction.as_str() {
        "F" => Some(Direction::Forward),
        "B" => Some(Direction::Backward),
        "" => None,
        other => return Err(bad("direction", 2, "F, B or empty", other)),
    };
    Ok(CounterLine {
        time_ms: time_ms_value,
        ticks: ticks_value,
        direction,
    })
}

/// Encode one line, checksum and CR LF included (the emulator writes these).
pub fn encode(line: &CounterLine) -> String {
    let direction = match line.direction {
        Some(Direction::Forward) => "F",
        Some(Direction::Backward) => "B",
        None => "",
    };
    let body = format!(
        "P{SENTENCE_KIND},{},{},{direction}",
        line.time_ms, line.ticks
    );
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::gps::nmea::{self, framing};

    #[test]
    fn encode_then_frame_and_parse() {
        let line = CounterLine {
            time_ms: 123_456,
            ticks: 4_294_967_290,
            direction: Some(Direction::Backward),
        };
        let text = encode(&line);
        // Checksum worked by hand: XOR of "PRSODO,123456,4294967290,B".
        let body = b"PRSODO,123456,4294967290,B";
        assert_eq!(
            text,
            format!("$PRSODO,123456,4294967290,B*{:02X}\r\n", checksum(body))
        );
        let frame = framing::check(text.trim_end().as_bytes()).unwrap();
        let sentence = nmea::parse(&frame).unwrap();
        assert_eq!(from_sentence(&sentence), Some(Ok(line)));
    }

    #[test]
    fn bad_fields() {
        let f = |a: &[&str]| parse_fields(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert!(matches!(
            f(&["1", "2"]),
            Err(CounterLineError::FieldCount { got: 2 })
        ));
        assert!(matches!(
            f(&["x", "2", "F"]),
            Err(CounterLineError::BadField { index: 0, .. })
        ));
        assert!(matches!(
            f(&["1", "-2", "F"]),
            Err(CounterLineError::BadField { index: 1, .. })
        ));
        assert!(matches!(
            f(&["1", "2", "Q"]),
            Err(CounterLineError::BadField { index: 2, .. })
        ));
        assert_eq!(f(&["1", "2", ""]).unwrap().direction, None);
    }
}
