//! The single writer of a run: its own thread, a bounded channel, and
//! `Command { Record, Metadata, Flush { done }, Stop }`.
//!
//! Producers (sensor tasks, the control server, the emulator) hand [`Envelope`]s to a
//! [`RunSender`]; the thread owns the MCAP writer. A chunk is closed when it holds a
//! second of log time or a second of wall time has passed since the last close (whichever
//! comes first), and on every `Flush`, so a cut file loses at most the last second.
//! A write error stops the thread; the error is kept and returned by [`RunWriter::finish`]
//! and shown in [`WriterStats`], and later sends fail with [`WriterError::Stopped`].

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use thiserror::Error;

use super::append_file::AppendFile;
use super::schema::PROFILE;

/// Capacity of the command channel: at the full emulated rate (≈1060 messages/s) four
/// seconds of data, so a slow disk stalls no sensor task.
pub const CHANNEL_CAPACITY: usize = 4096;
/// Longest time a chunk stays open, in wall time and in log time (issue 4: ≤ 1 s).
pub const CHUNK_INTERVAL: Duration = Duration::from_secs(1);
/// Chunks are also closed at this uncompressed size.
pub const CHUNK_SIZE_BYTES: u64 = 4 * 1024 * 1024;

#[derive(Debug, Error)]
pub enum WriterError {
    #[error("{path} exists; a run is never overwritten (choose another --out)")]
    Exists { path: PathBuf },
    #[error("cannot create {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing {path}: {reason}")]
    Write { path: PathBuf, reason: String },
    #[error("{path} reached its size limit of {limit_bytes} bytes; run closed")]
    SizeLimit { path: PathBuf, limit_bytes: u64 },
    #[error("the run writer has stopped: {reason}")]
    Stopped { reason: String },
    #[error("unknown channel {topic:?}")]
    UnknownChannel { topic: String },
}

/// A channel to declare when the run is created.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub topic: String,
    pub encoding: String,
    pub metadata: BTreeMap<String, String>,
}

/// Everything fixed when a run is created.
#[derive(Debug, Clone, Default)]
pub struct RunSpec {
    pub channels: Vec<ChannelSpec>,
    /// Metadata records written first (name → key/value map).
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Stop cleanly (complete file) once the file reaches this many bytes.
    pub max_bytes: Option<u64>,
    /// `fdatasync` at every chunk close (on for live runs, off for emulated ones).
    pub sync: bool,
    /// Close an open chunk once it has been open [`CHUNK_INTERVAL`] of wall time, so that a
    /// live run's data reaches the file within that (on for live runs). Off for files written
    /// whole (the emulator's `sim --out`): their chunks then follow the data alone (log time
    /// and size), and the same seed gives the same bytes however fast the machine is.
    pub clock_chunks: bool,
}

/// Index of a declared channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId(pub u16);

/// One message: raw bytes and both times.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    pub channel: ChannelId,
    /// Host receive time, UTC ns.
    pub log_time_ns: u64,
    /// Sensor time (ns) where it has one, else the log time.
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

pub enum Command {
    Record(Envelope),
    Metadata(String, BTreeMap<String, String>),
    Flush { done: SyncSender<()> },
    Stop,
}

/// Counters shared between the writer thread and its observers.
#[derive(Debug, Default)]
pub struct WriterStats {
    pub messages: AtomicU64,
    /// Bytes that reached the OS (up to the last chunk close).
    pub bytes: Arc<AtomicU64>,
    pub chunks: AtomicU64,
    /// Sends that found the channel full and had to wait.
    pub backpressure: AtomicU64,
    pub failed: AtomicBool,
    pub error: Mutex<Option<String>>,
}

impl WriterStats {
    pub fn error(&self) -> Option<String> {
        self.error.lock().ok().and_then(|e| e.clone())
    }
}

/// What a finished run holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterSummary {
    pub messages: u64,
    pub bytes: u64,
    pub chunks: u64,
}

/// Cheap, clonable handle for producers.
#[derive(Clone)]
pub struct RunSender {
    tx: SyncSender<Command>,
    stats: Arc<WriterStats>,
}

impl RunSender {
    /// Queues one message; waits (and counts it) when the queue is full.
    pub fn record(&self, envelope: Envelope) -> Result<(), WriterError> {
        match self.tx.try_send(Command::Record(envelope)) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(cmd)) => {
                self.stats.backpressure.fetch_add(1, Ordering::Relaxed);
                self.tx.send(cmd).map_err(|_| self.stopped())
            }
            Err(TrySendError::Disconnected(_)) => Err(self.stopped()),
        }
    }

    pub fn metadata(
        &self,
        name: &str,
        values: BTreeMap<String, String>,
    ) -> Result<(), WriterError> {
        self.tx
            .send(Command::Metadata(name.to_owned(), values))
            .map_err(|_| self.stopped())
    }

    /// Closes the open chunk and waits until it reached the OS.
    pub fn flush(&self) -> Result<(), WriterError> {
        let (done, wait) = mpsc::sync_channel(1);
        self.tx
            .send(Command::Flush { done })
            .map_err(|_| self.stopped())?;
        wait.recv().map_err(|_| self.stopped())
    }

    pub fn stats(&self) -> &Arc<WriterStats> {
        &self.stats
    }

    fn stopped(&self) -> WriterError {
        WriterError::Stopped {
            reason: self
                .stats
                .error()
                .unwrap_or_else(|| "writer closed".to_owned()),
        }
    }
}

/// Owner of the writer thread; `finish` (or drop) closes the run.
pub struct RunWriter {
    sender: RunSender,
    channels: HashMap<String, ChannelId>,
    thread: Option<JoinHandle<Result<WriterSummary, WriterError>>>,
    path: PathBuf,
}

impl RunWriter {
    /// Creates `path` (never an existing file), writes header, channels and metadata, and
    /// starts the writer thread.
    pub fn create(path: &Path, spec: RunSpec) -> Result<Self, WriterError> {
        let stats = Arc::new(WriterStats::default());
        let file = match AppendFile::create_new(path, spec.sync, stats.bytes.clone()) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(WriterError::Exists { path: path.into() })
            }
            Err(source) => {
                return Err(WriterError::Create {
                    path: path.into(),
                    source,
                })
            }
        };
        let werr = |e: mcap::McapError| WriterError::Write {
            path: path.into(),
            reason: describe(&e),
        };
        let options = WriteOptions::new()
            .profile(PROFILE)
            .library(format!("roadscan {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE_BYTES))
            .disable_seeking(true);
        let mut mcap = options.create(file).map_err(werr)?;
        let mut channels = HashMap::new();
        for ch in &spec.channels {
            let id = mcap
                .add_channel(0, &ch.topic, &ch.encoding, &ch.metadata)
                .map_err(werr)?;
            channels.insert(ch.topic.clone(), ChannelId(id));
        }
        for (name, values) in &spec.metadata {
            mcap.write_metadata(&Metadata {
                name: name.clone(),
                metadata: values.clone(),
            })
            .map_err(werr)?;
        }
        mcap.flush().map_err(werr)?;
        let (tx, rx) = mpsc::sync_channel(CHANNEL_CAPACITY);
        let thread_stats = stats.clone();
        let thread_path = path.to_path_buf();
        let max_bytes = spec.max_bytes;
        let clock_chunks = spec.clock_chunks;
        let thread = std::thread::Builder::new()
            .name("run-writer".into())
            .spawn(move || {
                let mut state = WriterThread {
                    mcap,
                    stats: thread_stats,
                    path: thread_path,
                    max_bytes,
                    clock_chunks,
                    sequence: HashMap::new(),
                    chunk_opened: None,
                    chunk_first_log_ns: None,
                };
                let result = state.run(rx);
                if let Err(e) = &result {
                    state.stats.failed.store(true, Ordering::Relaxed);
                    if let Ok(mut slot) = state.stats.error.lock() {
                        *slot = Some(e.to_string());
                    }
                }
                result
            })
            .map_err(|source| WriterError::Create {
                path: path.into(),
                source,
            })?;
        Ok(Self {
            sender: RunSender { tx, stats },
            channels,
            thread: Some(thread),
            path: path.into(),
        })
    }

    pub fn channel(&self, topic: &str) -> Result<ChannelId, WriterError> {
        self.channels
            .get(topic)
            .copied()
            .ok_or_else(|| WriterError::UnknownChannel {
                topic: topic.to_owned(),
            })
    }

    pub fn sender(&self) -> RunSender {
        self.sender.clone()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Stops the thread after everything queued is written, writes the summary and footer.
    pub fn finish(mut self) -> Result<WriterSummary, WriterError> {
        self.stop()
    }

    fn stop(&mut self) -> Result<WriterSummary, WriterError> {
        // A full queue is drained by the thread; a gone thread has its error stored.
        let _ = self.sender.tx.send(Command::Stop);
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| WriterError::Stopped {
                reason: "writer thread panicked".into(),
            })?,
            None => Err(WriterError::Stopped {
                reason: "already finished".into(),
            }),
        }
    }
}

impl Drop for RunWriter {
    fn drop(&mut self) {
        if self.thread.is_some() {
            if let Err(e) = self.stop() {
                tracing::error!(path = %self.path.display(), %e, "closing the run failed");
            }
        }
    }
}

struct WriterThread {
    mcap: mcap::Writer<AppendFile>,
    stats: Arc<WriterStats>,
    path: PathBuf,
    max_bytes: Option<u64>,
    sequence: HashMap<u16, u32>,
    /// Wall time the open chunk got its first message.
    chunk_opened: Option<Instant>,
    chunk_first_log_ns: Option<u64>,
    clock_chunks: bool,
}

impl WriterThread {
    fn run(&mut self, rx: mpsc::Receiver<Command>) -> Result<WriterSummary, WriterError> {
        loop {
            let timeout = match self.chunk_opened.filter(|_| self.clock_chunks) {
                Some(t) => CHUNK_INTERVAL.saturating_sub(t.elapsed()),
                None => CHUNK_INTERVAL,
            };
            match rx.recv_timeout(timeout) {
                Ok(Command::Record(env)) => self.record(env)?,
                Ok(Command::Metadata(name, metadata)) => {
                    let m = Metadata { name, metadata };
                    self.mcap.write_metadata(&m).map_err(|e| self.err(&e))?;
                }
                Ok(Command::Flush { done }) => {
                    self.close_chunk()?;
                    let _ = done.send(());
                }
                Ok(Command::Stop) | Err(RecvTimeoutError::Disconnected) => break,
                Err(RecvTimeoutError::Timeout) => {}
            }
            if self.clock_chunks
                && self
                    .chunk_opened
                    .is_some_and(|t| t.elapsed() >= CHUNK_INTERVAL)
            {
                self.close_chunk()?;
            }
        }
        self.finish()
    }

    fn record(&mut self, env: Envelope) -> Result<(), WriterError> {
        let first = *self.chunk_first_log_ns.get_or_insert(env.log_time_ns);
        if env.log_time_ns.saturating_sub(first) >= CHUNK_INTERVAL.as_nanos() as u64 {
            self.close_chunk()?;
            self.chunk_first_log_ns = Some(env.log_time_ns);
        }
        self.chunk_opened.get_or_insert_with(Instant::now);
        let seq = self.sequence.entry(env.channel.0).or_insert(0);
        *seq = seq.wrapping_add(1);
        let header = MessageHeader {
            channel_id: env.channel.0,
            sequence: *seq,
            log_time: env.log_time_ns,
            publish_time: env.publish_time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, &env.data)
            .map_err(|e| self.err(&e))?;
        self.stats.messages.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }

    fn close_chunk(&mut self) -> Result<(), WriterError> {
        self.mcap.flush().map_err(|e| self.err(&e))?;
        self.chunk_opened = None;
        self.chunk_first_log_ns = None;
        self.stats.chunks.fetch_add(1, Ordering::Relaxed);
        let bytes = self.stats.bytes.load(Ordering::Relaxed);
        if let Some(limit) = self.max_bytes {
            if bytes >= limit {
                // Close the run whole, then report why it stopped.
                self.finish()?;
                return Err(WriterError::SizeLimit {
                    path: self.path.clone(),
                    limit_bytes: limit,
                });
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<WriterSummary, WriterError> {
        if self.chunk_first_log_ns.take().is_some() {
            self.stats.chunks.fetch_add(1, Ordering::Relaxed);
        }
        self.mcap.finish().map_err(|e| self.err(&e))?;
        let summary = WriterSummary {
            messages: self.stats.messages.load(Ordering::Relaxed),
            bytes: self.stats.bytes.load(Ordering::Relaxed),
            chunks: self.stats.chunks.load(Ordering::Relaxed),
        };
        Ok(summary)
    }

    fn err(&self, e: &mcap::McapError) -> WriterError {
        WriterError::Write {
            path: self.path.clone(),
            reason: describe(e),
        }
    }
}

/// A write error in words a crew understands (disk full, file size limit).
fn describe(e: &mcap::McapError) -> String {
    if let mcap::McapError::Io(io) = e {
        match io.raw_os_error() {
            Some(libc::ENOSPC) => return format!("disk full ({io})"),
            Some(libc::EFBIG) => return format!("file size limit reached ({io})"),
            _ => {}
        }
    }
    e.to_string()
}
