//! The recorder's control server: a Unix domain socket only its owner can reach.
//!
//! The socket's directory is 0700 and the socket 0600 (bound under umask 077, so there is no
//! moment it is open to others); on top, each connection's peer credentials must name the
//! recorder's own user. A stale socket left by a killed recorder is replaced; a live one
//! means a recorder is already running, and this one refuses to start.

use std::collections::HashMap;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use thiserror::Error;
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::net::{UnixListener, UnixStream};
use tokio::sync::{mpsc, oneshot, watch};
use tracing::{debug, warn};

use super::protocol::{parse_request, Reply, Request, MAX_REQUEST_BYTES};
use crate::record::lms_task::Reconfigure;
use crate::record::run_state::Shared;
use crate::run::schema::{Event, EventKind};

/// Socket file name in the runtime directory.
pub const SOCKET_NAME: &str = "control.sock";

#[derive(Debug, Error)]
pub enum ControlError {
    #[error("a recorder is already running on {path} (`roadscan status` shows it, `roadscan stop` ends it)")]
    AlreadyRunning { path: PathBuf },
    #[error("{path}: {what}: {source}")]
    Io {
        path: PathBuf,
        what: &'static str,
        source: std::io::Error,
    },
    #[error("{path} belongs to uid {owner}, not to this user (uid {me}); choose another --socket")]
    NotOwner { path: PathBuf, owner: u32, me: u32 },
}

/// `$XDG_RUNTIME_DIR/roadscan/control.sock`, else `/tmp/roadscan-$UID/control.sock`.
pub fn default_socket() -> PathBuf {
    crate::record::sim_state::runtime_dir().join(SOCKET_NAME)
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Creates the directory (0700) and binds the socket (0600).
pub fn bind(path: &Path) -> Result<UnixListener, ControlError> {
    let io = |what, source| ControlError::Io {
        path: path.into(),
        what,
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.exists() {
            std::fs::create_dir_all(dir).map_err(|e| io("cannot create the directory", e))?;
            std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))
                .map_err(|e| io("cannot restrict the directory", e))?;
        }
        let meta = std::fs::metadata(dir).map_err(|e| io("cannot inspect the directory", e))?;
        if meta.uid() != euid() {
            return Err(ControlError::NotOwner {
                path: dir.into(),
                owner: meta.uid(),
                me: euid(),
            });
        }
    }
    if path.exists() {
        match std::os::unix::net::UnixStream::connect(path) {
            Ok(_) => {
                return Err(ControlError::AlreadyRunning { path: path.into() });
            }
            Err(_) => {
                std::fs::remove_file(path).map_err(|e| io("cannot remove the stale socket", e))?
            }
        }
    }
    // SAFETY: umask only swaps the process file-mode mask; restored right after bind.
    let old = unsafe { libc::umask(0o177) };
    let bound = UnixListener::bind(path);
    // SAFETY: as above.
    unsafe { libc::umask(old) };
    let listener = bound.map_err(|e| io("cannot bind", e))?;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600))
        .map_err(|e| io("cannot restrict the socket", e))?;
    Ok(listener)
}

/// What the daemon does on behalf of a client.
pub enum DaemonCommand {
    StartRun {
        out: PathBuf,
        done: oneshot::Sender<Result<String, String>>,
    },
    StopRun {
        done: oneshot::Sender<Result<String, String>>,
    },
    Stop,
}

#[derive(Clone)]
pub struct ControlContext {
    pub shared: Arc<Shared>,
    pub scanners: HashMap<String, mpsc::Sender<Reconfigure>>,
    pub daemon: mpsc::Sender<DaemonCommand>,
}

/// Serves clients until `stop` turns true.
pub async fn serve(listener: UnixListener, ctx: ControlContext, mut stop: watch::Receiver<bool>) {
    loop {
        tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => {
                    let ctx = ctx.clone();
                    let stop = stop.clone();
                    tokio::spawn(async move { connection(stream, ctx, stop).await });
                }
                Err(e) => {
                    warn!(%e, "control socket accept failed");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            },
            _ = stop.changed() => return,
        }
    }
}

async fn send(stream: &mut tokio::net::unix::WriteHalf<'_>, v: &impl serde::Serialize) -> bool {
    let Ok(mut line) = serde_json::to_vec(v) else {
        return false;
    };
    line.push(b'\n');
    stream.write_all(&line).await.is_ok()
}

async fn connection(mut stream: UnixStream, ctx: ControlContext, mut stop: watch::Receiver<bool>) {
    let me = euid();
    let peer = stream.peer_cred().map(|c| c.uid());
    let (read, mut write) = stream.split();
    if peer.as_ref().map_or(true, |&uid| uid != me) {
        warn!(?peer, "control connection from another user refused");
        let _ = send(
            &mut write,
            &Reply::error("permission denied: not the recorder's user"),
        )
        .await;
        return;
    }
    let mut lines = BufReader::new(read).lines();
    loop {
        let line = tokio::select! {
            l = lines.next_line() => l,
            _ = stop.changed() => return,
        };
        let line = match line {
            Ok(Some(l)) => l,
            Ok(None) | Err(_) => return,
        };
        if line.len() > MAX_REQUEST_BYTES {
            let _ = send(&mut write, &Reply::error("request too long")).await;
            return;
        }
        if line.trim().is_empty() {
            continue;
        }
        debug!(%line, "control request");
        let request = match parse_request(&line) {
            Ok(r) => r,
            Err(e) => {
                if !send(&mut write, &Reply::error(e)).await {
                    return;
                }
                continue;
            }
        };
        match request {
            Request::Subscribe { rate_hz, live } => {
                let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz));
                loop {
                    tokio::select! {
                        _ = tick.tick() => {
                            let st = if live { ctx.shared.snapshot_live() } else { ctx.shared.snapshot() };
                            if !send(&mut write, &st).await {
                                return;
                            }
                        }
                        _ = stop.changed() => return,
                    }
                }
            }
            Request::Status => {
                if !send(&mut write, &ctx.shared.snapshot()).await {
                    return;
                }
            }
            other => {
                let reply = handle(&ctx, other).await;
                if !send(&mut write, &reply).await {
                    return;
                }
            }
        }
    }
}

async fn handle(ctx: &ControlContext, request: Request) -> Reply {
    match request {
        Request::Event { kind, label, text } => {
            let mut e = Event::new(kind.unwrap_or(EventKind::Mark), text.unwrap_or_default());
            e.label = label;
            ctx.shared.event(e);
            Reply::ok("event", None)
        }
        Request::Reconfigure {
            scanner,
            frequency_hz,
            resolution_deg,
        } => {
            let Some(tx) = ctx.scanners.get(&scanner) else {
                let known: Vec<&String> = ctx.scanners.keys().collect();
                return Reply::error(format!("no scanner {scanner:?} (known: {known:?})"));
            };
            let (done, wait) = oneshot::channel();
            let req = Reconfigure {
                frequency_hz,
                resolution_deg,
                done,
            };
            if tx.send(req).await.is_err() {
                return Reply::error(format!("scanner {scanner} task has ended"));
            }
            answer("reconfigure", wait).await
        }
        Request::StartRun { out } => {
            let (done, wait) = oneshot::channel();
            if ctx
                .daemon
                .send(DaemonCommand::StartRun { out, done })
                .await
                .is_err()
            {
                return Reply::error("recorder is stopping");
            }
            answer("start_run", wait).await
        }
        Request::StopRun => {
            let (done, wait) = oneshot::channel();
            if ctx
                .daemon
                .send(DaemonCommand::StopRun { done })
                .await
                .is_err()
            {
                return Reply::error("recorder is stopping");
            }
            answer("stop_run", wait).await
        }
        Request::Stop => {
            let _ = ctx.daemon.send(DaemonCommand::Stop).await;
            Reply::ok("stop", None)
        }
        Request::Status | Request::Subscribe { .. } => Reply::error("handled elsewhere"),
    }
}

async fn answer(cmd: &str, wait: oneshot::Receiver<Result<String, String>>) -> Reply {
    match tokio::time::timeout(Duration::from_secs(20), wait).await {
        Ok(Ok(Ok(detail))) => Reply::ok(cmd, Some(detail)),
        Ok(Ok(Err(e))) => Reply::error(e),
        Ok(Err(_)) => Reply::error(format!("{cmd}: no answer (task ended)")),
        Err(_) => Reply::error(format!("{cmd}: no answer within 20 s")),
    }
}
