//! CoLa framing: CoLa-B (`02 02 02 02`, length, payload, XOR) and CoLa-A (`02` text `03`).
//!
//! Pure and push-based, in the manner of rerun's stream decoder: bytes go in with
//! [`FrameDecoder::push`], whole frames come out of [`FrameDecoder::next_frame`]. Both
//! dialects are detected per frame, so a capture that switches dialect mid-session (after
//! `sWN EIHstCola`) decodes without being told. Every fault is counted in [`DecoderStats`]
//! and followed by a resynchronisation at the next STX; nothing here panics.
//!
//! ```text
//!              ┌────────── STX (0x02) not found: skip byte, count it ─────────┐
//!              ▼                                                              │
//!  ┌──── SeekStx ────┐  02 02 02 02 + len ≤ max + plausible prefix  ┌──── CoLa-B ────┐
//!  │                 ├──────────────────────────────────────────────▶ wait len+9 B,   │
//!  │                 │  02 + 's'…  up to ETX (no STX inside, ≤ max)  │ check XOR      │
//!  │                 ├──────────────────────────────────────────────▶ CoLa-A frame   │
//!  └─────────────────┘  any fault: drop the STX byte and seek again  └────────────────┘
//! ```
//!
//! Sources: reference sheet §2 (CoLa-B frame layout and XOR over the payload only; CoLa-A
//! STX/ETX), §8 (LMS400 measurement frames are CoLa-B framed without a command prefix).

use thiserror::Error;

/// Start of text; CoLa-B repeats it four times [reference §2].
pub const STX: u8 = 0x02;
/// End of text, closes a CoLa-A frame [reference §2].
pub const ETX: u8 = 0x03;
/// The CoLa-B frame start [reference §2].
pub const COLA_B_MAGIC: [u8; 4] = [STX, STX, STX, STX];
/// CoLa-B header: four STX and the u32 big-endian payload length [reference §2].
pub const COLA_B_HEADER_BYTES: usize = 8;
/// Largest payload accepted by default. An LMS111 scan at 0.25° with RSSI is ~3.3 kB, the
/// LMS511 capture's largest frame 3.5 kB; 64 KiB leaves room without trusting garbage.
pub const DEFAULT_MAX_PAYLOAD_BYTES: usize = 64 * 1024;
/// Once this many consumed bytes sit before the unread data, they are dropped from the buffer.
const COMPACT_THRESHOLD_BYTES: usize = 16 * 1024;

/// The two CoLa dialects. For frames it names the framing; for arguments (`value`, `command`,
/// `telegram`) it names the argument syntax: binary big-endian (B) or ASCII tokens (A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dialect {
    /// ASCII: `0x02` text `0x03`, hex numbers, space-separated tokens.
    ColaA,
    /// Binary: `02 02 02 02`, u32 BE length, payload, XOR checksum.
    ColaB,
}

impl Dialect {
    /// The `EIHstCola` value selecting this dialect: 0 = CoLa-A, 1 = CoLa-B [reference §1].
    pub fn eihstcola_value(self) -> u8 {
        match self {
            Dialect::ColaA => 0,
            Dialect::ColaB => 1,
        }
    }

    /// Inverse of [`Dialect::eihstcola_value`].
    pub fn from_eihstcola_value(value: u8) -> Option<Dialect> {
        match value {
            0 => Some(Dialect::ColaA),
            1 => Some(Dialect::ColaB),
            _ => None,
        }
    }

    /// `"CoLa-A"` / `"CoLa-B"`.
    pub fn name(self) -> &'static str {
        match self {
            Dialect::ColaA => "CoLa-A",
            Dialect::ColaB => "CoLa-B",
        }
    }
}

/// XOR of all bytes: the CoLa-B checksum over the payload [reference §2].
pub fn xor_checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0, |acc, b| acc ^ b)
}

/// Wraps a payload in a frame of the given dialect.
pub fn encode_frame(dialect: Dialect, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + COLA_B_HEADER_BYTES + 1);
    encode_frame_into(dialect, payload, &mut out);
    out
}

/// Appends a framed payload to `out` (no allocation when `out` has room).
///
/// A CoLa-B payload longer than `u32::MAX` cannot be framed; the length saturates, which no
/// caller can reach with the payloads this crate builds (they are bounded by scan size).
pub fn encode_frame_into(dialect: Dialect, payload: &[u8], out: &mut Vec<u8>) {
    match dialect {
        Dialect::ColaB => {
            out.extend_from_slice(&COLA_B_MAGIC);
            let len = u32::try_from(payload.len()).unwrap_or(u32::MAX);
            out.extend_from_slice(&len.to_be_bytes());
            out.extend_from_slice(payload);
            out.push(xor_checksum(payload));
        }
        Dialect::ColaA => {
            out.push(STX);
            out.extend_from_slice(payload);
            out.push(ETX);
        }
    }
}

/// One complete frame taken from the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Framing it arrived in.
    pub dialect: Dialect,
    /// Payload without STX/length/checksum or ETX.
    pub payload: Vec<u8>,
    /// Stream offset (bytes pushed before it) of the frame's first STX.
    pub offset: u64,
    /// Whole frame length in bytes, framing included.
    pub frame_len: usize,
}

impl Frame {
    /// True for a payload with no command prefix: the LMS400 legacy measurement frame
    /// (starts with its u16 LE format 0x20/0x21/0x22, reference §8).
    pub fn is_lms400_measurement(&self) -> bool {
        is_lms400_measurement_prefix(&self.payload)
    }
}

/// Fault and throughput counters of a [`FrameDecoder`].
///
/// Invariant: every byte pushed is, once consumed, either part of a frame in `frame_bytes`
/// or counted in `bytes_skipped`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames returned (both dialects).
    pub frames: u64,
    /// CoLa-A frames among them.
    pub cola_a_frames: u64,
    /// CoLa-B frames among them.
    pub cola_b_frames: u64,
    /// Bytes that belong to returned frames.
    pub frame_bytes: u64,
    /// CoLa-B frames whose XOR did not match (dropped, then resynchronised).
    pub checksum_errors: u64,
    /// Lengths (CoLa-B field, or CoLa-A text without ETX) beyond the configured maximum.
    pub oversize: u64,
    /// CoLa-B length 0 or a payload that starts like no telegram, CoLa-A text cut by an STX.
    pub bad_headers: u64,
    /// Times the decoder had to search for a new frame start (after garbage or a fault).
    pub resyncs: u64,
    /// Bytes discarded while resynchronising.
    pub bytes_skipped: u64,
}

/// Errors of the one-shot [`split_frame`].
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FramingError {
    #[error("frame incomplete: {needed} more bytes needed")]
    Incomplete { needed: usize },
    #[error("no STX at offset 0 (found 0x{found:02X})")]
    NoStx { found: u8 },
    #[error("CoLa-B checksum: expected 0x{expected:02X}, got 0x{got:02X}")]
    Checksum { expected: u8, got: u8 },
    #[error("frame length {len} exceeds the maximum {max}")]
    Oversize { len: usize, max: usize },
    #[error("frame header invalid: {reason}")]
    BadHeader { reason: &'static str },
}

/// Push-based streaming frame decoder for both dialects (see the module doc).
///
/// The buffer holds only bytes not yet returned: after [`next_frame`](Self::next_frame) has
/// returned `None`, at most one incomplete frame (≤ max payload + 9 bytes) stays buffered.
#[derive(Debug)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    /// Index in `buf` of the first unread byte.
    start: usize,
    /// Stream offset of `buf[0]`.
    buf_offset: u64,
    max_payload: usize,
    /// True while the decoder is inside a run of skipped bytes (a resync counts once per run).
    skipping: bool,
    stats: DecoderStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

/// What the decoder found at an STX.
enum Probe {
    /// A complete frame: dialect, payload range in `buf`, frame length.
    Frame(Dialect, usize, usize, usize),
    /// More bytes are needed to decide.
    NeedMore,
    /// Not a frame start; the fault has been counted.
    Fault,
}

impl FrameDecoder {
    /// A decoder accepting payloads up to [`DEFAULT_MAX_PAYLOAD_BYTES`].
    pub fn new() -> Self {
        Self::with_max_payload(DEFAULT_MAX_PAYLOAD_BYTES)
    }

    /// A decoder accepting payloads up to `max_payload` bytes (at least 1).
    pub fn with_max_payload(max_payload: usize) -> Self {
        Self {
            buf: Vec::new(),
            start: 0,
            buf_offset: 0,
            max_payload: max_payload.max(1),
            skipping: false,
            stats: DecoderStats::default(),
        }
    }

    /// The configured payload bound.
    pub fn max_payload(&self) -> usize {
        self.max_payload
    }

    /// Counters so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Bytes pushed but not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Stream offset of the next unread byte.
    pub fn position(&self) -> u64 {
        self.buf_offset + self.start as u64
    }

    /// Appends received bytes (any chunking).
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && (self.start >= COMPACT_THRESHOLD_BYTES || self.start == self.buf.len())
        {
            self.buf.drain(..self.start);
            self.buf_offset += self.start as u64;
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// Iterator over the frames currently decodable.
    pub fn frames(&mut self) -> Frames<'_> {
        Frames { decoder: self }
    }

    /// Counts and discards whatever is buffered (end of stream): an incomplete frame at the
    /// end of a capture becomes skipped bytes. Returns how many bytes were discarded.
    pub fn finish(&mut self) -> usize {
        let n = self.buffered();
        if n > 0 {
            self.skip(n);
        }
        n
    }

    /// The next complete frame, or `None` when more bytes are needed.
    pub fn next_frame(&mut self) -> Option<Frame> {
        loop {
            let unread = self.buf.get(self.start..)?;
            match unread.iter().position(|&b| b == STX) {
                None => {
                    let n = unread.len();
                    if n > 0 {
                        self.skip(n);
                    }
                    return None;
                }
                Some(0) => {}
                Some(i) => self.skip(i),
            }
            match self.probe() {
                Probe::Frame(dialect, p0, p1, frame_len) => {
                    let payload = self.buf.get(p0..p1).map(<[u8]>::to_vec).unwrap_or_default();
                    let offset = self.position();
                    self.start += frame_len;
                    self.skipping = false;
                    self.stats.frames += 1;
                    self.stats.frame_bytes += frame_len as u64;
                    match dialect {
                        Dialect::ColaA => self.stats.cola_a_frames += 1,
                        Dialect::ColaB => self.stats.cola_b_frames += 1,
                    }
                    return Some(Frame {
                        dialect,
                        payload,
                        offset,
                        frame_len,
                    });
                }
                Probe::NeedMore => return None,
                Probe::Fault => self.skip(1),
            }
        }
    }

    /// Discards `n` unread bytes as garbage; a new run of garbage counts one resync.
    fn skip(&mut self, n: usize) {
        let n = n.min(self.buffered());
        if !self.skipping {
            self.stats.resyncs += 1;
            self.skipping = true;
        }
        self.stats.bytes_skipped += n as u64;
        self.start += n;
    }

    /// Examines the frame candidate at `buf[start]` (which is an STX).
    fn probe(&mut self) -> Probe {
        let data = self.buf.get(self.start..).unwrap_or_default();
        let stx_run = data.iter().take(4).take_while(|&&b| b == STX).count();
        if stx_run == data.len().min(4) && data.len() < 4 && data.len() > 1 {
            // `02 02 …` so far: could still become a CoLa-B header.
            return Probe::NeedMore;
        }
        if stx_run == 4 {
            return self.probe_cola_b();
        }
        if stx_run > 1 {
            // Two or three STX then something else: neither dialect.
            self.stats.bad_headers += 1;
            return Probe::Fault;
        }
        self.probe_cola_a()
    }

    fn probe_cola_b(&mut self) -> Probe {
        let data = self.buf.get(self.start..).unwrap_or_default();
        let Some(len_bytes) = data.get(4..COLA_B_HEADER_BYTES) else {
            return Probe::NeedMore;
        };
        let len = u32::from_be_bytes([len_bytes[0], len_bytes[1], len_bytes[2], len_bytes[3]]);
        let len = usize::try_from(len).unwrap_or(usize::MAX);
        if len == 0 {
            self.stats.bad_headers += 1;
            return Probe::Fault;
        }
        if len > self.max_payload {
            self.stats.oversize += 1;
            return Probe::Fault;
        }
        // Judge the payload's first bytes before waiting for a length that may be garbage.
        let prefix = data.get(COLA_B_HEADER_BYTES..).unwrap_or_default();
        let prefix = &prefix[..prefix.len().min(len).min(4)];
        if !plausible_cola_b_prefix(prefix, len) {
            self.stats.bad_headers += 1;
            return Probe::Fault;
        }
        let frame_len = COLA_B_HEADER_BYTES + len + 1;
        let (Some(payload), Some(&checksum)) = (
            data.get(COLA_B_HEADER_BYTES..COLA_B_HEADER_BYTES + len),
            data.get(frame_len - 1),
        ) else {
            return Probe::NeedMore;
        };
        if xor_checksum(payload) != checksum {
            self.stats.checksum_errors += 1;
            return Probe::Fault;
        }
        let p0 = self.start + COLA_B_HEADER_BYTES;
        Probe::Frame(Dialect::ColaB, p0, p0 + len, frame_len)
    }

    fn probe_cola_a(&mut self) -> Probe {
        let data = self.buf.get(self.start..).unwrap_or_default();
        let text = data.get(1..).unwrap_or_default();
        let window = &text[..text.len().min(self.max_payload + 1)];
        match window.iter().position(|&b| b == ETX || b == STX) {
            Some(end) if window.get(end) == Some(&ETX) => {
                let payload = &window[..end];
                if !plausible_cola_a(payload) {
                    self.stats.bad_headers += 1;
                    return Probe::Fault;
                }
                let p0 = self.start + 1;
                Probe::Frame(Dialect::ColaA, p0, p0 + end, end + 2)
            }
            Some(_) => {
                // A new STX before any ETX: this one was not a frame start.
                self.stats.bad_headers += 1;
                Probe::Fault
            }
            None if window.len() > self.max_payload => {
                self.stats.oversize += 1;
                Probe::Fault
            }
            None => {
                if !window.is_empty() && !plausible_cola_a_prefix(window) {
                    self.stats.bad_headers += 1;
                    return Probe::Fault;
                }
                Probe::NeedMore
            }
        }
    }
}

/// Iterator returned by [`FrameDecoder::frames`].
pub struct Frames<'a> {
    decoder: &'a mut FrameDecoder,
}

impl Iterator for Frames<'_> {
    type Item = Frame;
    fn next(&mut self) -> Option<Frame> {
        self.decoder.next_frame()
    }
}

/// `s` followed by two ASCII letters: the start of every CoLa command type [reference §1].
fn plausible_command_prefix(prefix: &[u8]) -> bool {
    prefix.iter().take(3).enumerate().all(|(i, &b)| match i {
        0 => b == b's',
        _ => b.is_ascii_alphabetic(),
    })
}

/// The LMS400 measurement frame starts with its format as u16 LE [reference §8].
fn is_lms400_measurement_prefix(payload: &[u8]) -> bool {
    matches!(payload, [0x20..=0x22, 0x00, ..])
}

/// A CoLa-B payload starts with a command type, or is an LMS400 measurement frame.
fn plausible_cola_b_prefix(prefix: &[u8], len: usize) -> bool {
    match prefix.first() {
        None => true,
        Some(b's') => len >= 3 && plausible_command_prefix(prefix),
        Some(0x20..=0x22) => prefix.get(1).is_none_or(|&b| b == 0) && len >= 20,
        Some(_) => false,
    }
}

fn plausible_cola_a_prefix(text: &[u8]) -> bool {
    plausible_command_prefix(text)
}

fn plausible_cola_a(payload: &[u8]) -> bool {
    payload.len() >= 3 && plausible_command_prefix(payload)
}

/// Splits one frame off the front of `bytes` (which must start with an STX).
///
/// Returns the dialect, the payload and the number of bytes the frame occupies. Meant for
/// request/answer exchanges and tests; streams use [`FrameDecoder`].
pub fn split_frame(
    bytes: &[u8],
    max_payload: usize,
) -> Result<(Dialect, &[u8], usize), FramingError> {
    let Some(&first) = bytes.first() else {
        return Err(FramingError::Incomplete { needed: 1 });
    };
    if first != STX {
        return Err(FramingError::NoStx { found: first });
    }
    if bytes.len() < 4 && bytes.iter().all(|&b| b == STX) {
        return Err(FramingError::Incomplete {
            needed: COLA_B_HEADER_BYTES - bytes.len(),
        });
    }
    if bytes.starts_with(&COLA_B_MAGIC) {
        let Some(len_bytes) = bytes.get(4..COLA_B_HEADER_BYTES) else {
            return Err(FramingError::Incomplete {
                needed: COLA_B_HEADER_BYTES - bytes.len(),
            });
        };
        let len = u32::from_be_bytes([len_bytes[0], len_bytes[1], len_bytes[2], len_bytes[3]]);
        let len = usize::try_from(len).unwrap_or(usize::MAX);
        if len == 0 {
            return Err(FramingError::BadHeader {
                reason: "CoLa-B length 0",
            });
        }
        if len > max_payload {
            return Err(FramingError::Oversize {
                len,
                max: max_payload,
            });
        }
        let frame_len = COLA_B_HEADER_BYTES + len + 1;
        if bytes.len() < frame_len {
            return Err(FramingError::Incomplete {
                needed: frame_len - bytes.len(),
            });
        }
        let payload = &bytes[COLA_B_HEADER_BYTES..COLA_B_HEADER_BYTES + len];
        let got = bytes[frame_len - 1];
        let expected = xor_checksum(payload);
        if expected != got {
            return Err(FramingError::Checksum { expected, got });
        }
        return Ok((Dialect::ColaB, payload, frame_len));
    }
    let text = &bytes[1..];
    match text.iter().position(|&b| b == ETX || b == STX) {
        Some(end) if text[end] == ETX => {
            if end > max_payload {
                return Err(FramingError::Oversize {
                    len: end,
                    max: max_payload,
                });
            }
            Ok((Dialect::ColaA, &text[..end], end + 2))
        }
        Some(_) => Err(FramingError::BadHeader {
            reason: "CoLa-A text interrupted by an STX",
        }),
        None if text.len() > max_payload => Err(FramingError::Oversize {
            len: text.len(),
            max: max_payload,
        }),
        None => Err(FramingError::Incomplete { needed: 1 }),
    }
}

#[cfg(test)]
#[path = "framing_tests.rs"]
mod tests;
