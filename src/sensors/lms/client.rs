//! Async client for SICK LMS111 / LMS400 scanners over TCP — the only file on the host side
//! that touches a `TcpStream`.
//!
//! One request is outstanding at a time; its answer is recognised by type and name
//! (`sRN X` → `sRA X`, `sWN X` → `sWA X`, `sMN X` → `sAN X` after an optional `sMA X`,
//! `sEN X` → `sEA X`, or `sFA` for any). Scan telegrams arriving meanwhile are queued, so a
//! request can be made while scans stream. Every wait has a deadline.

mod backoff;
mod loss;

use std::collections::VecDeque;
use std::time::Duration;

use thiserror::Error;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::time::Instant;

pub use backoff::Backoff;
pub use loss::LossCounter;

use super::framing::{encode_frame, Dialect, Frame, FrameDecoder};
use super::header::{split_header, Kind};
use super::lms400::Lms400Scan;
use super::scandata::{ScanData, LMDSCANDATA};

/// Bytes read from the socket per call.
const READ_CHUNK_BYTES: usize = 64 * 1024;
/// Scan telegrams kept while waiting for an answer; beyond this the oldest are dropped and
/// counted (at 500 Hz, 4096 scans are 8 s of data).
pub const MAX_QUEUED_SCANS: usize = 4096;

/// Errors of the client. Each names the command or address concerned.
#[derive(Debug, Error)]
pub enum ClientError {
    #[error("cannot connect to {addr} within {timeout_ms} ms")]
    ConnectTimeout { addr: String, timeout_ms: u64 },
    #[error("cannot connect to {addr}: {source}")]
    Connect {
        addr: String,
        source: std::io::Error,
    },
    #[error("no answer to {command} within {timeout_ms} ms")]
    Timeout { command: String, timeout_ms: u64 },
    #[error("no scan from {addr} within {timeout_ms} ms: link dead")]
    DeadLink { addr: String, timeout_ms: u64 },
    #[error("{addr} closed the connection")]
    Closed { addr: String },
    #[error("I/O with {addr}: {source}")]
    Io {
        addr: String,
        source: std::io::Error,
    },
    #[error("login refused by the device: level {level}, hash {hash:08X} (sAN SetAccessMode 0)")]
    LoginRefused { level: i8, hash: u32 },
    #[error("{command}: access denied (sFA 1, user level too low; log in first)")]
    AccessDenied { command: String },
    #[error("{command}: device error sFA {code:#X} ({meaning})")]
    Device {
        command: String,
        code: u16,
        meaning: &'static str,
    },
    #[error("invalid settings, nothing sent: {reason}")]
    InvalidSettings { reason: String },
    #[error("{command} refused by the device: error {code} ({meaning})")]
    Refused {
        command: String,
        code: u8,
        meaning: &'static str,
    },
    #[error("{command}: answer could not be decoded: {reason}")]
    BadAnswer { command: String, reason: String },
    #[error("{command}: the device answered differently than asked: {detail}")]
    NotApplied { command: String, detail: String },
}

/// One scan telegram as received: the raw frame (kept byte for byte) and its decoding.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanTelegram {
    /// Host time of arrival.
    pub received: Instant,
    pub frame: Frame,
    pub scan: Scan,
}

/// A decoded scan.
#[derive(Debug, Clone, PartialEq)]
pub enum Scan {
    /// `sSN`/`sRA LMDscandata` (LMS1xx).
    Lmd(Box<ScanData>),
    /// Legacy LMS400 measurement frame.
    Lms400(Box<Lms400Scan>),
}

impl Scan {
    /// The counter that goes up by one per telegram: LMDscandata's telegram counter, the
    /// LMS400 frame's scan counter (the only counter it has, reference §8).
    pub fn telegram_counter(&self) -> u16 {
        match self {
            Scan::Lmd(s) => s.telegram_counter,
            Scan::Lms400(s) => s.scan_counter(),
        }
    }

    /// Number of distance values.
    pub fn point_count(&self) -> usize {
        match self {
            Scan::Lmd(s) => s.channel_16bit(b"DIST1").map_or(0, |c| c.values.len()),
            Scan::Lms400(s) => s.distances.len(),
        }
    }
}

/// What answers a request: type and name (`sFA` always matches).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Expect<'a> {
    kind: Kind,
    name: &'a str,
}

/// The answer type to a request type.
fn answer_kind(request: Kind) -> Option<Kind> {
    match request {
        Kind::Read => Some(Kind::ReadAnswer),
        Kind::Write => Some(Kind::WriteAnswer),
        Kind::Method => Some(Kind::MethodAnswer),
        Kind::Event => Some(Kind::EventAnswer),
        _ => None,
    }
}

/// What a received frame is, relative to the outstanding request.
#[derive(Debug, PartialEq, Eq)]
enum Classified {
    Answer,
    /// `sFA` with its code.
    Error(u16),
    /// `sMA <name>`: accepted, the answer follows.
    Accepted,
    Scan,
    Other,
}

fn classify(frame: &Frame, expect: Option<Expect<'_>>) -> Classified {
    if frame.is_lms400_measurement() {
        return Classified::Scan;
    }
    let Ok(header) = split_header(&frame.payload, frame.dialect) else {
        return Classified::Other;
    };
    if header.kind == Kind::EventData && header.name == LMDSCANDATA {
        return Classified::Scan;
    }
    let Some(expect) = expect else {
        return Classified::Other;
    };
    match header.kind {
        Kind::Error => Classified::Error(sfa_code(header.args, frame.dialect)),
        Kind::MethodAccepted if header.name == expect.name => Classified::Accepted,
        kind if kind == expect.kind && header.name == expect.name => Classified::Answer,
        _ => Classified::Other,
    }
}

/// The u16 code of an `sFA` (CoLa-B binary right after the type, CoLa-A one hex token).
fn sfa_code(args: &[u8], dialect: Dialect) -> u16 {
    match dialect {
        Dialect::ColaB => match args {
            [hi, lo, ..] => u16::from_be_bytes([*hi, *lo]),
            [lo] => u16::from(*lo),
            [] => SFA_UNKNOWN_ERROR,
        },
        Dialect::ColaA => std::str::from_utf8(args)
            .ok()
            .and_then(|t| u16::from_str_radix(t.trim(), 16).ok())
            .unwrap_or(SFA_UNKNOWN_ERROR),
    }
}

/// `sFA 6`: unknown error (reference §6), used when the code itself is unreadable.
const SFA_UNKNOWN_ERROR: u16 = 6;

/// A TCP connection speaking one dialect, with frame decoding and a scan queue.
#[derive(Debug)]
pub struct Link {
    addr: String,
    dialect: Dialect,
    stream: TcpStream,
    decoder: FrameDecoder,
    buf: Vec<u8>,
    scans: VecDeque<ScanTelegram>,
    /// Scans dropped because the queue was full.
    pub scans_dropped: u64,
    /// Frames that were neither the awaited answer nor a scan.
    pub unexpected_frames: u64,
}

impl Link {
    /// Opens a TCP connection within `timeout`.
    pub async fn connect(
        addr: &str,
        dialect: Dialect,
        timeout: Duration,
    ) -> Result<Self, ClientError> {
        let stream = match tokio::time::timeout(timeout, TcpStream::connect(addr)).await {
            Err(_) => {
                return Err(ClientError::ConnectTimeout {
                    addr: addr.to_owned(),
                    timeout_ms: millis(timeout),
                })
            }
            Ok(Err(source)) => {
                return Err(ClientError::Connect {
                    addr: addr.to_owned(),
                    source,
                })
            }
            Ok(Ok(stream)) => stream,
        };
        // Small requests must not wait for Nagle's algorithm.
        let _ = stream.set_nodelay(true);
        Ok(Self {
            addr: addr.to_owned(),
            dialect,
            stream,
            decoder: FrameDecoder::new(),
            buf: vec![0; READ_CHUNK_BYTES],
            scans: VecDeque::new(),
            scans_dropped: 0,
            unexpected_frames: 0,
        })
    }

    pub fn addr(&self) -> &str {
        &self.addr
    }

    pub fn dialect(&self) -> Dialect {
        self.dialect
    }

    /// Switches the framing used from now on (after `sWN EIHstCola`).
    pub fn set_dialect(&mut self, dialect: Dialect) {
        self.dialect = dialect;
    }

    /// Frames and sends one payload.
    pub async fn send(&mut self, payload: &[u8]) -> Result<(), ClientError> {
        let bytes = encode_frame(self.dialect, payload);
        self.stream
            .write_all(&bytes)
            .await
            .map_err(|source| ClientError::Io {
                addr: self.addr.clone(),
                source,
            })
    }

    /// The next frame before `deadline`; `None` when the deadline passes first.
    async fn next_frame(&mut self, deadline: Instant) -> Result<Option<Frame>, ClientError> {
        loop {
            if let Some(frame) = self.decoder.next_frame() {
                return Ok(Some(frame));
            }
            let read = tokio::time::timeout_at(deadline, self.stream.read(&mut self.buf)).await;
            match read {
                Err(_) => return Ok(None),
                Ok(Ok(0)) => {
                    return Err(ClientError::Closed {
                        addr: self.addr.clone(),
                    })
                }
                Ok(Ok(n)) => self.decoder.push(self.buf.get(..n).unwrap_or_default()),
                Ok(Err(source)) => {
                    return Err(ClientError::Io {
                        addr: self.addr.clone(),
                        source,
                    })
                }
            }
        }
    }

    fn queue_scan(&mut self, frame: Frame) {
        let Some(scan) = decode_scan(&frame) else {
            self.unexpected_frames += 1;
            return;
        };
        if self.scans.len() >= MAX_QUEUED_SCANS {
            self.scans.pop_front();
            self.scans_dropped += 1;
        }
        self.scans.push_back(ScanTelegram {
            received: Instant::now(),
            frame,
            scan,
        });
    }

    /// Sends `payload` and waits for its answer frame (queueing scans that arrive meanwhile).
    /// `command` names the request in errors.
    pub async fn exchange(
        &mut self,
        payload: &[u8],
        timeout: Duration,
    ) -> Result<Frame, ClientError> {
        let header = split_header(payload, self.dialect).map_err(|e| ClientError::BadAnswer {
            command: String::from_utf8_lossy(
                payload.get(..payload.len().min(32)).unwrap_or_default(),
            )
            .into_owned(),
            reason: format!("request not well formed: {e}"),
        })?;
        let command = format!("{} {}", header.kind, header.name);
        let kind = answer_kind(header.kind).ok_or_else(|| ClientError::BadAnswer {
            command: command.clone(),
            reason: "not a request type".to_owned(),
        })?;
        let name = header.name.to_owned();
        self.send(payload).await?;
        let deadline = Instant::now() + timeout;
        loop {
            let Some(frame) = self.next_frame(deadline).await? else {
                return Err(ClientError::Timeout {
                    command,
                    timeout_ms: millis(timeout),
                });
            };
            match classify(&frame, Some(Expect { kind, name: &name })) {
                Classified::Answer => return Ok(frame),
                Classified::Error(code) => return Err(device_error(&command, code)),
                Classified::Accepted => {}
                Classified::Scan => self.queue_scan(frame),
                Classified::Other => self.unexpected_frames += 1,
            }
        }
    }

    /// The next scan telegram within `timeout`; `None` when none came.
    pub async fn next_scan(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<ScanTelegram>, ClientError> {
        if let Some(scan) = self.scans.pop_front() {
            return Ok(Some(scan));
        }
        let deadline = Instant::now() + timeout;
        loop {
            let Some(frame) = self.next_frame(deadline).await? else {
                return Ok(None);
            };
            match classify(&frame, None) {
                Classified::Scan => {
                    self.queue_scan(frame);
                    if let Some(scan) = self.scans.pop_front() {
                        return Ok(Some(scan));
                    }
                }
                _ => self.unexpected_frames += 1,
            }
        }
    }
}

/// Decodes a scan frame; `None` if it is not one or is malformed.
fn decode_scan(frame: &Frame) -> Option<Scan> {
    if frame.is_lms400_measurement() {
        return Lms400Scan::decode(&frame.payload)
            .ok()
            .map(|s| Scan::Lms400(Box::new(s)));
    }
    ScanData::decode(&frame.payload, frame.dialect)
        .ok()
        .map(|s| Scan::Lmd(Box::new(s)))
}

/// Meaning of an `sFA` code (reference §6).
pub fn sopas_error_meaning(code: u16) -> &'static str {
    match code {
        0 => "OK",
        1 => "method access denied (user level too low)",
        2 => "unknown method index",
        3 => "unknown variable index",
        4 => "local condition failed (value out of range)",
        5 => "invalid data",
        6 => "unknown error",
        7 => "buffer overflow",
        8 => "buffer underflow",
        9 => "unknown type",
        0xA => "variable write access denied",
        0xB => "unknown command for name server",
        0xC => "unknown CoLa command",
        0xD => "method server busy",
        0xE => "flex array out of bounds",
        0xF => "unknown event index",
        0x10 => "CoLa-A value overflow",
        0x11 => "CoLa-A invalid character",
        0x12 => "OSAI no message",
        0x13 => "OSAI no answer message",
        0x14 => "internal error",
        0x15 => "hub address corrupted",
        0x16 => "hub address decoding",
        0x17 => "hub address exceeded",
        0x18 => "hub address blank expected",
        0x19 => "asynchronous methods suppressed",
        0x20 => "complex arrays not supported",
        _ => "undocumented error code",
    }
}

fn device_error(command: &str, code: u16) -> ClientError {
    if code == 1 {
        ClientError::AccessDenied {
            command: command.to_owned(),
        }
    } else {
        ClientError::Device {
            command: command.to_owned(),
            code,
            meaning: sopas_error_meaning(code),
        }
    }
}

fn millis(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}
