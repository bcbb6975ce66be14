//! Real SICK captures decode with the values their sidecars establish independently.
//!
//! Fixtures: `tests/data/sick/` (Apache-2.0, see its README and NOTICE).

use std::path::PathBuf;

use roadscan::sensors::lms::{
    Channel, DecoderStats, DeviceState, Dialect, Frame, FrameDecoder, Kind, OutputRange, Reply,
    ScanData, ScanDataConfig, ScanSource, SopasError,
};
use serde_json::Value;

const LMS111: &str = "20210302_lms111";
const LMS511: &str = "20210301_lms511";
const RMS: &str = "20221018_rms_1xxx_ascii_rms2_objects";

struct Capture {
    bin: Vec<u8>,
    index: Value,
    sidecar: Value,
}

fn data_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sick")
        .join(file)
}

fn load(name: &str) -> Capture {
    let read = |suffix: &str| {
        let path = data_path(&format!("{name}{suffix}"));
        std::fs::read(&path).unwrap_or_else(|e| panic!("fixture {} missing: {e}", path.display()))
    };
    Capture {
        bin: read(".sensor2host.bin"),
        index: serde_json::from_slice(&read(".sensor2host.index.json")).unwrap(),
        sidecar: serde_json::from_slice(&read(".sidecar.json")).unwrap(),
    }
}

fn decode_all(bytes: &[u8]) -> (Vec<Frame>, DecoderStats) {
    let mut dec = FrameDecoder::new();
    dec.push(bytes);
    let frames: Vec<Frame> = dec.frames().collect();
    dec.finish();
    (frames, dec.stats())
}

fn u64_of(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not an integer: {v}"))
}

/// Every frame of the index, at its offset and length, with its type and name.
fn check_index(cap: &Capture, frames: &[Frame], stats: &DecoderStats) {
    let entries = cap.index["frames"].as_array().unwrap();
    assert_eq!(frames.len(), entries.len());
    for (f, e) in frames.iter().zip(entries) {
        assert_eq!(f.offset, u64_of(&e["offset"]), "{e}");
        assert_eq!(f.frame_len as u64, u64_of(&e["length"]), "{e}");
        let framing = match f.dialect {
            Dialect::ColaA => "CoLa-A",
            Dialect::ColaB => "CoLa-B",
        };
        assert_eq!(framing, e["framing"].as_str().unwrap());
        let h = roadscan::sensors::lms::split_header(&f.payload, f.dialect).unwrap();
        assert_eq!(h.kind.code(), e["type"].as_str().unwrap());
        assert_eq!(h.name, e["name"].as_str().unwrap());
    }
    assert_eq!(stats.checksum_errors, 0);
    assert_eq!(stats.bytes_skipped, 0);
    assert_eq!(stats.resyncs, 0);
    assert_eq!(stats.frame_bytes, cap.bin.len() as u64);
}

fn replies(frames: &[Frame]) -> Vec<Reply> {
    frames
        .iter()
        .map(|f| {
            Reply::decode(&f.payload, f.dialect)
                .unwrap_or_else(|e| panic!("frame at {}: {e}", f.offset))
        })
        .collect()
}

fn scans(replies: &[Reply]) -> Vec<&ScanData> {
    replies
        .iter()
        .filter_map(|r| match r {
            Reply::Scan {
                source: ScanSource::Stream,
                scan,
            } => Some(scan.as_ref()),
            _ => None,
        })
        .collect()
}

fn check_channel<T: Copy + Into<f64> + Into<u64>>(ch: &Channel<T>, e: &Value) {
    assert_eq!(ch.name_str(), e["name"].as_str().unwrap());
    assert_eq!(
        f64::from(ch.scale_factor),
        e["scale_factor"].as_f64().unwrap()
    );
    assert_eq!(
        f64::from(ch.scale_offset),
        e["scale_offset"].as_f64().unwrap()
    );
    assert_eq!(
        i64::from(ch.start_angle_1e4deg),
        e["start_angle_1e-4deg"].as_i64().unwrap()
    );
    assert_eq!(
        u64::from(ch.angular_step_1e4deg),
        u64_of(&e["angular_step_1e-4deg"])
    );
    assert!((ch.start_angle_deg() - e["start_angle_deg"].as_f64().unwrap()).abs() < 1e-9);
    assert!((ch.angular_step_deg() - e["angular_step_deg"].as_f64().unwrap()).abs() < 1e-9);
    let raw: Vec<u64> = ch.values.iter().map(|&v| v.into()).collect();
    assert_eq!(raw.len() as u64, u64_of(&e["num_data"]));
    let first: Vec<u64> = e["first_values_raw"]
        .as_array()
        .unwrap()
        .iter()
        .map(u64_of)
        .collect();
    let last: Vec<u64> = e["last_values_raw"]
        .as_array()
        .unwrap()
        .iter()
        .map(u64_of)
        .collect();
    assert_eq!(raw[..10], first[..]);
    assert_eq!(raw[raw.len() - 5..], last[..]);
    assert_eq!(raw.iter().sum::<u64>(), u64_of(&e["sum_raw"]));
    assert_eq!(*raw.iter().min().unwrap(), u64_of(&e["min_raw"]));
    assert_eq!(*raw.iter().max().unwrap(), u64_of(&e["max_raw"]));
    assert_eq!(
        raw.iter().filter(|&&v| v == 0).count() as u64,
        u64_of(&e["count_zero"])
    );
}

/// Every field the sidecar gives for its selected telegrams.
fn check_decoded_telegrams(cap: &Capture, frames: &[Frame], replies: &[Reply]) {
    let mut checked = 0;
    for e in cap.sidecar["decoded_telegrams"].as_array().unwrap() {
        let offset = u64_of(&e["byte_offset_in_bin"]);
        let i = frames.iter().position(|f| f.offset == offset).unwrap();
        assert_eq!(frames[i].frame_len as u64, u64_of(&e["frame_length"]));
        assert_eq!(frames[i].payload.len() as u64, u64_of(&e["payload_length"]));
        let Reply::Scan { scan: s, .. } = &replies[i] else {
            panic!("frame at {offset} is not a scan");
        };
        assert_eq!(u64::from(s.version), u64_of(&e["version"]));
        assert_eq!(u64::from(s.device_number), u64_of(&e["device_number"]));
        assert_eq!(u64::from(s.serial_number), u64_of(&e["serial_number"]));
        let bytes = |k: &str| -> Vec<u64> { e[k].as_array().unwrap().iter().map(u64_of).collect() };
        assert_eq!(
            s.device_status.map(u64::from).to_vec(),
            bytes("device_status_bytes")
        );
        assert_eq!(
            s.digital_inputs.map(u64::from).to_vec(),
            bytes("digital_inputs_bytes")
        );
        assert_eq!(
            s.digital_outputs.map(u64::from).to_vec(),
            bytes("digital_outputs_bytes")
        );
        assert_eq!(
            u64::from(s.telegram_counter),
            u64_of(&e["telegram_counter"])
        );
        assert_eq!(u64::from(s.scan_counter), u64_of(&e["scan_counter"]));
        assert_eq!(
            u64::from(s.time_since_startup_us),
            u64_of(&e["time_since_startup_us"])
        );
        assert_eq!(
            u64::from(s.time_of_transmission_us),
            u64_of(&e["time_of_transmission_us"])
        );
        assert_eq!(
            u64::from(s.layer_angle),
            u64_of(&e["reserved_or_layer_angle"])
        );
        assert_eq!(
            u64::from(s.scan_frequency_centihz),
            u64_of(&e["scan_frequency_1e-2Hz"])
        );
        assert_eq!(
            s.scan_frequency_hz(),
            e["scan_frequency_Hz"].as_f64().unwrap()
        );
        assert_eq!(
            u64::from(s.measurement_frequency_100hz),
            u64_of(&e["measurement_frequency_100Hz_units"])
        );
        assert_eq!(
            s.measurement_frequency_hz(),
            e["measurement_frequency_Hz"].as_f64().unwrap()
        );
        assert_eq!(s.encoders.len() as u64, u64_of(&e["num_encoders"]));
        assert_eq!(
            s.channels_16bit.len() as u64,
            u64_of(&e["num_16bit_channels"])
        );
        assert_eq!(
            s.channels_8bit.len() as u64,
            u64_of(&e["num_8bit_channels"])
        );
        for (ch, ec) in s
            .channels_16bit
            .iter()
            .zip(e["channels_16bit"].as_array().unwrap())
        {
            check_channel(ch, ec);
        }
        for (ch, ec) in s
            .channels_8bit
            .iter()
            .zip(e["channels_8bit"].as_array().unwrap())
        {
            check_channel(ch, ec);
        }
        assert_eq!(
            u64::from(s.position.is_some()),
            u64_of(&e["position_block"])
        );
        assert_eq!(
            u64::from(s.device_name.is_some()),
            u64_of(&e["device_name_block"])
        );
        assert_eq!(u64::from(s.comment.is_some()), u64_of(&e["comment_block"]));
        assert_eq!(u64::from(s.event.is_some()), u64_of(&e["event_block"]));
        assert_eq!(u64::from(s.timestamp.is_some()), u64_of(&e["time_block"]));
        let t = s.timestamp.unwrap();
        let et = &e["time"];
        assert_eq!(
            [
                u64::from(t.year),
                u64::from(t.month),
                u64::from(t.day),
                u64::from(t.hour),
                u64::from(t.minute),
                u64::from(t.second),
                u64::from(t.microsecond)
            ],
            ["year", "month", "day", "hour", "minute", "second", "usec"].map(|k| u64_of(&et[k]))
        );
        checked += 1;
    }
    assert!(checked >= 2);
}

/// The summary over all scans: count, counters, status histogram, one scan configuration.
fn check_summary(cap: &Capture, scans: &[&ScanData]) {
    let sum = &cap.sidecar["lmdscandata_summary"];
    assert_eq!(scans.len() as u64, u64_of(&sum["lmdscandata_count"]));
    let first = scans.first().unwrap();
    let last = scans.last().unwrap();
    assert_eq!(
        u64::from(first.telegram_counter),
        u64_of(&sum["telegram_counter_first"])
    );
    assert_eq!(
        u64::from(last.telegram_counter),
        u64_of(&sum["telegram_counter_last"])
    );
    assert_eq!(
        u64::from(first.scan_counter),
        u64_of(&sum["scan_counter_first"])
    );
    assert_eq!(
        u64::from(last.scan_counter),
        u64_of(&sum["scan_counter_last"])
    );
    let steps = scans
        .windows(2)
        .filter(|w| w[1].telegram_counter.wrapping_sub(w[0].telegram_counter) != 1)
        .count();
    assert_eq!(
        steps as u64,
        u64_of(&sum["telegram_counter_steps_not_equal_1"])
    );
    for (pair, count) in sum["device_status_byte_pairs_histogram"]
        .as_object()
        .unwrap()
    {
        let pair: Vec<u8> = serde_json::from_str(pair).unwrap();
        let n = scans
            .iter()
            .filter(|s| s.device_status[..] == pair[..])
            .count();
        assert_eq!(n as u64, u64_of(count), "status {pair:?}");
    }
    let cfgs = sum["distinct_scan_configs"].as_array().unwrap();
    assert_eq!(cfgs.len(), 1);
    let cfg = &cfgs[0];
    for s in scans {
        assert_eq!(
            u64::from(s.scan_frequency_centihz),
            u64_of(&cfg["scan_frequency_1e-2Hz"])
        );
        assert_eq!(
            u64::from(s.measurement_frequency_100hz),
            u64_of(&cfg["measurement_frequency_100Hz_units"])
        );
        assert_eq!(s.encoders.len() as u64, u64_of(&cfg["num_encoders"]));
        assert_eq!(u64::from(s.timestamp.is_some()), u64_of(&cfg["time_block"]));
        check_config_channels(&s.channels_16bit, &cfg["channels_16bit"]);
        check_config_channels(&s.channels_8bit, &cfg["channels_8bit"]);
    }
}

fn check_config_channels<T: Copy + Into<f64>>(chs: &[Channel<T>], e: &Value) {
    let e = e.as_array().unwrap();
    assert_eq!(chs.len(), e.len());
    for (ch, ec) in chs.iter().zip(e) {
        assert_eq!(ch.name_str(), ec[0].as_str().unwrap());
        assert_eq!(f64::from(ch.scale_factor), ec[1].as_f64().unwrap());
        assert_eq!(i64::from(ch.start_angle_1e4deg), ec[2].as_i64().unwrap());
        assert_eq!(u64::from(ch.angular_step_1e4deg), u64_of(&ec[3]));
        assert_eq!(ch.values.len() as u64, u64_of(&ec[4]));
    }
}

/// Each sensor → host answer of the session decodes, and re-encodes to its recorded frame.
fn check_session_answers(cap: &Capture) -> usize {
    let mut n = 0;
    for t in cap.sidecar["session_telegrams"].as_array().unwrap() {
        if t["direction"] != "sensor->host" || t["type"] == "sSN" {
            continue;
        }
        let Some(hex) = t["frame_hex"].as_str() else {
            continue;
        };
        let frame: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let (dialect, payload, _) = roadscan::sensors::lms::split_frame(&frame, 1 << 16).unwrap();
        let reply = Reply::decode(payload, dialect).unwrap();
        let again = roadscan::sensors::lms::encode_frame(dialect, &reply.encode(dialect));
        assert_eq!(again, frame, "{}", t["printable"]);
        n += 1;
    }
    n
}

#[test]
fn lms111_capture_decodes_with_sidecar_values() {
    let cap = load(LMS111);
    let (frames, stats) = decode_all(&cap.bin);
    check_index(&cap, &frames, &stats);
    let replies = replies(&frames);
    let scans = scans(&replies);
    assert!(scans
        .iter()
        .all(|s| s.channels_16bit[0].values.len() == 541));
    check_decoded_telegrams(&cap, &frames, &replies);
    check_summary(&cap, &scans);
    assert!(check_session_answers(&cap) >= 40);
    // Session answers the reference quotes (§4, §10).
    assert!(replies.contains(&Reply::OutputRange(OutputRange {
        sectors: 1,
        angular_step_1e4deg: 5000,
        start_angle_1e4deg: -449997,
        stop_angle_1e4deg: 2249997,
    })));
    assert!(replies.contains(&Reply::FirmwareVersion("V1.80.2  ".into())));
    assert!(replies.contains(&Reply::DeviceState(DeviceState::Busy)));
    assert!(replies.contains(&Reply::ScanDataConfig(ScanDataConfig::default())));
    assert!(replies.contains(&Reply::AccessMode { granted: true }));
    // The first scan, quoted by the data README.
    let d = &scans[0].channels_16bit[0].values;
    assert_eq!(d[..10], [93, 80, 86, 89, 82, 90, 95, 86, 86, 85]);
    assert_eq!(d.iter().map(|&v| u64::from(v)).sum::<u64>(), 462019);
}

#[test]
fn lms511_capture_decodes_with_sidecar_values() {
    let cap = load(LMS511);
    let (frames, stats) = decode_all(&cap.bin);
    check_index(&cap, &frames, &stats);
    let replies = replies(&frames);
    let scans = scans(&replies);
    check_decoded_telegrams(&cap, &frames, &replies);
    check_summary(&cap, &scans);
    assert!(check_session_answers(&cap) >= 30);
    let errors = replies
        .iter()
        .filter(|r| **r == Reply::Error(SopasError::UnknownVariable))
        .count();
    assert_eq!(errors, 18, "18 sFA 3 answers to field030…047");
    assert!(scans
        .iter()
        .all(|s| s.channel_8bit(b"RSSI1").map(|c| c.values.len()) == Some(1141)));
}

#[test]
fn rms_cola_a_capture_frames_all_parse() {
    let cap = load(RMS);
    let (frames, stats) = decode_all(&cap.bin);
    check_index(&cap, &frames, &stats);
    assert!(frames.iter().all(|f| f.dialect == Dialect::ColaA));
    let replies = replies(&frames);
    assert!(replies.contains(&Reply::FirmwareVersion("1.5.1.115R".into())));
    assert!(replies.contains(&Reply::AccessMode { granted: true }));
    assert!(replies.contains(&Reply::Run { ok: true }));
    assert!(replies.contains(&Reply::HostDialectSet));
    assert!(replies.contains(&Reply::DeviceState(DeviceState::Ready)));
    // Each recorded answer text is reproduced by encoding what was decoded.
    for (t, f) in cap.sidecar["session_telegrams"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["direction"] == "sensor->host")
        .zip(&frames)
    {
        let text = t["text"].as_str().unwrap();
        if !text.ends_with("...") {
            assert_eq!(f.payload, text.as_bytes());
        }
        let reply = Reply::decode(&f.payload, Dialect::ColaA).unwrap();
        if !matches!(reply, Reply::Unknown { .. }) {
            assert_eq!(reply.encode(Dialect::ColaA), f.payload, "{text}");
        }
    }
    let unknown_kinds: Vec<Kind> = replies
        .iter()
        .filter_map(|r| match r {
            Reply::Unknown { kind, .. } => Some(*kind),
            _ => None,
        })
        .collect();
    assert!(
        unknown_kinds.contains(&Kind::EventData),
        "sSN LMDradardata passes through"
    );
}

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn push_chunked(dec: &mut FrameDecoder, bytes: &[u8], rng: &mut Rng, out: &mut Vec<Frame>) {
    let mut pos = 0;
    while pos < bytes.len() {
        let n = (1 + rng.below(3000) as usize).min(bytes.len() - pos);
        dec.push(&bytes[pos..pos + n]);
        out.extend(dec.frames());
        pos += n;
    }
}

#[test]
fn rechunked_captures_decode_to_the_same_frames() {
    for name in [LMS111, LMS511, RMS] {
        let cap = load(name);
        let (reference, _) = decode_all(&cap.bin);
        for seed in 1..=4u64 {
            let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut dec = FrameDecoder::new();
            let mut got = Vec::new();
            push_chunked(&mut dec, &cap.bin, &mut rng, &mut got);
            assert_eq!(got, reference, "{name} seed {seed}");
            assert_eq!(dec.stats().bytes_skipped, 0);
        }
    }
}

#[test]
fn garbage_between_frames_is_skipped_and_counted() {
    for name in [LMS111, LMS511, RMS] {
        let cap = load(name);
        let (reference, _) = decode_all(&cap.bin);
        let mut rng = Rng(0xDEAD_BEEF);
        let mut stream = Vec::new();
        let mut garbage_total = 0u64;
        for f in &reference {
            let n = rng.below(40) as usize;
            for _ in 0..n {
                stream.push(rng.next() as u8);
            }
            garbage_total += n as u64;
            let start = f.offset as usize;
            stream.extend_from_slice(&cap.bin[start..start + f.frame_len]);
        }
        let mut dec = FrameDecoder::new();
        let mut got = Vec::new();
        push_chunked(&mut dec, &stream, &mut rng, &mut got);
        dec.finish();
        let payloads: Vec<&[u8]> = got.iter().map(|f| f.payload.as_slice()).collect();
        let expected: Vec<&[u8]> = reference.iter().map(|f| f.payload.as_slice()).collect();
        assert_eq!(payloads, expected, "{name}");
        let st = dec.stats();
        assert_eq!(st.bytes_skipped, garbage_total, "{name}");
        assert_eq!(st.bytes_skipped + st.frame_bytes, stream.len() as u64);
    }
}

#[test]
fn corrupted_frames_are_dropped_and_the_rest_recovered() {
    let cap = load(LMS111);
    let (reference, _) = decode_all(&cap.bin);
    let mut bytes = cap.bin.clone();
    // Flip one payload byte in every 10th frame.
    let mut corrupted = 0;
    for f in reference.iter().step_by(10) {
        let i = f.offset as usize + 8 + f.payload.len() / 2;
        bytes[i] ^= 0x5A;
        corrupted += 1;
    }
    let (frames, stats) = decode_all(&bytes);
    assert_eq!(stats.checksum_errors, corrupted);
    assert_eq!(frames.len(), reference.len() - corrupted as usize);
    assert_eq!(stats.bytes_skipped + stats.frame_bytes, bytes.len() as u64);
}
