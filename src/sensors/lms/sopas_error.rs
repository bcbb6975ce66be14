//! `sFA` error codes and their meaning [reference §6; sick_scan_xd `SopasBase.cpp`; TiM781
//! operating instructions 8024232].

/// The code of an `sFA` answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SopasError {
    Ok,
    MethodAccessDenied,
    UnknownMethod,
    UnknownVariable,
    LocalConditionFailed,
    InvalidData,
    UnknownError,
    BufferOverflow,
    BufferUnderflow,
    UnknownType,
    VariableWriteAccessDenied,
    UnknownCommandForNameServer,
    UnknownColaCommand,
    MethodServerBusy,
    FlexArrayOutOfBounds,
    UnknownEvent,
    ColaAValueOverflow,
    ColaAInvalidCharacter,
    OsaiNoMessage,
    OsaiNoAnswerMessage,
    Internal,
    HubAddressCorrupted,
    HubAddressDecoding,
    HubAddressExceeded,
    HubAddressBlankExpected,
    AsyncMethodsSuppressed,
    ComplexArraysNotSupported,
    /// A code no source lists.
    Other(u16),
}

/// Every listed code with its variant and meaning, in code order [reference §6].
const TABLE: [(u16, SopasError, &str); 27] = [
    (0x00, SopasError::Ok, "no error"),
    (
        0x01,
        SopasError::MethodAccessDenied,
        "method access denied (user level too low)",
    ),
    (0x02, SopasError::UnknownMethod, "unknown method index"),
    (0x03, SopasError::UnknownVariable, "unknown variable index"),
    (
        0x04,
        SopasError::LocalConditionFailed,
        "local condition failed (value out of range)",
    ),
    (0x05, SopasError::InvalidData, "invalid data"),
    (0x06, SopasError::UnknownError, "unknown error"),
    (0x07, SopasError::BufferOverflow, "buffer overflow"),
    (0x08, SopasError::BufferUnderflow, "buffer underflow"),
    (0x09, SopasError::UnknownType, "unknown type"),
    (
        0x0A,
        SopasError::VariableWriteAccessDenied,
        "variable write access denied",
    ),
    (
        0x0B,
        SopasError::UnknownCommandForNameServer,
        "unknown command for name server",
    ),
    (0x0C, SopasError::UnknownColaCommand, "unknown CoLa command"),
    (0x0D, SopasError::MethodServerBusy, "method server busy"),
    (
        0x0E,
        SopasError::FlexArrayOutOfBounds,
        "flex array out of bounds",
    ),
    (0x0F, SopasError::UnknownEvent, "unknown event index"),
    (
        0x10,
        SopasError::ColaAValueOverflow,
        "CoLa-A value overflow",
    ),
    (
        0x11,
        SopasError::ColaAInvalidCharacter,
        "CoLa-A invalid character",
    ),
    (0x12, SopasError::OsaiNoMessage, "OSAI: no message"),
    (
        0x13,
        SopasError::OsaiNoAnswerMessage,
        "OSAI: no answer message",
    ),
    (0x14, SopasError::Internal, "internal error"),
    (
        0x15,
        SopasError::HubAddressCorrupted,
        "hub address corrupted",
    ),
    (
        0x16,
        SopasError::HubAddressDecoding,
        "hub address decoding error",
    ),
    (0x17, SopasError::HubAddressExceeded, "hub address exceeded"),
    (
        0x18,
        SopasError::HubAddressBlankExpected,
        "hub address: blank expected",
    ),
    (
        0x19,
        SopasError::AsyncMethodsSuppressed,
        "asynchronous methods suppressed",
    ),
    (
        0x20,
        SopasError::ComplexArraysNotSupported,
        "complex arrays not supported",
    ),
];

impl SopasError {
    pub fn from_code(code: u16) -> Self {
        TABLE
            .iter()
            .find(|(c, _, _)| *c == code)
            .map_or(SopasError::Other(code), |(_, e, _)| *e)
    }

    pub fn code(self) -> u16 {
        match self {
            SopasError::Other(code) => code,
            known => TABLE
                .iter()
                .find(|(_, e, _)| *e == known)
                .map_or(0xFFFF, |(c, _, _)| *c),
        }
    }

    /// The meaning in words.
    pub fn meaning(self) -> &'static str {
        TABLE
            .iter()
            .find(|(_, e, _)| *e == self)
            .map_or("unlisted error code", |(_, _, m)| m)
    }

    /// Every listed code (for the emulator and tests).
    pub fn all_listed() -> impl Iterator<Item = SopasError> {
        TABLE.iter().map(|(_, e, _)| *e)
    }
}

impl std::fmt::Display for SopasError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "sFA 0x{:02X}: {}", self.code(), self.meaning())
    }
}

impl std::error::Error for SopasError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_read_in_words() {
        for e in SopasError::all_listed() {
            assert_eq!(SopasError::from_code(e.code()), e);
        }
        assert_eq!(SopasError::all_listed().count(), 27);
        assert_eq!(SopasError::from_code(3), SopasError::UnknownVariable);
        assert_eq!(
            SopasError::from_code(0x20),
            SopasError::ComplexArraysNotSupported
        );
        assert_eq!(SopasError::from_code(0x1A), SopasError::Other(0x1A));
        assert_eq!(
            SopasError::UnknownVariable.to_string(),
            "sFA 0x03: unknown variable index"
        );
        assert_eq!(SopasError::Other(0x30).meaning(), "unlisted error code");
    }
}
