//! MJPEG-over-HTTP camera client: the only file of the camera that touches a `TcpStream`.
//! Connects, sends the GET, checks the response head, and yields the frames (and the bytes
//! that are not frames) as they arrive, each with its host receive time.

use std::collections::VecDeque;
use std::time::Duration;

use thiserror::Error;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::time::Instant;

use super::chunked::{ChunkedDecoder, ChunkedError};
use super::http::{head_end, parse_response_head, CameraUrl, HttpError, MAX_HEAD_BYTES};
use super::multipart::{PartParser, Piece};

/// Bytes read from the socket per call (an 800×600 frame is 50–150 kB).
const READ_CHUNK_BYTES: usize = 64 * 1024;

#[derive(Debug, Error)]
pub enum ClientError {
    #[error(transparent)]
    Http(#[from] HttpError),
    #[error("cannot connect to camera {addr} within {timeout_ms} ms")]
    ConnectTimeout { addr: String, timeout_ms: u64 },
    #[error("cannot connect to camera {addr}: {source}")]
    Connect {
        addr: String,
        source: std::io::Error,
    },
    #[error("camera {addr}: {source}")]
    Io {
        addr: String,
        source: std::io::Error,
    },
    #[error("camera {addr} sent nothing for {timeout_ms} ms")]
    Stalled { addr: String, timeout_ms: u64 },
    #[error("camera {addr} closed the connection")]
    Closed { addr: String },
    #[error("camera {addr}: {source}")]
    Chunked { addr: String, source: ChunkedError },
}

/// Deadlines of the client.
#[derive(Debug, Clone, Copy)]
pub struct ClientOptions {
    pub connect_timeout: Duration,
    /// A camera silent this long (head or frames) is taken for dead.
    pub stall_timeout: Duration,
}

impl Default for ClientOptions {
    /// 3 s to connect and answer; 3 s without a byte is 30 periods at 10 Hz.
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(3),
            stall_timeout: Duration::from_secs(3),
        }
    }
}

/// What came off the stream, and when.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Received {
    pub piece: Piece,
    /// Host receive time: when the read that completed the piece returned.
    pub at: Instant,
}

/// An open MJPEG stream.
pub struct MjpegStream {
    addr: String,
    stream: TcpStream,
    parser: PartParser,
    chunked: Option<ChunkedDecoder>,
    pending: VecDeque<Received>,
    options: ClientOptions,
    closed: bool,
}

impl MjpegStream {
    /// Connects to `url`, sends the request and checks the response head.
    pub async fn open(url: &CameraUrl, options: ClientOptions) -> Result<Self, ClientError> {
        let addr = url.socket_address();
        let timeout_ms = u64::try_from(options.connect_timeout.as_millis()).unwrap_or(u64::MAX);
        let connect = TcpStream::connect(&addr);
        let mut stream = tokio::time::timeout(options.connect_timeout, connect)
            .await
            .map_err(|_| ClientError::ConnectTimeout {
                addr: addr.clone(),
                timeout_ms,
            })?
            .map_err(|source| ClientError::Connect {
                addr: addr.clone(),
                source,
            })?;
        let io = |source| ClientError::Io {
            addr: addr.clone(),
            source,
        };
        stream.set_nodelay(true).map_err(io)?;
        stream.write_all(&url.request()).await.map_err(io)?;
        let mut head = Vec::new();
        let mut buf = vec![0u8; READ_CHUNK_BYTES];
        let end = loop {
            if let Some(end) = head_end(&head) {
                break end;
            }
            if head.len() > MAX_HEAD_BYTES {
                return Err(HttpError::HeadTooLong.into());
            }
            let read = tokio::time::timeout(options.connect_timeout, stream.read(&mut buf));
            let n = read
                .await
                .map_err(|_| ClientError::Stalled {
                    addr: addr.clone(),
                    timeout_ms,
                })?
                .map_err(io)?;
            if n == 0 {
                return Err(ClientError::Closed { addr: addr.clone() });
            }
            head.extend_from_slice(buf.get(..n).unwrap_or_default());
        };
        let parsed = parse_response_head(head.get(..end).unwrap_or_default())?;
        let mut s = Self {
            addr: addr.clone(),
            stream,
            parser: PartParser::new(&parsed.boundary),
            chunked: parsed.chunked.then(ChunkedDecoder::default),
            pending: VecDeque::new(),
            options,
            closed: false,
        };
        let rest = head.get(end..).unwrap_or_default().to_vec();
        s.feed(&rest, Instant::now())?;
        Ok(s)
    }

    /// The camera's address.
    pub fn address(&self) -> &str {
        &self.addr
    }

    /// The next frame or unframed bytes; an error when the camera stalls or goes (what it
    /// sent before is yielded first, a part cut short as unframed bytes).
    pub async fn next(&mut self) -> Result<Received, ClientError> {
        let mut buf = vec![0u8; READ_CHUNK_BYTES];
        loop {
            if let Some(r) = self.pending.pop_front() {
                return Ok(r);
            }
            if self.closed {
                return Err(ClientError::Closed {
                    addr: self.addr.clone(),
                });
            }
            let timeout_ms =
                u64::try_from(self.options.stall_timeout.as_millis()).unwrap_or(u64::MAX);
            let read = tokio::time::timeout(self.options.stall_timeout, self.stream.read(&mut buf));
            let n = match read.await {
                Err(_) => {
                    return Err(ClientError::Stalled {
                        addr: self.addr.clone(),
                        timeout_ms,
                    })
                }
                Ok(Err(source)) => {
                    self.close_parser(Instant::now());
                    if let Some(r) = self.pending.pop_front() {
                        return Ok(r);
                    }
                    return Err(ClientError::Io {
                        addr: self.addr.clone(),
                        source,
                    });
                }
                Ok(Ok(n)) => n,
            };
            let at = Instant::now();
            if n == 0 {
                self.close_parser(at);
                continue;
            }
            self.feed(buf.get(..n).unwrap_or_default(), at)?;
        }
    }

    fn close_parser(&mut self, at: Instant) {
        self.closed = true;
        for piece in self.parser.finish() {
            self.pending.push_back(Received { piece, at });
        }
    }

    fn feed(&mut self, bytes: &[u8], at: Instant) -> Result<(), ClientError> {
        let pieces = match self.chunked.as_mut() {
            Some(d) => {
                let mut body = Vec::with_capacity(bytes.len());
                d.push(bytes, &mut body)
                    .map_err(|source| ClientError::Chunked {
                        addr: self.addr.clone(),
                        source,
                    })?;
                self.parser.push(&body)
            }
            None => self.parser.push(bytes),
        };
        self.pending
            .extend(pieces.into_iter().map(|piece| Received { piece, at }));
        Ok(())
    }
}
