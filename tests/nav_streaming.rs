//! Streaming: real NMEA and UBX logs re-chunked at random boundaries and with garbage spliced
//! in between frames decode to the same frames; arbitrary bytes never panic and never grow
//! the buffers past their bound.

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use roadscan::sensors::gps::nmea::{self, framing::MAX_SENTENCE_BYTES, NmeaFrame, NmeaFramer};
use roadscan::sensors::odo::counter_line;
use roadscan::sensors::odo::ubx::{self, framing, UbxFrame, UbxFramer};

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn nmea_logs() -> &'static Vec<Vec<u8>> {
    static LOGS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    LOGS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gpsd-nmea");
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "log"))
            .collect();
        names.sort();
        names.iter().map(|p| std::fs::read(p).unwrap()).collect()
    })
}

fn ubx_logs() -> &'static Vec<Vec<u8>> {
    static LOGS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    LOGS.get_or_init(|| {
        ["ublox-neo-m8l.log", "ublox-neo-m8u.log"]
            .iter()
            .map(|n| read(&format!("tests/data/gpsd-ubx-dr/{n}")))
            .collect()
    })
}

/// Split `bytes` at the given fractions (sorted, deduplicated).
fn chunks<'a>(bytes: &'a [u8], cuts: &[usize]) -> Vec<&'a [u8]> {
    let mut at: Vec<usize> = cuts.iter().map(|c| c % (bytes.len() + 1)).collect();
    at.sort_unstable();
    at.dedup();
    let mut out = Vec::new();
    let mut prev = 0;
    for c in at {
        out.push(&bytes[prev..c]);
        prev = c;
    }
    out.push(&bytes[prev..]);
    out
}

fn nmea_frames(chunks: &[&[u8]]) -> Vec<NmeaFrame> {
    let mut f = NmeaFramer::new();
    let mut out = Vec::new();
    for c in chunks {
        f.push(c);
        while let Some(r) = f.try_read() {
            out.extend(r.ok());
        }
        assert!(f.buffered() <= MAX_SENTENCE_BYTES);
    }
    out.extend(f.finish().and_then(Result::ok));
    out
}

fn ubx_frames(chunks: &[&[u8]]) -> Vec<(u8, u8, Vec<u8>)> {
    let mut f = UbxFramer::new();
    let mut out = Vec::new();
    for c in chunks {
        f.push(c);
        while let Some(r) = f.try_read() {
            out.extend(r.ok().map(|fr: UbxFrame| (fr.class, fr.id, fr.payload)));
        }
        assert!(f.buffered() <= framing::MAX_PAYLOAD_BYTES + 8);
    }
    out
}

/// Insert garbage after the line ends at the chosen positions.
fn splice_nmea(log: &[u8], picks: &[(usize, Vec<u8>)]) -> Vec<u8> {
    let ends: Vec<usize> = log
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .map(|(i, _)| i + 1)
        .collect();
    let mut at: Vec<(usize, &Vec<u8>)> = picks
        .iter()
        .map(|(p, g)| (ends[p % ends.len()], g))
        .collect();
    at.sort_by_key(|(p, _)| *p);
    let mut out = Vec::with_capacity(log.len() + 1024);
    let mut prev = 0;
    for (p, g) in at {
        out.extend_from_slice(&log[prev..p]);
        out.extend_from_slice(g);
        prev = p;
    }
    out.extend_from_slice(&log[prev..]);
    out
}

/// Insert garbage at frame boundaries (end offsets of the frames found in one pass).
fn splice_ubx(log: &[u8], picks: &[(usize, Vec<u8>)]) -> Vec<u8> {
    let mut f = UbxFramer::new();
    f.push(log);
    let ends: Vec<usize> = std::iter::from_fn(|| f.try_read())
        .filter_map(Result::ok)
        .map(|fr| fr.offset as usize + 8 + fr.payload.len())
        .collect();
    let mut at: Vec<(usize, &Vec<u8>)> = picks
        .iter()
        .map(|(p, g)| (ends[p % ends.len()], g))
        .collect();
    at.sort_by_key(|(p, _)| *p);
    let mut out = Vec::new();
    let mut prev = 0;
    for (p, g) in at {
        out.extend_from_slice(&log[prev..p]);
        out.extend_from_slice(g);
        prev = p;
    }
    out.extend_from_slice(&log[prev..]);
    out
}

/// NMEA garbage: anything but a line end or `#` (a `#` at line start makes a comment line,
/// which by design swallows the rest of that line).
fn nmea_garbage() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        any::<u8>().prop_filter("no line end or #", |b| !matches!(b, b'\r' | b'\n' | b'#')),
        1..40,
    )
}

/// UBX garbage: anything but the first sync byte (a false sync with a valid Fletcher
/// checksum would be a real frame).
fn ubx_garbage() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        any::<u8>().prop_filter("no sync", |b| *b != framing::SYNC_1),
        1..40,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn nmea_logs_survive_rechunking_and_garbage(
        cuts in prop::collection::vec(any::<usize>(), 0..200),
        picks in prop::collection::vec((any::<usize>(), nmea_garbage()), 0..20),
    ) {
        for log in nmea_logs() {
            let whole = nmea_frames(&[log]);
            prop_assert!(!whole.is_empty());
            prop_assert_eq!(&nmea_frames(&chunks(log, &cuts)), &whole);
            let dirty = splice_nmea(log, &picks);
            prop_assert_eq!(&nmea_frames(&chunks(&dirty, &cuts)), &whole);
        }
    }

    #[test]
    fn ubx_logs_survive_rechunking_and_garbage(
        cuts in prop::collection::vec(any::<usize>(), 0..300),
        picks in prop::collection::vec((any::<usize>(), ubx_garbage()), 0..30),
    ) {
        for log in ubx_logs() {
            let whole = ubx_frames(&[log]);
            prop_assert!(whole.len() > 100);
            prop_assert_eq!(&ubx_frames(&chunks(log, &cuts)), &whole);
            let dirty = splice_ubx(log, &picks);
            prop_assert_eq!(&ubx_frames(&chunks(&dirty, &cuts)), &whole);
        }
    }
}

/// Byte soup with the patterns that start frames mixed in, so the framers' slow paths run.
fn soup(markers: &'static [&'static [u8]]) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        prop_oneof![
            3 => prop::collection::vec(any::<u8>(), 0..64),
            1 => prop::sample::select(markers).prop_map(|m| m.to_vec()),
        ],
        0..64,
    )
    .prop_map(|parts| parts.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn nmea_arbitrary_bytes_never_panic(
        bytes in soup(&[b"$GPGGA,", b"$GPRMC,1,A,", b"*4", b"\r\n", b"#", b"$PRSODO,1,2,F", b",,,", b"!"]),
        cuts in prop::collection::vec(any::<usize>(), 0..20),
    ) {
        let mut f = NmeaFramer::new();
        for c in chunks(&bytes, &cuts) {
            f.push(c);
            while let Some(r) = f.try_read() {
                if let Ok(frame) = r {
                    if let Ok(s) = nmea::parse(&frame) {
                        let _ = counter_line::from_sentence(&s);
                    }
                }
            }
            prop_assert!(f.buffered() <= MAX_SENTENCE_BYTES);
        }
        let _ = f.finish();
    }

    #[test]
    fn nmea_sentence_decoders_never_panic(body in "[A-Z]{2}(GGA|RMC|VTG|GSA|GSV|GST|ZDA|GLL),[0-9.,NSEWAVMTKN+-]{0,80}") {
        let frame = nmea::framing::check(format!("${body}*{:02X}", nmea::framing::checksum(body.as_bytes())).as_bytes());
        prop_assert!(frame.is_ok());
        let _ = nmea::parse(&frame.unwrap());
    }

    #[test]
    fn ubx_arbitrary_bytes_never_panic(
        bytes in soup(&[&[0xB5, 0x62], &[0xB5, 0x62, 0x10, 0x02, 0x08, 0x00], &[0xB5, 0x62, 0x01, 0x07, 0x5C, 0x00], &[0xB5]]),
        cuts in prop::collection::vec(any::<usize>(), 0..20),
    ) {
        let mut f = UbxFramer::new();
        for c in chunks(&bytes, &cuts) {
            f.push(c);
            while let Some(r) = f.try_read() {
                if let Ok(frame) = r {
                    let _ = ubx::decode(&frame);
                }
            }
            prop_assert!(f.buffered() <= framing::MAX_PAYLOAD_BYTES + 8);
        }
    }

    #[test]
    fn ubx_message_decoders_never_panic_on_checked_frames(
        id in prop::sample::select(vec![(0x10u8, 0x02u8), (0x10, 0x03), (0x01, 0x07), (0x10, 0x10)]),
        payload in prop::collection::vec(any::<u8>(), 0..200),
    ) {
        let bytes = framing::encode(id.0, id.1, &payload);
        let mut f = UbxFramer::new();
        f.push(&bytes);
        let frame = f.try_read().unwrap().unwrap();
        prop_assert_eq!(&frame.payload, &payload);
        let _ = ubx::decode(&frame);
    }
}
