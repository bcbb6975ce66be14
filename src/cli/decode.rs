//! `roadscan decode`: a capture (raw sensor → host bytes, or a Wireshark pcapng/pcap) to JSON
//! lines on stdout, one object per telegram, then a `"type":"summary"` line.
//!
//! Faults never stop the run: a telegram that does not decode prints `{"error":…,"offset":…}`
//! and decoding goes on; framing faults are counted in the summary. Exit 0 once the file was
//! read and held at least one frame; non-zero when it cannot be read, is a malformed capture
//! file, or holds no frame of the format (the error says what was expected).

pub(crate) mod json;

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use serde_json::{json, Map, Value};

use roadscan::capture::{self, Reassembler, StreamStats};
use roadscan::sensors::lms::framing::DEFAULT_MAX_PAYLOAD_BYTES;
use roadscan::sensors::lms::{
    DecoderStats, Dialect, Frame, FrameDecoder, Reply, Request, TelegramError,
};
use roadscan::sensors::nav_decode::{decode_nav_to_json_lines, NavFormat};

/// TCP ports on which SICK scanners serve CoLa [reference §1].
const SICK_PORTS: [u16; 2] = [2111, 2112];

/// What the input file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Detect (for now: SICK LMS, raw or pcapng/pcap).
    Auto,
    /// SICK LMS CoLa-A/CoLa-B telegrams.
    Lms,
    /// NMEA 0183 sentences (GPS).
    Nmea,
    /// u-blox UBX (GPS).
    Ubx,
    /// Xsens MTData2 (IMU).
    Mtdata2,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Capture file: raw sensor→host bytes, or a Wireshark pcapng/pcap.
    pub file: PathBuf,
    /// What the file holds.
    #[arg(long, value_enum, default_value_t = Format::Auto)]
    pub format: Format,
    /// Sensor TCP port to follow in pcapng/pcap files (default: 2111 and 2112).
    #[arg(long)]
    pub port: Option<u16>,
    /// Leave out per-point values (channel `values`, LMS400 distances) for short output.
    #[arg(long)]
    pub no_values: bool,
    /// Largest accepted payload in bytes; longer frames count as faults.
    #[arg(long, default_value_t = DEFAULT_MAX_PAYLOAD_BYTES)]
    pub max_payload: usize,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    // A closed pipe (`roadscan decode … | head`) ends the program quietly in `main`.
    match args.format {
        Format::Auto | Format::Lms => run_lms(&args),
        other => decode_other(other, &args.file),
    }
}

/// NMEA, UBX and MTData2 captures: [`decode_nav_to_json_lines`] prints them.
fn decode_other(format: Format, file: &Path) -> anyhow::Result<ExitCode> {
    let nav = match format {
        Format::Nmea => NavFormat::Nmea,
        Format::Ubx => NavFormat::Ubx,
        Format::Mtdata2 => NavFormat::Mtdata2,
        Format::Auto | Format::Lms => anyhow::bail!("not a navigation format"),
    };
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let summary = decode_nav_to_json_lines(nav, &bytes, &mut out)
        .and_then(|s| out.flush().map(|()| s))
        .context("cannot write to stdout")?;
    if summary.messages == 0 {
        anyhow::bail!(
            "{}: no {} message decoded in {} bytes ({}); is it the right --format?",
            file.display(),
            summary.format,
            bytes.len(),
            match format {
                Format::Nmea => "expected NMEA 0183 sentences: $…*hh lines",
                Format::Ubx =>
                    "expected u-blox UBX frames: 0xB5 0x62, class, id, length, payload, checksum",
                _ => "expected Xsens Xbus frames: 0xFA 0xFF, MID, length, MTData2, checksum",
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Totals over all streams of the file.
#[derive(Debug, Default)]
struct Totals {
    decoder: DecoderStats,
    telegrams: u64,
    decode_errors: u64,
    streams: u64,
    tcp: StreamStats,
}

fn run_lms(args: &Args) -> anyhow::Result<ExitCode> {
    let path = &args.file;
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut totals = Totals::default();
    let values = !args.no_values;
    if capture::is_capture(&bytes) {
        let packets = capture::read_packets(&bytes)
            .with_context(|| format!("cannot read capture {}", path.display()))?;
        let mut reassembler = Reassembler::new();
        let mut skipped_packets = 0u64;
        for p in &packets {
            match capture::parse_segment(p) {
                Ok(seg) => reassembler.add(&seg),
                Err(_) => skipped_packets += 1,
            }
        }
        let wanted = |port: u16| match args.port {
            Some(p) => p == port,
            None => SICK_PORTS.contains(&port),
        };
        let streams: Vec<_> = reassembler
            .finish()
            .into_iter()
            .filter(|s| wanted(s.src.1))
            .collect();
        if streams.is_empty() {
            tracing::warn!(
                "{}: no TCP stream from port {} among {} packets",
                path.display(),
                args.port.map_or("2111/2112".to_owned(), |p| p.to_string()),
                packets.len()
            );
        }
        tracing::info!("{} packets, {} not TCP/IP", packets.len(), skipped_packets);
        for s in streams {
            totals.streams += 1;
            totals.tcp.segments += s.stats.segments;
            totals.tcp.duplicate_bytes += s.stats.duplicate_bytes;
            totals.tcp.gaps += s.stats.gaps;
            totals.tcp.missing_bytes += s.stats.missing_bytes;
            emit(
                &mut out,
                json!({
                    "type": "stream",
                    "src": format!("{}:{}", s.src.0, s.src.1),
                    "dst": format!("{}:{}", s.dst.0, s.dst.1),
                    "bytes": s.bytes.len(),
                    "segments": s.stats.segments,
                    "duplicate_bytes": s.stats.duplicate_bytes,
                    "gaps": s.stats.gaps,
                    "missing_bytes": s.stats.missing_bytes,
                }),
            )?;
            decode_stream(&s.bytes, args.max_payload, values, &mut out, &mut totals)?;
        }
    } else {
        totals.streams = 1;
        decode_stream(&bytes, args.max_payload, values, &mut out, &mut totals)?;
    }
    let d = totals.decoder;
    emit(
        &mut out,
        json!({
            "type": "summary",
            "file": path.display().to_string(),
            "bytes": bytes.len(),
            "streams": totals.streams,
            "frames": d.frames,
            "cola_a_frames": d.cola_a_frames,
            "cola_b_frames": d.cola_b_frames,
            "telegrams": totals.telegrams,
            "decode_errors": totals.decode_errors,
            "checksum_errors": d.checksum_errors,
            "oversize": d.oversize,
            "bad_headers": d.bad_headers,
            "resyncs": d.resyncs,
            "bytes_skipped": d.bytes_skipped,
            "tcp_gaps": totals.tcp.gaps,
            "tcp_missing_bytes": totals.tcp.missing_bytes,
            "tcp_duplicate_bytes": totals.tcp.duplicate_bytes,
        }),
    )?;
    out.flush().context("cannot write to stdout")?;
    if d.frames == 0 {
        anyhow::bail!(
            "{}: no SICK telegram found in {} bytes (expected CoLa-B frames: 02 02 02 02, \
             length, payload, XOR checksum; or CoLa-A: STX … ETX; or a pcapng/pcap capture \
             of ports 2111/2112); --format nmea|ubx|mtdata2 for GPS and IMU captures",
            path.display(),
            bytes.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn emit(out: &mut impl Write, v: Value) -> anyhow::Result<()> {
    serde_json::to_writer(&mut *out, &v).context("cannot write to stdout")?;
    out.write_all(b"\n").context("cannot write to stdout")?;
    Ok(())
}

fn decode_stream(
    bytes: &[u8],
    max_payload: usize,
    values: bool,
    out: &mut impl Write,
    totals: &mut Totals,
) -> anyhow::Result<()> {
    let mut decoder = FrameDecoder::with_max_payload(max_payload);
    decoder.push(bytes);
    while let Some(frame) = decoder.next_frame() {
        let v = telegram_json(&frame, values);
        if v.contains_key("error") {
            totals.decode_errors += 1;
        } else {
            totals.telegrams += 1;
        }
        emit(out, Value::Object(v))?;
    }
    decoder.finish();
    let s = decoder.stats();
    let t = &mut totals.decoder;
    t.frames += s.frames;
    t.cola_a_frames += s.cola_a_frames;
    t.cola_b_frames += s.cola_b_frames;
    t.frame_bytes += s.frame_bytes;
    t.checksum_errors += s.checksum_errors;
    t.oversize += s.oversize;
    t.bad_headers += s.bad_headers;
    t.resyncs += s.resyncs;
    t.bytes_skipped += s.bytes_skipped;
    Ok(())
}

/// Decodes one frame: as an answer, as a request (captures of the other direction), and, for
/// CoLa-B frames, with CoLa-A arguments (the LMS400 speaks ASCII inside CoLa-B frames).
fn telegram_json(frame: &Frame, values: bool) -> Map<String, Value> {
    let mut m = match decode_frame(frame) {
        Ok(Decoded::Reply(r)) => json::reply(&r, values),
        Ok(Decoded::Request(r)) => json::request(&r),
        Err(e) => {
            let mut m = Map::new();
            m.insert("error".into(), json!(e));
            m
        }
    };
    m.insert("offset".into(), json!(frame.offset));
    m.insert("dialect".into(), json!(frame.dialect.name()));
    m
}

enum Decoded {
    Reply(Reply),
    Request(Request),
}

fn decode_frame(frame: &Frame) -> Result<Decoded, String> {
    let dialects: &[Dialect] = match frame.dialect {
        Dialect::ColaB => &[Dialect::ColaB, Dialect::ColaA],
        Dialect::ColaA => &[Dialect::ColaA],
    };
    let mut first_error = None;
    for &dialect in dialects {
        let error = match Reply::decode(&frame.payload, dialect) {
            Ok(r) => return Ok(Decoded::Reply(r)),
            Err(TelegramError::NotAnAnswer { .. }) => {
                match Request::decode(&frame.payload, dialect) {
                    Ok(r) => return Ok(Decoded::Request(r)),
                    Err(e) => e.to_string(),
                }
            }
            Err(e) => e.to_string(),
        };
        first_error.get_or_insert(error);
    }
    Err(first_error.unwrap_or_default())
}
