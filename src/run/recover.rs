//! Recovery of a run cut short: stream what the file holds into a new, complete file.
//!
//! The original is only read. Every channel, message (with its sequence, log and publish
//! time) and metadata record that reads back is copied; the cut chunk at the end, if any,
//! is what is lost (at most the last second, by the writer's chunk discipline). A
//! `roadscan.recovery` metadata record says where the copy came from and why it stopped.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use thiserror::Error;

use super::append_file::AppendFile;
use super::reader::{read_run, ReadOutcome, ReaderError, RunItem};
use super::schema::PROFILE;

/// Metadata record added to a recovered run.
pub const META_RECOVERY: &str = "roadscan.recovery";

#[derive(Debug, Error)]
pub enum RecoverError {
    #[error(transparent)]
    Read(#[from] ReaderError),
    #[error("{path} exists; remove it or choose another output")]
    Exists { path: PathBuf },
    #[error("cannot create {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

/// What a recovery kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    pub output: PathBuf,
    pub messages: u64,
    pub channels: usize,
    /// The source had its footer (nothing was missing).
    pub source_complete: bool,
    /// Why the source stopped reading, if it was cut.
    pub cut: Option<String>,
    /// Log time of the last message kept.
    pub last_log_time_ns: Option<u64>,
}

/// `RUN.mcap` → `RUN.recovered.mcap` beside it.
pub fn default_output(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    input.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Copies everything readable from `input` into a new complete file `output`.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let file = AppendFile::create_new(output, true, Arc::new(AtomicU64::new(0))).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AlreadyExists {
            RecoverError::Exists {
                path: output.into(),
            }
        } else {
            RecoverError::Create {
                path: output.into(),
                source: e,
            }
        }
    })?;
    let werr = |e: mcap::McapError| RecoverError::Write {
        path: output.into(),
        reason: e.to_string(),
    };
    let mut writer = WriteOptions::new()
        .profile(PROFILE)
        .library(format!("roadscan {} recover", env!("CARGO_PKG_VERSION")))
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .disable_seeking(true)
        .create(file)
        .map_err(werr)?;
    let mut first_error: Option<mcap::McapError> = None;
    let mut known: HashSet<u16> = HashSet::new();
    let mut messages = 0u64;
    let mut last_log_time_ns = None;
    let outcome: ReadOutcome = read_run(input, |item| {
        if first_error.is_some() {
            return;
        }
        let result = match item {
            RunItem::Channel(c) => {
                known.insert(c.id);
                writer
                    .add_channel_with_id(c.id, 0, &c.topic, &c.encoding, &c.metadata)
                    .map(|_| ())
            }
            RunItem::Message {
                channel,
                sequence,
                log_time_ns,
                publish_time_ns,
                data,
            } => {
                messages += 1;
                last_log_time_ns = Some(log_time_ns);
                let header = MessageHeader {
                    channel_id: channel.id,
                    sequence,
                    log_time: log_time_ns,
                    publish_time: publish_time_ns,
                };
                writer.write_to_known_channel(&header, data)
            }
            RunItem::Metadata { name, metadata } => writer.write_metadata(&Metadata {
                name: name.to_owned(),
                metadata: metadata.clone(),
            }),
        };
        if let Err(e) = result {
            first_error = Some(e);
        }
    })?;
    if let Some(e) = first_error {
        return Err(werr(e));
    }
    let mut note = BTreeMap::new();
    note.insert("source".to_owned(), input.display().to_string());
    note.insert("messages".to_owned(), messages.to_string());
    note.insert("source_complete".to_owned(), outcome.complete.to_string());
    if let Some(cut) = &outcome.cut {
        note.insert("cut".to_owned(), cut.clone());
    }
    writer
        .write_metadata(&Metadata {
            name: META_RECOVERY.to_owned(),
            metadata: note,
        })
        .map_err(werr)?;
    writer.finish().map_err(werr)?;
    Ok(Recovered {
        output: output.into(),
        messages,
        channels: known.len(),
        source_complete: outcome.complete,
        cut: outcome.cut,
        last_log_time_ns,
    })
}
