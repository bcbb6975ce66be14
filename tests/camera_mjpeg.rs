//! The camera as a sensor, over real loopback TCP: the MJPEG client against the emulator's
//! camera server (frames byte for byte, stamps, drops), against hand-written bad servers
//! (errors or unframed bytes, never a panic), and `roadscan record` writing a `/camera`
//! channel whose frames decode as JPEG while the scanner beside it loses nothing.

use std::collections::BTreeSet;
use std::io::{Read, Write};
use std::sync::Arc;
use std::time::{Duration, Instant};

use roadscan::run::reader::{read_run, RunItem};
use roadscan::sensors::camera::{
    CameraUrl, ClientError, ClientOptions, FrameGaps, MjpegStream, NotFrame, Piece,
};
use roadscan::sim::mjpeg_server::{FrameSource, MjpegOptions, MjpegServer};

use crate::record_support::*;

/// UTC of emulator time 0 in these tests: the whole second before the tests began (the
/// recorder takes a camera's stamps as UTC when they lie near its clock).
fn t0_ns() -> u64 {
    static T0: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *T0.get_or_init(|| utc_now_ns() / 1_000_000_000 * 1_000_000_000)
}
const WIDTH: u32 = 64;
const HEIGHT: u32 = 48;

/// A synthetic view at emulator time `t_s`: a gradient that moves with time, encoded as
/// JPEG by the `image` crate (what the client compares against is what this produced).
fn synthetic_jpeg(t_s: f64) -> Result<Vec<u8>, String> {
    let shift = (t_s * 100.0).round() as u32;
    let img = image::RgbImage::from_fn(WIDTH, HEIGHT, |x, y| {
        image::Rgb([((x + shift) * 4) as u8, (y * 5) as u8, (shift % 256) as u8])
    });
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 80)
        .encode_image(&img)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// The emulator time of the frame stamped `stamp_ns` at `rate_hz` (frame k at k / rate).
fn frame_time_s(stamp_ns: u64, rate_hz: f64) -> f64 {
    let k = ((stamp_ns - t0_ns()) as f64 * 1e-9 * rate_hz).round();
    k / rate_hz
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

fn options(rate_hz: f64, start_in: Duration, skip: &[u64]) -> MjpegOptions {
    MjpegOptions {
        rate_hz,
        start: Instant::now() + start_in,
        t0_ns: t0_ns(),
        skip: skip.iter().copied().collect::<BTreeSet<_>>(),
    }
}

async fn frames(url: &str, n: usize) -> Vec<(Vec<u8>, Option<u64>)> {
    let url = CameraUrl::parse(url).unwrap();
    let mut s = MjpegStream::open(&url, ClientOptions::default())
        .await
        .unwrap();
    let mut got = Vec::new();
    while got.len() < n {
        match s.next().await.unwrap().piece {
            Piece::Frame(f) => got.push((f.jpeg, f.timestamp_ns)),
            other => panic!("not a frame: {other:?}"),
        }
    }
    got
}

#[test]
fn emulated_camera_frames_arrive_byte_for_byte_with_their_stamps() {
    let rt = runtime();
    rt.block_on(async {
        let source: Arc<dyn FrameSource> = Arc::new(synthetic_jpeg);
        let rate = 20.0;
        let server = MjpegServer::spawn(
            "127.0.0.1:0".parse().unwrap(),
            source,
            options(rate, Duration::ZERO, &[]),
        )
        .await
        .unwrap();
        let t = Instant::now();
        let got = frames(&server.url(), 10).await;
        let took = t.elapsed().as_secs_f64();
        let period_ns = (1e9 / rate) as u64;
        let first = got[0].1.unwrap();
        for (i, (jpeg, stamp)) in got.iter().enumerate() {
            let stamp = stamp.unwrap();
            // Consecutive frames, one period apart, on the emulator clock.
            assert_eq!(stamp, first + i as u64 * period_ns, "frame {i}");
            let t_s = frame_time_s(stamp, rate);
            assert_eq!(jpeg, &synthetic_jpeg(t_s).unwrap(), "frame {i} at {t_s} s");
            let img = image::load_from_memory_with_format(jpeg, image::ImageFormat::Jpeg).unwrap();
            assert_eq!((img.width(), img.height()), (WIDTH, HEIGHT));
        }
        // Paced: ten frames at 20 Hz take about 0.45…0.5 s after the first is due.
        assert!((0.4..1.5).contains(&took), "{took} s");
        server.shutdown().await;
    });
}

#[test]
fn frames_a_camera_skips_are_counted_exactly() {
    let rt = runtime();
    rt.block_on(async {
        let source: Arc<dyn FrameSource> = Arc::new(synthetic_jpeg);
        let rate = 25.0;
        let skip = [2, 3, 6, 9, 10, 11];
        let server = MjpegServer::spawn(
            "127.0.0.1:0".parse().unwrap(),
            source,
            options(rate, Duration::from_millis(300), &skip),
        )
        .await
        .unwrap();
        let got = frames(&server.url(), 8).await;
        let mut gaps = FrameGaps::new(Some(rate)).unwrap();
        let lost: u64 = got.iter().map(|(_, t)| gaps.observe(t.unwrap())).sum();
        assert_eq!(lost, skip.len() as u64);
        let period_ns = 40_000_000;
        let numbers: Vec<u64> = got
            .iter()
            .map(|(_, t)| (t.unwrap() - t0_ns()) / period_ns)
            .collect();
        assert_eq!(numbers, [0, 1, 4, 5, 7, 8, 12, 13]);
        server.shutdown().await;
    });
}

/// A one-connection server that reads the request and writes `bytes`, then keeps the
/// connection open for `hold` (or closes it).
fn raw_server(bytes: Vec<u8>, hold: Duration) -> (String, std::thread::JoinHandle<()>) {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/stream", l.local_addr().unwrap());
    let t = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let mut req = [0u8; 1024];
        let _ = s.read(&mut req);
        let _ = s.write_all(&bytes);
        std::thread::sleep(hold);
    });
    (url, t)
}

const GOOD_HEAD: &[u8] =
    b"HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;boundary=boundarydonotcross\r\n\r\n";

#[test]
fn bad_servers_give_clear_errors() {
    let rt = runtime();
    rt.block_on(async {
        let cases: [(&[u8], &str); 4] = [
            (b"\x00\x17garbage\xFF\r\n\r\n", "expected a status line"),
            (
                b"HTTP/1.1 404 Not Found\r\n\r\n",
                "HTTP 404 \"Not Found\": expected 200",
            ),
            (
                b"HTTP/1.1 200 OK\r\nContent-Type: text/html\r\n\r\n<html>",
                "Content-Type is \"text/html\": expected multipart/x-mixed-replace",
            ),
            (
                b"HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace\r\n\r\n",
                "has no boundary parameter",
            ),
        ];
        for (bytes, expected) in cases {
            let (url, t) = raw_server(bytes.to_vec(), Duration::ZERO);
            let url = CameraUrl::parse(&url).unwrap();
            let e = MjpegStream::open(&url, ClientOptions::default())
                .await
                .err()
                .unwrap_or_else(|| panic!("{expected}: opened"));
            assert!(e.to_string().contains(expected), "{e}");
            t.join().unwrap();
        }
        // Nobody listening.
        let port = free_port();
        let url = CameraUrl::parse(&format!("http://127.0.0.1:{port}/")).unwrap();
        let e = MjpegStream::open(&url, ClientOptions::default())
            .await
            .err()
            .unwrap();
        assert!(matches!(e, ClientError::Connect { .. }), "{e}");
    });
}

#[test]
fn bad_parts_become_unframed_bytes_and_a_silent_camera_an_error() {
    let good = synthetic_jpeg(0.0).unwrap();
    let mut bytes = GOOD_HEAD.to_vec();
    let part = |ct: &str, body: &[u8], len: usize| {
        let mut p =
            format!("--boundarydonotcross\r\nContent-Type: {ct}\r\nContent-Length: {len}\r\n\r\n")
                .into_bytes();
        p.extend_from_slice(body);
        p.extend_from_slice(b"\r\n");
        p
    };
    bytes.extend(part("text/plain", b"hello", 5));
    bytes.extend(part("image/jpeg", b"\xFF\xD8 not an image", 16));
    bytes.extend(part("image/jpeg", &good, good.len()));
    bytes.extend_from_slice(b"line noise \x00\x01\x02\r\n");
    bytes.extend(part("image/jpeg", &good, good.len()));
    // The last part is cut short: its head says more than follows before the silence.
    let cut = part("image/jpeg", &good[..100], good.len());
    bytes.extend_from_slice(&cut[..cut.len() - 2]);
    let (url, t) = raw_server(bytes, Duration::from_millis(1500));
    let rt = runtime();
    rt.block_on(async {
        let url = CameraUrl::parse(&url).unwrap();
        let opts = ClientOptions {
            connect_timeout: Duration::from_secs(2),
            stall_timeout: Duration::from_millis(500),
        };
        let mut s = MjpegStream::open(&url, opts).await.unwrap();
        let mut seen = Vec::new();
        let end = loop {
            match s.next().await {
                Ok(r) => seen.push(r.piece),
                Err(e) => break e,
            }
        };
        let kinds: Vec<String> = seen
            .iter()
            .map(|p| match p {
                Piece::Frame(f) => {
                    assert_eq!(f.jpeg, good);
                    "frame".to_owned()
                }
                Piece::Unframed { why, .. } => format!("{why:?}"),
            })
            .collect();
        assert_eq!(
            kinds,
            [
                format!("{:?}", NotFrame::ContentType("text/plain".into())),
                format!("{:?}", NotFrame::NotJpeg),
                "frame".to_owned(),
                format!("{:?}", NotFrame::Junk),
                "frame".to_owned(),
            ]
        );
        assert!(matches!(end, ClientError::Stalled { .. }), "{end}");
    });
    t.join().unwrap();
    // The same cut part with the camera closing the connection: the part comes out as
    // truncated bytes, then the stream ends.
    let mut bytes = GOOD_HEAD.to_vec();
    bytes.extend_from_slice(b"--boundarydonotcross\r\nContent-Type: image/jpeg\r\nContent-Length: 999\r\n\r\n\xFF\xD8\xFF");
    let (url, t) = raw_server(bytes, Duration::ZERO);
    rt.block_on(async {
        let url = CameraUrl::parse(&url).unwrap();
        let mut s = MjpegStream::open(&url, ClientOptions::default())
            .await
            .unwrap();
        let first = s.next().await.unwrap().piece;
        assert_eq!(
            first,
            Piece::Unframed {
                bytes: vec![0xFF, 0xD8, 0xFF],
                why: NotFrame::Truncated
            }
        );
        assert!(matches!(s.next().await, Err(ClientError::Closed { .. })));
    });
    t.join().unwrap();
}

/// The emulator's camera in a thread of its own (a runtime beside the recorder process).
struct CameraThread {
    url: String,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl CameraThread {
    fn start(options: MjpegOptions) -> Self {
        let (url_tx, url_rx) = std::sync::mpsc::channel();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            runtime().block_on(async move {
                let source: Arc<dyn FrameSource> = Arc::new(synthetic_jpeg);
                let server = MjpegServer::spawn("127.0.0.1:0".parse().unwrap(), source, options)
                    .await
                    .unwrap();
                url_tx.send(server.url()).unwrap();
                let _ = stopped.await;
                server.shutdown().await;
            });
        });
        let url = url_rx.recv().unwrap();
        Self {
            url,
            stop: Some(stop),
            thread: Some(thread),
        }
    }
}

impl Drop for CameraThread {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[test]
fn the_recorder_writes_camera_frames_and_counts_a_stall_while_the_scanner_records_on() {
    let dir = tmp("camera");
    let port = free_port();
    let _lms = Sim::start(port);
    // 10 Hz from 1.5 s on; frames 10…19 never come: a one-second stall of the stream
    // (shorter than the client's stall timeout, so the link stays up).
    let skip: Vec<u64> = (10..20).collect();
    let camera = CameraThread::start(options(10.0, Duration::from_millis(1500), &skip));
    let survey = survey(&dir, port, None);
    let mut text = std::fs::read_to_string(&survey).unwrap();
    text.push_str(&format!(
        "\n[[camera]]\nname = \"camera\"\nurl = \"{}\"\nrate_hz = 10.0\n\n[calibration.camera]\nwidth_px = {WIDTH}\nheight_px = {HEIGHT}\nfx_px = 50.0\nfy_px = 50.0\ncx_px = 32.0\ncy_px = 24.0\nx_m = 1.2\ny_m = 0.0\nz_m = 2.4\npitch_deg = 12.0\n",
        camera.url
    ));
    std::fs::write(&survey, text).unwrap();
    let out = dir.join("run.mcap");
    let rec = record_cmd(&survey, &out, &dir.join("ctl/c.sock"), 4.5)
        .output()
        .unwrap();
    assert!(
        rec.status.success(),
        "record: {}",
        String::from_utf8_lossy(&rec.stderr)
    );
    drop(camera);
    let info = info_json(&out);
    let cam = channel(&info, "/camera");
    assert_eq!(cam["kind"], "camera");
    assert_eq!(cam["encoding"], "jpeg");
    let n = cam["messages"].as_u64().unwrap();
    // ≈ 4.5 s − 1.5 s before the first frame − 1 s of stall, at 10 Hz.
    assert!((14..=26).contains(&n), "{cam}");
    assert_eq!(cam["lost"], 10, "{cam}");
    // The scanner went on through the camera's stall.
    let lms = channel(&info, "/lms111");
    assert!(lms["messages"].as_u64().unwrap() >= 150, "{lms}");
    assert_eq!(lms["lost"], 0);
    let counters = &info["metadata"]["roadscan.counters"]["camera"];
    let counters: serde_json::Value = serde_json::from_str(counters.as_str().unwrap()).unwrap();
    assert_eq!(counters["lost"], 10, "{counters}");
    assert_eq!(counters["camera"]["dropped"], 10, "{counters}");
    assert_eq!(counters["camera"]["bad_frames"], 0, "{counters}");
    // The survey's intrinsics and mount are the run's calibration of the camera.
    let calibration = info["metadata"]["roadscan.calibration"]["json"]
        .as_str()
        .unwrap();
    let calibration: serde_json::Value = serde_json::from_str(calibration).unwrap();
    let c = &calibration["cameras"]["camera"];
    assert_eq!(
        (c["width_px"].as_u64(), c["fx_px"].as_f64()),
        (Some(64), Some(50.0)),
        "{c}"
    );
    assert_eq!(
        (c["mount"]["x_m"].as_f64(), c["mount"]["pitch_deg"].as_f64()),
        (Some(1.2), Some(12.0)),
        "{c}"
    );

    let mut decoded = 0;
    let mut meta = None;
    read_run(&out, |item| {
        if let RunItem::Message {
            channel,
            data,
            publish_time_ns,
            log_time_ns,
            ..
        } = item
        {
            if channel.topic == "/camera" {
                meta.get_or_insert_with(|| channel.metadata.clone());
                let img =
                    image::load_from_memory_with_format(data, image::ImageFormat::Jpeg).unwrap();
                assert_eq!((img.width(), img.height()), (WIDTH, HEIGHT));
                // Byte for byte the emulator's frame of the stamped exposure time.
                let t_s = frame_time_s(publish_time_ns, 10.0);
                assert_eq!(data, synthetic_jpeg(t_s).unwrap().as_slice(), "{t_s} s");
                assert_ne!(publish_time_ns, log_time_ns);
                decoded += 1;
            }
        }
    })
    .unwrap();
    assert_eq!(decoded, n);
    let meta = meta.unwrap();
    assert_eq!(meta["protocol"], "jpeg");
    assert_eq!(meta["configured_rate_hz"], "10");
    assert_eq!(meta["width_px"], WIDTH.to_string());
    assert_eq!(meta["height_px"], HEIGHT.to_string());
    assert_eq!(meta["source"], camera_url_of(&info));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn camera_url_of(info: &serde_json::Value) -> String {
    let toml = info["metadata"]["roadscan.survey"]["toml"]
        .as_str()
        .unwrap();
    let line = toml.lines().find(|l| l.starts_with("url = ")).unwrap();
    line.trim_start_matches("url = ")
        .trim_matches('"')
        .to_owned()
}

#[test]
fn the_recorder_reopens_a_camera_that_drops_and_counts_the_frames_between() {
    let dir = tmp("camera-drop");
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/?action=stream", l.local_addr().unwrap());
    // Two connections: frames 0…4, the camera goes away; frames 8…12 after the reopening.
    let camera = std::thread::spawn(move || {
        for frames in [0u64..5, 8..13] {
            let (mut s, _) = l.accept().unwrap();
            let mut req = [0u8; 1024];
            let _ = s.read(&mut req);
            s.write_all(
                b"HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=\"--frame\"\r\n\r\n",
            )
            .unwrap();
            for k in frames {
                let jpeg = synthetic_jpeg(k as f64 / 10.0).unwrap();
                let stamp = t0_ns() + k * 100_000_000;
                let head = format!(
                    "--frame\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\nX-Timestamp: {}.{:06}\r\n\r\n",
                    jpeg.len(),
                    stamp / 1_000_000_000,
                    stamp % 1_000_000_000 / 1000
                );
                let _ = s.write_all(head.as_bytes());
                let _ = s.write_all(&jpeg);
                let _ = s.write_all(b"\r\n");
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    });
    let survey = dir.join("survey.toml");
    std::fs::write(
        &survey,
        format!("[[camera]]\nname = \"front\"\nurl = \"{url}\"\nrate_hz = 10\n"),
    )
    .unwrap();
    let out = dir.join("run.mcap");
    let rec = record_cmd(&survey, &out, &dir.join("ctl/c.sock"), 2.5)
        .output()
        .unwrap();
    assert!(
        rec.status.success(),
        "record: {}",
        String::from_utf8_lossy(&rec.stderr)
    );
    camera.join().unwrap();
    let info = info_json(&out);
    let cam = channel(&info, "/front");
    assert_eq!(cam["messages"], 10, "{cam}");
    assert_eq!(cam["lost"], 3, "{cam}");
    let counters = info["metadata"]["roadscan.counters"]["front"]
        .as_str()
        .unwrap();
    let counters: serde_json::Value = serde_json::from_str(counters).unwrap();
    // The camera went away twice: after frame 4, and for good after frame 12.
    assert_eq!(counters["reconnects"], 2, "{counters}");
    assert_eq!(counters["camera"]["dropped"], 3, "{counters}");
    let reopened = info["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["text"] == "camera stream dropped, reopened")
        .unwrap_or_else(|| panic!("{}", info["events"]));
    assert_eq!(reopened["count"], 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_emulated_camera_answers_its_paths_and_refuses_others() {
    let rt = runtime();
    rt.block_on(async {
        let source: Arc<dyn FrameSource> = Arc::new(synthetic_jpeg);
        let server = MjpegServer::spawn(
            "127.0.0.1:0".parse().unwrap(),
            source,
            options(20.0, Duration::ZERO, &[]),
        )
        .await
        .unwrap();
        let base = format!("http://{}", server.local_addr());
        let wrong = CameraUrl::parse(&format!("{base}/video")).unwrap();
        let e = MjpegStream::open(&wrong, ClientOptions::default())
            .await
            .err()
            .unwrap();
        assert!(e.to_string().contains("HTTP 404"), "{e}");
        let got = frames(&format!("{base}/?action=stream"), 1).await;
        assert!(got[0].0.starts_with(&[0xFF, 0xD8]));
        server.shutdown().await;
    });
}

#[test]
fn the_recorder_records_the_live_emulators_rendered_camera() {
    let dir = tmp("camera-sim");
    // urban-street with its camera made small, so an unoptimised build renders 10 Hz.
    let scene = dir.join("scene.toml");
    let mut text = std::fs::read_to_string(format!(
        "{}/samples/scenes/urban-street.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert!(
        text.trim_end().ends_with("[camera]"),
        "the scene's last table is its camera"
    );
    text.push_str("width_px = 64\nheight_px = 48\nfx_px = 45.0\nfy_px = 45.0\n");
    std::fs::write(&scene, text).unwrap();
    let state = dir.join("sim.json");
    let _sim = Sim::scene(&scene, &state);
    let survey = dir.join("survey.toml");
    std::fs::write(
        &survey,
        "[[lms]]\nname = \"lms111\"\nmodel = \"lms111\"\naddress = \"sim\"\nfrequency_hz = 50.0\nresolution_deg = 0.5\n\n\
         [[camera]]\nname = \"camera\"\nurl = \"sim\"\nrate_hz = 10.0\n\n\
         [calibration.camera]\nwidth_px = 64\nheight_px = 48\nfx_px = 45.0\nfy_px = 45.0\n",
    )
    .unwrap();
    let out = dir.join("run.mcap");
    let rec = record_cmd(&survey, &out, &dir.join("ctl/c.sock"), 3.0)
        .arg("--sim-state")
        .arg(&state)
        .output()
        .unwrap();
    assert!(
        rec.status.success(),
        "record: {}",
        String::from_utf8_lossy(&rec.stderr)
    );
    let info = info_json(&out);
    let cam = channel(&info, "/camera");
    assert!(cam["messages"].as_u64().unwrap() >= 20, "{cam}");
    assert_eq!(cam["lost"], 0, "{cam}");
    assert!(channel(&info, "/lms111")["messages"].as_u64().unwrap() >= 100);
    let mut stamps = Vec::new();
    read_run(&out, |item| {
        if let RunItem::Message {
            channel,
            data,
            publish_time_ns,
            ..
        } = item
        {
            if channel.topic == "/camera" {
                let img =
                    image::load_from_memory_with_format(data, image::ImageFormat::Jpeg).unwrap();
                assert_eq!((img.width(), img.height()), (64, 48));
                stamps.push(publish_time_ns);
            }
        }
    })
    .unwrap();
    // Exposures 100 ms apart on the emulator clock (µs in X-Timestamp).
    for w in stamps.windows(2) {
        assert_eq!((w[1] - w[0]) / 1000, 100_000, "{stamps:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
