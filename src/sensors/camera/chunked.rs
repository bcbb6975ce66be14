//! HTTP/1.1 chunked transfer coding undone (RFC 7230 §4.1), push-based and without I/O: a
//! camera answering an HTTP/1.1 request may send its endless multipart body in chunks.
//!
//! ```text
//! chunked-body = *chunk last-chunk trailer-part CRLF
//! chunk        = chunk-size [ chunk-ext ] CRLF chunk-data CRLF
//! ```

use thiserror::Error;

/// The longest chunk-size line accepted (hex size and extensions).
pub const MAX_SIZE_LINE_BYTES: usize = 1024;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ChunkedError {
    #[error("chunked body at byte {offset}: size line {line:?}: expected a hexadecimal chunk-size (RFC 7230 §4.1)")]
    Size { offset: u64, line: String },
    #[error("chunked body at byte {offset}: expected CRLF after the chunk data")]
    MissingCrlf { offset: u64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Size,
    Data(u64),
    DataEnd,
    Trailer,
    Done,
}

#[derive(Debug, Clone)]
pub struct ChunkedDecoder {
    state: State,
    line: Vec<u8>,
    /// Bytes of the coded body taken so far (for error offsets).
    offset: u64,
}

impl Default for ChunkedDecoder {
    fn default() -> Self {
        Self {
            state: State::Size,
            line: Vec::new(),
            offset: 0,
        }
    }
}

impl ChunkedDecoder {
    /// Takes coded bytes, appends the decoded ones to `out`.
    pub fn push(&mut self, mut bytes: &[u8], out: &mut Vec<u8>) -> Result<(), ChunkedError> {
        while let Some((&b, rest)) = bytes.split_first() {
            match self.state {
                State::Data(n) => {
                    let take = usize::try_from(n).unwrap_or(usize::MAX).min(bytes.len());
                    let (data, rest) = bytes.split_at(take);
                    out.extend_from_slice(data);
                    self.offset += take as u64;
                    let left = n - take as u64;
                    self.state = if left == 0 {
                        State::DataEnd
                    } else {
                        State::Data(left)
                    };
                    bytes = rest;
                    continue;
                }
                State::Done => {
                    self.offset += bytes.len() as u64;
                    return Ok(());
                }
                State::Size | State::DataEnd | State::Trailer => {
                    self.offset += 1;
                    bytes = rest;
                    if b != b'\n' {
                        if self.line.len() >= MAX_SIZE_LINE_BYTES {
                            return Err(self.size_error());
                        }
                        self.line.push(b);
                        continue;
                    }
                    let line = std::mem::take(&mut self.line);
                    let line = line.strip_suffix(b"\r").unwrap_or(&line);
                    self.state = match self.state {
                        State::DataEnd if line.is_empty() => State::Size,
                        State::DataEnd => {
                            return Err(ChunkedError::MissingCrlf {
                                offset: self.offset,
                            })
                        }
                        State::Trailer if line.is_empty() => State::Done,
                        State::Trailer => State::Trailer,
                        _ => {
                            let text = String::from_utf8_lossy(line);
                            let size = text.split(';').next().unwrap_or("").trim();
                            match u64::from_str_radix(size, 16) {
                                Ok(0) => State::Trailer,
                                Ok(n) => State::Data(n),
                                Err(_) => {
                                    self.line = line.to_vec();
                                    return Err(self.size_error());
                                }
                            }
                        }
                    };
                }
            }
        }
        Ok(())
    }

    /// The last chunk and its trailer have come.
    pub fn done(&self) -> bool {
        self.state == State::Done
    }

    fn size_error(&self) -> ChunkedError {
        ChunkedError::Size {
            offset: self.offset,
            line: String::from_utf8_lossy(&self.line)
                .chars()
                .take(40)
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_decode_in_any_split() {
        let coded = b"5;ext=1\r\nhello\r\n6\r\n world\r\n0\r\nTrailer: x\r\n\r\n";
        for cut in 1..coded.len() {
            let mut d = ChunkedDecoder::default();
            let mut out = Vec::new();
            d.push(&coded[..cut], &mut out).unwrap();
            d.push(&coded[cut..], &mut out).unwrap();
            assert_eq!(out, b"hello world", "cut {cut}");
            assert!(d.done());
        }
    }

    #[test]
    fn bad_chunks_name_the_offset() {
        let mut out = Vec::new();
        let e = ChunkedDecoder::default()
            .push(b"zz\r\n", &mut out)
            .unwrap_err();
        assert_eq!(
            e,
            ChunkedError::Size {
                offset: 4,
                line: "zz".into()
            }
        );
        let e = ChunkedDecoder::default()
            .push(b"2\r\nabX\r\n", &mut out)
            .unwrap_err();
        assert!(matches!(e, ChunkedError::MissingCrlf { .. }), "{e}");
    }
}
