//! Run files end to end: written by `RunWriter`, read back by our reader and by the
//! independent Python `mcap` package; a copy taken while the writer is still open (what a
//! kill -9 leaves) recovers to everything closed more than a second before.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use roadscan::run::recover::{default_output, recover};
use roadscan::run::schema::{self, Event, EventKind, Protocol, SensorKind};
use roadscan::run::{read_run, ChannelSpec, Envelope, RunItem, RunSpec, RunWriter};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rs-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn spec() -> RunSpec {
    let chan = |name: &str, kind: SensorKind, p: Protocol, hz: f64| ChannelSpec {
        topic: schema::sensor_topic(name),
        encoding: p.encoding().into(),
        metadata: schema::sensor_channel_metadata(kind, p, "test", Some(hz)),
    };
    let mut meta = BTreeMap::new();
    meta.insert("operator".to_owned(), "test".to_owned());
    RunSpec {
        channels: vec![
            chan("lms111", SensorKind::Lms111, Protocol::ColaB, 50.0),
            chan("gps", SensorKind::Gps, Protocol::Nmea, 10.0),
            ChannelSpec {
                topic: schema::EVENTS_TOPIC.into(),
                encoding: schema::JSON_ENCODING.into(),
                metadata: BTreeMap::new(),
            },
        ],
        metadata: vec![(schema::META_OPERATOR.into(), meta)],
        max_bytes: None,
        sync: false,
        clock_chunks: true,
    }
}

const T0_NS: u64 = 1_797_033_600_000_000_000;

/// `seconds` of 50 Hz + 10 Hz messages whose payload names their channel and index.
fn write_messages(w: &RunWriter, seconds: u64) -> BTreeMap<String, u64> {
    let lms = w.channel("/lms111").unwrap();
    let gps = w.channel("/gps").unwrap();
    let tx = w.sender();
    let mut counts = BTreeMap::new();
    for i in 0..seconds * 50 {
        let t = T0_NS + i * 20_000_000;
        tx.record(Envelope {
            channel: lms,
            log_time_ns: t,
            publish_time_ns: i * 20_000,
            data: format!("lms {i}").into_bytes(),
        })
        .unwrap();
        *counts.entry("/lms111".to_owned()).or_insert(0) += 1;
        if i % 5 == 0 {
            tx.record(Envelope {
                channel: gps,
                log_time_ns: t,
                publish_time_ns: t,
                data: format!("$GPZDA,{i}*00\r\n").into_bytes(),
            })
            .unwrap();
            *counts.entry("/gps".to_owned()).or_insert(0) += 1;
        }
    }
    counts
}

fn count_ours(path: &Path) -> (BTreeMap<String, u64>, bool) {
    let mut counts = BTreeMap::new();
    let outcome = read_run(path, |item| {
        if let RunItem::Message { channel, .. } = item {
            *counts.entry(channel.topic.clone()).or_insert(0) += 1;
        }
    })
    .unwrap();
    (counts, outcome.complete)
}

fn count_python(path: &Path) -> BTreeMap<String, u64> {
    let probe = Command::new("python3").args(["-c", "import mcap"]).status();
    assert!(
        matches!(probe, Ok(s) if s.success()),
        "python3 with the `mcap` package is needed (python3 -m pip install mcap; .ci/run installs it)"
    );
    let script = r#"
import sys, json
from mcap.reader import make_reader
counts = {}
with open(sys.argv[1], 'rb') as f:
    for schema, channel, message in make_reader(f).iter_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
print(json.dumps(counts))
"#;
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python mcap failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn run_reads_back_with_python_mcap_and_ours() {
    let dir = tmp("readback");
    let path = dir.join("run.mcap");
    let w = RunWriter::create(&path, spec()).unwrap();
    let mut want = write_messages(&w, 3);
    let ev = w.channel(schema::EVENTS_TOPIC).unwrap();
    let e = Event::new(EventKind::Mark, "bridge").label("bridge_start");
    w.sender()
        .record(Envelope {
            channel: ev,
            log_time_ns: T0_NS + 1,
            publish_time_ns: T0_NS + 1,
            data: serde_json::to_vec(&e).unwrap(),
        })
        .unwrap();
    want.insert(schema::EVENTS_TOPIC.into(), 1);
    let summary = w.finish().unwrap();
    assert_eq!(summary.messages, 3 * 50 + 3 * 10 + 1);
    // Log-time chunking: at most a second of data per chunk.
    assert!(summary.chunks >= 3, "chunks {}", summary.chunks);
    let (ours, complete) = count_ours(&path);
    assert!(complete);
    assert_eq!(ours, want);
    assert_eq!(count_python(&path), want);
    // Never overwritten.
    let again = RunWriter::create(&path, spec());
    assert!(matches!(
        again,
        Err(roadscan::run::WriterError::Exists { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn file_copied_while_open_recovers_all_closed_chunks() {
    let dir = tmp("cut");
    let path = dir.join("run.mcap");
    let w = RunWriter::create(&path, spec()).unwrap();
    let want = write_messages(&w, 2);
    // More than the chunk interval of wall time: the open chunk is closed by the clock.
    std::thread::sleep(Duration::from_millis(1300));
    let cut = dir.join("cut.mcap");
    std::fs::copy(&path, &cut).unwrap();
    // A torn tail as a kill -9 mid-write leaves it.
    let mut bytes = std::fs::read(&cut).unwrap();
    bytes.extend_from_slice(&[0x06, 0x40, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3]);
    std::fs::write(&cut, &bytes).unwrap();
    drop(w);
    let (ours, complete) = count_ours(&cut);
    assert!(!complete);
    assert_eq!(ours, want);
    let out = default_output(&cut);
    assert_eq!(out, dir.join("cut.recovered.mcap"));
    let r = recover(&cut, &out).unwrap();
    assert_eq!(r.messages, 2 * 60);
    assert!(r.cut.is_some());
    let (recovered, complete) = count_ours(&out);
    assert!(complete);
    assert_eq!(recovered, want);
    assert_eq!(count_python(&out), want);
    // The original is untouched, and a second recover refuses to overwrite.
    assert_eq!(std::fs::read(&cut).unwrap(), bytes);
    assert!(recover(&cut, &out).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file written whole (`clock_chunks: false`, the emulator's) is cut into chunks by its log
/// times alone: a writer that waits seconds between messages writes the same bytes as one
/// that does not.
#[test]
fn without_clock_chunks_the_bytes_do_not_depend_on_the_wall_clock() {
    let dir = tmp("noclock");
    let write = |name: &str, pause: Duration| {
        let path = dir.join(name);
        let mut s = spec();
        s.clock_chunks = false;
        let w = RunWriter::create(&path, s).unwrap();
        let lms = w.channel("/lms111").unwrap();
        let tx = w.sender();
        for i in 0..4u64 {
            tx.record(Envelope {
                channel: lms,
                // Four messages within one chunk interval of log time.
                log_time_ns: T0_NS + i * 100_000_000,
                publish_time_ns: 0,
                data: vec![i as u8; 64],
            })
            .unwrap();
            std::thread::sleep(pause);
        }
        let summary = w.finish().unwrap();
        (std::fs::read(&path).unwrap(), summary.chunks)
    };
    let (fast, fast_chunks) = write("fast.mcap", Duration::ZERO);
    // Longer than the chunk interval of wall time between messages.
    let (slow, slow_chunks) = write("slow.mcap", Duration::from_millis(1100));
    assert_eq!((fast_chunks, slow_chunks), (1, 1));
    assert!(fast == slow, "a slow writer wrote other bytes");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn size_limit_closes_the_run_whole() {
    let dir = tmp("limit");
    let path = dir.join("run.mcap");
    let mut s = spec();
    s.max_bytes = Some(2_000);
    let w = RunWriter::create(&path, s).unwrap();
    let tx = w.sender();
    let lms = w.channel("/lms111").unwrap();
    let mut sent = 0u64;
    for i in 0..20_000u64 {
        let env = Envelope {
            channel: lms,
            log_time_ns: T0_NS + i * 20_000_000,
            publish_time_ns: 0,
            data: vec![(i % 251) as u8; 200],
        };
        if tx.record(env).is_err() {
            break;
        }
        sent += 1;
    }
    assert!(sent < 20_000, "the writer never stopped");
    let err = w.finish().unwrap_err().to_string();
    assert!(err.contains("size limit"), "{err}");
    let (ours, complete) = count_ours(&path);
    assert!(complete, "closed whole at the limit");
    assert!(ours["/lms111"] > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
