//! Streaming reader of run files that reads what is readable: a run cut short, with flipped
//! bits, zeroed or duplicated blocks reads back everything outside the damaged records.
//!
//! Records come from the [`scanner`](super::scanner) in file order (memory bounded by the
//! largest chunk); what it skips is reported in [`ReadOutcome::skipped`] with offsets and
//! reasons. Channels declared in the summary section (when its CRC holds) are known from the
//! start, so messages whose chunk of channel records was damaged still find their channel.
//! [`ReadOutcome::complete`] tells whether the file ended with its footer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::records::{self, op, ChannelRecord, Record, MAGIC, PREFIX_BYTES};
use super::scanner::{self, Item, Skipped};

/// Largest summary section read to learn the channels up front; a run's summary is a few
/// kB per hour (one chunk index per second of data).
const MAX_SUMMARY_BYTES: u64 = 64 << 20;

#[derive(Debug, Error)]
pub enum ReaderError {
    /// The OS reason is the source, said once by whoever prints the chain.
    #[error("cannot open {}", path.display())]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not an MCAP run: {reason}")]
    NotMcap { path: PathBuf, reason: String },
}

/// A channel as declared in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub encoding: String,
    pub metadata: BTreeMap<String, String>,
}

impl From<&ChannelRecord<'_>> for ChannelInfo {
    fn from(c: &ChannelRecord<'_>) -> Self {
        Self {
            id: c.id,
            topic: c.topic.to_owned(),
            encoding: c.message_encoding.to_owned(),
            metadata: c.metadata.clone(),
        }
    }
}

/// One item of a run, in file order.
#[derive(Debug)]
pub enum RunItem<'a> {
    Channel(&'a ChannelInfo),
    Message {
        channel: &'a ChannelInfo,
        sequence: u32,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &'a [u8],
    },
    Metadata {
        name: &'a str,
        metadata: &'a BTreeMap<String, String>,
    },
}

/// How reading ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOutcome {
    /// The footer was read: the file was closed properly (it may still be damaged).
    pub complete: bool,
    /// Why the file ends early (a cut chunk, a torn record), if its last bytes were skipped.
    pub cut: Option<String>,
    pub messages: u64,
    /// Regions of the file not read, in file order.
    pub skipped: Vec<Skipped>,
    /// Messages dropped because their channel was declared nowhere readable.
    pub undeclared: u64,
    /// Messages the summary section counts (`None` without a readable summary).
    pub summary_messages: Option<u64>,
}

impl ReadOutcome {
    /// The run had damage (skipped regions or messages of unknown channels).
    pub fn damaged(&self) -> bool {
        !self.skipped.is_empty() || self.undeclared > 0
    }
}

/// Calls `visit` for every channel, message and metadata record of `path`, and warns (through
/// `tracing`) once per region it had to skip.
pub fn read_run(path: &Path, visit: impl FnMut(RunItem<'_>)) -> Result<ReadOutcome, ReaderError> {
    let outcome = read_run_quiet(path, visit)?;
    warn_damage(path, &outcome);
    Ok(outcome)
}

/// [`read_run`] without the warnings, for callers that report the damage themselves.
pub fn read_run_quiet(
    path: &Path,
    visit: impl FnMut(RunItem<'_>),
) -> Result<ReadOutcome, ReaderError> {
    let file = File::open(path).map_err(|source| ReaderError::Open {
        path: path.into(),
        source,
    })?;
    read_from(path, file, visit)
}

/// One warning per skipped region (and one for messages of unknown channels).
pub fn warn_damage(path: &Path, outcome: &ReadOutcome) {
    for s in &outcome.skipped {
        tracing::warn!("{}: {s}", path.display());
    }
    if outcome.undeclared > 0 {
        tracing::warn!(
            "{}: {} messages dropped: their channel's record was in a damaged region",
            path.display(),
            outcome.undeclared
        );
    }
}

/// [`read_run_quiet`] over any seekable source; `path` names it in errors.
pub fn read_from<R: Read + Seek>(
    path: &Path,
    mut src: R,
    mut visit: impl FnMut(RunItem<'_>),
) -> Result<ReadOutcome, ReaderError> {
    let not_mcap = |reason: String| ReaderError::NotMcap {
        path: path.into(),
        reason,
    };
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let mut outcome = ReadOutcome {
        complete: false,
        cut: None,
        messages: 0,
        skipped: Vec::new(),
        undeclared: 0,
        summary_messages: None,
    };
    if let Some(summary) = read_summary(&mut src) {
        outcome.summary_messages = summary.message_count;
        for c in summary.channels {
            declare(&mut channels, c, &mut visit);
        }
    }
    let end = scanner::scan(src, |item| {
        let record = match item {
            Item::Skipped(s) => {
                outcome.skipped.push(s);
                return;
            }
            Item::Record { record, .. } | Item::InChunk { record, .. } => record,
        };
        match record {
            Record::Channel(c) => declare(&mut channels, ChannelInfo::from(&c), &mut visit),
            Record::Message(m) => match channels.get(&m.channel_id) {
                Some(channel) => {
                    outcome.messages += 1;
                    visit(RunItem::Message {
                        channel,
                        sequence: m.sequence,
                        log_time_ns: m.log_time,
                        publish_time_ns: m.publish_time,
                        data: m.data,
                    });
                }
                None => outcome.undeclared += 1,
            },
            Record::Metadata { name, metadata } => visit(RunItem::Metadata {
                name,
                metadata: &metadata,
            }),
            Record::Footer(_) => outcome.complete = true,
            _ => {}
        }
    })
    .map_err(|e| not_mcap(format!("cannot read: {e}")))?;
    if !end.magic && end.records == 0 {
        return Err(not_mcap(format!(
            "no MCAP magic and no readable record in its {} bytes",
            end.file_bytes
        )));
    }
    if let Some(last) = outcome.skipped.last() {
        if last.offset + last.bytes == end.file_bytes && !outcome.complete {
            outcome.cut = Some(last.reason.clone());
        }
    }
    Ok(outcome)
}

/// Declares `c` and visits it, unless the same channel is known already (summary sections
/// repeat channels).
fn declare(
    channels: &mut BTreeMap<u16, ChannelInfo>,
    c: ChannelInfo,
    visit: &mut impl FnMut(RunItem<'_>),
) {
    if channels.get(&c.id) == Some(&c) {
        return;
    }
    let id = c.id;
    channels.insert(id, c);
    if let Some(ch) = channels.get(&id) {
        visit(RunItem::Channel(ch));
    }
}

/// What the summary section says, when the footer and the summary CRC hold.
struct Summary {
    channels: Vec<ChannelInfo>,
    message_count: Option<u64>,
}

/// The footer record with the closing magic: 9 + 20 + 8 bytes at the end of the file.
const FOOTER_TAIL_BYTES: u64 = PREFIX_BYTES + 20 + 8;

fn read_summary<R: Read + Seek>(src: &mut R) -> Option<Summary> {
    let len = src.seek(SeekFrom::End(0)).ok()?;
    let footer_at = len.checked_sub(FOOTER_TAIL_BYTES)?;
    src.seek(SeekFrom::Start(footer_at)).ok()?;
    let mut tail = [0u8; FOOTER_TAIL_BYTES as usize];
    src.read_exact(&mut tail).ok()?;
    let (prefix, magic) = tail.split_at(tail.len() - MAGIC.len());
    if magic != MAGIC || records::prefix(prefix)? != (op::FOOTER, 20) {
        return None;
    }
    let Ok(Record::Footer(footer)) = records::parse(op::FOOTER, prefix.get(9..)?) else {
        return None;
    };
    let start = footer.summary_start;
    if start < MAGIC.len() as u64 || start >= footer_at || footer_at - start > MAX_SUMMARY_BYTES {
        return None;
    }
    let mut summary = vec![0u8; usize::try_from(footer_at - start).ok()?];
    src.seek(SeekFrom::Start(start)).ok()?;
    src.read_exact(&mut summary).ok()?;
    if footer.summary_crc != 0 {
        // CRC of the summary section through the footer's summary_offset_start field.
        let mut crc = crc32fast::Hasher::new();
        crc.update(&summary);
        crc.update(prefix.get(..PREFIX_BYTES as usize + 16)?);
        if crc.finalize() != footer.summary_crc {
            return None;
        }
    }
    let mut out = Summary {
        channels: Vec::new(),
        message_count: None,
    };
    let mut rest = &summary[..];
    while !rest.is_empty() {
        let (opcode, n) = records::prefix(rest)?;
        let n = usize::try_from(n).ok()?;
        let body = rest.get(PREFIX_BYTES as usize..)?.get(..n)?;
        match records::parse(opcode, body).ok()? {
            Record::Channel(c) => out.channels.push(ChannelInfo::from(&c)),
            Record::Statistics { message_count } => out.message_count = Some(message_count),
            _ => {}
        }
        rest = rest.get(PREFIX_BYTES as usize + n..)?;
    }
    Some(out)
}

/// Messages in the run by its summary section's statistics, without reading the data; `None`
/// for a run cut short (no summary) or a damaged summary. For progress reporting.
pub fn message_count(path: &Path) -> Option<u64> {
    let mut file = File::open(path).ok()?;
    read_summary(&mut file)?.message_count
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// Written by the Python `mcap` package 1.6 (tests/data/mcap/README.md): 40 messages on
    /// each of two channels, zstd chunks of ≈ 600 bytes, a metadata record.
    const PYTHON_ZSTD: &[u8] = include_bytes!("../../tests/data/mcap/python-zstd.mcap");
    /// The same writer, uncompressed chunks, 12 messages per channel.
    const PYTHON_PLAIN: &[u8] = include_bytes!("../../tests/data/mcap/python-plain.mcap");

    fn read(bytes: &[u8]) -> (Vec<(String, u32)>, ReadOutcome) {
        let mut seen = Vec::new();
        let outcome = read_from(Path::new("t.mcap"), Cursor::new(bytes), |item| {
            if let RunItem::Message {
                channel, sequence, ..
            } = item
            {
                seen.push((channel.topic.clone(), sequence));
            }
        })
        .unwrap();
        (seen, outcome)
    }

    #[test]
    fn another_writers_runs_read_whole() {
        for (bytes, n) in [(PYTHON_ZSTD, 40), (PYTHON_PLAIN, 12)] {
            let (seen, outcome) = read(bytes);
            assert!(outcome.complete && !outcome.damaged(), "{outcome:?}");
            assert_eq!(outcome.summary_messages, Some(2 * n));
            let want: Vec<(String, u32)> = (0..n as u32)
                .flat_map(|i| [("/lms111".to_owned(), i), ("/odometer".to_owned(), i)])
                .collect();
            assert_eq!(seen, want);
        }
    }

    #[test]
    fn every_single_byte_damage_keeps_the_rest_once_and_in_order() {
        let (all, _) = read(PYTHON_ZSTD);
        for k in (0..PYTHON_ZSTD.len()).step_by(7) {
            let mut b = PYTHON_ZSTD.to_vec();
            b[k] ^= 0x5A;
            let Ok(outcome) = read_from(Path::new("t.mcap"), Cursor::new(&b), |_| {}) else {
                continue;
            };
            let (seen, _) = read(&b);
            // A subsequence of the intact messages: nothing invented, repeated or reordered.
            let mut it = all.iter();
            assert!(
                seen.iter().all(|m| it.any(|a| a == m)),
                "byte {k}: {seen:?}"
            );
            if seen.len() < all.len() {
                assert!(outcome.damaged(), "byte {k}: loss without a skipped region");
            }
        }
    }

    #[test]
    fn channels_come_from_the_summary_when_their_chunk_is_lost() {
        // Python's writer puts the channel records in the first chunk; zero it.
        let mut b = PYTHON_ZSTD.to_vec();
        let mut first_chunk = MAGIC.len();
        while let Some((opcode, n)) = records::prefix(&b[first_chunk..]) {
            if opcode == op::CHUNK {
                break;
            }
            first_chunk += PREFIX_BYTES as usize + n as usize;
        }
        b[first_chunk..first_chunk + 12].fill(0);
        let (seen, outcome) = read(&b);
        assert_eq!(outcome.undeclared, 0);
        assert!(
            outcome.skipped[0].offset == first_chunk as u64,
            "{outcome:?}"
        );
        assert!(seen.len() >= 60, "{}", seen.len());
    }

    /// The `run_reader` fuzz target's invariants (fuzz/fuzz_targets/run_reader.rs) over
    /// seeded mutations of the other writer's runs: overwritten, inserted and deleted bytes,
    /// cuts and splices. Where libFuzzer is not available this is the bounded stand-in.
    #[test]
    fn fuzz_target_invariants_hold_on_seeded_mutations() {
        const INPUTS: usize = 4000;
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut read_some = 0;
        for i in 0..INPUTS {
            let seed = if i % 2 == 0 {
                PYTHON_ZSTD
            } else {
                PYTHON_PLAIN
            };
            let mut d = seed.to_vec();
            for _ in 0..1 + next() % 6 {
                let k = (next() % d.len().max(1) as u64) as usize;
                match next() % 5 {
                    0 => d[k] = next() as u8,
                    1 => d[k] ^= 1 << (next() % 8),
                    2 => d.insert(k, next() as u8),
                    3 => {
                        d.remove(k);
                    }
                    _ => {
                        let n = (next() % 600) as usize;
                        let from = (next() % seed.len() as u64) as usize;
                        let piece = &seed[from..(from + n).min(seed.len())];
                        d.splice(k..k, piece.iter().copied());
                    }
                }
                if d.is_empty() {
                    d.push(0);
                }
            }
            if next() % 8 == 0 {
                d.truncate((next() % d.len() as u64) as usize);
            }
            let mut visited = 0u64;
            let Ok(outcome) = read_from(Path::new("m.mcap"), Cursor::new(&d), |item| {
                if let RunItem::Message { .. } = item {
                    visited += 1;
                }
            }) else {
                continue;
            };
            read_some += usize::from(visited > 0);
            assert_eq!(outcome.messages, visited, "input {i}");
            let mut end = 0u64;
            for s in &outcome.skipped {
                assert!(s.offset >= end, "input {i}: regions overlap: {outcome:?}");
                end = s.offset + s.bytes;
                assert!(end <= d.len() as u64, "input {i}: region past the end");
            }
        }
        assert!(
            read_some > INPUTS / 2,
            "{read_some} of {INPUTS} mutations read anything"
        );
    }
}
