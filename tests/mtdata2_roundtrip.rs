//! MTData2 / Xbus: encode → decode round trips (every precision and frame), a frame built by
//! hand from the Xsens documentation, re-chunking with garbage, and arbitrary bytes.

use proptest::prelude::*;
use roadscan::sensors::imu::mtdata2::{
    self, Mtdata2Packet, XsensUtc, FP1220_SCALE, FP1632_SCALE, VECTOR_QUANTITIES,
};
use roadscan::sensors::imu::xbus::{self, XbusFramer, BUS_ID_MASTER, MID_MTDATA2};
use roadscan::sensors::nav_decode::{decode_nav_to_json_lines, NavFormat};

/// A value exactly representable in the precision selected by `precision` (0–3).
fn real(precision: u16) -> BoxedStrategy<f64> {
    match precision {
        0 => any::<f32>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(f64::from)
            .boxed(),
        1 => any::<i32>()
            .prop_map(|v| f64::from(v) / FP1220_SCALE)
            .boxed(),
        2 => (any::<i16>(), any::<u32>())
            .prop_map(|(i, f)| ((i64::from(i) << 32) | i64::from(f)) as f64 / FP1632_SCALE)
            .boxed(),
        _ => any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .boxed(),
    }
}

fn vector_packet() -> impl Strategy<Value = Mtdata2Packet> {
    (
        prop::sample::select(VECTOR_QUANTITIES.to_vec()),
        prop::sample::select(vec![0u16, 4, 8]),
        0u16..4,
    )
        .prop_flat_map(|((base, _, n), frame, precision)| {
            prop::collection::vec(real(precision), n).prop_map(move |values| {
                Mtdata2Packet::Vector {
                    id: base | frame | precision,
                    values,
                }
            })
        })
}

fn packet() -> impl Strategy<Value = Mtdata2Packet> {
    prop_oneof![
        1 => any::<u16>().prop_map(Mtdata2Packet::PacketCounter),
        1 => any::<u32>().prop_map(Mtdata2Packet::SampleTimeFine),
        1 => any::<u32>().prop_map(Mtdata2Packet::SampleTimeCoarse),
        1 => any::<u8>().prop_map(Mtdata2Packet::StatusByte),
        1 => any::<u32>().prop_map(Mtdata2Packet::StatusWord),
        1 => (any::<u32>(), any::<u16>(), any::<[u8; 6]>()).prop_map(|(ns, year, b)| Mtdata2Packet::UtcTime(XsensUtc {
            nanosecond: ns,
            year,
            month: b[0],
            day: b[1],
            hour: b[2],
            minute: b[3],
            second: b[4],
            flags: b[5],
        })),
        4 => vector_packet(),
        // 0x9990 is no Xsens identifier: passed through as bytes.
        1 => prop::collection::vec(any::<u8>(), 0..32).prop_map(|data| Mtdata2Packet::Unknown { id: 0x9990, data }),
    ]
}

fn decode_stream(chunks: &[&[u8]]) -> Vec<Vec<Mtdata2Packet>> {
    let mut f = XbusFramer::new();
    let mut out = Vec::new();
    for c in chunks {
        f.push(c);
        while let Some(r) = f.try_read() {
            if let Ok(frame) = r {
                out.push(mtdata2::decode(&frame.data).unwrap());
            }
        }
        assert!(f.buffered() <= xbus::MAX_DATA_BYTES + 7);
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn encode_then_decode_is_identity(packets in prop::collection::vec(packet(), 0..12)) {
        let payload = mtdata2::encode(&packets).unwrap();
        prop_assert_eq!(mtdata2::decode(&payload).unwrap(), packets.clone());
        let frame = xbus::encode(BUS_ID_MASTER, MID_MTDATA2, &payload).unwrap();
        prop_assert_eq!(frame.iter().skip(1).fold(0u8, |a, &b| a.wrapping_add(b)), 0);
        prop_assert_eq!(decode_stream(&[&frame]), vec![packets]);
    }

    #[test]
    fn stream_survives_chunking_and_garbage(
        messages in prop::collection::vec(prop::collection::vec(packet(), 1..6), 1..8),
        garbage in prop::collection::vec(prop::collection::vec(any::<u8>().prop_filter("no preamble", |b| *b != xbus::PREAMBLE), 0..20), 8),
        cuts in prop::collection::vec(any::<usize>(), 0..40),
    ) {
        let mut stream = Vec::new();
        for (m, g) in messages.iter().zip(garbage.iter().cycle()) {
            stream.extend_from_slice(g);
            stream.extend(xbus::encode(BUS_ID_MASTER, MID_MTDATA2, &mtdata2::encode(m).unwrap()).unwrap());
        }
        let mut at: Vec<usize> = cuts.iter().map(|c| c % (stream.len() + 1)).collect();
        at.sort_unstable();
        at.dedup();
        let mut chunks = Vec::new();
        let mut prev = 0;
        for c in at {
            chunks.push(&stream[prev..c]);
            prev = c;
        }
        chunks.push(&stream[prev..]);
        prop_assert_eq!(decode_stream(&chunks), messages);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2048)) {
        let _ = mtdata2::decode(&bytes);
        let mut out = Vec::new();
        decode_nav_to_json_lines(NavFormat::Mtdata2, &bytes, &mut out).unwrap();
        let mut framed = xbus::encode(BUS_ID_MASTER, MID_MTDATA2, &bytes).unwrap();
        framed.extend_from_slice(&bytes);
        let mut out = Vec::new();
        decode_nav_to_json_lines(NavFormat::Mtdata2, &framed, &mut out).unwrap();
    }
}

/// An MTData2 message assembled byte by byte from the layout in the Xsens MT Low-Level
/// Communication Protocol documentation (preamble FA, bus ID FF, MID 36, LEN, packets
/// `ID(2) size(1) data`, checksum making Σ BID…CS ≡ 0), checksum worked out by hand.
#[test]
fn hand_built_mtdata2_frame() {
    let bytes: [u8; 32] = [
        0xFA, 0xFF, 0x36, 0x1B, // preamble, bus ID, MID MTData2, LEN 27
        0x10, 0x20, 0x02, 0x12, 0x34, // PacketCounter = 0x1234
        0x10, 0x60, 0x04, 0x00, 0x01, 0x86, 0xA0, // SampleTimeFine = 100000 (10 s at 10 kHz)
        0x80, 0x20, 0x0C, // RateOfTurn, ENU, float32, 12 bytes:
        0x3F, 0x80, 0x00, 0x00, // 1.0
        0x00, 0x00, 0x00, 0x00, // 0.0
        0xBF, 0x80, 0x00, 0x00, // -1.0
        0xF3, // Σ FF…data = 0x60D → CS = 0x100 − 0x0D
    ];
    let mut f = XbusFramer::new();
    f.push(&bytes);
    let frame = f.try_read().unwrap().unwrap();
    assert_eq!(frame.mid, MID_MTDATA2);
    let packets = mtdata2::decode(&frame.data).unwrap();
    assert_eq!(
        packets,
        vec![
            Mtdata2Packet::PacketCounter(0x1234),
            Mtdata2Packet::SampleTimeFine(100_000),
            Mtdata2Packet::Vector {
                id: 0x8020,
                values: vec![1.0, 0.0, -1.0]
            },
        ]
    );
    assert_eq!(
        xbus::encode(BUS_ID_MASTER, MID_MTDATA2, &frame.data).unwrap(),
        bytes
    );
    let mut out = Vec::new();
    let summary = decode_nav_to_json_lines(NavFormat::Mtdata2, &bytes, &mut out).unwrap();
    assert_eq!(summary.messages, 1);
    let first: serde_json::Value =
        serde_json::from_str(String::from_utf8(out).unwrap().lines().next().unwrap()).unwrap();
    assert_eq!(first["packet_counter"], 0x1234);
    assert_eq!(
        first["rate_of_turn_rad_s"],
        serde_json::json!([1.0, 0.0, -1.0])
    );
    assert_eq!(first["rate_of_turn_rad_s_frame"], "ENU");
}
