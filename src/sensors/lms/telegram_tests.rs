//! Answers from the real LMS111/LMS511/RMS sessions (sidecar `session_telegrams`).

use super::*;
use crate::sensors::lms::framing::{encode_frame, split_frame};

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// Decodes a recorded frame and checks that encoding the result gives the same bytes.
fn check(frame_hex: &str, expected: Reply) {
    let frame = hex(frame_hex);
    let (dialect, payload, _) = split_frame(&frame, 1 << 16).unwrap();
    assert_eq!(Reply::decode(payload, dialect).unwrap(), expected);
    assert_eq!(
        encode_frame(dialect, &expected.encode(dialect)),
        frame,
        "{expected:?}"
    );
}

#[test]
fn real_lms111_answers_byte_for_byte() {
    check(
        "020202020000001373414e205365744163636573734d6f6465200138",
        Reply::AccessMode { granted: true },
    );
    check(
        "020202020000000e735741204549487374436f6c612007",
        Reply::HostDialectSet,
    );
    check(
        "020202020000001f735241204669726d7761726556657273696f6e20000956312e38302e3220205f",
        Reply::FirmwareVersion("V1.80.2  ".into()),
    );
    check(
        "0202020200000013735241205343646576696365737461746520001f",
        Reply::DeviceState(DeviceState::Busy),
    );
    check(
        "0202020200000021735241204c4d506f757470757452616e676520000100001388fff922330022550d86",
        Reply::OutputRange(OutputRange {
            sectors: 1,
            angular_step_1e4deg: 5000,
            start_angle_1e4deg: -449997,
            stop_angle_1e4deg: 2249997,
        }),
    );
    check(
        "0202020200000013735741204c4d506f757470757452616e67652074",
        Reply::OutputRangeWritten,
    );
    check(
        "0202020200000013735741204c4d447363616e64617461636667204d",
        Reply::ScanDataConfigWritten,
    );
    check(
        "0202020200000020735241204c4d447363616e64617461636667200100000000000000000001000149",
        Reply::ScanDataConfig(ScanDataConfig::default()),
    );
    check(
        "020202020000001273414e204c4d4373746172746d656173200044",
        Reply::MeasurementStarted { status: 0 },
    );
    check(
        "020202020000000973414e2052756e200134",
        Reply::Run { ok: true },
    );
    check(
        "0202020200000011734541204c4d447363616e6461746120013c",
        Reply::ScanDataSubscription { enabled: true },
    );
    check(
        "020202020000000f735241204f446f70726820000004563c",
        Reply::Unknown {
            kind: Kind::ReadAnswer,
            name: "ODoprh".into(),
            args: vec![0, 0, 4, 0x56],
        },
    );
}

#[test]
fn real_lms511_answers() {
    check(
        "0202020200000005734641000377",
        Reply::Error(SopasError::UnknownVariable),
    );
    check(
        "0202020200000020735241204c4d447363616e64617461636667200100010000000000000001000148",
        Reply::ScanDataConfig(ScanDataConfig {
            remission: true,
            ..ScanDataConfig::default()
        }),
    );
    check(
        "0202020200000021735241204c4d506f757470757452616e676520000100000683ffff3cb0001c3a90cf",
        Reply::OutputRange(OutputRange {
            sectors: 1,
            angular_step_1e4deg: 1667,
            start_angle_1e4deg: -50000,
            stop_angle_1e4deg: 1850000,
        }),
    );
}

/// The RMS CoLa-A capture (text as recorded).
#[test]
fn real_cola_a_answers() {
    let cases = [
        (
            "sRA SCdevicestate 1",
            Reply::DeviceState(DeviceState::Ready),
        ),
        ("sAN SetAccessMode 1", Reply::AccessMode { granted: true }),
        ("sWA EIHstCola", Reply::HostDialectSet),
        (
            "sRA FirmwareVersion A 1.5.1.115R",
            Reply::FirmwareVersion("1.5.1.115R".into()),
        ),
        ("sAN Run 1", Reply::Run { ok: true }),
        (
            "sEA LMDradardata 1",
            Reply::Unknown {
                kind: Kind::EventAnswer,
                name: "LMDradardata".into(),
                args: b"1".to_vec(),
            },
        ),
    ];
    for (text, expected) in cases {
        let mut frame = vec![0x02];
        frame.extend_from_slice(text.as_bytes());
        frame.push(0x03);
        let (dialect, payload, _) = split_frame(&frame, 1 << 16).unwrap();
        assert_eq!(dialect, Dialect::ColaA);
        assert_eq!(Reply::decode(payload, dialect).unwrap(), expected, "{text}");
        assert_eq!(expected.encode(Dialect::ColaA), text.as_bytes(), "{text}");
    }
}

#[test]
fn cola_a_reference_answers() {
    assert_eq!(
        Reply::decode(
            b"sRA LMPscancfg 1388 1 1388 FFF92230 225510",
            Dialect::ColaA
        )
        .unwrap(),
        Reply::ScanConfig(ScanConfig {
            scan_frequency_centihz: 5000,
            sectors: 1,
            angular_step_1e4deg: 5000,
            start_angle_1e4deg: -450000,
            stop_angle_1e4deg: 2250000,
        })
    );
    let set = Reply::ScanConfigSet {
        status: ScanConfigStatus::Ok,
        config: ScanConfig {
            scan_frequency_centihz: 2500,
            sectors: 1,
            angular_step_1e4deg: 2500,
            start_angle_1e4deg: -450000,
            stop_angle_1e4deg: 2250000,
        },
    };
    assert_eq!(
        set.encode(Dialect::ColaA),
        b"sAN mLMPsetscancfg 0 9C4 1 9C4 FFF92230 225510"
    );
    assert_eq!(
        Reply::decode(&set.encode(Dialect::ColaB), Dialect::ColaB).unwrap(),
        set
    );
    assert_eq!(
        Reply::decode(b"sFA 3", Dialect::ColaA).unwrap(),
        Reply::Error(SopasError::UnknownVariable)
    );
}

#[test]
fn lms400_answers() {
    assert_eq!(
        Reply::decode(b"sMA mLRreqdata", Dialect::ColaB).unwrap(),
        Reply::MethodAccepted {
            name: "mLRreqdata".into()
        }
    );
    assert_eq!(
        Reply::decode(b"sAN mLRreqdata 00000000", Dialect::ColaB).unwrap(),
        Reply::Lms400DataRequested { status: 0 }
    );
    assert_eq!(
        Reply::Lms400DataRequested { status: 0 }.encode(Dialect::ColaB),
        b"sAN mLRreqdata 00000000"
    );
    assert_eq!(
        Reply::decode(b"sFA 3", Dialect::ColaB).unwrap(),
        Reply::Error(SopasError::UnknownVariable)
    );
    assert_eq!(
        Reply::decode(b"sFA\x00\x0A", Dialect::ColaB).unwrap(),
        Reply::Error(SopasError::VariableWriteAccessDenied)
    );
    let set = Reply::decode(b"sAN mSCsetscanconfig 0 1F4 9C4 7", Dialect::ColaB).unwrap();
    assert_eq!(
        set,
        Reply::Lms400ScanConfigSet {
            status: 0,
            frequency: 500,
            resolution: 2500,
            quality: 7
        }
    );
}

#[test]
fn bad_answers_are_errors() {
    assert!(matches!(
        Reply::decode(b"sMN Run", Dialect::ColaB),
        Err(TelegramError::NotAnAnswer { .. })
    ));
    assert!(matches!(
        Reply::decode(b"sAN Run \x02", Dialect::ColaB),
        Err(TelegramError::Value { .. })
    ));
    assert!(matches!(
        Reply::decode(b"sAN Run \x01\x00", Dialect::ColaB),
        Err(TelegramError::Value {
            source: ValueError::TrailingBytes { .. },
            ..
        })
    ));
    assert!(matches!(
        Reply::decode(b"sSN LMDscandata \x00", Dialect::ColaB),
        Err(TelegramError::Scan(_))
    ));
    assert!(matches!(
        Reply::decode(b"", Dialect::ColaB),
        Err(TelegramError::Header(_))
    ));
}
