//! The control protocol: newline-delimited JSON over a Unix domain socket.
//!
//! Each request is one JSON object on one line, tagged by `cmd`; each answer is one JSON
//! object on one line, tagged by `type` (`status`, `ok`, `error`). `subscribe` answers with
//! a status line at the chosen rate until the client closes the connection. The full
//! description with examples is `docs/control-protocol.md`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::run::schema::EventKind;

/// Fastest subscription rate served (the console's refresh is 10 Hz at most).
pub const MAX_SUBSCRIBE_HZ: f64 = 20.0;
/// Slowest subscription rate served.
pub const MIN_SUBSCRIBE_HZ: f64 = 0.1;
/// Longest request line accepted.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub enum Request {
    /// One status object.
    Status,
    /// Status objects at `rate_hz` until the connection closes; with `live`, each carries
    /// the latest scans, markings and fade alarm (the console's live view).
    Subscribe {
        rate_hz: f64,
        #[serde(default)]
        live: bool,
    },
    /// An event record (operator mark by default).
    Event {
        #[serde(default)]
        kind: Option<EventKind>,
        /// Short machine label (`bridge_start`, `km_12`).
        #[serde(default)]
        label: Option<String>,
        #[serde(default)]
        text: Option<String>,
    },
    /// New scan frequency and angular resolution for one scanner (by its survey name).
    Reconfigure {
        scanner: String,
        frequency_hz: f64,
        resolution_deg: f64,
    },
    /// Open a new run file (the sensors stay connected between runs).
    StartRun { out: PathBuf },
    /// Close the current run; the recorder keeps running.
    StopRun,
    /// Close the run and end the recorder.
    Stop,
}

/// An answer that is not a status.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Reply {
    Ok {
        cmd: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detail: Option<String>,
    },
    Error {
        error: String,
    },
}

impl Reply {
    pub fn ok(cmd: &str, detail: Option<String>) -> Self {
        Reply::Ok {
            cmd: cmd.to_owned(),
            detail,
        }
    }

    pub fn error(error: impl Into<String>) -> Self {
        Reply::Error {
            error: error.into(),
        }
    }
}

/// Parses one request line; the error text is what the client is told.
pub fn parse_request(line: &str) -> Result<Request, String> {
    let r: Request = serde_json::from_str(line.trim()).map_err(|e| format!("bad request: {e}"))?;
    if let Request::Subscribe { rate_hz, .. } = &r {
        if !(MIN_SUBSCRIBE_HZ..=MAX_SUBSCRIBE_HZ).contains(rate_hz) {
            return Err(format!(
                "rate_hz {rate_hz}: expected {MIN_SUBSCRIBE_HZ}–{MAX_SUBSCRIBE_HZ}"
            ));
        }
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_requests_parse() {
        assert_eq!(parse_request(r#"{"cmd":"status"}"#), Ok(Request::Status));
        assert_eq!(
            parse_request(r#"{"cmd":"subscribe","rate_hz":2}"#),
            Ok(Request::Subscribe {
                rate_hz: 2.0,
                live: false
            })
        );
        assert_eq!(
            parse_request(r#"{"cmd":"event","label":"bridge_start","text":"A1 bridge"}"#),
            Ok(Request::Event {
                kind: None,
                label: Some("bridge_start".into()),
                text: Some("A1 bridge".into())
            })
        );
        assert_eq!(
            parse_request(
                r#"{"cmd":"reconfigure","scanner":"lms111","frequency_hz":25,"resolution_deg":0.25}"#
            ),
            Ok(Request::Reconfigure {
                scanner: "lms111".into(),
                frequency_hz: 25.0,
                resolution_deg: 0.25
            })
        );
        assert_eq!(parse_request(r#"{"cmd":"stop"}"#), Ok(Request::Stop));
        assert!(parse_request(r#"{"cmd":"subscribe","rate_hz":1000}"#).is_err());
        assert!(parse_request(r#"{"cmd":"format_disk"}"#).is_err());
        assert!(parse_request("not json").is_err());
    }

    #[test]
    fn replies_are_tagged() {
        let j = serde_json::to_string(&Reply::error("nope")).unwrap();
        assert_eq!(j, r#"{"type":"error","error":"nope"}"#);
    }
}
