//! Argument encoding in both dialects behind one writer ([`ArgWriter`]) and one reader
//! ([`ArgReader`]).
//!
//! CoLa-B: big-endian binary, no separators; strings and flex arrays carry a u16 length.
//! CoLa-A: space-separated tokens; integers as uppercase hex without leading zeros, negatives
//! as 32-bit two's complement (`FFF92230` = −450000); input may also be decimal with an
//! explicit sign (`+2500`, `-450000`); floats as the 8 hex digits of their bit pattern;
//! strings as `<len hex> <chars>` [reference §2].

use std::io::Write as _;

use thiserror::Error;

use super::framing::Dialect;
use super::header::Kind;

/// Errors while reading arguments. Offsets count from the start of the payload.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ValueError {
    #[error("{field}: payload ends at offset {offset}, {needed} more bytes needed")]
    UnexpectedEnd {
        field: &'static str,
        offset: usize,
        needed: usize,
    },
    #[error("{field}: token {token:?} at offset {offset} is not a valid {expected}")]
    BadToken {
        field: &'static str,
        offset: usize,
        token: String,
        expected: &'static str,
    },
    #[error("{field}: value {value} at offset {offset} out of range for {expected}")]
    OutOfRange {
        field: &'static str,
        offset: usize,
        value: i64,
        expected: &'static str,
    },
    #[error("{count} trailing bytes after the last field, at offset {offset}")]
    TrailingBytes { offset: usize, count: usize },
}

/// Builds a telegram payload: type, name, arguments.
#[derive(Debug, Clone)]
pub struct ArgWriter {
    dialect: Dialect,
    buf: Vec<u8>,
    has_args: bool,
}

impl ArgWriter {
    /// Starts `"<kind> <name>"`.
    pub fn new(dialect: Dialect, kind: Kind, name: &str) -> Self {
        let mut buf = Vec::with_capacity(32);
        buf.extend_from_slice(kind.code().as_bytes());
        buf.push(b' ');
        buf.extend_from_slice(name.as_bytes());
        Self {
            dialect,
            buf,
            has_args: false,
        }
    }

    /// Starts with a preallocated buffer (reused between scans by encoders that care).
    pub fn with_buffer(dialect: Dialect, kind: Kind, name: &str, mut buf: Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(kind.code().as_bytes());
        buf.push(b' ');
        buf.extend_from_slice(name.as_bytes());
        Self {
            dialect,
            buf,
            has_args: false,
        }
    }

    /// Starts an `sFA` error payload: CoLa-B `sFA` + u16 with no space; CoLa-A `sFA <hex>`.
    pub fn error(dialect: Dialect, code: u16) -> Vec<u8> {
        let mut buf = b"sFA".to_vec();
        match dialect {
            Dialect::ColaB => buf.extend_from_slice(&code.to_be_bytes()),
            Dialect::ColaA => {
                let _ = write!(buf, " {code:X}");
            }
        }
        buf
    }

    pub fn dialect(&self) -> Dialect {
        self.dialect
    }

    /// The separator before an argument: CoLa-A one space per token; CoLa-B one space
    /// before the first (binary) argument only.
    fn sep(&mut self) {
        match self.dialect {
            Dialect::ColaA => self.buf.push(b' '),
            Dialect::ColaB if !self.has_args => self.buf.push(b' '),
            Dialect::ColaB => {}
        }
        self.has_args = true;
    }

    /// The CoLa-B write acknowledgement keeps a trailing space (`sWA LMPoutputRange␠`,
    /// reference §2); CoLa-A answers have none (`sWA EIHstCola`, RMS capture).
    pub fn ack_space(&mut self) -> &mut Self {
        if self.dialect == Dialect::ColaB && !self.has_args {
            self.buf.push(b' ');
            self.has_args = true;
        }
        self
    }

    fn hex(&mut self, v: u32) {
        let _ = write!(self.buf, "{v:X}");
    }

    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.push(v),
            Dialect::ColaA => self.hex(u32::from(v)),
        }
        self
    }

    pub fn i8(&mut self, v: i8) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.push(v as u8),
            Dialect::ColaA => self.hex(i32::from(v) as u32),
        }
        self
    }

    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => self.hex(u32::from(v)),
        }
        self
    }

    pub fn i16(&mut self, v: i16) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => self.hex(i32::from(v) as u32),
        }
        self
    }

    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => self.hex(v),
        }
        self
    }

    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => self.hex(v as u32),
        }
        self
    }

    /// CoLa-A only differs: a decimal with explicit sign (`+5000`, `-450000`), the form SICK
    /// examples and sick_scan_xd send for `mLMPsetscancfg`. CoLa-B writes an i32.
    pub fn i32_signed_decimal(&mut self, v: i32) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => {
                let _ = write!(self.buf, "{v:+}");
            }
        }
        self
    }

    /// As [`i32_signed_decimal`](Self::i32_signed_decimal) for an unsigned field (u32 in CoLa-B).
    pub fn u32_signed_decimal(&mut self, v: u32) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => {
                let _ = write!(self.buf, "+{v}");
            }
        }
        self
    }

    /// As [`i32_signed_decimal`](Self::i32_signed_decimal) for a u16 field.
    pub fn u16_signed_decimal(&mut self, v: u16) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_be_bytes()),
            Dialect::ColaA => {
                let _ = write!(self.buf, "+{v}");
            }
        }
        self
    }

    /// IEEE-754 float32: CoLa-B its 4 BE bytes, CoLa-A its 8 hex digits (`3F800000`).
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(&v.to_bits().to_be_bytes()),
            Dialect::ColaA => {
                let _ = write!(self.buf, "{:08X}", v.to_bits());
            }
        }
        self
    }

    /// Bool as one byte / one digit.
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(u8::from(v))
    }

    /// A string with a u16 length (CoLa-B) or `<len hex> <chars>` (CoLa-A).
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.string_bytes(s.as_bytes(), false)
    }

    /// A string with a u8 length (LMDscandata name/comment blocks, reference §2).
    pub fn string_u8_len(&mut self, s: &str) -> &mut Self {
        self.string_bytes(s.as_bytes(), true)
    }

    fn string_bytes(&mut self, bytes: &[u8], short_len: bool) -> &mut Self {
        self.sep();
        let max = if short_len { 0xFF } else { 0xFFFF };
        let bytes = &bytes[..bytes.len().min(max)];
        match self.dialect {
            Dialect::ColaB => {
                if short_len {
                    self.buf.push(bytes.len() as u8);
                } else {
                    self.buf
                        .extend_from_slice(&(bytes.len() as u16).to_be_bytes());
                }
            }
            Dialect::ColaA => {
                self.hex(bytes.len() as u32);
                if !bytes.is_empty() {
                    self.buf.push(b' ');
                }
            }
        }
        self.buf.extend_from_slice(bytes);
        self
    }

    /// Fixed-width characters without length (channel names `DIST1`, event type `FDIN`).
    pub fn chars(&mut self, bytes: &[u8]) -> &mut Self {
        self.sep();
        self.buf.extend_from_slice(bytes);
        self
    }

    /// A raw CoLa-A token or raw CoLa-B bytes, written as given after the separator.
    pub fn raw(&mut self, bytes: &[u8]) -> &mut Self {
        self.sep();
        self.buf.extend_from_slice(bytes);
        self
    }

    /// Many u16 values (channel data) at once.
    pub fn u16_values(&mut self, values: &[u16]) -> &mut Self {
        match self.dialect {
            Dialect::ColaB => {
                self.sep();
                self.buf.reserve(values.len() * 2);
                for v in values {
                    self.buf.extend_from_slice(&v.to_be_bytes());
                }
            }
            Dialect::ColaA => {
                for &v in values {
                    self.u16(v);
                }
            }
        }
        self
    }

    /// Many u8 values (8-bit channel data) at once.
    pub fn u8_values(&mut self, values: &[u8]) -> &mut Self {
        match self.dialect {
            Dialect::ColaB => {
                self.sep();
                self.buf.extend_from_slice(values);
            }
            Dialect::ColaA => {
                for &v in values {
                    self.u8(v);
                }
            }
        }
        self
    }

    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads arguments from the bytes after a header (see [`super::header::Header::args`]).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cola_a_integers_follow_the_reference() {
        let mut w = ArgWriter::new(Dialect::ColaA, Kind::ReadAnswer, "LMPscancfg");
        w.u32(5000).u16(1).u32(5000).i32(-450000).i32(2250000);
        assert_eq!(w.finish(), b"sRA LMPscancfg 1388 1 1388 FFF92230 225510");
        let mut r = ArgReader::new(Dialect::ColaA, b"+2500 -450000 FFF92230 03 1388", 0);
        assert_eq!(r.u32("a").unwrap(), 2500);
        assert_eq!(r.i32("b").unwrap(), -450000);
        assert_eq!(r.i32("c").unwrap(), -450000);
        assert_eq!(r.u8("level").unwrap(), 3);
        assert_eq!(r.u16("d").unwrap(), 5000);
        r.finish().unwrap();
    }

    #[test]
    fn cola_a_floats_and_strings() {
        let mut w = ArgWriter::new(Dialect::ColaA, Kind::ReadAnswer, "X");
        w.f32(1.0).string("1.5.1.115R").string("").u8(7);
        assert_eq!(w.finish(), b"sRA X 3F800000 A 1.5.1.115R 0 7");
        let mut r = ArgReader::new(Dialect::ColaA, b"3F800000 B SN 20439907 0 7", 0);
        assert_eq!(r.f32("f").unwrap(), 1.0);
        assert_eq!(r.string("s").unwrap(), "SN 20439907");
        assert_eq!(r.string("e").unwrap(), "");
        assert_eq!(r.u8("x").unwrap(), 7);
        r.finish().unwrap();
    }

    #[test]
    fn cola_b_binary_layout() {
        let mut w = ArgWriter::new(Dialect::ColaB, Kind::ReadAnswer, "FirmwareVersion");
        w.string("V1.80.2  ");
        assert_eq!(w.finish(), b"sRA FirmwareVersion \x00\x09V1.80.2  ");
        let mut w = ArgWriter::new(Dialect::ColaB, Kind::WriteAnswer, "LMPoutputRange");
        w.ack_space();
        assert_eq!(w.finish(), b"sWA LMPoutputRange ");
        let mut w = ArgWriter::new(Dialect::ColaA, Kind::WriteAnswer, "EIHstCola");
        w.ack_space();
        assert_eq!(w.finish(), b"sWA EIHstCola");
        assert_eq!(ArgWriter::error(Dialect::ColaB, 3), b"sFA\x00\x03");
    }

    #[test]
    fn reader_errors_name_field_and_offset() {
        let mut r = ArgReader::new(Dialect::ColaB, &[0, 1, 2], 10);
        assert_eq!(r.u16("a").unwrap(), 1);
        assert_eq!(
            r.u32("b"),
            Err(ValueError::UnexpectedEnd {
                field: "b",
                offset: 12,
                needed: 3
            })
        );
        let mut r = ArgReader::new(Dialect::ColaA, b"1FF", 0);
        assert!(matches!(r.u8("x"), Err(ValueError::OutOfRange { .. })));
        let mut r = ArgReader::new(Dialect::ColaA, b"zz", 0);
        assert!(matches!(r.u8("x"), Err(ValueError::BadToken { .. })));
        let mut r = ArgReader::new(Dialect::ColaA, b"2", 0);
        assert!(matches!(r.bool("x"), Err(ValueError::OutOfRange { .. })));
        let r = ArgReader::new(Dialect::ColaB, &[1], 4);
        assert_eq!(
            r.finish(),
            Err(ValueError::TrailingBytes {
                offset: 4,
                count: 1
            })
        );
    }

    #[test]
    fn narrow_signed_values_round_trip_in_cola_a() {
        for v in [i16::MIN, -1, 0, 1, i16::MAX] {
            let mut w = ArgWriter::new(Dialect::ColaA, Kind::Read, "x");
            w.i16(v);
            let bytes = w.finish();
            let mut r = ArgReader::new(Dialect::ColaA, &bytes[6..], 6);
            assert_eq!(r.i16("v").unwrap(), v);
        }
        let mut r = ArgReader::new(Dialect::ColaA, b"FF", 0);
        assert_eq!(r.i8("v").unwrap(), -1);
    }
}
