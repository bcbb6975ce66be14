//! NMEA 0183 framing: finds `$…*hh` / `!…*hh` sentences in a byte stream and checks the XOR checksum.
//!
//! Push-based and free of I/O: [`NmeaFramer::push`] takes bytes in any chunking,
//! [`NmeaFramer::try_read`] hands out one frame or fault at a time.
//!
//! ```text
//!   '$' talker type ',' field … '*' H H CR LF
//!   └── XOR of every byte strictly between '$' and '*' ──┘
//!
//!  state:  LineStart ──'#'──► Comment ──LF──► LineStart
//!              │  '$'/'!'                         ▲
//!              ▼                                  │ CR/LF: frame or fault
//!          Sentence ──────────────────────────────┘
//!   Hunting (mid-line junk) ──'$'/'!'──► Sentence;  a '$' inside a sentence restarts it (fault)
//! ```
//!
//! A line that starts with `#` is a comment (the header convention of gpsd's test logs) and is
//! skipped whole; any other byte outside a sentence is skipped and counted.

use thiserror::Error;

/// Longest sentence kept, start character to last checksum digit.
///
/// NMEA 0183 allows 82 characters including `$` and CR LF [reference/gnss-imu-odometer.md §1,
/// "NMEA Revealed"], but real receivers exceed it (Trimble GGA with 8-decimal minutes is 88),
/// so the framer accepts up to this bound and only then gives up on the line.
pub const MAX_SENTENCE_BYTES: usize = 1024;

/// A framing fault; the stream continues after it.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FramingError {
    /// The XOR of the body does not match the two hex digits after `*`.
    #[error("checksum mismatch in {text:?}: expected {expected:02X}, got {got:02X}")]
    ChecksumMismatch { expected: u8, got: u8, text: String },
    /// The sentence ended (CR/LF) without `*hh`.
    #[error("no `*hh` checksum in {text:?}")]
    MissingChecksum { text: String },
    /// The characters after `*` are not two hex digits.
    #[error("checksum field {got:?} is not two hex digits in {text:?}")]
    BadChecksumDigits { got: String, text: String },
    /// A new `$`/`!` arrived before the previous sentence ended.
    #[error("sentence cut short by a new start character after {got_bytes} bytes: {text:?}")]
    Truncated { got_bytes: usize, text: String },
    /// The sentence grew past [`MAX_SENTENCE_BYTES`] without a line end.
    #[error("sentence longer than {expected_max} bytes without a line end")]
    TooLong { expected_max: usize },
}

/// One checked sentence: everything between the start character and `*` (exclusive).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NmeaFrame {
    /// `$` for ordinary sentences, `!` for encapsulated ones (AIS).
    pub start: u8,
    /// Body between the start character and `*`, e.g. `GPGGA,123519,…`.
    pub body: String,
}

impl NmeaFrame {
    /// The sentence as sent, without CR LF: `$body*hh`.
    pub fn text(&self) -> String {
        format!(
            "{}{}*{:02X}",
            self.start as char,
            self.body,
            checksum(self.body.as_bytes())
        )
    }
}

/// Counts of what the framer has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FramingStats {
    pub frames: u64,
    pub checksum_errors: u64,
    /// Faults other than checksum mismatches (missing checksum, truncated, too long).
    pub other_faults: u64,
    /// Bytes outside any sentence (junk, blank lines, CR LF excluded), comment lines included.
    pub bytes_skipped: u64,
    /// Lines that started with `#`.
    pub comment_lines: u64,
    /// Lines that did not start with `$`/`!` (comment lines included).
    pub skipped_lines: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    LineStart,
    Hunting,
    Comment,
    Sentence,
    /// Sentence overflowed: drop bytes until the line ends.
    Overflow,
}

/// XOR of the bytes, the NMEA 0183 checksum [reference §1].
pub const fn checksum(body: &[u8]) -> u8 {
    let mut x = 0u8;
    let mut i = 0;
    while i < body.len() {
        x ^= body[i];
        i += 1;
    }
    x
}

/// Streaming NMEA 0183 framer with a bounded sentence buffer.
#[derive(Debug)]
pub struct NmeaFramer {
    input: Vec<u8>,
    cursor: usize,
    sentence: Vec<u8>,
    state: State,
    stats: FramingStats,
}

impl Default for NmeaFramer {
    fn default() -> Self {
        Self::new()
    }
}

impl NmeaFramer {
    pub fn new() -> Self {
        Self {
            input: Vec::new(),
            cursor: 0,
            sentence: Vec::with_capacity(128),
            state: State::LineStart,
            stats: FramingStats::default(),
        }
    }

    /// Queue bytes; call [`Self::try_read`] until it returns `None` before the next push to keep
    /// memory bounded by one chunk plus one sentence.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.cursor >= self.input.len() {
            self.input.clear();
            self.cursor = 0;
        } else if self.cursor > 0 {
            self.input.drain(..self.cursor);
            self.cursor = 0;
        }
        self.input.extend_from_slice(bytes);
    }

    /// End of stream: a sentence still open is judged as if its line had ended.
    pub fn finish(&mut self) -> Option<Result<NmeaFrame, FramingError>> {
        match self.state {
            State::Sentence => {
                self.state = State::LineStart;
                Some(self.complete())
            }
            _ => None,
        }
    }

    /// Bytes held: queued input not yet read plus the open sentence (bounded by
    /// [`MAX_SENTENCE_BYTES`] plus the last pushed chunk).
    pub fn buffered(&self) -> usize {
        self.input.len().saturating_sub(self.cursor) + self.sentence.len()
    }

    pub fn stats(&self) -> FramingStats {
        self.stats
    }

    /// Next frame or fault from the queued bytes, `None` when more bytes are needed.
    pub fn try_read(&mut self) -> Option<Result<NmeaFrame, FramingError>> {
        while let Some(&b) = self.input.get(self.cursor) {
            self.cursor += 1;
            let is_eol = b == b'\r' || b == b'\n';
            match self.state {
                State::LineStart | State::Hunting => {
                    if b == b'$' || b == b'!' {
                        self.begin(b);
                    } else if is_eol {
                        self.state = State::LineStart;
                    } else {
                        if self.state == State::LineStart {
                            self.stats.skipped_lines += 1;
                        }
                        self.stats.bytes_skipped += 1;
                        if b == b'#' && self.state == State::LineStart {
                            self.state = State::Comment;
                            self.stats.comment_lines += 1;
                        } else {
                            self.state = State::Hunting;
                        }
                    }
                }
                State::Comment => {
                    if is_eol {
                        self.state = State::LineStart;
                    } else {
                        self.stats.bytes_skipped += 1;
                    }
                }
                State::Overflow => {
                    if is_eol {
                        self.state = State::LineStart;
                    } else {
                        self.stats.bytes_skipped += 1;
                    }
                }
                State::Sentence => {
                    if is_eol {
                        self.state = State::LineStart;
                        return Some(self.complete());
                    }
                    if b == b'$' || b == b'!' {
                        let got_bytes = self.sentence.len();
                        let text = String::from_utf8_lossy(&self.sentence).into_owned();
                        self.stats.other_faults += 1;
                        self.stats.bytes_skipped += got_bytes as u64;
                        self.begin(b);
                        return Some(Err(FramingError::Truncated { got_bytes, text }));
                    }
                    if self.sentence.len() >= MAX_SENTENCE_BYTES {
                        self.stats.other_faults += 1;
                        self.stats.bytes_skipped += self.sentence.len() as u64 + 1;
                        self.sentence.clear();
                        self.state = State::Overflow;
                        return Some(Err(FramingError::TooLong {
                            expected_max: MAX_SENTENCE_BYTES,
                        }));
                    }
                    self.sentence.push(b);
                }
            }
        }
        None
    }

    fn begin(&mut self, start: u8) {
        self.sentence.clear();
        self.sentence.push(start);
        self.state = State::Sentence;
    }

    /// Judge the collected sentence (start character included, line end excluded).
    fn complete(&mut self) -> Result<NmeaFrame, FramingError> {
        let result = check(&self.sentence);
        match &result {
            Ok(_) => self.stats.frames += 1,
            Err(FramingError::ChecksumMismatch { .. }) => self.stats.checksum_errors += 1,
            Err(_) => self.stats.other_faults += 1,
        }
        if result.is_err() {
            self.stats.bytes_skipped += self.sentence.len() as u64;
        }
        self.sentence.clear();
        result
    }
}

/// Check one sentence `$body*hh` (line end already removed). Pure, usable without the framer.
pub fn check(sentence: &[u8]) -> Result<NmeaFrame, FramingError> {
    let text = || String::from_utf8_lossy(sentence).into_owned();
    let (&start, rest) = sentence
        .split_first()
        .ok_or(FramingError::MissingChecksum { text: text() })?;
    let star = rest
        .iter()
        .rposition(|&c| c == b'*')
        .ok_or_else(|| FramingError::MissingChecksum { text: text() })?;
    let (body, tail) = rest.split_at(star);
    let digits = tail.get(1..).unwrap_or_default();
    let got = parse_hex2(digits).ok_or_else(|| FramingError::BadChecksumDigits {
        got: String::from_utf8_lossy(digits).into_owned(),
        text: text(),
    })?;
    let expected = checksum(body);
    if expected != got {
        return Err(FramingError::ChecksumMismatch {
            expected,
            got,
            text: text(),
        });
    }
    Ok(NmeaFrame {
        start,
        body: String::from_utf8_lossy(body).into_owned(),
    })
}

fn parse_hex2(digits: &[u8]) -> Option<u8> {
    match digits {
        [hi, lo] => Some(hex_value(*hi)? << 4 | hex_value(*lo)?),
        _ => None,
    }
}

fn hex_value(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'A'..=b'F' => Some(c - b'A' + 10),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Example from "NMEA Revealed" (gpsd www/NMEA.adoc, GGA section).
    const GGA: &[u8] = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";

    fn drain(f: &mut NmeaFramer) -> Vec<Result<NmeaFrame, FramingError>> {
        std::iter::from_fn(|| f.try_read()).collect()
    }

    #[test]
    fn published_sentence_checks() {
        let mut f = NmeaFramer::new();
        f.push(GGA);
        let out = drain(&mut f);
        assert_eq!(out.len(), 1);
        let frame = out[0].as_ref().unwrap();
        assert!(frame.body.starts_with("GPGGA,123519"));
        assert_eq!(frame.text().as_bytes(), &GGA[..GGA.len() - 2]);
    }

    #[test]
    fn corrupted_digit_is_a_checksum_error() {
        let mut bad = GGA.to_vec();
        bad[20] = b'9';
        let mut f = NmeaFramer::new();
        f.push(&bad);
        let out = drain(&mut f);
        assert!(matches!(
            out[..],
            [Err(FramingError::ChecksumMismatch { got: 0x47, .. })]
        ));
        assert_eq!(f.stats().checksum_errors, 1);
    }

    #[test]
    fn comments_and_junk_are_skipped_byte_by_byte() {
        let mut f = NmeaFramer::new();
        f.push(b"# header with $GPXXX inside\r\nzz");
        f.push(GGA);
        let out = drain(&mut f);
        assert_eq!(out.len(), 1);
        assert!(out[0].is_ok());
        assert_eq!(f.stats().comment_lines, 1);
        assert_eq!(f.stats().skipped_lines, 2);
        assert_eq!(f.stats().bytes_skipped, 27 + 2);
    }

    #[test]
    fn one_byte_chunks_give_the_same_frame() {
        let mut f = NmeaFramer::new();
        let mut out = Vec::new();
        for b in GGA {
            f.push(std::slice::from_ref(b));
            out.extend(drain(&mut f));
        }
        assert_eq!(out.len(), 1);
        assert!(out[0].is_ok());
    }

    #[test]
    fn restart_inside_sentence_and_overflow() {
        let mut f = NmeaFramer::new();
        f.push(b"$GPGG");
        f.push(GGA);
        let out = drain(&mut f);
        assert!(matches!(
            out[0],
            Err(FramingError::Truncated { got_bytes: 5, .. })
        ));
        assert!(out[1].is_ok());
        let mut long = vec![b'$'];
        long.extend(std::iter::repeat_n(b'A', MAX_SENTENCE_BYTES + 10));
        long.extend_from_slice(b"\r\n");
        f.push(&long);
        f.push(GGA);
        let out = drain(&mut f);
        assert!(matches!(out[0], Err(FramingError::TooLong { .. })));
        assert!(out[1].is_ok());
    }

    #[test]
    fn missing_and_bad_digits() {
        assert!(matches!(
            check(b"$GPGGA,1"),
            Err(FramingError::MissingChecksum { .. })
        ));
        assert!(matches!(
            check(b"$GPGGA,1*G1"),
            Err(FramingError::BadChecksumDigits { .. })
        ));
        assert!(matches!(
            check(b""),
            Err(FramingError::MissingChecksum { .. })
        ));
        assert!(check(b"$GPGGA,1*").is_err());
    }
}
