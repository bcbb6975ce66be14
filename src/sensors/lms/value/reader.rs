//! [`ArgReader`]: reads arguments in either dialect, naming field and offset on error.

use super::super::framing::Dialect;
use super::ValueError;

/// Reads arguments from the bytes after a header (see [`crate::sensors::lms::header::Header::args`]).
#[derive(Debug, Clone)]
pub struct ArgReader<'a> {
    dialect: Dialect,
    bytes: &'a [u8],
    pos: usize,
    /// Payload offset of `bytes[0]`, for error messages.
    base: usize,
}

impl<'a> ArgReader<'a> {
    pub fn new(dialect: Dialect, bytes: &'a [u8], base_offset: usize) -> Self {
        Self {
            dialect,
            bytes,
            pos: 0,
            base: base_offset,
        }
    }

    pub fn dialect(&self) -> Dialect {
        self.dialect
    }

    /// Payload offset of the next unread byte.
    pub fn offset(&self) -> usize {
        self.base + self.pos
    }

    pub fn is_empty(&self) -> bool {
        self.pos >= self.bytes.len()
    }

    /// Fails with `TrailingBytes` unless everything was read.
    pub fn finish(&self) -> Result<(), ValueError> {
        if self.is_empty() {
            Ok(())
        } else {
            Err(ValueError::TrailingBytes {
                offset: self.offset(),
                count: self.bytes.len() - self.pos,
            })
        }
    }

    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], ValueError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(end) => {
                let s = &self.bytes[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(ValueError::UnexpectedEnd {
                field,
                offset: self.offset(),
                needed: n - (self.bytes.len() - self.pos.min(self.bytes.len())),
            }),
        }
    }

    fn take_array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], ValueError> {
        let s = self.take(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// The next CoLa-A token and its payload offset; consumes one following space.
    fn token(&mut self, field: &'static str) -> Result<(&'a [u8], usize), ValueError> {
        let rest = self.bytes.get(self.pos..).unwrap_or_default();
        let start = self.offset();
        let len = rest.iter().position(|&b| b == b' ').unwrap_or(rest.len());
        if len == 0 {
            return Err(if rest.is_empty() {
                ValueError::UnexpectedEnd {
                    field,
                    offset: start,
                    needed: 1,
                }
            } else {
                ValueError::BadToken {
                    field,
                    offset: start,
                    token: String::new(),
                    expected: "token (double space)",
                }
            });
        }
        let tok = &rest[..len];
        self.pos += len;
        if self.bytes.get(self.pos) == Some(&b' ') {
            self.pos += 1;
        }
        Ok((tok, start))
    }

    /// A CoLa-A integer token: hex (no sign) or decimal with explicit sign; returned as i64.
    fn int_token(&mut self, field: &'static str) -> Result<(i64, usize), ValueError> {
        let (tok, offset) = self.token(field)?;
        parse_cola_a_int(tok)
            .map(|v| (v, offset))
            .ok_or_else(|| ValueError::BadToken {
                field,
                offset,
                token: String::from_utf8_lossy(tok).into_owned(),
                expected: "CoLa-A integer (hex, or decimal with sign)",
            })
    }

    /// An unsigned CoLa-A value of `bits` width; hex negatives (two's complement) are refused.
    fn unsigned_token(
        &mut self,
        field: &'static str,
        max: u32,
        name: &'static str,
    ) -> Result<u32, ValueError> {
        let (v, offset) = self.int_token(field)?;
        if (0..=i64::from(max)).contains(&v) {
            Ok(v as u32)
        } else {
            Err(ValueError::OutOfRange {
                field,
                offset,
                value: v,
                expected: name,
            })
        }
    }

    /// A signed CoLa-A value of `bits` width: a decimal in range, a 32-bit two's complement
    /// hex (`FFF92230`), or the narrow type's own bit pattern (`FF` for an i8 −1).
    fn signed_token(
        &mut self,
        field: &'static str,
        bits: u32,
        name: &'static str,
    ) -> Result<i32, ValueError> {
        let (v, offset) = self.int_token(field)?;
        let min = -(1i64 << (bits - 1));
        let max = (1i64 << (bits - 1)) - 1;
        let wrapped = if v > i64::from(i32::MAX) && v <= i64::from(u32::MAX) {
            i64::from(v as u32 as i32)
        } else {
            v
        };
        if (min..=max).contains(&wrapped) {
            return Ok(wrapped as i32);
        }
        if bits < 32 && (0..(1i64 << bits)).contains(&v) {
            let shift = 64 - bits;
            return Ok(((v << shift) >> shift) as i32);
        }
        Err(ValueError::OutOfRange {
            field,
            offset,
            value: v,
            expected: name,
        })
    }

    pub fn u8(&mut self, field: &'static str) -> Result<u8, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(self.take_array::<1>(field)?[0]),
            Dialect::ColaA => self
                .unsigned_token(field, u32::from(u8::MAX), "u8")
                .map(|v| v as u8),
        }
    }

    pub fn i8(&mut self, field: &'static str) -> Result<i8, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(self.take_array::<1>(field)?[0] as i8),
            Dialect::ColaA => self.signed_token(field, 8, "i8").map(|v| v as i8),
        }
    }

    pub fn u16(&mut self, field: &'static str) -> Result<u16, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(u16::from_be_bytes(self.take_array(field)?)),
            Dialect::ColaA => self
                .unsigned_token(field, u32::from(u16::MAX), "u16")
                .map(|v| v as u16),
        }
    }

    pub fn i16(&mut self, field: &'static str) -> Result<i16, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(i16::from_be_bytes(self.take_array(field)?)),
            Dialect::ColaA => self.signed_token(field, 16, "i16").map(|v| v as i16),
        }
    }

    pub fn u32(&mut self, field: &'static str) -> Result<u32, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(u32::from_be_bytes(self.take_array(field)?)),
            Dialect::ColaA => self.unsigned_token(field, u32::MAX, "u32"),
        }
    }

    pub fn i32(&mut self, field: &'static str) -> Result<i32, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(i32::from_be_bytes(self.take_array(field)?)),
            Dialect::ColaA => self.signed_token(field, 32, "i32"),
        }
    }

    pub fn f32(&mut self, field: &'static str) -> Result<f32, ValueError> {
        match self.dialect {
            Dialect::ColaB => Ok(f32::from_bits(u32::from_be_bytes(self.take_array(field)?))),
            Dialect::ColaA => {
                let (tok, offset) = self.token(field)?;
                parse_hex_u32(tok)
                    .map(f32::from_bits)
                    .ok_or_else(|| ValueError::BadToken {
                        field,
                        offset,
                        token: String::from_utf8_lossy(tok).into_owned(),
                        expected: "float32 as up to 8 hex digits",
                    })
            }
        }
    }

    /// Bool: 0 or 1; anything else is an error.
    pub fn bool(&mut self, field: &'static str) -> Result<bool, ValueError> {
        let offset = self.offset();
        match self.u8(field)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(ValueError::OutOfRange {
                field,
                offset,
                value: i64::from(v),
                expected: "bool (0 or 1)",
            }),
        }
    }

    /// A length-prefixed string (u16 in CoLa-B, hex token in CoLa-A), lossily decoded.
    pub fn string(&mut self, field: &'static str) -> Result<String, ValueError> {
        let len = self.u16(field)?;
        self.string_body(usize::from(len), field)
    }

    /// A string with a u8 length (LMDscandata name/comment blocks).
    pub fn string_u8_len(&mut self, field: &'static str) -> Result<String, ValueError> {
        let len = self.u8(field)?;
        self.string_body(usize::from(len), field)
    }

    fn string_body(&mut self, len: usize, field: &'static str) -> Result<String, ValueError> {
        let bytes = self.take(len, field)?;
        if self.dialect == Dialect::ColaA && len > 0 && self.bytes.get(self.pos) == Some(&b' ') {
            self.pos += 1;
        }
        Ok(String::from_utf8_lossy(bytes).into_owned())
    }

    /// `N` fixed characters (a token of exactly `N` bytes in CoLa-A).
    pub fn chars<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], ValueError> {
        match self.dialect {
            Dialect::ColaB => self.take_array(field),
            Dialect::ColaA => {
                let (tok, offset) = self.token(field)?;
                <[u8; N]>::try_from(tok).map_err(|_| ValueError::BadToken {
                    field,
                    offset,
                    token: String::from_utf8_lossy(tok).into_owned(),
                    expected: "fixed-width characters",
                })
            }
        }
    }

    /// The next space-separated token as bytes (CoLa-A text such as `+500.00`).
    pub fn text_token(&mut self, field: &'static str) -> Result<&'a [u8], ValueError> {
        self.token(field).map(|(tok, _)| tok)
    }

    /// All remaining bytes, as they are.
    pub fn rest(&mut self) -> &'a [u8] {
        let s = self.bytes.get(self.pos..).unwrap_or_default();
        self.pos = self.bytes.len();
        s
    }

    /// Reads `n` u16 values into `out` (cleared first); fast path for channel data.
    pub fn u16_values_into(
        &mut self,
        n: usize,
        out: &mut Vec<u16>,
        field: &'static str,
    ) -> Result<(), ValueError> {
        out.clear();
        match self.dialect {
            Dialect::ColaB => {
                let bytes = self.take(n * 2, field)?;
                out.extend(
                    bytes
                        .chunks_exact(2)
                        .map(|c| u16::from_be_bytes([c[0], c[1]])),
                );
            }
            Dialect::ColaA => {
                out.reserve(n.min(self.bytes.len()));
                for _ in 0..n {
                    out.push(self.u16(field)?);
                }
            }
        }
        Ok(())
    }

    /// Reads `n` u8 values into `out` (cleared first).
    pub fn u8_values_into(
        &mut self,
        n: usize,
        out: &mut Vec<u8>,
        field: &'static str,
    ) -> Result<(), ValueError> {
        out.clear();
        match self.dialect {
            Dialect::ColaB => out.extend_from_slice(self.take(n, field)?),
            Dialect::ColaA => {
                out.reserve(n.min(self.bytes.len()));
                for _ in 0..n {
                    out.push(self.u8(field)?);
                }
            }
        }
        Ok(())
    }
}

/// Hex digits (either case, 1–8 of them) as u32.
fn parse_hex_u32(tok: &[u8]) -> Option<u32> {
    if tok.is_empty() || tok.len() > 8 {
        return None;
    }
    tok.iter().try_fold(0u32, |acc, &b| {
        let d = (b as char).to_digit(16)?;
        Some((acc << 4) | d)
    })
}

/// A CoLa-A integer: hex without sign, or decimal with an explicit `+`/`-` [reference §2].
pub fn parse_cola_a_int(tok: &[u8]) -> Option<i64> {
    match tok.first()? {
        sign @ (b'+' | b'-') => {
            let digits = tok.get(1..)?;
            if digits.is_empty() || digits.len() > 10 || !digits.iter().all(u8::is_ascii_digit) {
                return None;
            }
            let v = digits
                .iter()
                .fold(0i64, |acc, &d| acc * 10 + i64::from(d - b'0'));
            Some(if *sign == b'-' { -v } else { v })
        }
        _ => parse_hex_u32(tok).map(i64::from),
    }
}
