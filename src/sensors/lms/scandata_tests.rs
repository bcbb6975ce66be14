//! Unit tests of `scandata`.
use super::*;

fn sample() -> ScanData {
    ScanData {
        version: 1,
        device_number: 1,
        serial_number: 18090362,
        device_status: [1, 0],
        telegram_counter: 63336,
        scan_counter: 4,
        time_since_startup_us: 1948810585,
        time_of_transmission_us: 1948813715,
        digital_inputs: [0, 0],
        digital_outputs: [1, 0],
        layer_angle: 0,
        scan_frequency_centihz: 5000,
        measurement_frequency_100hz: 360,
        encoders: vec![Encoder {
            position_ticks: 7,
            speed_ticks_per_mm: 3,
        }],
        channels_16bit: vec![Channel {
            name: *b"DIST1",
            scale_factor: 1.0,
            scale_offset: 0.0,
            start_angle_1e4deg: -450000,
            angular_step_1e4deg: 5000,
            values: vec![93, 80, 86, 0, 65535],
        }],
        channels_8bit: vec![Channel {
            name: *b"RSSI1",
            scale_factor: 1.0,
            scale_offset: 0.0,
            start_angle_1e4deg: -450000,
            angular_step_1e4deg: 5000,
            values: vec![254, 0, 7],
        }],
        position: Some(Position {
            x: 1.5,
            rotation_type: 2,
            ..Position::default()
        }),
        device_name: Some("LMS".into()),
        comment: Some("road scan".into()),
        timestamp: Some(Timestamp {
            year: 1970,
            month: 1,
            day: 1,
            hour: 2,
            minute: 55,
            second: 34,
            microsecond: 889000,
        }),
        event: Some(ScanEvent {
            event_type: *b"FDIN",
            encoder_position_ticks: 1,
            time_us: 2,
            angle_1e4deg: -3,
        }),
    }
}

#[test]
fn round_trips_in_both_dialects() {
    let scan = sample();
    for dialect in [Dialect::ColaA, Dialect::ColaB] {
        for source in [ScanSource::Stream, ScanSource::Poll] {
            let bytes = scan.encode(dialect, source);
            let mut back = ScanData::default();
            assert_eq!(back.decode_into(&bytes, dialect).unwrap(), source);
            assert_eq!(back, scan, "{dialect:?}");
        }
    }
}

#[test]
fn cola_a_layout_matches_sick_examples() {
    let mut scan = sample();
    scan.encoders.clear();
    scan.channels_8bit.clear();
    scan.position = None;
    scan.device_name = None;
    scan.comment = None;
    scan.event = None;
    scan.timestamp = None;
    scan.channels_16bit[0].values = vec![0x5D, 0x50];
    let text = String::from_utf8(scan.encode(Dialect::ColaA, ScanSource::Stream)).unwrap();
    assert_eq!(
        text,
        "sSN LMDscandata 1 1 114097A 1 0 F768 4 74287D59 74288993 0 0 1 0 0 1388 168 0 \
         1 DIST1 3F800000 00000000 FFF92230 1388 2 5D 50 0 0 0 0 0 0"
    );
}

#[test]
fn trailing_bytes_and_truncation_are_errors() {
    let mut bytes = sample().encode(Dialect::ColaB, ScanSource::Stream);
    bytes.push(0);
    assert!(matches!(
        ScanData::decode(&bytes, Dialect::ColaB),
        Err(ScanDataError::Value(ValueError::TrailingBytes {
            count: 1,
            ..
        }))
    ));
    bytes.truncate(bytes.len() - 10);
    assert!(matches!(
        ScanData::decode(&bytes, Dialect::ColaB),
        Err(ScanDataError::Value(ValueError::UnexpectedEnd { .. }))
    ));
    assert!(matches!(
        ScanData::decode(b"sRA LMPscancfg ", Dialect::ColaB),
        Err(ScanDataError::NotScanData { .. })
    ));
}

#[test]
fn decode_into_reuses_and_shrinks() {
    let big = sample();
    let mut small = sample();
    small.channels_8bit.clear();
    small.channels_16bit[0].values.truncate(1);
    let mut s = ScanData::default();
    s.decode_into(
        &big.encode(Dialect::ColaB, ScanSource::Stream),
        Dialect::ColaB,
    )
    .unwrap();
    s.decode_into(
        &small.encode(Dialect::ColaB, ScanSource::Stream),
        Dialect::ColaB,
    )
    .unwrap();
    assert_eq!(s, small);
}
