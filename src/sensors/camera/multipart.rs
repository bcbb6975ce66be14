//! The body of an MJPEG stream cut into its parts (RFC 2046 §5.1.1 multipart syntax, as
//! `multipart/x-mixed-replace` uses it): a push-based state machine without I/O, fed with
//! the bytes in whatever chunks they arrive. Each part is a JPEG frame, passed on byte for
//! byte, or bytes that are not one (kept as unframed, with why).
//!
//! ```text
//!            ┌──────────────── bytes before a delimiter: junk ──┐
//!            ▼                                                   │
//!   Seek ──"--boundary"──► Delimiter line ──LF──► Part head ──empty line──► Body
//!    ▲                      │ "--boundary--": close                          │
//!    │                      ▼                            Content-Length bytes, or up to
//!    └──────────────────── Seek ◄──────────────────────── CRLF "--boundary" ─┘
//! ```

use super::http::{field, header_fields};

/// The longest part head accepted (Content-Type, Content-Length, X-Timestamp… are < 200
/// bytes from every camera seen; the limit keeps a stream without a blank line bounded).
pub const MAX_PART_HEAD_BYTES: usize = 8 * 1024;
/// The largest frame accepted: 16 MiB is a 12-megapixel JPEG at high quality; a part that
/// grows beyond is not a frame (a stream without boundaries).
pub const MAX_FRAME_BYTES: usize = 16 * 1024 * 1024;
/// Junk between parts is passed on in pieces of at most this size while no boundary comes.
pub const MAX_JUNK_PIECE_BYTES: usize = 64 * 1024;
/// The longest delimiter line accepted after its boundary (RFC 5322 §2.1.1's 998-octet line
/// limit, which RFC 2046 inherits).
pub const MAX_LINE_BYTES: usize = 998;
/// JPEG start-of-image marker (ITU-T T.81 Table B.1, SOI = X'FFD8').
pub const JPEG_SOI: [u8; 2] = [0xFF, 0xD8];
/// JPEG end-of-image marker (ITU-T T.81 Table B.1, EOI = X'FFD9').
pub const JPEG_EOI: [u8; 2] = [0xFF, 0xD9];
/// Nanoseconds per second, and the digits of a nanosecond fraction.
const NS_PER_S: u64 = 1_000_000_000;
const NS_DIGITS: usize = 9;

/// One frame: the JPEG image as received and the camera's time stamp of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub jpeg: Vec<u8>,
    /// The part's `X-Timestamp` (exposure time, UTC), ns since the Unix epoch.
    pub timestamp_ns: Option<u64>,
}

/// Why bytes are not a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotFrame {
    /// Bytes outside any part (before a delimiter, after a Content-Length body).
    Junk,
    /// A part whose Content-Type is not image/jpeg (it says what it is).
    ContentType(String),
    /// A part that does not start with SOI FF D8 and end with EOI FF D9.
    NotJpeg,
    /// A part head without its blank line within [`MAX_PART_HEAD_BYTES`], or with a bad
    /// field (it says which).
    BadHead(String),
    /// A part beyond [`MAX_FRAME_BYTES`].
    TooLarge,
    /// The stream ended inside a part.
    Truncated,
}

impl std::fmt::Display for NotFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotFrame::Junk => f.write_str("bytes outside any part"),
            NotFrame::ContentType(t) => write!(f, "a part of type {t:?}, expected image/jpeg"),
            NotFrame::NotJpeg => {
                f.write_str("a part that is not a JPEG image (SOI FF D8 … EOI FF D9)")
            }
            NotFrame::BadHead(why) => write!(f, "a part head: {why}"),
            NotFrame::TooLarge => write!(f, "a part over {MAX_FRAME_BYTES} bytes"),
            NotFrame::Truncated => f.write_str("a part cut short by the end of the stream"),
        }
    }
}

/// What the parser cuts out of the stream, in stream order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece {
    Frame(Frame),
    Unframed { bytes: Vec<u8>, why: NotFrame },
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum State {
    /// Looking for a delimiter.
    Seek,
    /// After a delimiter: the rest of its line (`--` closes the body).
    DelimiterLine,
    /// The part's header fields, up to the blank line.
    Head,
    /// The part's body: `length` bytes, or up to the next delimiter.
    Body {
        length: Option<usize>,
        content_type: Option<String>,
        timestamp_ns: Option<u64>,
    },
}

/// The push parser. `boundary` is the header's value; some cameras write it with the `--`
/// of the delimiter already in front (`boundary=--myboundary`, lines `--myboundary`), so a
/// boundary starting with `--` is also taken as the delimiter itself.
#[derive(Debug, Clone)]
pub struct PartParser {
    delimiters: Vec<Vec<u8>>,
    buf: Vec<u8>,
    /// No match can start in `buf[..scanned]` (searching resumes there).
    scanned: usize,
    state: State,
}

impl PartParser {
    pub fn new(boundary: &str) -> Self {
        let mut delimiters = vec![format!("--{boundary}").into_bytes()];
        if boundary.starts_with("--") {
            delimiters.push(boundary.as_bytes().to_vec());
        }
        Self {
            delimiters,
            buf: Vec::new(),
            scanned: 0,
            state: State::Seek,
        }
    }

    /// Takes the next bytes of the body; returns the pieces they complete.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Piece> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        while self.step(&mut out) {}
        out
    }

    /// The stream ended: what is left is a part cut short (or junk between parts).
    pub fn finish(&mut self) -> Vec<Piece> {
        let rest = std::mem::take(&mut self.buf);
        self.scanned = 0;
        let why = match std::mem::replace(&mut self.state, State::Seek) {
            // `--boundary--` at the very end, without its line end: the close delimiter.
            State::DelimiterLine if rest.starts_with(b"--") => return Vec::new(),
            State::Seek | State::DelimiterLine => NotFrame::Junk,
            State::Head | State::Body { .. } => NotFrame::Truncated,
        };
        if rest.iter().all(u8::is_ascii_whitespace) {
            return Vec::new();
        }
        vec![Piece::Unframed { bytes: rest, why }]
    }

    /// Bytes held back, waiting for more.
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    fn longest_delimiter(&self) -> usize {
        self.delimiters.iter().map(Vec::len).max().unwrap_or(0)
    }

    /// The earliest delimiter at or after `from` (with `newline`, only one right after LF):
    /// `(start of the match, its length)`.
    fn find_delimiter(&self, from: usize, newline: bool) -> Option<(usize, usize)> {
        let hay = self.buf.get(from..)?;
        let lead = usize::from(newline);
        self.delimiters
            .iter()
            .filter_map(|d| {
                let found = if newline {
                    hay.windows(d.len() + 1)
                        .position(|w| w.first() == Some(&b'\n') && w.get(1..) == Some(d))
                } else {
                    hay.windows(d.len()).position(|w| w == d.as_slice())
                };
                found.map(|p| (from + p + lead, d.len()))
            })
            .min_by_key(|&(p, len)| (p, std::cmp::Reverse(len)))
    }

    /// Removes and returns `buf[..n]`.
    fn take(&mut self, n: usize) -> Vec<u8> {
        let rest = self.buf.split_off(n.min(self.buf.len()));
        self.scanned = 0;
        std::mem::replace(&mut self.buf, rest)
    }

    /// One transition; `false` when more bytes are needed.
    fn step(&mut self, out: &mut Vec<Piece>) -> bool {
        match std::mem::replace(&mut self.state, State::Seek) {
            State::Seek => self.seek(out),
            State::DelimiterLine => self.delimiter_line(out),
            State::Head => self.head(out),
            State::Body {
                length,
                content_type,
                timestamp_ns,
            } => self.body(out, length, content_type, timestamp_ns),
        }
    }

    fn seek(&mut self, out: &mut Vec<Piece>) -> bool {
        let keep = self.longest_delimiter().saturating_sub(1);
        match self.find_delimiter(self.scanned, false) {
            Some((at, len)) if at <= MAX_JUNK_PIECE_BYTES => {
                let junk = self.take(at);
                junk_piece(junk, out);
                self.take(len);
                self.state = State::DelimiterLine;
                true
            }
            // Junk goes out in pieces of a fixed size, so that any split cuts it alike.
            _ if self.buf.len() >= MAX_JUNK_PIECE_BYTES + keep => {
                let junk = self.take(MAX_JUNK_PIECE_BYTES);
                junk_piece(junk, out);
                true
            }
            _ => {
                self.scanned = self.buf.len().saturating_sub(keep);
                false
            }
        }
    }

    fn delimiter_line(&mut self, out: &mut Vec<Piece>) -> bool {
        let window = self.buf.get(..=MAX_LINE_BYTES).unwrap_or(&self.buf);
        let Some(lf) = window.iter().position(|&b| b == b'\n') else {
            if self.buf.len() > MAX_LINE_BYTES {
                let junk = self.take(MAX_LINE_BYTES + 1);
                junk_piece(junk, out);
                return true;
            }
            self.state = State::DelimiterLine;
            return false;
        };
        let line = self.take(lf + 1);
        if line.starts_with(b"--") {
            // The close delimiter: what follows is the epilogue, then perhaps a new body.
            return true;
        }
        if line
            .iter()
            .all(|b| matches!(b, b' ' | b'\t' | b'\r' | b'\n'))
        {
            self.state = State::Head;
        } else {
            // `--boundary` was the start of some other line: not a delimiter.
            out.push(Piece::Unframed {
                bytes: line,
                why: NotFrame::Junk,
            });
        }
        true
    }

    fn head(&mut self, out: &mut Vec<Piece>) -> bool {
        let end = if self.buf.starts_with(b"\r\n") {
            Some(2)
        } else if self.buf.starts_with(b"\n") {
            Some(1)
        } else {
            super::http::head_end(&self.buf)
        };
        let Some(end) = end.filter(|&e| e <= MAX_PART_HEAD_BYTES) else {
            if self.buf.len() > MAX_PART_HEAD_BYTES {
                let bytes = self.take(MAX_PART_HEAD_BYTES);
                out.push(Piece::Unframed {
                    bytes,
                    why: NotFrame::BadHead(format!(
                        "no blank line within {MAX_PART_HEAD_BYTES} bytes"
                    )),
                });
                return true;
            }
            self.state = State::Head;
            return false;
        };
        let head = self.take(end);
        match part_head(&head) {
            Ok((length, content_type, timestamp_ns)) => {
                self.state = State::Body {
                    length,
                    content_type,
                    timestamp_ns,
                };
            }
            Err(why) => out.push(Piece::Unframed {
                bytes: head,
                why: NotFrame::BadHead(why),
            }),
        }
        true
    }

    fn body(
        &mut self,
        out: &mut Vec<Piece>,
        length: Option<usize>,
        content_type: Option<String>,
        timestamp_ns: Option<u64>,
    ) -> bool {
        let bytes = match length {
            Some(n) if self.buf.len() >= n => Some(self.take(n)),
            Some(_) => None,
            None => {
                let keep = self.longest_delimiter();
                match self.find_delimiter(self.scanned, true) {
                    Some((at, _)) if at <= MAX_FRAME_BYTES => {
                        // The (CR)LF before the delimiter belongs to it (RFC 2046 §5.1.1).
                        let mut body = self.take(at);
                        body.pop();
                        if body.last() == Some(&b'\r') {
                            body.pop();
                        }
                        Some(body)
                    }
                    _ if self.buf.len() >= MAX_FRAME_BYTES + keep => {
                        let bytes = self.take(MAX_FRAME_BYTES);
                        out.push(Piece::Unframed {
                            bytes,
                            why: NotFrame::TooLarge,
                        });
                        return true;
                    }
                    _ => {
                        self.scanned = self.buf.len().saturating_sub(keep);
                        None
                    }
                }
            }
        };
        let Some(bytes) = bytes else {
            self.state = State::Body {
                length,
                content_type,
                timestamp_ns,
            };
            return false;
        };
        out.push(classify(bytes, content_type, timestamp_ns));
        true
    }
}

/// Bytes outside parts: passed on unless they are only white space (the CRLF after a
/// Content-Length body, a preamble's blank lines).
fn junk_piece(bytes: Vec<u8>, out: &mut Vec<Piece>) {
    if !bytes.iter().all(u8::is_ascii_whitespace) {
        out.push(Piece::Unframed {
            bytes,
            why: NotFrame::Junk,
        });
    }
}

/// A complete part body: a frame when it is image/jpeg from SOI to EOI.
fn classify(bytes: Vec<u8>, content_type: Option<String>, timestamp_ns: Option<u64>) -> Piece {
    if let Some(t) = content_type.filter(|t| !is_jpeg_type(t)) {
        return Piece::Unframed {
            bytes,
            why: NotFrame::ContentType(t),
        };
    }
    if bytes.starts_with(&JPEG_SOI) && bytes.ends_with(&JPEG_EOI) && bytes.len() >= 4 {
        Piece::Frame(Frame {
            jpeg: bytes,
            timestamp_ns,
        })
    } else {
        Piece::Unframed {
            bytes,
            why: NotFrame::NotJpeg,
        }
    }
}

/// `image/jpeg`, parameters and case aside (RFC 2045 §5.1).
fn is_jpeg_type(t: &str) -> bool {
    t.split(';')
        .next()
        .is_some_and(|m| m.trim().eq_ignore_ascii_case("image/jpeg"))
}

type PartHead = (Option<usize>, Option<String>, Option<u64>);

/// The fields of a part head that matter: Content-Length, Content-Type, X-Timestamp.
fn part_head(head: &[u8]) -> Result<PartHead, String> {
    let text = String::from_utf8_lossy(head);
    let fields = header_fields(&text).map_err(|e| e.to_string())?;
    let length = match field(&fields, "Content-Length") {
        None => None,
        Some(v) => match v.parse::<usize>() {
            Ok(n) if n <= MAX_FRAME_BYTES => Some(n),
            Ok(n) => return Err(format!("Content-Length {n} is over {MAX_FRAME_BYTES}")),
            Err(_) => return Err(format!("Content-Length {v:?}: expected a byte count")),
        },
    };
    let content_type = field(&fields, "Content-Type").map(str::to_owned);
    let timestamp_ns = field(&fields, "X-Timestamp").and_then(parse_timestamp);
    Ok((length, content_type, timestamp_ns))
}

/// mjpg-streamer's `X-Timestamp: <seconds>.<microseconds>` (UTC since the Unix epoch, the
/// frame's capture time; `output_http/httpd.c` prints it `%d.%06d`), ns. Up to nine fraction
/// digits are taken; anything else is `None`.
pub fn parse_timestamp(v: &str) -> Option<u64> {
    let (s, frac) = v.trim().split_once('.').unwrap_or((v.trim(), ""));
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if !digits(s) || (!frac.is_empty() && !digits(frac)) || frac.len() > NS_DIGITS {
        return None;
    }
    let secs: u64 = s.parse().ok()?;
    let frac_ns: u64 = if frac.is_empty() {
        0
    } else {
        format!("{frac:0<NS_DIGITS$}").parse().ok()?
    };
    secs.checked_mul(NS_PER_S)?.checked_add(frac_ns)
}

/// Formats a time stamp as `X-Timestamp` does (seconds, `.`, six digits of microseconds).
pub fn format_timestamp(ns: u64) -> String {
    format!("{}.{:06}", ns / NS_PER_S, (ns % NS_PER_S) / 1_000)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn jpeg(n: u8) -> Vec<u8> {
        let mut j = vec![0xFF, 0xD8, 0xFF, 0xE0];
        j.extend((0..n).map(|i| i.wrapping_mul(37)));
        j.extend([0x0D, 0x0A, b'-', b'-', 0xFF, 0xD9]);
        j
    }

    /// A stream as mjpg-streamer writes it (Content-Length, X-Timestamp, CRLF after each
    /// body, the delimiter before each part).
    fn streamer(frames: &[(Vec<u8>, &str)], with_length: bool) -> Vec<u8> {
        let mut s = Vec::new();
        for (j, ts) in frames {
            s.extend_from_slice(b"--boundarydonotcross\r\nContent-Type: image/jpeg\r\n");
            if with_length {
                s.extend_from_slice(format!("Content-Length: {}\r\n", j.len()).as_bytes());
            }
            s.extend_from_slice(format!("X-Timestamp: {ts}\r\n\r\n").as_bytes());
            s.extend_from_slice(j);
            s.extend_from_slice(b"\r\n");
        }
        s
    }

    fn frames(pieces: &[Piece]) -> Vec<&Frame> {
        pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Frame(f) => Some(f),
                Piece::Unframed { .. } => None,
            })
            .collect()
    }

    #[test]
    fn frames_come_out_byte_for_byte_with_their_time_stamps() {
        let input = vec![
            (jpeg(10), "1700000000.000001"),
            (jpeg(200), "1700000000.100001"),
        ];
        for with_length in [true, false] {
            let mut p = PartParser::new("boundarydonotcross");
            let mut out = p.push(&streamer(&input, with_length));
            // Without a length the last part ends at the next delimiter.
            out.extend(p.push(b"--boundarydonotcross\r\n"));
            assert_eq!(out.len(), 2, "{with_length}: {out:?}");
            let f = frames(&out);
            assert_eq!(f[0].jpeg, input[0].0);
            assert_eq!(f[1].jpeg, input[1].0);
            assert_eq!(f[0].timestamp_ns, Some(1_700_000_000_000_001_000));
            assert_eq!(f[1].timestamp_ns, Some(1_700_000_000_100_001_000));
        }
    }

    #[test]
    fn a_boundary_given_with_its_dashes_is_found_either_way() {
        for line in ["--myboundary", "----myboundary"] {
            let mut p = PartParser::new("--myboundary");
            let j = jpeg(5);
            let mut s = format!("{line}\r\nContent-Type: image/jpeg\r\n\r\n").into_bytes();
            s.extend_from_slice(&j);
            s.extend_from_slice(format!("\r\n{line}\r\n").as_bytes());
            let out = p.push(&s);
            assert_eq!(
                out,
                vec![Piece::Frame(Frame {
                    jpeg: j,
                    timestamp_ns: None
                })],
                "{line}"
            );
        }
    }

    #[test]
    fn what_is_not_a_frame_is_kept_with_why() {
        let mut p = PartParser::new("b");
        let mut s = b"preamble junk\r\n--b\r\nContent-Type: text/plain\r\nContent-Length: 5\r\n\r\nhello\r\n".to_vec();
        s.extend_from_slice(
            b"--b\r\nContent-Type: image/jpeg\r\nContent-Length: 4\r\n\r\nnope\r\n",
        );
        s.extend_from_slice(b"--b\r\nContent-Length: many\r\n\r\n");
        s.extend_from_slice(b"--b\r\nContent-Type: image/jpeg\r\n\r\n\xFF\xD8 cut");
        let mut out = p.push(&s);
        out.extend(p.finish());
        let why: Vec<_> = out
            .iter()
            .map(|p| match p {
                Piece::Unframed { why, .. } => why.clone(),
                Piece::Frame(_) => panic!("{p:?}"),
            })
            .collect();
        assert_eq!(
            why,
            vec![
                NotFrame::Junk,
                NotFrame::ContentType("text/plain".into()),
                NotFrame::NotJpeg,
                NotFrame::BadHead("Content-Length \"many\": expected a byte count".into()),
                NotFrame::Truncated,
            ]
        );
        let Some(Piece::Unframed { bytes, .. }) = out.first() else {
            panic!()
        };
        assert_eq!(bytes, b"preamble junk\r\n");
    }

    #[test]
    fn a_close_delimiter_ends_the_body() {
        let mut p = PartParser::new("b");
        let mut s = b"--b\r\nContent-Type: image/jpeg\r\n\r\n".to_vec();
        s.extend_from_slice(&jpeg(3));
        s.extend_from_slice(b"\r\n--b--\r\n");
        let out = p.push(&s);
        assert_eq!(frames(&out).len(), 1);
        assert!(p.finish().is_empty());
    }

    #[test]
    fn time_stamps_parse_as_mjpg_streamer_writes_them() {
        assert_eq!(parse_timestamp("12.000034"), Some(12_000_034_000));
        assert_eq!(parse_timestamp("12"), Some(12_000_000_000));
        assert_eq!(parse_timestamp("12.5"), Some(12_500_000_000));
        assert_eq!(parse_timestamp(" 1.123456789 "), Some(1_123_456_789));
        for bad in ["", "-1.0", "1.2.3", "1.1234567890", "x", "1e9"] {
            assert_eq!(parse_timestamp(bad), None, "{bad}");
        }
        assert_eq!(
            format_timestamp(1_700_000_000_123_456_789),
            "1700000000.123456"
        );
    }

    proptest! {
        /// Arbitrary bytes, rich in the stream's own tokens, in any chunks: no panic, the
        /// same pieces as in one piece, never more bytes out than in.
        #[test]
        fn arbitrary_bytes_in_any_chunks(
            tokens in proptest::collection::vec(0usize..9, 0..120),
            cuts in proptest::collection::vec(1usize..30, 1..50),
        ) {
            const T: [&[u8]; 9] = [
                b"--b", b"\r\n", b"\n", b"Content-Length: 3", b"Content-Type: image/jpeg",
                b"\xFF\xD8", b"\xFF\xD9", b"x", b"--",
            ];
            let bytes: Vec<u8> = tokens.iter().flat_map(|&i| T[i].iter().copied()).collect();
            let mut whole = PartParser::new("b");
            let mut expected = whole.push(&bytes);
            expected.extend(whole.finish());
            let mut split = PartParser::new("b");
            let mut got = Vec::new();
            let mut rest = bytes.as_slice();
            for c in cuts.iter().cycle() {
                if rest.is_empty() { break; }
                let (a, b) = rest.split_at((*c).min(rest.len()));
                got.extend(split.push(a));
                rest = b;
            }
            got.extend(split.finish());
            prop_assert_eq!(&got, &expected);
            let out: usize = got.iter().map(|p| match p {
                Piece::Frame(f) => f.jpeg.len(),
                Piece::Unframed { bytes, .. } => bytes.len(),
            }).sum();
            prop_assert!(out <= bytes.len());
        }

        /// Any cut of a stream into chunks gives the same pieces as the stream in one piece.
        #[test]
        fn any_split_gives_the_same_pieces(
            sizes in proptest::collection::vec(0u8..60, 1..6),
            with_length in any::<bool>(),
            junk in any::<bool>(),
            cuts in proptest::collection::vec(1usize..40, 1..200),
        ) {
            let input: Vec<(Vec<u8>, String)> = sizes
                .iter()
                .enumerate()
                .map(|(i, &n)| (jpeg(n), format!("100.{:06}", i * 100_000)))
                .collect();
            let refs: Vec<(Vec<u8>, &str)> = input.iter().map(|(j, t)| (j.clone(), t.as_str())).collect();
            let mut stream = streamer(&refs, with_length);
            if junk {
                stream.splice(0..0, b"\x00garbage\r\n".iter().copied());
            }
            stream.extend_from_slice(b"--boundarydonotcross\r\nContent-Type: image/jpeg\r\n\r\n\xFF\xD8");
            let mut whole = PartParser::new("boundarydonotcross");
            let mut expected = whole.push(&stream);
            expected.extend(whole.finish());
            let mut split = PartParser::new("boundarydonotcross");
            let mut got = Vec::new();
            let mut rest = stream.as_slice();
            for c in cuts.iter().cycle() {
                if rest.is_empty() { break; }
                let (a, b) = rest.split_at((*c).min(rest.len()));
                got.extend(split.push(a));
                rest = b;
            }
            got.extend(split.push(rest));
            got.extend(split.finish());
            prop_assert_eq!(&got, &expected);
            prop_assert_eq!(frames(&expected).len(), sizes.len());
            for (f, (j, _)) in frames(&expected).iter().zip(&input) {
                prop_assert_eq!(&f.jpeg, j);
            }
        }
    }
}
