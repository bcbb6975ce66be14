//! Async client for SICK LMS111 / LMS400 scanners over TCP — the only file on the host side
//! that touches a `TcpStream`.
//!
//! One request is outstanding at a time; its answer is recognised by type and name
//! (`sRN X` → `sRA X`, `sWN X` → `sWA X`, `sMN X` → `sAN X` after an optional `sMA X`,
//! `sEN X` → `sEA X`, or `sFA` for any). Scan telegrams arriving meanwhile are queued, so a
//! request can be made while scans stream. Every wait has a deadline.

mod backoff;
mod loss;
mod operations;
mod stream;

use std::collections::VecDeque;
use std::time::Duration;

use thiserror::Error;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::time::Instant;

pub use backoff::Backoff;
pub use loss::LossCounter;
pub use operations::{
    device_state_meaning, scan_status_meaning, Applied, DeviceConfig, Identity, Lms400Geometry,
    LmsClient,
};
pub use stream::{ScanStream, StreamStats};

use super::command::{
    Request, AUTHORIZED_CLIENT_HASH, LEVEL_AUTHORIZED_CLIENT, LEVEL_SERVICE, SERVICE_HASH,
};
use super::config::ScanDataConfig;
use super::device::{validate, Model, ScanSettings};
use super::framing::{encode_frame, Dialect, Frame, FrameDecoder};
use super::header::{split_header, Kind};
use super::lms400::Lms400Scan;
use super::scandata::{ScanData, LMDSCANDATA};
use super::sopas_error::SopasError;
use super::telegram::Reply;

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
    LoginRefused { level: u8, hash: u32 },
    #[error(
        "{command}: access denied by the device (sFA {code:X}: user level too low, log in first)"
    )]
    AccessDenied { command: String, code: u16 },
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

/// How to reach and treat one scanner.
#[derive(Debug, Clone, PartialEq)]
pub struct ClientOptions {
    pub model: Model,
    /// Framing on the wire. The LMS1xx uses it for arguments too; the LMS400 always writes
    /// its arguments as ASCII (reference §8).
    pub dialect: Dialect,
    pub connect_timeout: Duration,
    /// Time allowed for every answer.
    pub answer_timeout: Duration,
    /// `SetAccessMode` level and password hash (reference §5).
    pub login_level: u8,
    pub password_hash: u32,
    /// What each LMS1xx scan carries, written by [`LmsClient::configure`].
    pub content: ScanDataConfig,
    /// A stream is dead after this many scan periods without a scan …
    pub dead_link_periods: u32,
    /// … but never sooner than this (absorbs scheduler jitter on a loaded host).
    pub dead_link_min: Duration,
    /// Reconnection back-off: first delay and cap.
    pub backoff_initial: Duration,
    pub backoff_max: Duration,
}

/// Default connect timeout: a scanner on the vehicle LAN answers within milliseconds.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);
/// Default answer timeout.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(2);
/// Scan periods without a scan before the link counts as dead.
pub const DEAD_LINK_PERIODS: u32 = 5;
/// Lower bound of the dead-link timeout.
pub const DEAD_LINK_MIN: Duration = Duration::from_millis(200);

impl ClientOptions {
    /// Defaults for `model`: its login (LMS1xx level 3 `F4724744`, LMS400 level 4
    /// `81BE23AA`, reference §5), 3 s connect, 2 s answer timeouts.
    pub fn new(model: Model, dialect: Dialect) -> Self {
        let (login_level, password_hash) = match model {
            Model::Lms111 => (LEVEL_AUTHORIZED_CLIENT, AUTHORIZED_CLIENT_HASH),
            Model::Lms400 => (LEVEL_SERVICE, SERVICE_HASH),
        };
        Self {
            model,
            dialect,
            connect_timeout: CONNECT_TIMEOUT,
            answer_timeout: ANSWER_TIMEOUT,
            login_level,
            password_hash,
            content: ScanDataConfig::default(),
            dead_link_periods: DEAD_LINK_PERIODS,
            dead_link_min: DEAD_LINK_MIN,
            backoff_initial: Duration::from_millis(100),
            backoff_max: Duration::from_secs(5),
        }
    }

    /// Dialect of request and answer arguments.
    pub fn args_dialect(&self) -> Dialect {
        match self.model {
            Model::Lms111 => self.dialect,
            Model::Lms400 => Dialect::ColaA,
        }
    }
}

/// Checks settings against the model's table; nothing is sent when they are refused.
pub fn check_settings(
    model: Model,
    frequency_hz: f64,
    step_deg: f64,
) -> Result<ScanSettings, ClientError> {
    validate(model, frequency_hz, step_deg).map_err(|e| ClientError::InvalidSettings {
        reason: e.to_string(),
    })
}

/// A TCP connection with frame decoding and a queue for scans that arrive between answers.
#[derive(Debug)]
pub struct Link {
    addr: String,
    framing: Dialect,
    args: Dialect,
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
        framing: Dialect,
        args: Dialect,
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
        // Small requests must not wait for Nagle's algorithm; failure only costs latency.
        let _ = stream.set_nodelay(true);
        Ok(Self {
            addr: addr.to_owned(),
            framing,
            args,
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

    /// Switches the dialect used from now on (after `sWN EIHstCola`).
    pub fn set_dialect(&mut self, framing: Dialect, args: Dialect) {
        self.framing = framing;
        self.args = args;
    }

    fn io_error(&self, source: std::io::Error) -> ClientError {
        ClientError::Io {
            addr: self.addr.clone(),
            source,
        }
    }

    /// The next frame before `deadline`; `None` when the deadline passes first.
    async fn next_frame(&mut self, deadline: Instant) -> Result<Option<Frame>, ClientError> {
        loop {
            if let Some(frame) = self.decoder.next_frame() {
                return Ok(Some(frame));
            }
            match tokio::time::timeout_at(deadline, self.stream.read(&mut self.buf)).await {
                Err(_) => return Ok(None),
                Ok(Ok(0)) => {
                    return Err(ClientError::Closed {
                        addr: self.addr.clone(),
                    })
                }
                Ok(Ok(n)) => self.decoder.push(self.buf.get(..n).unwrap_or_default()),
                Ok(Err(source)) => return Err(self.io_error(source)),
            }
        }
    }

    /// Decodes `frame` as a scan telegram if it is one.
    fn as_scan(&self, frame: &Frame) -> Option<Scan> {
        if frame.is_lms400_measurement() {
            return Lms400Scan::decode(&frame.payload)
                .ok()
                .map(|s| Scan::Lms400(Box::new(s)));
        }
        let header = split_header(&frame.payload, frame.dialect).ok()?;
        if header.kind != Kind::EventData || header.name != LMDSCANDATA {
            return None;
        }
        ScanData::decode(&frame.payload, frame.dialect)
            .ok()
            .map(|s| Scan::Lmd(Box::new(s)))
    }

    fn queue(&mut self, telegram: ScanTelegram) {
        if self.scans.len() >= MAX_QUEUED_SCANS {
            self.scans.pop_front();
            self.scans_dropped += 1;
        }
        self.scans.push_back(telegram);
    }

    /// Sends `request` and waits for its answer (scans arriving meanwhile are queued).
    /// Returns the answer frame as received and its decoding; `sFA` becomes an error.
    pub async fn exchange(
        &mut self,
        request: &Request,
        timeout: Duration,
    ) -> Result<(Frame, Reply), ClientError> {
        let (kind, name) = request.kind_and_name();
        let command = format!("{kind} {name}");
        let expected = answer_kind(kind);
        let bytes = encode_frame(self.framing, &request.encode(self.args));
        self.stream
            .write_all(&bytes)
            .await
            .map_err(|e| self.io_error(e))?;
        let deadline = Instant::now() + timeout;
        loop {
            let Some(frame) = self.next_frame(deadline).await? else {
                return Err(ClientError::Timeout {
                    command,
                    timeout_ms: millis(timeout),
                });
            };
            if let Some(scan) = self.as_scan(&frame) {
                self.queue(ScanTelegram {
                    received: Instant::now(),
                    frame,
                    scan,
                });
                continue;
            }
            let reply = match Reply::decode(&frame.payload, self.args) {
                Ok(reply) => reply,
                Err(err) => {
                    // An answer of the right name that does not decode is fatal for this
                    // request; anything else is counted and skipped.
                    let ours = split_header(&frame.payload, self.args)
                        .is_ok_and(|h| Some(h.kind) == expected && h.name == name);
                    if ours {
                        return Err(ClientError::BadAnswer {
                            command,
                            reason: err.to_string(),
                        });
                    }
                    self.unexpected_frames += 1;
                    continue;
                }
            };
            match &reply {
                Reply::Error(code) => return Err(device_error(&command, *code)),
                Reply::MethodAccepted { name: accepted } if accepted == name => continue,
                _ => {}
            }
            let (got_kind, got_name) = reply.kind_and_name();
            if Some(got_kind) == expected && got_name == name {
                return Ok((frame, reply));
            }
            self.unexpected_frames += 1;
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
            match self.as_scan(&frame) {
                Some(scan) => {
                    return Ok(Some(ScanTelegram {
                        received: Instant::now(),
                        frame,
                        scan,
                    }))
                }
                None => self.unexpected_frames += 1,
            }
        }
    }
}

/// The answer type of a request type (reference §1).
fn answer_kind(request: Kind) -> Option<Kind> {
    match request {
        Kind::Read => Some(Kind::ReadAnswer),
        Kind::Write => Some(Kind::WriteAnswer),
        Kind::Method => Some(Kind::MethodAnswer),
        Kind::Event => Some(Kind::EventAnswer),
        _ => None,
    }
}

fn device_error(command: &str, error: SopasError) -> ClientError {
    match error {
        SopasError::MethodAccessDenied | SopasError::VariableWriteAccessDenied => {
            ClientError::AccessDenied {
                command: command.to_owned(),
                code: error.code(),
            }
        }
        _ => ClientError::Device {
            command: command.to_owned(),
            code: error.code(),
            meaning: error.meaning(),
        },
    }
}

fn millis(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}
