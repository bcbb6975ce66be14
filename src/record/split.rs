//! Cuts a serial byte stream into frames and the bytes between them, keeping every byte.
//!
//! The run keeps a sensor's bytes exactly as received: each checked frame becomes one
//! message of the sensor channel, anything else (junk, bad checksums, cut sentences)
//! becomes an `unframed` message, so nothing is thrown away and a later decoder can look
//! again. NMEA, the counter line and UBX share one splitter, since u-blox receivers (and
//! the emulated odometer) interleave NMEA sentences and UBX frames on one port: sentences
//! are cut at their line end (keeping their CR LF), UBX frames by their length field and
//! checked by their Fletcher checksum. Xbus frames are cut at the offsets its framer reports.

use crate::run::schema::Protocol;
use crate::sensors::gps::nmea::framing::check as check_nmea;
use crate::sensors::imu::xbus::{self, XbusFramer};
use crate::sensors::odo::ubx::framing::fletcher8;

/// A line longer than this without a line end is flushed as unframed bytes
/// (NMEA's own limit is 82; see `nmea::framing::MAX_SENTENCE_BYTES`).
pub const MAX_LINE_BYTES: usize = 4096;
/// UBX frame overhead: 2 sync, class, id, u16 length, 2 checksum bytes [u-blox M8 §32.2].
const UBX_OVERHEAD_BYTES: usize = 8;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece {
    /// One checked frame, bytes as received.
    Frame(Vec<u8>),
    /// Bytes that are not part of any checked frame.
    Unframed(Vec<u8>),
}

enum Framer {
    /// NMEA sentences and UBX frames, interleaved.
    Mixed,
    Xbus(XbusFramer),
}

pub struct Splitter {
    framer: Framer,
    /// Bytes not yet handed out; `base` is the stream offset of `pending[0]`.
    pending: Vec<u8>,
    base: u64,
    pushed: u64,
}

impl Splitter {
    pub fn new(protocol: Protocol) -> Self {
        let framer = match protocol {
            Protocol::Mtdata2 => Framer::Xbus(XbusFramer::new()),
            _ => Framer::Mixed,
        };
        Self {
            framer,
            pending: Vec::new(),
            base: 0,
            pushed: 0,
        }
    }

    /// Feeds `bytes`; returns the pieces now complete, in stream order.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Piece> {
        self.pending.extend_from_slice(bytes);
        self.pushed += bytes.len() as u64;
        let mut out = Vec::new();
        match &mut self.framer {
            Framer::Mixed => split_mixed(&mut self.pending, &mut out),
            Framer::Xbus(f) => {
                f.push(bytes);
                while let Some(r) = f.try_read() {
                    if let Ok(frame) = r {
                        let len = xbus::encode(frame.bus_id, frame.mid, &frame.data)
                            .map_or(0, |v| v.len());
                        take_frame(
                            &mut self.pending,
                            &mut self.base,
                            frame.offset,
                            len,
                            &mut out,
                        );
                    }
                }
                let consumed = self.pushed - f.buffered() as u64;
                take_unframed_before(&mut self.pending, &mut self.base, consumed, &mut out);
            }
        }
        out
    }

    /// Bytes held waiting for the rest of a frame.
    pub fn buffered(&self) -> usize {
        self.pending.len()
    }
}

fn take_frame(
    pending: &mut Vec<u8>,
    base: &mut u64,
    offset: u64,
    len: usize,
    out: &mut Vec<Piece>,
) {
    take_unframed_before(pending, base, offset, out);
    let len = len.min(pending.len());
    if len > 0 {
        out.push(Piece::Frame(pending.drain(..len).collect()));
        *base += len as u64;
    }
}

/// Hands out everything before stream offset `end` as unframed.
fn take_unframed_before(pending: &mut Vec<u8>, base: &mut u64, end: u64, out: &mut Vec<Piece>) {
    let n = usize::try_from(end.saturating_sub(*base))
        .unwrap_or(usize::MAX)
        .min(pending.len());
    if n > 0 {
        out.push(Piece::Unframed(pending.drain(..n).collect()));
        *base += n as u64;
    }
}

/// UBX sync characters [u-blox M8 protocol §32.2].
const UBX_SYNC: [u8; 2] = [0xB5, 0x62];
/// Longest UBX payload accepted; a longer length field is taken for junk.
const MAX_UBX_PAYLOAD_BYTES: usize = 8192;

/// What the head of the pending bytes is.
enum Head {
    /// A complete piece of this many bytes.
    Frame(usize),
    Junk(usize),
    Line(usize),
    /// More bytes are needed.
    Wait,
}

fn ubx_head(p: &[u8]) -> Head {
    let Some(&[l0, l1]) = p.get(4..6) else {
        return Head::Wait;
    };
    let len = usize::from(u16::from_le_bytes([l0, l1]));
    if len > MAX_UBX_PAYLOAD_BYTES {
        return Head::Junk(1);
    }
    let total = len + UBX_OVERHEAD_BYTES;
    let (Some(body), Some(&[a, b])) = (p.get(2..6 + len), p.get(6 + len..total)) else {
        return Head::Wait;
    };
    if fletcher8(body) == (a, b) {
        Head::Frame(total)
    } else {
        Head::Junk(1)
    }
}

fn head(p: &[u8]) -> Head {
    if p.starts_with(&UBX_SYNC) {
        return ubx_head(p);
    }
    if p == [UBX_SYNC[0]] {
        return Head::Wait;
    }
    // Up to the line end, unless a UBX frame starts first (a sentence never holds 0xB5).
    let sync = p.windows(2).position(|w| w == UBX_SYNC);
    let nl = p.iter().position(|&b| b == b'\n');
    match (nl, sync) {
        (Some(nl), Some(s)) if s <= nl => Head::Junk(s),
        (Some(nl), _) => Head::Line(nl + 1),
        (None, Some(s)) => Head::Junk(s),
        (None, None) if p.len() > MAX_LINE_BYTES => Head::Junk(p.len()),
        (None, None) => Head::Wait,
    }
}

fn split_mixed(pending: &mut Vec<u8>, out: &mut Vec<Piece>) {
    let mut junk: Vec<u8> = Vec::new();
    loop {
        match head(pending) {
            Head::Wait => break,
            Head::Junk(n) => junk.extend(pending.drain(..n.clamp(1, pending.len()))),
            Head::Frame(n) => {
                flush_junk(&mut junk, out);
                out.push(Piece::Frame(pending.drain(..n).collect()));
            }
            Head::Line(n) => {
                let line: Vec<u8> = pending.drain(..n).collect();
                flush_junk(&mut junk, out);
                classify_line(line, out);
            }
        }
        if pending.is_empty() {
            break;
        }
    }
    flush_junk(&mut junk, out);
}

fn flush_junk(junk: &mut Vec<u8>, out: &mut Vec<Piece>) {
    if !junk.is_empty() {
        // Junk right before a sentence's line belongs with the junk of that line.
        match out.last_mut() {
            Some(Piece::Unframed(prev)) => prev.append(junk),
            _ => out.push(Piece::Unframed(std::mem::take(junk))),
        }
    }
}

/// A whole line (LF included): a sentence, junk, or junk followed by a sentence.
fn classify_line(line: Vec<u8>, out: &mut Vec<Piece>) {
    let body_end = line
        .iter()
        .rposition(|&b| b != b'\r' && b != b'\n')
        .map_or(0, |i| i + 1);
    let body = line.get(..body_end).unwrap_or_default();
    let Some(start) = body.iter().rposition(|&b| b == b'$' || b == b'!') else {
        out.push(Piece::Unframed(line));
        return;
    };
    let sentence_ok = body.get(start..).is_some_and(|s| check_nmea(s).is_ok());
    if !sentence_ok {
        out.push(Piece::Unframed(line));
        return;
    }
    if start > 0 {
        let mut line = line;
        let sentence = line.split_off(start);
        out.push(Piece::Unframed(line));
        out.push(Piece::Frame(sentence));
    } else {
        out.push(Piece::Frame(line));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::odo::ubx::framing::encode as ubx_encode;

    const GGA: &[u8] = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";

    fn joined(pieces: &[Piece]) -> Vec<u8> {
        pieces
            .iter()
            .flat_map(|p| match p {
                Piece::Frame(b) | Piece::Unframed(b) => b.clone(),
            })
            .collect()
    }

    #[test]
    fn nmea_junk_is_kept_apart_and_decoding_resumes() {
        let mut input = b"\x00\xff\x13garbage".to_vec();
        input.extend_from_slice(GGA);
        input.extend_from_slice(b"$GPGGA,bad*00\r\n");
        input.extend_from_slice(GGA);
        let mut s = Splitter::new(Protocol::Nmea);
        // Byte by byte: any chunking gives the same pieces.
        let pieces: Vec<Piece> = input.iter().flat_map(|b| s.push(&[*b])).collect();
        assert_eq!(
            pieces,
            vec![
                Piece::Unframed(b"\x00\xff\x13garbage".to_vec()),
                Piece::Frame(GGA.to_vec()),
                Piece::Unframed(b"$GPGGA,bad*00\r\n".to_vec()),
                Piece::Frame(GGA.to_vec()),
            ]
        );
        assert_eq!(joined(&pieces), input);
    }

    #[test]
    fn counter_lines_and_ubx_interleave_on_one_port() {
        let ubx = ubx_encode(0x10, 0x02, &[0x0A, b'\n', 0xB5, 0x62]);
        let line = crate::sensors::odo::counter_line::encode(
            &crate::sensors::odo::counter_line::CounterLine {
                time_ms: 5000,
                ticks: 1234,
                direction: None,
            },
        )
        .into_bytes();
        let mut input = line.clone();
        input.extend_from_slice(&ubx);
        input.extend_from_slice(b"zz");
        input.extend_from_slice(&line);
        let mut s = Splitter::new(Protocol::CounterLine);
        let pieces: Vec<Piece> = input.chunks(3).flat_map(|c| s.push(c)).collect();
        assert_eq!(pieces.first(), Some(&Piece::Frame(line.clone())));
        assert_eq!(pieces.get(1), Some(&Piece::Frame(ubx.clone())));
        assert_eq!(joined(&pieces), input);
        assert_eq!(
            pieces
                .iter()
                .filter(|p| matches!(p, Piece::Frame(_)))
                .count(),
            3,
            "{pieces:?}"
        );
    }

    #[test]
    fn ubx_frames_are_cut_at_their_offsets() {
        let a = ubx_encode(0x10, 0x02, &[1, 2, 3, 4, 5, 6, 7, 8]);
        let b = ubx_encode(0x01, 0x07, &[9; 20]);
        let mut input = b"junk".to_vec();
        input.extend_from_slice(&a);
        input.extend_from_slice(&[0xB5, 0x00]); // a lone sync byte
        input.extend_from_slice(&b);
        let mut s = Splitter::new(Protocol::Ubx);
        let mut pieces = Vec::new();
        for chunk in input.chunks(5) {
            pieces.extend(s.push(chunk));
        }
        let frames: Vec<&Vec<u8>> = pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Frame(f) => Some(f),
                Piece::Unframed(_) => None,
            })
            .collect();
        assert_eq!(frames, vec![&a, &b]);
        assert_eq!(joined(&pieces), input);
    }

    #[test]
    fn xbus_frames_are_cut_exactly() {
        let f = xbus::encode(0xFF, xbus::MID_MTDATA2, &[0x10, 0x20, 0x02, 0x00, 0x07]).unwrap();
        let mut input = vec![0xAA, 0x01];
        input.extend_from_slice(&f);
        input.extend_from_slice(&f);
        let mut s = Splitter::new(Protocol::Mtdata2);
        let pieces = s.push(&input);
        assert_eq!(
            pieces,
            vec![
                Piece::Unframed(vec![0xAA, 0x01]),
                Piece::Frame(f.clone()),
                Piece::Frame(f)
            ]
        );
    }
}
