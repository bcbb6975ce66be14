//! Bounded parsing of MCAP record bodies ([MCAP spec](https://mcap.dev/spec), "Records"):
//! pure, no I/O. Every length field is checked against the bytes of the body before it is
//! used, nothing is allocated from a length field, and each record must be consumed exactly
//! (where the spec fixes its end), so that a damaged or misaligned body is told from a real
//! record. The scanner ([`super::scanner`]) uses this to resynchronise after damage.

use std::collections::BTreeMap;

use thiserror::Error;

pub use mcap::records::op;

/// File magic, at the start and at the end of every MCAP file (spec, "Magic").
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Record prefix: opcode (u8) and body length (u64 LE) (spec, "Records").
pub const PREFIX_BYTES: u64 = 9;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseError {
    #[error("{field}: needs {need} bytes, {left} left in the record")]
    Short {
        field: &'static str,
        need: u64,
        left: usize,
    },
    #[error("{field}: not UTF-8")]
    Utf8 { field: &'static str },
    #[error("{left} bytes left over after the last field")]
    Trailing { left: usize },
    #[error("{field}: key {key:?} twice")]
    DuplicateKey { field: &'static str, key: String },
    #[error("opcode 0x{0:02X} is no MCAP record")]
    UnknownOpcode(u8),
}

/// A Channel record (op 0x04).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelRecord<'a> {
    pub id: u16,
    pub schema_id: u16,
    pub topic: &'a str,
    pub message_encoding: &'a str,
    pub metadata: BTreeMap<String, String>,
}

/// A Message record (op 0x05).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageRecord<'a> {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: &'a [u8],
}

/// A Chunk record (op 0x06), its records still compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkRecord<'a> {
    pub message_start_time: u64,
    pub message_end_time: u64,
    pub uncompressed_size: u64,
    /// CRC-32 (ISO-HDLC) of the uncompressed records; 0 = not computed.
    pub uncompressed_crc: u32,
    pub compression: &'a str,
    pub records: &'a [u8],
}

/// A Footer record (op 0x02).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Footer {
    pub summary_start: u64,
    pub summary_offset_start: u64,
    pub summary_crc: u32,
}

/// One parsed record. Index and summary records are checked for shape only.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Record<'a> {
    Header {
        profile: &'a str,
        library: &'a str,
    },
    Footer(Footer),
    Schema {
        id: u16,
    },
    Channel(ChannelRecord<'a>),
    Message(MessageRecord<'a>),
    Chunk(ChunkRecord<'a>),
    Statistics {
        message_count: u64,
    },
    Metadata {
        name: &'a str,
        metadata: BTreeMap<String, String>,
    },
    DataEnd {
        data_section_crc: u32,
    },
    /// Message index, chunk index, attachment (index), metadata index, summary offset.
    Index {
        opcode: u8,
    },
}

/// Little-endian reader over one record body that never reads past it.
struct Body<'a> {
    rest: &'a [u8],
}

impl<'a> Body<'a> {
    fn take(&mut self, n: u64, field: &'static str) -> Result<&'a [u8], ParseError> {
        let short = ParseError::Short {
            field,
            need: n,
            left: self.rest.len(),
        };
        let n = usize::try_from(n).map_err(|_| short.clone())?;
        if n > self.rest.len() {
            return Err(short);
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], ParseError> {
        let b = self.take(N as u64, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        Ok(a)
    }

    fn u8(&mut self, field: &'static str) -> Result<u8, ParseError> {
        Ok(self.array::<1>(field)?[0])
    }
    fn u16(&mut self, field: &'static str) -> Result<u16, ParseError> {
        Ok(u16::from_le_bytes(self.array(field)?))
    }
    fn u32(&mut self, field: &'static str) -> Result<u32, ParseError> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }
    fn u64(&mut self, field: &'static str) -> Result<u64, ParseError> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    /// `uint32` length-prefixed bytes.
    fn bytes32(&mut self, field: &'static str) -> Result<&'a [u8], ParseError> {
        let n = self.u32(field)?;
        self.take(u64::from(n), field)
    }

    /// `uint64` length-prefixed bytes.
    fn bytes64(&mut self, field: &'static str) -> Result<&'a [u8], ParseError> {
        let n = self.u64(field)?;
        self.take(n, field)
    }

    fn str(&mut self, field: &'static str) -> Result<&'a str, ParseError> {
        std::str::from_utf8(self.bytes32(field)?).map_err(|_| ParseError::Utf8 { field })
    }

    /// `Map<string, string>`: a `uint32` byte length, then key/value pairs.
    fn string_map(&mut self, field: &'static str) -> Result<BTreeMap<String, String>, ParseError> {
        let mut inner = Body {
            rest: self.bytes32(field)?,
        };
        let mut map = BTreeMap::new();
        while !inner.rest.is_empty() {
            let k = inner.str(field)?;
            let v = inner.str(field)?;
            if map.insert(k.to_owned(), v.to_owned()).is_some() {
                return Err(ParseError::DuplicateKey {
                    field,
                    key: k.to_owned(),
                });
            }
        }
        Ok(map)
    }

    /// A `uint32` byte length and entries of `entry` bytes each.
    fn fixed_array(&mut self, entry: u64, field: &'static str) -> Result<(), ParseError> {
        let b = self.bytes32(field)?;
        if !(b.len() as u64).is_multiple_of(entry) {
            return Err(ParseError::Short {
                field,
                need: entry - b.len() as u64 % entry,
                left: 0,
            });
        }
        Ok(())
    }

    fn end(self) -> Result<(), ParseError> {
        match self.rest.len() {
            0 => Ok(()),
            left => Err(ParseError::Trailing { left }),
        }
    }
}

/// Parses the body of a record of `opcode`.
pub fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, ParseError> {
    let mut b = Body { rest: body };
    let record = match opcode {
        op::HEADER => Record::Header {
            profile: b.str("header profile")?,
            library: b.str("header library")?,
        },
        op::FOOTER => Record::Footer(Footer {
            summary_start: b.u64("footer summary_start")?,
            summary_offset_start: b.u64("footer summary_offset_start")?,
            summary_crc: b.u32("footer summary_crc")?,
        }),
        op::SCHEMA => {
            let id = b.u16("schema id")?;
            b.str("schema name")?;
            b.str("schema encoding")?;
            b.bytes32("schema data")?;
            Record::Schema { id }
        }
        op::CHANNEL => Record::Channel(ChannelRecord {
            id: b.u16("channel id")?,
            schema_id: b.u16("channel schema_id")?,
            topic: b.str("channel topic")?,
            message_encoding: b.str("channel message_encoding")?,
            metadata: b.string_map("channel metadata")?,
        }),
        op::MESSAGE => {
            let m = MessageRecord {
                channel_id: b.u16("message channel_id")?,
                sequence: b.u32("message sequence")?,
                log_time: b.u64("message log_time")?,
                publish_time: b.u64("message publish_time")?,
                data: b.rest,
            };
            b.rest = &[];
            Record::Message(m)
        }
        op::CHUNK => Record::Chunk(ChunkRecord {
            message_start_time: b.u64("chunk message_start_time")?,
            message_end_time: b.u64("chunk message_end_time")?,
            uncompressed_size: b.u64("chunk uncompressed_size")?,
            uncompressed_crc: b.u32("chunk uncompressed_crc")?,
            compression: b.str("chunk compression")?,
            records: b.bytes64("chunk records")?,
        }),
        op::MESSAGE_INDEX => {
            b.u16("message index channel_id")?;
            b.fixed_array(16, "message index records")?;
            Record::Index { opcode }
        }
        op::CHUNK_INDEX => {
            for f in ["start", "end", "chunk_start_offset", "chunk_length"] {
                b.u64(f)?;
            }
            b.fixed_array(10, "chunk index message_index_offsets")?;
            b.u64("chunk index message_index_length")?;
            b.str("chunk index compression")?;
            b.u64("chunk index compressed_size")?;
            b.u64("chunk index uncompressed_size")?;
            Record::Index { opcode }
        }
        op::ATTACHMENT => {
            b.u64("attachment log_time")?;
            b.u64("attachment create_time")?;
            b.str("attachment name")?;
            b.str("attachment media_type")?;
            b.bytes64("attachment data")?;
            b.u32("attachment crc")?;
            Record::Index { opcode }
        }
        op::ATTACHMENT_INDEX => {
            for f in ["offset", "length", "log_time", "create_time", "data_size"] {
                b.u64(f)?;
            }
            b.str("attachment index name")?;
            b.str("attachment index media_type")?;
            Record::Index { opcode }
        }
        op::STATISTICS => {
            let message_count = b.u64("statistics message_count")?;
            b.u16("statistics schema_count")?;
            for f in [
                "channel_count",
                "attachment_count",
                "metadata_count",
                "chunk_count",
            ] {
                b.u32(f)?;
            }
            b.u64("statistics message_start_time")?;
            b.u64("statistics message_end_time")?;
            b.fixed_array(10, "statistics channel_message_counts")?;
            Record::Statistics { message_count }
        }
        op::METADATA => Record::Metadata {
            name: b.str("metadata name")?,
            metadata: b.string_map("metadata metadata")?,
        },
        op::METADATA_INDEX => {
            b.u64("metadata index offset")?;
            b.u64("metadata index length")?;
            b.str("metadata index name")?;
            Record::Index { opcode }
        }
        op::SUMMARY_OFFSET => {
            b.u8("summary offset group_opcode")?;
            b.u64("summary offset group_start")?;
            b.u64("summary offset group_length")?;
            Record::Index { opcode }
        }
        op::DATA_END => Record::DataEnd {
            data_section_crc: b.u32("data end data_section_crc")?,
        },
        other => return Err(ParseError::UnknownOpcode(other)),
    };
    b.end()?;
    Ok(record)
}

/// The smallest body a record of `opcode` can have, `None` for an opcode the spec does not
/// define: a cheap first test before parsing.
pub fn min_body_bytes(opcode: u8) -> Option<u64> {
    Some(match opcode {
        op::HEADER => 8,
        op::FOOTER => 20,
        op::SCHEMA => 2 + 4 + 4 + 4,
        op::CHANNEL => 2 + 2 + 4 + 4 + 4,
        op::MESSAGE => 2 + 4 + 8 + 8,
        op::CHUNK => 8 + 8 + 8 + 4 + 4 + 8,
        op::MESSAGE_INDEX => 2 + 4,
        op::CHUNK_INDEX => 4 * 8 + 4 + 8 + 4 + 8 + 8,
        op::ATTACHMENT => 8 + 8 + 4 + 4 + 8 + 4,
        op::ATTACHMENT_INDEX => 5 * 8 + 4 + 4,
        op::STATISTICS => 8 + 2 + 4 * 4 + 8 + 8 + 4,
        op::METADATA => 4 + 4,
        op::METADATA_INDEX => 8 + 8 + 4,
        op::SUMMARY_OFFSET => 1 + 8 + 8,
        op::DATA_END => 4,
        _ => return None,
    })
}

/// Opcode and body length of the record prefix `p` (at least [`PREFIX_BYTES`] long).
pub fn prefix(p: &[u8]) -> Option<(u8, u64)> {
    let (&opcode, rest) = p.split_first()?;
    let len: [u8; 8] = rest.get(..8)?.try_into().ok()?;
    Some((opcode, u64::from_le_bytes(len)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s.as_bytes());
        v
    }

    fn channel_body() -> Vec<u8> {
        let mut b = 7u16.to_le_bytes().to_vec();
        b.extend_from_slice(&0u16.to_le_bytes());
        b.extend(string("/lms111"));
        b.extend(string("sick-cola-b"));
        let mut map = string("kind");
        map.extend(string("lms111"));
        b.extend((map.len() as u32).to_le_bytes());
        b.extend(map);
        b
    }

    #[test]
    fn channel_parses_exactly_and_rejects_every_cut_and_extension() {
        let body = channel_body();
        let Ok(Record::Channel(c)) = parse(op::CHANNEL, &body) else {
            panic!("channel did not parse");
        };
        assert_eq!(
            (c.id, c.topic, c.message_encoding),
            (7, "/lms111", "sick-cola-b")
        );
        assert_eq!(c.metadata.get("kind").map(String::as_str), Some("lms111"));
        for cut in 0..body.len() {
            assert!(parse(op::CHANNEL, &body[..cut]).is_err(), "cut at {cut}");
        }
        let mut longer = body.clone();
        longer.push(0);
        assert_eq!(
            parse(op::CHANNEL, &longer),
            Err(ParseError::Trailing { left: 1 })
        );
    }

    #[test]
    fn huge_length_fields_are_errors_not_allocations() {
        // A string claiming 4 GiB inside a 12-byte body.
        let mut body = vec![0u8; 4];
        body.extend_from_slice(&u32::MAX.to_le_bytes());
        body.extend_from_slice(b"abcd");
        assert!(matches!(
            parse(op::HEADER, &body),
            Err(ParseError::Short {
                need: 4294967295,
                ..
            })
        ));
        // A chunk claiming u64::MAX compressed bytes.
        let mut chunk = vec![0u8; 8 + 8 + 8 + 4];
        chunk.extend(string("zstd"));
        chunk.extend_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(
            parse(op::CHUNK, &chunk),
            Err(ParseError::Short { .. })
        ));
    }

    #[test]
    fn minimum_sizes_are_what_the_parser_needs() {
        for opcode in 0u8..=0x20 {
            let Some(min) = min_body_bytes(opcode) else {
                assert!(matches!(
                    parse(opcode, &[0; 64]),
                    Err(ParseError::UnknownOpcode(_))
                ));
                continue;
            };
            let zeros = vec![0u8; min as usize];
            assert!(parse(opcode, &zeros).is_ok(), "opcode {opcode:#x}");
            if min > 0 {
                assert!(parse(opcode, &zeros[1..]).is_err(), "opcode {opcode:#x}");
            }
        }
    }
}
