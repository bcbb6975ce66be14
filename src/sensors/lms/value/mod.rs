//! Argument encoding in both dialects behind one writer ([`ArgWriter`]) and one reader
//! ([`ArgReader`]).
//!
//! CoLa-B: big-endian binary, no separators; strings and flex arrays carry a u16 length.
//! CoLa-A: space-separated tokens; integers as uppercase hex without leading zeros, negatives
//! as 32-bit two's complement (`FFF92230` = −450000); input may also be decimal with an
//! explicit sign (`+2500`, `-450000`); floats as the 8 hex digits of their bit pattern;
//! strings as `<len hex> <chars>` [reference §2].

use thiserror::Error;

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

mod reader;
mod writer;

pub use reader::{parse_cola_a_int, ArgReader};
pub use writer::ArgWriter;

#[cfg(test)]
mod tests;
