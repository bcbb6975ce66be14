//! Recovery of a run cut short or damaged: stream what the file holds into a new, complete
//! file.
//!
//! The original is only read. Every channel, message (with its sequence, log and publish
//! time) and metadata record that reads back is copied; the cut chunk at the end and the
//! damaged regions the reader skips are what is lost (a second of data per damaged chunk, by
//! the writer's chunk discipline). A `roadscan.recovery` metadata record says where the copy
//! came from, why it stopped and what was skipped.
//!
//! The copy is written to a hidden file beside the output and linked into place only when
//! complete, so a failed recovery leaves no file behind and an existing file is never
//! replaced.

use std::collections::{BTreeMap, HashSet};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use thiserror::Error;

use super::append_file::AppendFile;
use super::reader::{read_from, ReadOutcome, ReaderError, RunItem};
use super::scanner::Skipped;
use super::schema::PROFILE;

/// Metadata record added to a recovered run.
pub const META_RECOVERY: &str = "roadscan.recovery";
/// Skipped regions described one by one in the recovery record (all are counted).
pub const MAX_REGIONS_NOTED: usize = 20;

#[derive(Debug, Error)]
pub enum RecoverError {
    #[error(transparent)]
    Read(#[from] ReaderError),
    #[error("{path} exists; remove it or choose another output")]
    Exists { path: PathBuf },
    /// The OS reason is the source, said once by whoever prints the chain.
    #[error("cannot create {}", path.display())]
    Create {
        path: PathBuf,
        #[source]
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
    /// Regions of the source not read (damage), in file order.
    pub skipped: Vec<Skipped>,
    /// Messages of the source whose channel was declared nowhere readable.
    pub undeclared: u64,
}

/// `RUN.mcap` → `RUN.recovered.mcap` beside it.
pub fn default_output(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    input.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Copies everything readable from `input` into a new complete file `output`; on failure
/// nothing is left at `output`.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let source = File::open(input).map_err(|source| ReaderError::Open {
        path: input.into(),
        source,
    })?;
    if output.symlink_metadata().is_ok() {
        return Err(RecoverError::Exists {
            path: output.into(),
        });
    }
    let partial = partial_path(output);
    let result = write_copy(input, source, &partial, output)
        .and_then(|r| publish(&partial, output).map(|()| r));
    if result.is_err() {
        // Best effort: the partial file is ours, made with create_new.
        let _ = std::fs::remove_file(&partial);
    }
    result
}

/// `.NAME.partial-PID` beside `output`.
fn partial_path(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run.recovered.mcap".into());
    output.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

/// Moves the finished `partial` to `output`, refusing to replace an existing file: a hard
/// link (atomic, fails on an existing name), else, on file systems without links, a rename
/// after checking the name is free.
fn publish(partial: &Path, output: &Path) -> Result<(), RecoverError> {
    let exists = || RecoverError::Exists {
        path: output.into(),
    };
    match std::fs::hard_link(partial, output) {
        Ok(()) => {
            let _ = std::fs::remove_file(partial);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(exists()),
        Err(_) if output.symlink_metadata().is_ok() => Err(exists()),
        Err(_) => std::fs::rename(partial, output).map_err(|source| RecoverError::Create {
            path: output.into(),
            source,
        }),
    }
}

fn write_copy(
    input: &Path,
    source: File,
    partial: &Path,
    output: &Path,
) -> Result<Recovered, RecoverError> {
    let file = AppendFile::create_new(partial, true, Arc::new(AtomicU64::new(0))).map_err(|e| {
        RecoverError::Create {
            path: partial.into(),
            source: e,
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
    let outcome: ReadOutcome = read_from(input, source, |item| {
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
    if outcome.damaged() {
        let bytes: u64 = outcome.skipped.iter().map(|s| s.bytes).sum();
        note.insert("skipped_regions".into(), outcome.skipped.len().to_string());
        note.insert("skipped_bytes".into(), bytes.to_string());
        note.insert("undeclared_messages".into(), outcome.undeclared.to_string());
        let listed: Vec<String> = outcome
            .skipped
            .iter()
            .take(MAX_REGIONS_NOTED)
            .map(ToString::to_string)
            .collect();
        note.insert("skipped".into(), listed.join("; "));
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
        skipped: outcome.skipped,
        undeclared: outcome.undeclared,
    })
}
