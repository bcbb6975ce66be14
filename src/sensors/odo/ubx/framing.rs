//! UBX framing: sync `B5 62`, class, id, u16 LE length, payload, 8-bit Fletcher checksum.
//!
//! ```text
//!  B5 62 | class | id | len_lo len_hi | payload (len bytes, LE fields) | CK_A CK_B
//!        └──────────── Fletcher-8 over these bytes ─────────────┘
//! ```
//! [reference/gnss-imu-odometer.md §2; gpsd drivers/driver_ubx.c]
//!
//! Push-based and free of I/O ([`UbxFramer::push`] / [`UbxFramer::try_read`]). Bytes that are
//! not a frame (NMEA interleaved on the same port, line noise) are skipped and counted; after a
//! checksum failure the framer resumes one byte after the false sync, so a real frame hidden
//! behind a bogus header is still found.

use thiserror::Error;

use crate::sensors::stream_buffer::StreamBuffer;

/// First sync character [reference §2].
pub const SYNC_1: u8 = 0xB5;
/// Second sync character [reference §2].
pub const SYNC_2: u8 = 0x62;
/// Sync (2) + class + id + length (2).
pub const HEADER_BYTES: usize = 6;
/// CK_A + CK_B.
pub const CHECKSUM_BYTES: usize = 2;
/// Largest payload accepted. UBX allows 65535, but the messages roadscan receives (ESF-RAW
/// batches, NAV-SAT with ~60 satellites: 8 + 12·60 B) stay far below; a larger length is far
/// more likely a false sync in noise, and the bound keeps the buffer small.
pub const MAX_PAYLOAD_BYTES: usize = 4096;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum UbxFramingError {
    #[error("UBX {class:#04x}/{id:#04x} at byte {offset}: checksum expected {expected:#06x}, got {got:#06x}")]
    ChecksumMismatch {
        class: u8,
        id: u8,
        offset: u64,
        expected: u16,
        got: u16,
    },
    #[error("UBX {class:#04x}/{id:#04x} at byte {offset}: length {got} exceeds {expected_max}")]
    TooLong {
        class: u8,
        id: u8,
        offset: u64,
        expected_max: usize,
        got: usize,
    },
}

/// One checked UBX frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UbxFrame {
    pub class: u8,
    pub id: u8,
    pub payload: Vec<u8>,
    /// Stream offset of the first sync byte.
    pub offset: u64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UbxStats {
    pub frames: u64,
    pub checksum_errors: u64,
    pub too_long: u64,
    pub bytes_skipped: u64,
}

/// 8-bit Fletcher over `bytes` (A += byte; B += A, both mod 256) [reference §2].
pub const fn fletcher8(bytes: &[u8]) -> (u8, u8) {
    let mut a = 0u8;
    let mut b = 0u8;
    let mut i = 0;
    while i < bytes.len() {
        a = a.wrapping_add(bytes[i]);
        b = b.wrapping_add(a);
        i += 1;
    }
    (a, b)
}

/// Build a frame (the emulator and tests use this).
pub fn encode(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
    let len = u16::try_from(payload.len()).unwrap_or(u16::MAX);
    let payload = payload.get(..usize::from(len)).unwrap_or(payload);
    let mut out = Vec::with_capacity(HEADER_BYTES + payload.len() + CHECKSUM_BYTES);
    out.extend_from_slice(&[SYNC_1, SYNC_2, class, id]);
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(payload);
    let (a, b) = fletcher8(out.get(2..).unwrap_or_default());
    out.extend_from_slice(&[a, b]);
    out
}

/// Streaming UBX framer; holds at most one pushed chunk plus one frame.
#[derive(Debug, Default)]
pub struct UbxFramer {
    input: StreamBuffer,
    stats: UbxStats,
}

impl UbxFramer {
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes held and not yet handed out (bounded by one frame plus the last pushed chunk).
    pub fn buffered(&self) -> usize {
        self.input.buffered()
    }

    pub fn stats(&self) -> UbxStats {
        UbxStats {
            bytes_skipped: self.input.skipped(),
            ..self.stats
        }
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.input.push(bytes);
    }

    /// End of stream: whatever is left is counted as skipped.
    pub fn finish(&mut self) {
        self.input.finish();
    }

    fn skip(&mut self, n: usize) {
        self.input.skip(n);
    }

    pub fn try_read(&mut self) -> Option<Result<UbxFrame, UbxFramingError>> {
        loop {
            let rest = self.input.rest();
            // Hunt for the two sync bytes; keep a lone trailing B5.
            let sync = rest.windows(2).position(|w| w == [SYNC_1, SYNC_2]);
            let Some(at) = sync else {
                let keep = usize::from(rest.last() == Some(&SYNC_1));
                let n = rest.len() - keep;
                self.skip(n);
                return None;
            };
            if at > 0 {
                self.skip(at);
                continue;
            }
            let [_, _, class, id, lo, hi, ..] = *rest else {
                return None;
            };
            let len = usize::from(u16::from_le_bytes([lo, hi]));
            let offset = self.input.offset();
            if len > MAX_PAYLOAD_BYTES {
                self.stats.too_long += 1;
                self.skip(1);
                return Some(Err(UbxFramingError::TooLong {
                    class,
                    id,
                    offset,
                    expected_max: MAX_PAYLOAD_BYTES,
                    got: len,
                }));
            }
            let total = HEADER_BYTES + len + CHECKSUM_BYTES;
            let frame = rest.get(..total)?;
            let (a, b) = fletcher8(frame.get(2..HEADER_BYTES + len).unwrap_or_default());
            let [.., got_a, got_b] = *frame else {
                return None;
            };
            if (a, b) != (got_a, got_b) {
                self.stats.checksum_errors += 1;
                self.skip(1);
                return Some(Err(UbxFramingError::ChecksumMismatch {
                    class,
                    id,
                    offset,
                    expected: u16::from_be_bytes([a, b]),
                    got: u16::from_be_bytes([got_a, got_b]),
                }));
            }
            let payload = frame
                .get(HEADER_BYTES..HEADER_BYTES + len)
                .unwrap_or_default()
                .to_vec();
            self.input.consume(total);
            self.stats.frames += 1;
            return Some(Ok(UbxFrame {
                class,
                id,
                payload,
                offset,
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// UBX-MON-VER poll (class 0x0A, id 0x04, empty payload): `B5 62 0A 04 00 00 0E 34`, as
    /// printed in u-blox application notes and gpsd's ubxtool.
    const MON_VER_POLL: [u8; 8] = [0xB5, 0x62, 0x0A, 0x04, 0x00, 0x00, 0x0E, 0x34];

    fn drain(f: &mut UbxFramer) -> Vec<Result<UbxFrame, UbxFramingError>> {
        std::iter::from_fn(|| f.try_read()).collect()
    }

    #[test]
    fn known_poll_frame_checksum() {
        assert_eq!(encode(0x0A, 0x04, &[]), MON_VER_POLL);
        let mut f = UbxFramer::new();
        f.push(b"$GPTXT junk\r\n");
        f.push(&MON_VER_POLL);
        let out = drain(&mut f);
        assert_eq!(out.len(), 1);
        let frame = out[0].as_ref().unwrap();
        assert_eq!((frame.class, frame.id, frame.offset), (0x0A, 0x04, 13));
        assert_eq!(f.stats().bytes_skipped, 13);
    }

    #[test]
    fn corrupted_frame_then_resync() {
        let mut bad = encode(0x10, 0x02, &[1, 2, 3, 4]);
        bad[7] ^= 0xFF;
        let mut f = UbxFramer::new();
        f.push(&bad);
        f.push(&MON_VER_POLL);
        let out = drain(&mut f);
        assert!(matches!(
            out[0],
            Err(UbxFramingError::ChecksumMismatch { class: 0x10, .. })
        ));
        assert!(out.last().unwrap().is_ok());
        assert_eq!(f.stats().checksum_errors, 1);
    }

    #[test]
    fn byte_at_a_time_and_oversized_length() {
        let mut f = UbxFramer::new();
        let mut out = Vec::new();
        for b in [0xB5, 0x62, 0x01, 0x07, 0xFF, 0xFF]
            .iter()
            .chain(&MON_VER_POLL)
        {
            f.push(std::slice::from_ref(b));
            out.extend(drain(&mut f));
        }
        assert!(matches!(
            out[0],
            Err(UbxFramingError::TooLong { got: 65535, .. })
        ));
        assert!(out.last().unwrap().is_ok());
    }
}
