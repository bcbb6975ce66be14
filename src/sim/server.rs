//! TCP front of an emulated scanner: one listener per device, one session per connection.
//!
//! The device logic is sans-I/O ([`super::lms_device`]); this file only moves bytes. Each
//! connection decodes frames of either dialect, hands them to its session and writes the
//! answers; between requests it sleeps until the next scan is due and sends it. The device
//! state (configuration, access level, clocks) is shared by all sessions of a device, so a
//! configuration made on one connection holds on the next.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::{debug, info, warn};

use super::lms_device::{EmulatedLms, Session};
use crate::sensors::lms::framing::FrameDecoder;

/// Bytes read from a socket per call.
const READ_CHUNK_BYTES: usize = 16 * 1024;

/// A running emulated scanner; dropping it does not stop it, [`LmsServer::shutdown`] does.
#[derive(Debug)]
pub struct LmsServer {
    local_addr: SocketAddr,
    stop: watch::Sender<bool>,
    task: JoinHandle<()>,
}

impl LmsServer {
    /// Binds `addr` (port 0 picks one) and serves `device` until [`LmsServer::shutdown`].
    pub async fn spawn(addr: SocketAddr, device: Arc<EmulatedLms>) -> std::io::Result<Self> {
        let listener = TcpListener::bind(addr).await?;
        let local_addr = listener.local_addr()?;
        let (stop, stopped) = watch::channel(false);
        info!(%local_addr, model = device.model_name(), "emulated scanner listening");
        let task = tokio::spawn(accept_loop(listener, device, stopped));
        Ok(Self {
            local_addr,
            stop,
            task,
        })
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// Closes the listener and every open connection, and waits until they are gone.
    pub async fn shutdown(self) {
        let _ = self.stop.send(true);
        if let Err(err) = self.task.await {
            warn!(%err, "emulator accept task ended abnormally");
        }
    }
}

async fn accept_loop(
    listener: TcpListener,
    device: Arc<EmulatedLms>,
    mut stopped: watch::Receiver<bool>,
) {
    let mut sessions = tokio::task::JoinSet::new();
    loop {
        tokio::select! {
            _ = stopped.changed() => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => {
                    info!(%peer, model = device.model_name(), "connection opened");
                    let session = device.open_session();
                    sessions.spawn(serve(stream, peer, session, stopped.clone()));
                }
                Err(err) => warn!(%err, "accept failed"),
            },
            Some(_) = sessions.join_next(), if !sessions.is_empty() => {}
        }
    }
    drop(listener);
    sessions.shutdown().await;
    debug!(model = device.model_name(), "emulated scanner stopped");
}

/// One connection: answers requests and streams scans until the peer leaves or we stop.
async fn serve(
    mut stream: TcpStream,
    peer: SocketAddr,
    mut session: Session,
    mut stopped: watch::Receiver<bool>,
) {
    if let Err(err) = stream.set_nodelay(true) {
        debug!(%err, "TCP_NODELAY not set");
    }
    let mut decoder = FrameDecoder::new();
    let mut buf = vec![0u8; READ_CHUNK_BYTES];
    let mut out = Vec::new();
    loop {
        let next_due = session.next_scan_due();
        tokio::select! {
            _ = stopped.changed() => break,
            read = stream.read(&mut buf) => {
                let n = match read {
                    Ok(0) => break,
                    Ok(n) => n,
                    Err(err) => {
                        debug!(%peer, %err, "read failed");
                        break;
                    }
                };
                decoder.push(buf.get(..n).unwrap_or_default());
                while let Some(frame) = decoder.next_frame() {
                    session.handle_frame(&frame, Instant::now(), &mut out);
                }
            }
            _ = sleep_until(next_due), if next_due.is_some() => {
                session.emit_due_scans(Instant::now(), &mut out);
            }
        }
        if !out.is_empty() {
            if let Err(err) = stream.write_all(&out).await {
                debug!(%peer, %err, "write failed");
                break;
            }
            out.clear();
        }
    }
    let stats = decoder.stats();
    info!(%peer, frames = stats.frames, skipped_bytes = stats.bytes_skipped, "connection closed");
}

async fn sleep_until(due: Option<Instant>) {
    if let Some(due) = due {
        tokio::time::sleep_until(tokio::time::Instant::from_std(due)).await;
    }
}
