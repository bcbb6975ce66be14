//! V4L2 capture devices (`/dev/videoN`, cargo feature `v4l2`): a UVC or CSI camera's
//! Motion-JPEG frames recorded byte for byte, like an IP camera's parts.
//!
//! The device is opened and negotiated (MJPG at the calibration's size, the survey's rate)
//! and then read from its own thread through memory-mapped streaming I/O (V4L2 API §3.2,
//! "Streaming I/O (Memory Mapping)"), which hands each frame over as a [`Received`] piece:
//! the same pieces the MJPEG client yields, so the recorder treats both alike.
//!
//! Time: the driver stamps a buffer on `CLOCK_MONOTONIC` (`V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC`,
//! Linux ≥ 3.9); the frame's stamp here is that instant moved onto UTC by the offset between
//! the two clocks read together when the frame is dequeued, so the exposure time (not the
//! dequeue time, 30–100 ms later on a UVC camera) is what the run records. Frames the driver
//! dropped show as gaps in the stamps and in the buffers' sequence numbers.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use thiserror::Error;
use tokio::sync::{mpsc, oneshot};
use v4l::buffer::{Flags, Type};
use v4l::capability::Flags as Caps;
use v4l::io::traits::CaptureStream;
use v4l::video::capture::Parameters;
use v4l::video::Capture;
use v4l::{Device, Format, FourCC};

use super::client::Received;
use super::multipart::{Frame, NotFrame, Piece, JPEG_EOI, JPEG_SOI, MAX_FRAME_BYTES};

/// Motion-JPEG, the pixel format whose buffers are whole JPEG images (V4L2 API §2.14,
/// "Compressed Formats": `V4L2_PIX_FMT_MJPEG`).
pub const MJPG: [u8; 4] = *b"MJPG";
/// Buffers queued to the driver: four lets the thread hand one over while the driver fills
/// the others (a 24 Hz camera then has 160 ms of slack).
const BUFFERS: u32 = 4;
/// A device silent this long is taken for dead, as an IP camera is (`ClientOptions`).
const STALL: Duration = Duration::from_secs(3);
/// Frames waiting for the recorder before the thread blocks (and the driver drops, which the
/// stamps then show).
const QUEUE: usize = 8;

#[derive(Debug, Error)]
pub enum V4l2Error {
    #[error("camera {path}: cannot open: {source}")]
    Open { path: String, source: io::Error },
    #[error("camera {path}: not a V4L2 device (VIDIOC_QUERYCAP: {source})")]
    NotV4l2 { path: String, source: io::Error },
    #[error("camera {path} ({card}): no video capture with streaming I/O")]
    NotCapture { path: String, card: String },
    #[error(
        "camera {path} ({card}): no Motion-JPEG (MJPG) format, it offers {offered}; roadscan \
         records the frames as the camera encodes them"
    )]
    NoMjpeg {
        path: String,
        card: String,
        offered: String,
    },
    #[error(
        "camera {path} ({card}): asked for {want} px, the device gives {got} px; the \
         calibration's intrinsics are for {want}"
    )]
    Size {
        path: String,
        card: String,
        want: String,
        got: String,
    },
    #[error("camera {path}: {what}: {source}")]
    Io {
        path: String,
        what: &'static str,
        source: io::Error,
    },
    #[error("camera {path} gave no frame for {timeout_ms} ms")]
    Stalled { path: String, timeout_ms: u64 },
    #[error("camera {path}: the capture thread ended")]
    Ended { path: String },
}

/// What the survey and the calibration ask of the device; `None` keeps the device's own.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct V4l2Request {
    pub width_px: Option<u32>,
    pub height_px: Option<u32>,
    pub rate_hz: Option<f64>,
}

/// An open, streaming V4L2 camera.
pub struct V4l2Camera {
    path: String,
    card: String,
    frames: mpsc::Receiver<Result<Received, V4l2Error>>,
    stop: Arc<AtomicBool>,
}

impl V4l2Camera {
    /// Opens `path`, negotiates MJPG at the requested size and rate, and starts streaming.
    pub async fn open(path: &str, request: V4l2Request) -> Result<Self, V4l2Error> {
        let (ready_tx, ready_rx) = oneshot::channel();
        let (tx, frames) = mpsc::channel(QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        let thread_stop = Arc::clone(&stop);
        let thread_path = path.to_owned();
        std::thread::Builder::new()
            .name(format!("v4l2 {path}"))
            .spawn(move || capture(&thread_path, request, ready_tx, &tx, &thread_stop))
            .map_err(|source| V4l2Error::Io {
                path: path.to_owned(),
                what: "starting the capture thread",
                source,
            })?;
        let card = ready_rx.await.map_err(|_| V4l2Error::Ended {
            path: path.to_owned(),
        })??;
        Ok(Self {
            path: path.to_owned(),
            card,
            frames,
            stop,
        })
    }

    /// The device, as the recorder's events name it.
    pub fn address(&self) -> String {
        format!("{} ({})", self.path, self.card)
    }

    /// The next frame (or not-a-frame buffer), or why the stream ended.
    pub async fn next(&mut self) -> Result<Received, V4l2Error> {
        match self.frames.recv().await {
            Some(r) => r,
            None => Err(V4l2Error::Ended {
                path: self.path.clone(),
            }),
        }
    }
}

impl Drop for V4l2Camera {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// The capture thread: open, negotiate, report, then hand frames over until told to stop or
/// the receiver is gone.
fn capture(
    path: &str,
    request: V4l2Request,
    ready: oneshot::Sender<Result<String, V4l2Error>>,
    tx: &mpsc::Sender<Result<Received, V4l2Error>>,
    stop: &AtomicBool,
) {
    let (dev, card) = match negotiate(path, request) {
        Ok(d) => d,
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let io_err = |what, source| V4l2Error::Io {
        path: path.to_owned(),
        what,
        source,
    };
    let mut stream = match v4l::io::mmap::Stream::with_buffers(&dev, Type::VideoCapture, BUFFERS) {
        Ok(s) => s,
        Err(e) => {
            let _ = ready.send(Err(io_err("VIDIOC_REQBUFS (memory-mapped buffers)", e)));
            return;
        }
    };
    stream.set_timeout(STALL);
    if ready.send(Ok(card)).is_err() {
        return;
    }
    while !stop.load(Ordering::Relaxed) {
        let item = match stream.next() {
            Ok((buf, meta)) => {
                let used = (meta.bytesused as usize).min(buf.len());
                let stamp = meta
                    .flags
                    .contains(Flags::TIMESTAMP_MONOTONIC)
                    .then(|| monotonic_to_utc_ns(meta.timestamp.sec, meta.timestamp.usec))
                    .flatten();
                Ok(Received {
                    piece: piece_of_buffer(&buf[..used], stamp),
                    at: tokio::time::Instant::now(),
                })
            }
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Err(V4l2Error::Stalled {
                path: path.to_owned(),
                timeout_ms: u64::try_from(STALL.as_millis()).unwrap_or(u64::MAX),
            }),
            Err(e) => Err(io_err("VIDIOC_DQBUF", e)),
        };
        let end = item.is_err();
        if tx.blocking_send(item).is_err() || end {
            return;
        }
    }
}

/// Opens the device and sets MJPG at the requested size and rate; returns it with its card
/// name.
fn negotiate(path: &str, request: V4l2Request) -> Result<(Device, String), V4l2Error> {
    let dev = Device::with_path(path).map_err(|source| V4l2Error::Open {
        path: path.to_owned(),
        source,
    })?;
    let caps = dev.query_caps().map_err(|source| V4l2Error::NotV4l2 {
        path: path.to_owned(),
        source,
    })?;
    let card = caps.card.clone();
    if !caps
        .capabilities
        .contains(Caps::VIDEO_CAPTURE | Caps::STREAMING)
    {
        return Err(V4l2Error::NotCapture {
            path: path.to_owned(),
            card,
        });
    }
    let io_err = |what, source| V4l2Error::Io {
        path: path.to_owned(),
        what,
        source,
    };
    let formats = dev
        .enum_formats()
        .map_err(|e| io_err("VIDIOC_ENUM_FMT", e))?;
    let mjpg = FourCC::new(&MJPG);
    if !formats.iter().any(|f| f.fourcc == mjpg) {
        let offered: Vec<String> = formats.iter().map(|f| f.fourcc.to_string()).collect();
        return Err(V4l2Error::NoMjpeg {
            path: path.to_owned(),
            card,
            offered: if offered.is_empty() {
                "none".into()
            } else {
                offered.join(", ")
            },
        });
    }
    let current = dev.format().map_err(|e| io_err("VIDIOC_G_FMT", e))?;
    let want = (
        request.width_px.unwrap_or(current.width),
        request.height_px.unwrap_or(current.height),
    );
    let got = dev
        .set_format(&Format::new(want.0, want.1, mjpg))
        .map_err(|e| io_err("VIDIOC_S_FMT", e))?;
    if (got.width, got.height) != want || got.fourcc != mjpg {
        return Err(V4l2Error::Size {
            path: path.to_owned(),
            card,
            want: format!("{}×{} MJPG", want.0, want.1),
            got: format!("{}×{} {}", got.width, got.height, got.fourcc),
        });
    }
    if let Some(hz) = request.rate_hz.filter(|hz| hz.is_finite() && *hz >= 1.0) {
        // Frame intervals are fractions (V4L2 API, VIDIOC_S_PARM: timeperframe); a driver
        // that cannot change its rate keeps its own, which the stamps then show.
        let _ = dev.set_params(&Parameters::with_fps(hz.round() as u32));
    }
    Ok((dev, card))
}

/// A dequeued buffer as a piece: a frame when it is a JPEG from SOI to EOI. Zero bytes after
/// the last EOI are the driver's padding of a fixed-size buffer (some UVC cameras report the
/// whole buffer as used), not image data, and are cut.
pub fn piece_of_buffer(bytes: &[u8], timestamp_ns: Option<u64>) -> Piece {
    let end = match bytes.windows(2).rposition(|w| w == JPEG_EOI) {
        Some(i) if bytes[i + 2..].iter().all(|&b| b == 0) => i + 2,
        _ => bytes.len(),
    };
    let jpeg = &bytes[..end];
    if jpeg.len() > MAX_FRAME_BYTES {
        return Piece::Unframed {
            bytes: jpeg.to_vec(),
            why: NotFrame::TooLarge,
        };
    }
    if jpeg.len() >= 4 && jpeg.starts_with(&JPEG_SOI) && jpeg.ends_with(&JPEG_EOI) {
        Piece::Frame(Frame {
            jpeg: jpeg.to_vec(),
            timestamp_ns,
        })
    } else {
        Piece::Unframed {
            bytes: jpeg.to_vec(),
            why: NotFrame::NotJpeg,
        }
    }
}

/// A `CLOCK_MONOTONIC` instant (s, µs) on UTC, ns since the Unix epoch: now's UTC less how
/// long ago the instant was on the monotonic clock. `None` for an instant in the future or
/// before the epoch.
fn monotonic_to_utc_ns(sec: i64, usec: i64) -> Option<u64> {
    let then_ns = i128::from(sec) * 1_000_000_000 + i128::from(usec) * 1_000;
    let mut now = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer and reads nothing.
    if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut now) } != 0 {
        return None;
    }
    let utc_ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .ok()?
        .as_nanos();
    let mono_ns = i128::from(now.tv_sec) * 1_000_000_000 + i128::from(now.tv_nsec);
    shift_onto_utc(then_ns, mono_ns, i128::try_from(utc_ns).ok()?)
}

/// `then_ns` on a clock that reads `clock_now_ns` when UTC reads `utc_now_ns`, on UTC.
fn shift_onto_utc(then_ns: i128, clock_now_ns: i128, utc_now_ns: i128) -> Option<u64> {
    let ago = clock_now_ns - then_ns;
    if ago < 0 {
        return None;
    }
    u64::try_from(utc_now_ns - ago).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg() -> Vec<u8> {
        vec![0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 0x4A, 0x46, 0xFF, 0xD9]
    }

    #[test]
    fn a_buffer_padded_with_zeros_is_the_jpeg_before_them() {
        let mut padded = jpeg();
        padded.extend([0u8; 300]);
        assert_eq!(
            piece_of_buffer(&padded, Some(7)),
            Piece::Frame(Frame {
                jpeg: jpeg(),
                timestamp_ns: Some(7)
            })
        );
        // Anything but zeros after the EOI is not padding: the buffer is not one JPEG.
        let mut tail = jpeg();
        tail.extend([0, 0, 1]);
        assert!(matches!(
            piece_of_buffer(&tail, None),
            Piece::Unframed {
                why: NotFrame::NotJpeg,
                ..
            }
        ));
        assert!(matches!(
            piece_of_buffer(&[0u8; 64], None),
            Piece::Unframed {
                why: NotFrame::NotJpeg,
                ..
            }
        ));
        assert!(matches!(piece_of_buffer(&[], None), Piece::Unframed { .. }));
    }

    #[test]
    fn a_monotonic_stamp_lands_on_utc_by_how_long_ago_it_was() {
        // 40 ms before "now" on a clock that reads 1000 s when UTC reads 1.7e18 ns.
        let now_mono = 1_000_000_000_000;
        let utc = 1_700_000_000_000_000_000;
        assert_eq!(
            shift_onto_utc(now_mono - 40_000_000, now_mono, utc),
            Some(1_700_000_000_000_000_000 - 40_000_000)
        );
        assert_eq!(shift_onto_utc(now_mono + 1, now_mono, utc), None);
        // A real stamp of just now lands within a second of the host's UTC.
        let mut now = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: as in monotonic_to_utc_ns.
        assert_eq!(
            unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut now) },
            0
        );
        let t = monotonic_to_utc_ns(now.tv_sec, now.tv_nsec / 1000).expect("a past instant");
        let host = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        assert!((i128::try_from(host).unwrap_or(0) - i128::from(t)).abs() < 1_000_000_000);
    }

    #[tokio::test]
    async fn a_missing_device_and_a_file_that_is_no_device_are_named() {
        let missing = "/dev/roadscan-no-such-video-device";
        let e = V4l2Camera::open(missing, V4l2Request::default())
            .await
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains(missing) && e.contains("cannot open"), "{e}");
        // /dev/null opens but answers VIDIOC_QUERYCAP with ENOTTY.
        let e = V4l2Camera::open("/dev/null", V4l2Request::default())
            .await
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("/dev/null") && e.contains("not a V4L2 device"),
            "{e}"
        );
    }
}
