//! The telegram header: command type (`sRN`, `sAN`, …) and name, shared by requests and replies.
//!
//! Source: reference sheet §1 (command types and their answers) and §2 (payload = 3-char type,
//! space, name, then a space before any arguments; `sFA` carries its code right after the type).

use thiserror::Error;

use super::framing::Dialect;

/// The CoLa command types [reference §1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `sRN`: read a variable.
    Read,
    /// `sWN`: write a variable.
    Write,
    /// `sMN`: call a method.
    Method,
    /// `sEN`: (un)subscribe an event.
    Event,
    /// `sRA`: answer to a read.
    ReadAnswer,
    /// `sWA`: answer to a write.
    WriteAnswer,
    /// `sAN`: answer to a method.
    MethodAnswer,
    /// `sMA`: a method was accepted (LMS400 sends it before `sAN`, reference §1/§8).
    MethodAccepted,
    /// `sEA`: answer to an (un)subscription.
    EventAnswer,
    /// `sSN`: an event notification (e.g. one streamed scan).
    EventData,
    /// `sFA`: error answer.
    Error,
}

impl Kind {
    /// All types, for tests and lookups.
    pub const ALL: [Kind; 11] = [
        Kind::Read,
        Kind::Write,
        Kind::Method,
        Kind::Event,
        Kind::ReadAnswer,
        Kind::WriteAnswer,
        Kind::MethodAnswer,
        Kind::MethodAccepted,
        Kind::EventAnswer,
        Kind::EventData,
        Kind::Error,
    ];

    /// The three characters on the wire.
    pub fn code(self) -> &'static str {
        match self {
            Kind::Read => "sRN",
            Kind::Write => "sWN",
            Kind::Method => "sMN",
            Kind::Event => "sEN",
            Kind::ReadAnswer => "sRA",
            Kind::WriteAnswer => "sWA",
            Kind::MethodAnswer => "sAN",
            Kind::MethodAccepted => "sMA",
            Kind::EventAnswer => "sEA",
            Kind::EventData => "sSN",
            Kind::Error => "sFA",
        }
    }

    /// Parses the three-character code.
    pub fn from_code(code: &[u8]) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.code().as_bytes() == code)
    }

    /// True for the host → device types (`sRN sWN sMN sEN`).
    pub fn is_request(self) -> bool {
        matches!(self, Kind::Read | Kind::Write | Kind::Method | Kind::Event)
    }
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.code())
    }
}

/// Errors while splitting a payload into type, name and arguments.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum HeaderError {
    #[error("payload too short for a command type ({len} bytes)")]
    TooShort { len: usize },
    #[error("unknown command type {found:?} at offset 0")]
    UnknownKind { found: String },
    #[error("expected a space after the command type at offset 3, found 0x{found:02X}")]
    MissingSpace { found: u8 },
    #[error("command name at offset 4 is empty or not ASCII alphanumeric")]
    BadName,
}

/// A payload split into its parts. `args` starts after the single space that follows the
/// name (CoLa-B: binary; CoLa-A: the first token); `args_offset` is its payload offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header<'a> {
    pub kind: Kind,
    /// Empty only for `sFA`.
    pub name: &'a str,
    pub args: &'a [u8],
    pub args_offset: usize,
}

/// Splits a telegram payload. `sFA` has no name: in CoLa-B its u16 code follows the type
/// directly; in CoLa-A the code token follows one space [reference §2].
pub fn split_header(payload: &[u8], dialect: Dialect) -> Result<Header<'_>, HeaderError> {
    let code = payload
        .get(..3)
        .ok_or(HeaderError::TooShort { len: payload.len() })?;
    let kind = Kind::from_code(code).ok_or_else(|| HeaderError::UnknownKind {
        found: String::from_utf8_lossy(code).into_owned(),
    })?;
    let rest = &payload[3..];
    if kind == Kind::Error {
        let (args, args_offset) = match (dialect, rest.first()) {
            (Dialect::ColaA, Some(b' ')) => (&rest[1..], 4),
            _ => (rest, 3),
        };
        return Ok(Header {
            kind,
            name: "",
            args,
            args_offset,
        });
    }
    match rest.first() {
        Some(b' ') => {}
        Some(&found) => return Err(HeaderError::MissingSpace { found }),
        None => return Err(HeaderError::BadName),
    }
    let after = &rest[1..];
    let name_len = after.iter().position(|&b| b == b' ').unwrap_or(after.len());
    let name_bytes = &after[..name_len];
    if name_bytes.is_empty()
        || !name_bytes
            .iter()
            .all(|b| b.is_ascii_alphanumeric() || *b == b'_')
    {
        return Err(HeaderError::BadName);
    }
    let name = std::str::from_utf8(name_bytes).map_err(|_| HeaderError::BadName)?;
    let (args, args_offset) = match after.get(name_len) {
        Some(b' ') => (&after[name_len + 1..], 4 + name_len + 1),
        _ => (&after[name_len..], 4 + name_len),
    };
    Ok(Header {
        kind,
        name,
        args,
        args_offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_real_headers() {
        let h = split_header(b"sWA LMPoutputRange ", Dialect::ColaB).unwrap();
        assert_eq!(
            (h.kind, h.name, h.args),
            (Kind::WriteAnswer, "LMPoutputRange", &b""[..])
        );
        let h = split_header(b"sMN Run", Dialect::ColaB).unwrap();
        assert_eq!((h.kind, h.name, h.args.len()), (Kind::Method, "Run", 0));
        let h = split_header(b"sFA\x00\x03", Dialect::ColaB).unwrap();
        assert_eq!((h.kind, h.args), (Kind::Error, &[0u8, 3][..]));
        let h = split_header(b"sRA FirmwareVersion A 1.5.1.115R", Dialect::ColaA).unwrap();
        assert_eq!(h.args, b"A 1.5.1.115R");
        assert_eq!(h.args_offset, 20);
    }

    #[test]
    fn rejects_bad_headers() {
        assert!(matches!(
            split_header(b"sX", Dialect::ColaB),
            Err(HeaderError::TooShort { .. })
        ));
        assert!(matches!(
            split_header(b"xyz Run", Dialect::ColaB),
            Err(HeaderError::UnknownKind { .. })
        ));
        assert!(matches!(
            split_header(b"sMNRun", Dialect::ColaB),
            Err(HeaderError::MissingSpace { .. })
        ));
        assert!(matches!(
            split_header(b"sMN  x", Dialect::ColaB),
            Err(HeaderError::BadName)
        ));
    }
}
