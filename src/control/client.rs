//! A blocking client of the control socket for `roadscan status|stop|event` and scripts.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::Value;
use thiserror::Error;

use super::protocol::Request;

/// How long a client waits for an answer.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(25);

#[derive(Debug, Error)]
pub enum ClientError {
    #[error("no recorder at {path}: {source} (is `roadscan record` running? is this its user?)")]
    Connect {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("control socket {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("control socket {path}: answer is not JSON: {reason}")]
    BadAnswer { path: PathBuf, reason: String },
    #[error("recorder refused: {error}")]
    Refused { error: String },
}

pub struct ControlClient {
    path: PathBuf,
    reader: BufReader<UnixStream>,
    writer: UnixStream,
}

impl ControlClient {
    pub fn connect(path: &Path) -> Result<Self, ClientError> {
        let stream = UnixStream::connect(path).map_err(|source| ClientError::Connect {
            path: path.into(),
            source,
        })?;
        let io = |source| ClientError::Io {
            path: path.into(),
            source,
        };
        stream.set_read_timeout(Some(ANSWER_TIMEOUT)).map_err(io)?;
        let writer = stream.try_clone().map_err(io)?;
        Ok(Self {
            path: path.into(),
            reader: BufReader::new(stream),
            writer,
        })
    }

    pub fn send(&mut self, request: &Request) -> Result<(), ClientError> {
        let mut line = serde_json::to_vec(request).map_err(|e| ClientError::BadAnswer {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        line.push(b'\n');
        self.writer
            .write_all(&line)
            .map_err(|source| ClientError::Io {
                path: self.path.clone(),
                source,
            })
    }

    /// The next answer line; `type: error` becomes [`ClientError::Refused`].
    pub fn next_answer(&mut self) -> Result<Value, ClientError> {
        let mut line = String::new();
        let n = self
            .reader
            .read_line(&mut line)
            .map_err(|source| ClientError::Io {
                path: self.path.clone(),
                source,
            })?;
        if n == 0 {
            return Err(ClientError::Io {
                path: self.path.clone(),
                source: std::io::ErrorKind::UnexpectedEof.into(),
            });
        }
        let v: Value = serde_json::from_str(&line).map_err(|e| ClientError::BadAnswer {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        if v.get("type").and_then(Value::as_str) == Some("error") {
            let error = v
                .get("error")
                .and_then(Value::as_str)
                .unwrap_or("unknown")
                .to_owned();
            return Err(ClientError::Refused { error });
        }
        Ok(v)
    }

    /// One request, one answer.
    pub fn request(&mut self, request: &Request) -> Result<Value, ClientError> {
        self.send(request)?;
        self.next_answer()
    }
}
