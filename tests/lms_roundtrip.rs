//! Property tests: encode → decode is the identity for every request, answer, scan (both
//! dialects) and LMS400 frame; the stream decoder survives arbitrary bytes and chunking.

use proptest::collection::vec;
use proptest::prelude::*;

use roadscan::sensors::lms::lms400::Lms400Format;
use roadscan::sensors::lms::{
    encode_frame, Channel, DeviceState, Dialect, Encoder, FrameDecoder, Kind, Lms400Scan,
    OutputRange, Position, Reply, Request, ScanConfig, ScanConfigStatus, ScanData, ScanDataConfig,
    ScanEvent, ScanSource, SopasError, Timestamp,
};

const KNOWN_NAMES: [&str; 17] = [
    "SetAccessMode",
    "EIHstCola",
    "mLMPsetscancfg",
    "LMPscancfg",
    "LMDscandatacfg",
    "LMPoutputRange",
    "mEEwriteall",
    "Run",
    "LMCstartmeas",
    "LMCstopmeas",
    "LMDscandata",
    "DeviceIdent",
    "FirmwareVersion",
    "SCdevicestate",
    "mLRreqdata",
    "mLRstopdata",
    "mSCsetscanconfig",
];

fn dialect() -> impl Strategy<Value = Dialect> {
    prop_oneof![Just(Dialect::ColaA), Just(Dialect::ColaB)]
}

fn name() -> impl Strategy<Value = String> {
    "[A-Za-z][A-Za-z0-9_]{0,15}"
        .prop_filter("not a typed name", |n| !KNOWN_NAMES.contains(&n.as_str()))
}

fn text(max: usize) -> impl Strategy<Value = String> {
    proptest::string::string_regex(&format!("[ -~]{{0,{max}}}")).unwrap()
}

fn finite_f32() -> impl Strategy<Value = f32> {
    any::<u32>()
        .prop_map(f32::from_bits)
        .prop_filter("finite", |f| f.is_finite())
}

fn scan_config() -> impl Strategy<Value = ScanConfig> {
    (
        any::<u32>(),
        any::<u16>(),
        any::<u32>(),
        any::<i32>(),
        any::<i32>(),
    )
        .prop_map(|(f, s, r, a, b)| ScanConfig {
            scan_frequency_centihz: f,
            sectors: s,
            angular_step_1e4deg: r,
            start_angle_1e4deg: a,
            stop_angle_1e4deg: b,
        })
}

fn output_range() -> impl Strategy<Value = OutputRange> {
    (any::<u16>(), any::<u32>(), any::<i32>(), any::<i32>()).prop_map(|(s, r, a, b)| OutputRange {
        sectors: s,
        angular_step_1e4deg: r,
        start_angle_1e4deg: a,
        stop_angle_1e4deg: b,
    })
}

fn scan_data_config() -> impl Strategy<Value = ScanDataConfig> {
    (
        any::<[u8; 2]>(),
        any::<[bool; 2]>(),
        any::<u8>(),
        any::<[u8; 2]>(),
        any::<[bool; 4]>(),
        any::<u16>(),
    )
        .prop_map(
            |(ch, [rem, res], unit, enc, [pos, name, comment, time], rate)| ScanDataConfig {
                output_channel: ch,
                remission: rem,
                remission_16bit: res,
                unit,
                encoder: enc,
                position: pos,
                device_name: name,
                comment,
                time,
                output_rate: rate,
            },
        )
}

fn lms400_format() -> impl Strategy<Value = Lms400Format> {
    prop_oneof![
        Just(Lms400Format::DistanceRemission),
        Just(Lms400Format::Distance),
        Just(Lms400Format::Remission)
    ]
}

fn centi() -> impl Strategy<Value = f64> {
    (-99_999i32..=99_999).prop_map(|n| f64::from(n) / 100.0)
}

/// Bytes biased towards frame structure (STX, ETX, command letters, small lengths); mapped
/// from plain bytes so that generating thousands of them stays cheap.
fn frame_ish_bytes(max_len: usize) -> impl Strategy<Value = Vec<u8>> {
    const STRUCTURE: [u8; 13] = [
        0x02, 0x02, 0x03, b's', b'R', b'A', b'N', b'F', b' ', 0x00, 0x20, 0x21, 0x05,
    ];
    vec(any::<u8>(), 0..max_len).prop_map(|v| {
        v.into_iter()
            .map(|b| {
                if b < 0x68 {
                    STRUCTURE[usize::from(b) % STRUCTURE.len()]
                } else {
                    b
                }
            })
            .collect()
    })
}

fn request() -> impl Strategy<Value = Request> {
    let request_kind = prop_oneof![
        Just(Kind::Read),
        Just(Kind::Write),
        Just(Kind::Method),
        Just(Kind::Event)
    ];
    prop_oneof![
        (any::<u8>(), any::<u32>()).prop_map(|(level, password_hash)| Request::SetAccessMode {
            level,
            password_hash
        }),
        dialect().prop_map(Request::SetHostDialect),
        scan_config().prop_map(Request::SetScanConfig),
        Just(Request::ReadScanConfig),
        Just(Request::ReadScanDataConfig),
        scan_data_config().prop_map(Request::WriteScanDataConfig),
        Just(Request::ReadOutputRange),
        output_range().prop_map(Request::WriteOutputRange),
        Just(Request::WriteEeprom),
        Just(Request::Run),
        Just(Request::StartMeasurement),
        Just(Request::StopMeasurement),
        any::<bool>().prop_map(|enabled| Request::SubscribeScanData { enabled }),
        Just(Request::PollScan),
        Just(Request::ReadDeviceIdent),
        Just(Request::ReadFirmwareVersion),
        Just(Request::ReadDeviceState),
        lms400_format().prop_map(|format| Request::Lms400RequestData { format }),
        Just(Request::Lms400StopData),
        (centi(), centi(), centi(), centi()).prop_map(|(f, r, s, w)| {
            Request::Lms400SetScanConfig {
                frequency_hz: f,
                angular_step_deg: r,
                start_angle_deg: s,
                span_deg: w,
            }
        }),
        (request_kind, name(), vec(any::<u8>(), 0..40))
            .prop_map(|(kind, name, args)| Request::Unknown { kind, name, args }),
    ]
}

fn channel<T: Arbitrary + Clone + std::fmt::Debug>() -> impl Strategy<Value = Channel<T>> {
    (
        "[A-Z0-9]{5}",
        finite_f32(),
        finite_f32(),
        any::<i32>(),
        any::<u16>(),
        vec(any::<T>(), 0..40),
    )
        .prop_map(
            |(name, scale_factor, scale_offset, start, step, values)| Channel {
                name: name.as_bytes().try_into().unwrap(),
                scale_factor,
                scale_offset,
                start_angle_1e4deg: start,
                angular_step_1e4deg: step,
                values,
            },
        )
}

fn scan_data() -> impl Strategy<Value = ScanData> {
    let head = (
        any::<[u16; 2]>(),
        any::<u32>(),
        any::<[u8; 2]>(),
        any::<[u16; 2]>(),
        any::<[u32; 2]>(),
        any::<[[u8; 2]; 2]>(),
        any::<u16>(),
        any::<[u32; 2]>(),
    );
    let position = proptest::option::of((vec(finite_f32(), 6), any::<u8>()).prop_map(
        |(v, rotation_type)| Position {
            x: v[0],
            y: v[1],
            z: v[2],
            x_rotation: v[3],
            y_rotation: v[4],
            z_rotation: v[5],
            rotation_type,
        },
    ));
    let timestamp = proptest::option::of((any::<u16>(), any::<[u8; 5]>(), any::<u32>()).prop_map(
        |(year, b, microsecond)| Timestamp {
            year,
            month: b[0],
            day: b[1],
            hour: b[2],
            minute: b[3],
            second: b[4],
            microsecond,
        },
    ));
    let event = proptest::option::of(
        ("[A-Z]{4}", any::<u32>(), any::<u32>(), any::<i32>()).prop_map(|(t, e, time_us, a)| {
            ScanEvent {
                event_type: t.as_bytes().try_into().unwrap(),
                encoder_position_ticks: e,
                time_us,
                angle_1e4deg: a,
            }
        }),
    );
    let tail = (
        vec(any::<(u32, u16)>(), 0..3),
        vec(channel::<u16>(), 0..3),
        vec(channel::<u8>(), 0..3),
        position,
        proptest::option::of(text(16)),
        proptest::option::of(text(16)),
        timestamp,
        event,
    );
    (head, tail).prop_map(
        |(
            (dn, serial, status, counters, times, io, layer, freqs),
            (enc, c16, c8, position, name, comment, timestamp, event),
        )| ScanData {
            version: dn[0],
            device_number: dn[1],
            serial_number: serial,
            device_status: status,
            telegram_counter: counters[0],
            scan_counter: counters[1],
            time_since_startup_us: times[0],
            time_of_transmission_us: times[1],
            digital_inputs: io[0],
            digital_outputs: io[1],
            layer_angle: layer,
            scan_frequency_centihz: freqs[0],
            measurement_frequency_100hz: freqs[1],
            encoders: enc
                .into_iter()
                .map(|(position_ticks, speed_ticks_per_mm)| Encoder {
                    position_ticks,
                    speed_ticks_per_mm,
                })
                .collect(),
            channels_16bit: c16,
            channels_8bit: c8,
            position,
            device_name: name,
            comment,
            timestamp,
            event,
        },
    )
}

fn lms400_scan() -> impl Strategy<Value = Lms400Scan> {
    (
        lms400_format(),
        any::<[u16; 7]>(),
        any::<i32>(),
        vec(any::<(u16, u8)>(), 0..60),
        any::<[u8; 16]>(),
    )
        .prop_map(|(format, h, start, points, trailer)| Lms400Scan {
            format,
            distance_scaling: h[0],
            start_angle_1e4deg: start,
            angular_step_1e4deg: h[1],
            scan_frequency: h[2],
            remission_scaling: h[3],
            remission_start: h[4],
            remission_end: h[5],
            distances: if format.has_distance() {
                points.iter().map(|p| p.0).collect()
            } else {
                vec![]
            },
            remissions: if format.has_remission() {
                points.iter().map(|p| p.1).collect()
            } else {
                vec![]
            },
            trailer: trailer.to_vec(),
        })
}

fn reply() -> impl Strategy<Value = Reply> {
    let answer_kind = prop_oneof![
        Just(Kind::ReadAnswer),
        Just(Kind::WriteAnswer),
        Just(Kind::MethodAnswer),
        Just(Kind::EventAnswer),
        Just(Kind::EventData)
    ];
    prop_oneof![
        any::<bool>().prop_map(|granted| Reply::AccessMode { granted }),
        Just(Reply::HostDialectSet),
        (any::<u8>(), scan_config()).prop_map(|(s, config)| Reply::ScanConfigSet {
            status: ScanConfigStatus::from_code(s),
            config
        }),
        scan_config().prop_map(Reply::ScanConfig),
        Just(Reply::ScanDataConfigWritten),
        scan_data_config().prop_map(Reply::ScanDataConfig),
        output_range().prop_map(Reply::OutputRange),
        Just(Reply::OutputRangeWritten),
        any::<bool>().prop_map(|ok| Reply::EepromWritten { ok }),
        any::<bool>().prop_map(|ok| Reply::Run { ok }),
        any::<u8>().prop_map(|status| Reply::MeasurementStarted { status }),
        any::<u8>().prop_map(|status| Reply::MeasurementStopped { status }),
        any::<bool>().prop_map(|enabled| Reply::ScanDataSubscription { enabled }),
        (
            prop_oneof![Just(ScanSource::Stream), Just(ScanSource::Poll)],
            scan_data()
        )
            .prop_map(|(source, scan)| Reply::Scan {
                source,
                scan: Box::new(scan)
            }),
        (text(20), text(20)).prop_map(|(name, version)| Reply::DeviceIdent { name, version }),
        text(20).prop_map(Reply::FirmwareVersion),
        any::<u8>().prop_map(|s| Reply::DeviceState(DeviceState::from_code(s))),
        name().prop_map(|name| Reply::MethodAccepted { name }),
        any::<u32>().prop_map(|status| Reply::Lms400DataRequested { status }),
        any::<u32>().prop_map(|status| Reply::Lms400DataStopped { status }),
        any::<[u32; 4]>().prop_map(|v| Reply::Lms400ScanConfigSet {
            status: v[0],
            frequency: v[1],
            resolution: v[2],
            quality: v[3]
        }),
        lms400_scan().prop_map(|s| Reply::Lms400Scan(Box::new(s))),
        // Codes 0x20xx would read as the LMS400's ASCII `sFA <hex>` (see `Reply::decode`).
        (0u16..0x2000).prop_map(|c| Reply::Error(SopasError::from_code(c))),
        (answer_kind, name(), vec(any::<u8>(), 0..40))
            .prop_map(|(kind, name, args)| Reply::Unknown { kind, name, args }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn requests_round_trip(req in request(), d in dialect()) {
        let payload = req.encode(d);
        prop_assert_eq!(Request::decode(&payload, d).unwrap(), req);
    }

    #[test]
    fn replies_round_trip(reply in reply(), d in dialect()) {
        let payload = reply.encode(d);
        prop_assert_eq!(Reply::decode(&payload, d).unwrap(), reply);
    }

    #[test]
    fn scans_round_trip_through_frames(scan in scan_data(), d in dialect()) {
        let frame = encode_frame(d, &scan.encode(d, ScanSource::Stream));
        let mut dec = FrameDecoder::new();
        dec.push(&frame);
        let f = dec.next_frame().unwrap();
        prop_assert_eq!(f.dialect, d);
        let mut back = ScanData::default();
        prop_assert_eq!(back.decode_into(&f.payload, d).unwrap(), ScanSource::Stream);
        prop_assert_eq!(back, scan);
    }

    #[test]
    fn lms400_frames_round_trip(scan in lms400_scan()) {
        prop_assert_eq!(Lms400Scan::decode(&scan.encode()).unwrap(), scan);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Arbitrary bytes in arbitrary chunks: no panic, every byte accounted for, bounded buffer,
    /// and whatever comes out decodes (or errs) without panicking.
    #[test]
    fn stream_decoder_takes_any_bytes(bytes in frame_ish_bytes(4096), cuts in vec(1usize..300, 1..40), max in 16usize..2048) {
        let mut dec = FrameDecoder::with_max_payload(max);
        let mut frames = Vec::new();
        let mut pos = 0;
        for c in cuts.iter().cycle() {
            if pos >= bytes.len() { break; }
            let end = (pos + c).min(bytes.len());
            dec.push(&bytes[pos..end]);
            frames.extend(dec.frames());
            prop_assert!(dec.buffered() <= max + 9 + 1, "buffer {} > bound", dec.buffered());
            pos = end;
        }
        dec.finish();
        let st = dec.stats();
        prop_assert_eq!(st.frames as usize, frames.len());
        prop_assert_eq!(st.frames, st.cola_a_frames + st.cola_b_frames);
        prop_assert_eq!(st.frame_bytes + st.bytes_skipped, bytes.len() as u64);
        for f in &frames {
            prop_assert!(f.payload.len() <= max);
            let _ = Reply::decode(&f.payload, f.dialect);
            let _ = Request::decode(&f.payload, f.dialect);
            let _ = ScanData::decode(&f.payload, f.dialect);
        }
    }

    /// Valid frames between STX-free garbage all come out, in order, in any chunking.
    #[test]
    fn frames_survive_garbage(parts in vec((vec(any::<u8>().prop_filter("no STX", |b| *b != 0x02), 0..50), reply(), dialect()), 1..12), cuts in vec(1usize..500, 1..20)) {
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        let mut garbage = 0u64;
        for (g, reply, d) in &parts {
            stream.extend_from_slice(g);
            garbage += g.len() as u64;
            // CoLa-A frames carry text without 0x02/0x03; LMS400 measurements are CoLa-B only.
            let payload = reply.encode(*d);
            let binary = payload.first() != Some(&b's') || payload.iter().any(|&b| b == 0x02 || b == 0x03);
            let d = if binary { Dialect::ColaB } else { *d };
            stream.extend_from_slice(&encode_frame(d, &payload));
            expected.push(payload);
        }
        let mut dec = FrameDecoder::new();
        let mut got = Vec::new();
        let mut pos = 0;
        for c in cuts.iter().cycle() {
            if pos >= stream.len() { break; }
            let end = (pos + c).min(stream.len());
            dec.push(&stream[pos..end]);
            got.extend(dec.frames().map(|f| f.payload));
            pos = end;
        }
        prop_assert_eq!(got, expected);
        prop_assert_eq!(dec.stats().bytes_skipped, garbage);
    }
}
