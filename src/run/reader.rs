//! Streaming, cut-tolerant reader of run files.
//!
//! Reads record by record from the file (memory bounded by the largest chunk), through the
//! chunks, and stops quietly at the first record that is cut short: a run killed mid-chunk
//! reads back up to its last closed chunk. [`ReadOutcome::complete`] tells whether the
//! file ended with its footer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use thiserror::Error;

/// Bytes read from the file per request at most.
const READ_BYTES: usize = 1 << 20;

#[derive(Debug, Error)]
pub enum ReaderError {
    #[error("cannot open {path}: {source}")]
    Open {
        path: PathBuf,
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
    /// The footer was reached: the file was closed properly.
    pub complete: bool,
    /// Why reading stopped early (a cut chunk, a torn record), if it did.
    pub cut: Option<String>,
    pub messages: u64,
}

/// Calls `visit` for every channel, message and metadata record of `path`.
pub fn read_run(
    path: &Path,
    mut visit: impl FnMut(RunItem<'_>),
) -> Result<ReadOutcome, ReaderError> {
    let mut file = File::open(path).map_err(|source| ReaderError::Open {
        path: path.into(),
        source,
    })?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(false),
    );
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let mut outcome = ReadOutcome {
        complete: false,
        cut: None,
        messages: 0,
    };
    let mut saw_header = false;
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let buf = reader.insert(n.clamp(1, READ_BYTES));
                match file.read(buf) {
                    Ok(k) => reader.notify_read(k),
                    Err(e) => {
                        outcome.cut = Some(format!("read error: {e}"));
                        break;
                    }
                }
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(e) => {
                if !saw_header {
                    return Err(ReaderError::NotMcap {
                        path: path.into(),
                        reason: e.to_string(),
                    });
                }
                outcome.cut = Some(e.to_string());
                break;
            }
        };
        let record = match mcap::parse_record(opcode, data) {
            Ok(r) => r,
            Err(e) => {
                outcome.cut = Some(format!("record 0x{opcode:02X}: {e}"));
                break;
            }
        };
        match record {
            Record::Header(_) => saw_header = true,
            Record::Channel(c) => {
                let info = ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    encoding: c.message_encoding,
                    metadata: c.metadata,
                };
                // Summary sections repeat channels; report each once.
                if channels.get(&info.id) != Some(&info) {
                    channels.insert(info.id, info.clone());
                    if let Some(ch) = channels.get(&info.id) {
                        visit(RunItem::Channel(ch));
                    }
                }
            }
            Record::Message { header, data } => {
                if let Some(channel) = channels.get(&header.channel_id) {
                    outcome.messages += 1;
                    visit(RunItem::Message {
                        channel,
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: &data,
                    });
                }
            }
            Record::Metadata(m) => visit(RunItem::Metadata {
                name: &m.name,
                metadata: &m.metadata,
            }),
            Record::DataEnd(_) => {}
            Record::Footer(_) => {
                outcome.complete = true;
                break;
            }
            _ => {}
        }
        if opcode == op::FOOTER {
            outcome.complete = true;
            break;
        }
    }
    if !saw_header {
        return Err(ReaderError::NotMcap {
            path: path.into(),
            reason: "no MCAP header".into(),
        });
    }
    Ok(outcome)
}
