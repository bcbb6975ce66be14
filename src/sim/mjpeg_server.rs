//! The emulated camera over HTTP: an MJPEG stream (`multipart/x-mixed-replace`, one JPEG a
//! part with `Content-Length` and `X-Timestamp`, as mjpg-streamer serves it) on a TCP port,
//! one part per frame at the configured rate, paced on the emulator clock.
//!
//! The frames come from a [`FrameSource`]: any function giving the JPEG bytes of the view
//! at an emulator time (the scene renderer, or a test's synthetic image).

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::{debug, info, warn};

use crate::sensors::camera::http::{head_end, MAX_HEAD_BYTES};
use crate::sensors::camera::multipart::format_timestamp;

/// The path the emulated camera serves its stream on.
pub const MJPEG_PATH: &str = "/mjpeg";
/// mjpg-streamer's stream URL (`output_http`'s `?action=stream`), served too, so a survey
/// written for such a camera finds the emulator's.
pub const MJPG_STREAMER_TARGET: &str = "/?action=stream";
/// The multipart boundary of the stream (RFC 2046 §5.1.1 bchars).
pub const BOUNDARY: &str = "roadscanframe";
/// Time a client has to send its request.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);

/// The JPEG image of the camera's view at emulator time `t_s` (s since the emulator began).
pub trait FrameSource: Send + Sync + 'static {
    fn frame_jpeg(&self, t_s: f64) -> Result<Vec<u8>, String>;
}

impl<F> FrameSource for F
where
    F: Fn(f64) -> Result<Vec<u8>, String> + Send + Sync + 'static,
{
    fn frame_jpeg(&self, t_s: f64) -> Result<Vec<u8>, String> {
        self(t_s)
    }
}

/// How the emulated camera streams.
#[derive(Debug, Clone)]
pub struct MjpegOptions {
    pub rate_hz: f64,
    /// The emulator clock: `start` is emulator time 0, which is `t0_ns` UTC.
    pub start: Instant,
    pub t0_ns: u64,
    /// Frame numbers (0 at `start`) the camera leaves out, as a camera dropping frames.
    pub skip: BTreeSet<u64>,
}

impl MjpegOptions {
    fn period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.rate_hz)
    }

    /// The exposure time of frame `k`, UTC ns.
    pub fn stamp_ns(&self, k: u64) -> u64 {
        self.t0_ns + (k as f64 * 1e9 / self.rate_hz).round() as u64
    }

    /// The emulator time of frame `k`, s.
    pub fn time_s(&self, k: u64) -> f64 {
        k as f64 / self.rate_hz
    }

    /// The first frame due at or after `at`.
    fn frame_after(&self, at: Instant) -> u64 {
        (at.saturating_duration_since(self.start).as_secs_f64() * self.rate_hz).ceil() as u64
    }
}

/// A running emulated camera; [`MjpegServer::shutdown`] stops it.
pub struct MjpegServer {
    local_addr: SocketAddr,
    stop: watch::Sender<bool>,
    task: JoinHandle<()>,
}

impl MjpegServer {
    /// Binds `addr` (port 0 picks one) and serves `source` until shut down.
    pub async fn spawn(
        addr: SocketAddr,
        source: Arc<dyn FrameSource>,
        options: MjpegOptions,
    ) -> std::io::Result<Self> {
        if !(options.rate_hz.is_finite() && options.rate_hz > 0.0) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "camera rate {} Hz: expected a positive rate",
                    options.rate_hz
                ),
            ));
        }
        let listener = TcpListener::bind(addr).await?;
        let local_addr = listener.local_addr()?;
        let (stop, stopped) = watch::channel(false);
        info!(%local_addr, rate_hz = options.rate_hz, "emulated camera listening");
        let task = tokio::spawn(accept_loop(listener, source, Arc::new(options), stopped));
        Ok(Self {
            local_addr,
            stop,
            task,
        })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// `http://ADDR/mjpeg`, what a survey's `url` names.
    pub fn url(&self) -> String {
        format!("http://{}{MJPEG_PATH}", self.local_addr)
    }

    /// Closes the listener and every stream, and waits until they are gone.
    pub async fn shutdown(self) {
        let _ = self.stop.send(true);
        if let Err(err) = self.task.await {
            warn!(%err, "camera accept task ended abnormally");
        }
    }
}

async fn accept_loop(
    listener: TcpListener,
    source: Arc<dyn FrameSource>,
    options: Arc<MjpegOptions>,
    mut stopped: watch::Receiver<bool>,
) {
    let mut sessions = tokio::task::JoinSet::new();
    loop {
        tokio::select! {
            _ = stopped.changed() => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => {
                    info!(%peer, "camera stream opened");
                    sessions.spawn(serve(stream, peer, source.clone(), options.clone(), stopped.clone()));
                }
                Err(err) => warn!(%err, "accept failed"),
            },
            Some(_) = sessions.join_next(), if !sessions.is_empty() => {}
        }
    }
    drop(listener);
    sessions.shutdown().await;
}

/// The request's target, once its head is in (`None`: not a GET, or no head in time).
async fn read_request(stream: &mut TcpStream) -> Option<String> {
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    let deadline = tokio::time::Instant::now() + REQUEST_TIMEOUT;
    while head_end(&head).is_none() && head.len() <= MAX_HEAD_BYTES {
        let n = tokio::time::timeout_at(deadline, stream.read(&mut buf))
            .await
            .ok()?
            .ok()?;
        if n == 0 {
            return None;
        }
        head.extend_from_slice(buf.get(..n).unwrap_or_default());
    }
    let text = String::from_utf8_lossy(&head);
    let line = text.lines().next()?;
    let mut words = line.split(' ');
    (words.next()? == "GET").then(|| words.next().unwrap_or("/").to_owned())
}

/// The head of one part (mjpg-streamer's fields: type, length, time stamp).
fn part_head(len: usize, stamp_ns: u64) -> String {
    format!(
        "--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len}\r\nX-Timestamp: {}\r\n\r\n",
        format_timestamp(stamp_ns)
    )
}

async fn serve(
    mut stream: TcpStream,
    peer: SocketAddr,
    source: Arc<dyn FrameSource>,
    options: Arc<MjpegOptions>,
    mut stopped: watch::Receiver<bool>,
) {
    let _ = stream.set_nodelay(true);
    let target = read_request(&mut stream).await;
    let path = target.as_deref().map(|t| t.split('?').next().unwrap_or(t));
    let streamer = target.as_deref() == Some(MJPG_STREAMER_TARGET);
    if path != Some(MJPEG_PATH) && !streamer {
        let body = format!("the camera stream is at {MJPEG_PATH}\r\n");
        let answer = format!(
            "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        );
        let _ = stream.write_all(answer.as_bytes()).await;
        return;
    }
    let head = format!(
        "HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary={BOUNDARY}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n"
    );
    if stream.write_all(head.as_bytes()).await.is_err() {
        return;
    }
    let period = options.period();
    let mut k = options.frame_after(Instant::now());
    let mut sent = 0u64;
    loop {
        let due = options.start + period.mul_f64(k as f64);
        tokio::select! {
            _ = stopped.changed() => break,
            _ = tokio::time::sleep_until(tokio::time::Instant::from_std(due)) => {}
        }
        if options.skip.contains(&k) {
            k += 1;
            continue;
        }
        let t_s = options.time_s(k);
        let src = source.clone();
        let jpeg = match tokio::task::spawn_blocking(move || src.frame_jpeg(t_s)).await {
            Ok(Ok(j)) => j,
            Ok(Err(e)) => {
                warn!(%e, t_s, "camera frame not rendered");
                k += 1;
                continue;
            }
            Err(e) => {
                warn!(%e, "camera renderer failed");
                break;
            }
        };
        let mut part = part_head(jpeg.len(), options.stamp_ns(k)).into_bytes();
        part.extend_from_slice(&jpeg);
        part.extend_from_slice(b"\r\n");
        if let Err(err) = stream.write_all(&part).await {
            debug!(%peer, %err, "camera client gone");
            break;
        }
        sent += 1;
        // A frame rendered later than its period: the ones already past are dropped, as a
        // camera that cannot keep up does (the recorder counts them from the stamps).
        k = (k + 1).max(options.frame_after(Instant::now()).saturating_sub(1));
    }
    info!(%peer, frames = sent, "camera stream closed");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_and_pacing_follow_the_emulator_clock() {
        let start = Instant::now();
        let o = MjpegOptions {
            rate_hz: 10.0,
            start,
            t0_ns: 1_000_000_000_000,
            skip: BTreeSet::new(),
        };
        assert_eq!(o.stamp_ns(0), 1_000_000_000_000);
        assert_eq!(o.stamp_ns(3), 1_000_300_000_000);
        assert_eq!(o.frame_after(start), 0);
        assert_eq!(o.frame_after(start + Duration::from_millis(250)), 3);
        assert_eq!(
            part_head(5, o.stamp_ns(1)),
            "--roadscanframe\r\nContent-Type: image/jpeg\r\nContent-Length: 5\r\nX-Timestamp: 1000.100000\r\n\r\n"
        );
    }
}
