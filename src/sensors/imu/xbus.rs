//! Xsens Xbus framing: `FA` preamble, bus ID, message ID, length (extended when `FF`), data,
//! checksum.
//!
//! ```text
//! FA | BID | MID | LEN      | data (LEN bytes)        | CS      LEN < 255
//! FA | BID | MID | FF LH LL | data ((LH<<8)|LL bytes) | CS      extended length
//!      └──── byte sum BID … CS ≡ 0 (mod 256) ─────────────┘
//! ```
//! [reference/gnss-imu-odometer.md §3; Xsens MT SDK `xsmessage.c` `XsMessage_computeChecksum`
//! (CS = 0 − Σ BID…data) and `XsMessage_getTotalMessageSize` (LEN = 255 → extended)]
//!
//! Push-based and free of I/O; after a bad checksum the framer resumes one byte after the
//! false preamble (MTData2 values often contain `FA`).

use thiserror::Error;

use crate::sensors::stream_buffer::StreamBuffer;

/// Preamble byte [reference §3].
pub const PREAMBLE: u8 = 0xFA;
/// Bus ID of the master device; MTi units answer with it [reference §3].
pub const BUS_ID_MASTER: u8 = 0xFF;
/// LEN value that announces a 2-byte big-endian extended length.
pub const EXTENDED_LENGTH_MARKER: u8 = 0xFF;
/// Largest data length accepted: MTData2 with every output configured stays well below;
/// a larger length is almost certainly a false preamble, and the bound keeps memory small.
pub const MAX_DATA_BYTES: usize = 4096;

/// MID 0x36: MTData2 [reference §3].
pub const MID_MTDATA2: u8 = 0x36;
/// MID 0x30: GoToConfig [reference §3].
pub const MID_GOTO_CONFIG: u8 = 0x30;
/// MID 0x10: GoToMeasurement [reference §3].
pub const MID_GOTO_MEASUREMENT: u8 = 0x10;
/// MID 0x42: Error [reference §3].
pub const MID_ERROR: u8 = 0x42;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum XbusError {
    #[error(
        "Xbus MID {mid:#04x} at byte {offset}: checksum expected {expected:#04x}, got {got:#04x}"
    )]
    ChecksumMismatch {
        mid: u8,
        offset: u64,
        expected: u8,
        got: u8,
    },
    #[error("Xbus MID {mid:#04x} at byte {offset}: length {got} exceeds {expected_max}")]
    TooLong {
        mid: u8,
        offset: u64,
        expected_max: usize,
        got: usize,
    },
    #[error("Xbus data of {got} bytes exceeds the extended length field (max {expected_max})")]
    EncodeTooLong { expected_max: usize, got: usize },
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct XbusFrame {
    pub bus_id: u8,
    pub mid: u8,
    pub data: Vec<u8>,
    /// Stream offset of the preamble.
    pub offset: u64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct XbusStats {
    pub frames: u64,
    pub checksum_errors: u64,
    pub too_long: u64,
    pub bytes_skipped: u64,
}

/// Checksum byte that makes Σ(BID … CS) ≡ 0 (mod 256).
pub fn checksum(bus_id_to_data: &[u8]) -> u8 {
    bus_id_to_data
        .iter()
        .fold(0u8, |acc, &b| acc.wrapping_sub(b))
}

/// Build a frame; data of 255 bytes or more uses the extended length.
pub fn encode(bus_id: u8, mid: u8, data: &[u8]) -> Result<Vec<u8>, XbusError> {
    let mut out = Vec::with_capacity(data.len() + 7);
    out.extend_from_slice(&[PREAMBLE, bus_id, mid]);
    if data.len() < usize::from(EXTENDED_LENGTH_MARKER) {
        out.push(data.len() as u8);
    } else {
        let len = u16::try_from(data.len()).map_err(|_| XbusError::EncodeTooLong {
            expected_max: usize::from(u16::MAX),
            got: data.len(),
        })?;
        out.push(EXTENDED_LENGTH_MARKER);
        out.extend_from_slice(&len.to_be_bytes());
    }
    out.extend_from_slice(data);
    let cs = checksum(out.get(1..).unwrap_or_default());
    out.push(cs);
    Ok(out)
}

/// Streaming Xbus framer; holds at most one pushed chunk plus one frame.
#[derive(Debug, Default)]
pub struct XbusFramer {
    input: StreamBuffer,
    stats: XbusStats,
}

impl XbusFramer {
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes held and not yet handed out (bounded by one frame plus the last pushed chunk).
    pub fn buffered(&self) -> usize {
        self.input.buffered()
    }

    pub fn stats(&self) -> XbusStats {
        XbusStats {
            bytes_skipped: self.input.skipped(),
            ..self.stats
        }
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.input.push(bytes);
    }

    /// End of stream: leftover bytes count as skipped.
    pub fn finish(&mut self) {
        self.input.finish();
    }

    fn skip(&mut self, n: usize) {
        self.input.skip(n);
    }

    pub fn try_read(&mut self) -> Option<Result<XbusFrame, XbusError>> {
        loop {
            let rest = self.input.rest();
            let Some(at) = rest.iter().position(|&b| b == PREAMBLE) else {
                let n = rest.len();
                self.skip(n);
                return None;
            };
            if at > 0 {
                self.skip(at);
                continue;
            }
            let [_, bus_id, mid, len_byte, ..] = *rest else {
                return None;
            };
            let (header, len) = if len_byte == EXTENDED_LENGTH_MARKER {
                let [_, _, _, _, hi, lo, ..] = *rest else {
                    return None;
                };
                (6, usize::from(u16::from_be_bytes([hi, lo])))
            } else {
                (4, usize::from(len_byte))
            };
            let offset = self.input.offset();
            if len > MAX_DATA_BYTES {
                self.stats.too_long += 1;
                self.skip(1);
                return Some(Err(XbusError::TooLong {
                    mid,
                    offset,
                    expected_max: MAX_DATA_BYTES,
                    got: len,
                }));
            }
            let frame = rest.get(..header + len + 1)?;
            let sum = frame
                .get(1..)
                .unwrap_or_default()
                .iter()
                .fold(0u8, |a, &b| a.wrapping_add(b));
            if sum != 0 {
                let got = frame.last().copied().unwrap_or_default();
                let expected = checksum(frame.get(1..header + len).unwrap_or_default());
                self.stats.checksum_errors += 1;
                self.skip(1);
                return Some(Err(XbusError::ChecksumMismatch {
                    mid,
                    offset,
                    expected,
                    got,
                }));
            }
            let data = frame.get(header..header + len).unwrap_or_default().to_vec();
            self.input.consume(header + len + 1);
            self.stats.frames += 1;
            return Some(Ok(XbusFrame {
                bus_id,
                mid,
                data,
                offset,
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GoToConfig and GoToMeasurement as printed in the Xsens MT Low-Level Communication
    /// Protocol documentation: `FA FF 30 00 D1`, `FA FF 10 00 F1`.
    #[test]
    fn published_command_frames() {
        assert_eq!(
            encode(BUS_ID_MASTER, MID_GOTO_CONFIG, &[]).unwrap(),
            [0xFA, 0xFF, 0x30, 0x00, 0xD1]
        );
        assert_eq!(
            encode(BUS_ID_MASTER, MID_GOTO_MEASUREMENT, &[]).unwrap(),
            [0xFA, 0xFF, 0x10, 0x00, 0xF1]
        );
    }

    #[test]
    fn extended_length_round_trip() {
        let data: Vec<u8> = (0..300u32).map(|i| (i % 251) as u8).collect();
        let frame = encode(BUS_ID_MASTER, MID_MTDATA2, &data).unwrap();
        assert_eq!(&frame[3..6], &[0xFF, 0x01, 0x2C]);
        let mut f = XbusFramer::new();
        f.push(&[0x00, 0xFA, 0x13]);
        f.push(&frame);
        let out: Vec<_> = std::iter::from_fn(|| f.try_read()).collect();
        let ok: Vec<&XbusFrame> = out.iter().filter_map(|r| r.as_ref().ok()).collect();
        assert_eq!(ok.len(), 1);
        assert_eq!(ok[0].data, data);
        assert_eq!(ok[0].offset, 3);
    }

    #[test]
    fn corrupted_checksum_then_resync() {
        let mut bad = encode(BUS_ID_MASTER, MID_MTDATA2, &[0x10, 0x20, 0x02, 0x01, 0x02]).unwrap();
        let last = bad.len() - 1;
        bad[last] ^= 0x01;
        let good = encode(BUS_ID_MASTER, MID_GOTO_CONFIG, &[]).unwrap();
        let mut f = XbusFramer::new();
        f.push(&bad);
        f.push(&good);
        let out: Vec<_> = std::iter::from_fn(|| f.try_read()).collect();
        assert!(matches!(
            out[0],
            Err(XbusError::ChecksumMismatch { mid: 0x36, .. })
        ));
        assert_eq!(out.last().unwrap().as_ref().unwrap().mid, MID_GOTO_CONFIG);
    }
}
