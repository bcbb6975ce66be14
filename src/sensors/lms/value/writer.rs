//! [`ArgWriter`]: builds payloads in either dialect.

use std::io::Write as _;

use super::super::framing::Dialect;
use super::super::header::Kind;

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
        self.signed_decimal(&v.to_be_bytes(), format_args!("{v:+}"))
    }

    /// As [`i32_signed_decimal`](Self::i32_signed_decimal) for an unsigned field (u32 in CoLa-B).
    pub fn u32_signed_decimal(&mut self, v: u32) -> &mut Self {
        self.signed_decimal(&v.to_be_bytes(), format_args!("+{v}"))
    }

    /// As [`i32_signed_decimal`](Self::i32_signed_decimal) for a u16 field.
    pub fn u16_signed_decimal(&mut self, v: u16) -> &mut Self {
        self.signed_decimal(&v.to_be_bytes(), format_args!("+{v}"))
    }

    /// CoLa-B: the big-endian bytes; CoLa-A: the signed decimal text.
    fn signed_decimal(&mut self, be: &[u8], text: std::fmt::Arguments<'_>) -> &mut Self {
        self.sep();
        match self.dialect {
            Dialect::ColaB => self.buf.extend_from_slice(be),
            Dialect::ColaA => {
                let _ = self.buf.write_fmt(text);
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
