//! Emulated device answers, checked against the byte vectors and values of the reference
//! sheet (real LMS111 capture) and the device rules in the module doc.

use std::time::Duration;

use super::*;
use crate::sensors::lms::command::{
    AUTHORIZED_CLIENT_HASH, LEVEL_AUTHORIZED_CLIENT, LEVEL_SERVICE, SERVICE_HASH,
};
use crate::sensors::lms::framing::{encode_frame, FrameDecoder};
use crate::sensors::lms::lms400::Lms400Scan;
use crate::sim::config::ScannerModel;
use crate::sim::lms_state::remission_u8;
use crate::sim::lms_telegrams::utc_timestamp;
use crate::sim::slice::FlatRoad;
use std::time::SystemTime;

fn lms(model: ScannerModel) -> (Arc<EmulatedLms>, Instant) {
    let boot = Instant::now();
    let config = ScannerConfig::new(model, "127.0.0.1:0".parse().unwrap());
    let lms = Arc::new(EmulatedLms::new(
        &config,
        FlatRoad::default().slice(),
        1,
        boot,
    ));
    (lms, boot)
}

/// Sends one framed payload; returns the framed answers split into (dialect, payload).
fn ask(
    session: &mut Session,
    framing: Dialect,
    payload: &[u8],
    now: Instant,
) -> Vec<(Dialect, Vec<u8>)> {
    let mut out = Vec::new();
    let mut dec = FrameDecoder::new();
    dec.push(&encode_frame(framing, payload));
    let frame = dec.next_frame().unwrap();
    session.handle_frame(&frame, now, &mut out);
    frames(&out)
}

fn frames(bytes: &[u8]) -> Vec<(Dialect, Vec<u8>)> {
    let mut dec = FrameDecoder::new();
    dec.push(bytes);
    dec.frames().map(|f| (f.dialect, f.payload)).collect()
}

/// Wakes the session every 0.7 ms (a late, jittery timer) until `span` has passed.
fn run_for(session: &mut Session, start: Instant, span: Duration) -> Vec<(Dialect, Vec<u8>)> {
    let mut out = Vec::new();
    let mut now = start;
    while now < start + span {
        session.emit_due_scans(now, &mut out);
        now += Duration::from_micros(700);
    }
    frames(&out)
}

fn request(session: &mut Session, dialect: Dialect, req: &Request, now: Instant) -> Vec<Reply> {
    // The LMS400 speaks ASCII arguments inside any framing (reference §8).
    let args = if session.lms.model == Model::Lms400 {
        Dialect::ColaA
    } else {
        dialect
    };
    let answers = ask(session, dialect, &req.encode(args), now);
    answers
        .iter()
        .map(|(_, p)| Reply::decode(p, args).unwrap())
        .collect()
}

fn login(session: &mut Session, now: Instant) {
    let req = Request::SetAccessMode {
        level: LEVEL_AUTHORIZED_CLIENT,
        password_hash: AUTHORIZED_CLIENT_HASH,
    };
    assert_eq!(
        request(session, Dialect::ColaB, &req, now),
        [Reply::AccessMode { granted: true }]
    );
}

#[test]
fn login_answers_the_reference_bytes_and_a_wrong_password_gets_0() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    // Reference §2 (real LMS111): `sMN SetAccessMode 03 F4724744` → `sAN SetAccessMode 01`.
    let mut payload = b"sMN SetAccessMode ".to_vec();
    payload.extend_from_slice(&[0x03, 0xF4, 0x72, 0x47, 0x44]);
    let mut out = Vec::new();
    let mut dec = FrameDecoder::new();
    dec.push(&encode_frame(Dialect::ColaB, &payload));
    s.handle_frame(&dec.next_frame().unwrap(), boot, &mut out);
    let expected: Vec<u8> = [
        &[2, 2, 2, 2, 0, 0, 0, 0x13][..],
        b"sAN SetAccessMode ",
        &[0x01, 0x38],
    ]
    .concat();
    assert_eq!(out, expected);
    let wrong = Request::SetAccessMode {
        level: 3,
        password_hash: 0x1234_5678,
    };
    assert_eq!(
        request(&mut s, Dialect::ColaB, &wrong, boot),
        [Reply::AccessMode { granted: false }]
    );
}

#[test]
fn configuration_before_login_is_refused_with_the_access_codes() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    let cfg = Request::SetScanConfig(ScanConfig {
        scan_frequency_centihz: 2500,
        angular_step_1e4deg: 2500,
        ..lms_state::LMS111_DEFAULT_SCAN
    });
    // CoLa-B `sFA` + u16 code 1, no space (reference §2).
    assert_eq!(
        ask(&mut s, Dialect::ColaB, &cfg.encode(Dialect::ColaB), boot),
        [(Dialect::ColaB, b"sFA\x00\x01".to_vec())]
    );
    assert_eq!(
        ask(&mut s, Dialect::ColaA, &cfg.encode(Dialect::ColaA), boot),
        [(Dialect::ColaA, b"sFA 1".to_vec())]
    );
    let write = Request::WriteOutputRange(lms_state::full_output(&lms_state::LMS111_DEFAULT_SCAN));
    assert_eq!(
        request(&mut s, Dialect::ColaB, &write, boot),
        [Reply::Error(SopasError::VariableWriteAccessDenied)]
    );
    assert_eq!(lms.scan_config(), lms_state::LMS111_DEFAULT_SCAN);
}

#[test]
fn scan_config_status_codes_follow_the_table() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    login(&mut s, boot);
    let set = |f: u32, r: u32| {
        Request::SetScanConfig(ScanConfig {
            scan_frequency_centihz: f,
            angular_step_1e4deg: r,
            ..lms_state::LMS111_DEFAULT_SCAN
        })
    };
    let cases = [
        (5000, 2500, ScanConfigStatus::ResolutionError),
        (3000, 2500, ScanConfigStatus::FrequencyError),
        (3000, 3000, ScanConfigStatus::FrequencyAndResolutionError),
        (2500, 2500, ScanConfigStatus::Ok),
    ];
    for (f, r, status) in cases {
        let req = set(f, r);
        let Request::SetScanConfig(cfg) = req else {
            unreachable!()
        };
        assert_eq!(
            request(&mut s, Dialect::ColaB, &req, boot),
            [Reply::ScanConfigSet {
                status,
                config: cfg
            }],
            "{f}/{r}"
        );
    }
    let wide = Request::SetScanConfig(ScanConfig {
        start_angle_1e4deg: -500_000,
        ..lms_state::LMS111_DEFAULT_SCAN
    });
    assert!(matches!(
        request(&mut s, Dialect::ColaB, &wide, boot)[..],
        [Reply::ScanConfigSet {
            status: ScanConfigStatus::ScanAreaError,
            ..
        }]
    ));
    assert_eq!(lms.scan_config().scan_frequency_centihz, 2500);
}

#[test]
fn cola_a_read_of_the_default_scan_config_matches_the_reference_text() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    // Reference §4: `sRA LMPscancfg 1388 1 1388 FFF92230 225510`.
    assert_eq!(
        ask(&mut s, Dialect::ColaA, b"sRN LMPscancfg", boot),
        [(
            Dialect::ColaA,
            b"sRA LMPscancfg 1388 1 1388 FFF92230 225510".to_vec()
        )]
    );
    assert_eq!(
        ask(&mut s, Dialect::ColaA, b"sRN NoSuchVar", boot),
        [(Dialect::ColaA, b"sFA 3".to_vec())]
    );
    assert_eq!(
        ask(&mut s, Dialect::ColaA, b"sMN NoSuchMethod", boot),
        [(Dialect::ColaA, b"sFA 2".to_vec())]
    );
    assert_eq!(
        ask(&mut s, Dialect::ColaA, b"sEN NoSuchEvent 1", boot),
        [(Dialect::ColaA, b"sFA F".to_vec())]
    );
}

#[test]
fn streaming_is_paced_and_counted_and_honours_eihstcola() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    login(&mut s, boot);
    let to_a = Request::SetHostDialect(Dialect::ColaA);
    assert_eq!(
        request(&mut s, Dialect::ColaB, &to_a, boot),
        [Reply::HostDialectSet]
    );
    request(
        &mut s,
        Dialect::ColaB,
        &Request::SubscribeScanData { enabled: true },
        boot,
    );
    // Logged in: the LMS1xx sends nothing until Run.
    assert_eq!(s.next_scan_due(), None);
    assert_eq!(
        request(&mut s, Dialect::ColaB, &Request::Run, boot),
        [Reply::Run { ok: true }]
    );
    let sent = run_for(&mut s, boot, Duration::from_secs(1));
    // 50 Hz default: scans due at 0, 20, …, 980 ms → 50 scans in the first second.
    assert_eq!(sent.len(), 50);
    for (i, (dialect, payload)) in sent.iter().enumerate() {
        assert_eq!(*dialect, Dialect::ColaA, "EIHstCola 0 was asked");
        let Reply::Scan { scan, .. } = Reply::decode(payload, Dialect::ColaA).unwrap() else {
            panic!()
        };
        assert_eq!(usize::from(scan.telegram_counter), i);
        assert_eq!(scan.channel_16bit(b"DIST1").unwrap().values.len(), 541);
        assert_eq!(scan.time_since_startup_us, (i as u32) * 20_000);
        assert_eq!(
            scan.measurement_frequency_100hz, 360,
            "reference §3: 36 kHz at 50 Hz/0.5°"
        );
    }
}

#[test]
fn lms400_accepts_then_answers_and_streams_legacy_frames() {
    let (lms, boot) = lms(ScannerModel::Lms400);
    let mut s = lms.open_session();
    let login = Request::SetAccessMode {
        level: LEVEL_SERVICE,
        password_hash: SERVICE_HASH,
    };
    let answers = request(&mut s, Dialect::ColaB, &login, boot);
    assert_eq!(
        answers,
        [
            Reply::MethodAccepted {
                name: "SetAccessMode".into()
            },
            Reply::AccessMode { granted: true }
        ]
    );
    let cfg = Request::Lms400SetScanConfig {
        frequency_hz: 500.0,
        angular_step_deg: 0.3636,
        start_angle_deg: 55.0,
        span_deg: 70.0,
    };
    let answers = request(&mut s, Dialect::ColaB, &cfg, boot);
    // Sent with two decimals (+0.36), applied as such.
    assert_eq!(
        answers[1],
        Reply::Lms400ScanConfigSet {
            status: 0,
            frequency: 50_000,
            resolution: 3600,
            quality: 5
        }
    );
    let start = Request::Lms400RequestData {
        format: Lms400Format::DistanceRemission,
    };
    assert_eq!(
        request(&mut s, Dialect::ColaB, &start, boot)[1],
        Reply::Lms400DataRequested { status: 0 }
    );
    let sent = run_for(&mut s, boot, Duration::from_millis(100));
    assert_eq!(sent.len(), 50, "500 Hz → 50 frames in 100 ms");
    for (i, (dialect, payload)) in sent.iter().enumerate() {
        assert_eq!(*dialect, Dialect::ColaB);
        let scan = Lms400Scan::decode(payload).unwrap();
        assert_eq!(usize::from(scan.scan_counter()), i);
        // 70° / 0.36° = 194.4 → 195 beams, all on the road within 0.7–3 m.
        assert_eq!(scan.distances.len(), 195);
        assert!(scan.distances.iter().all(|&d| (700..=3000).contains(&d)));
    }
    // LMS1xx commands are unknown to the LMS400.
    assert_eq!(
        request(&mut s, Dialect::ColaB, &Request::ReadScanConfig, boot),
        [Reply::Error(SopasError::UnknownVariable)]
    );
}

#[test]
fn utc_timestamp_of_a_known_instant() {
    // 2021-03-02 12:34:56.789 UTC = 1614688496.789 s after the epoch.
    let t = SystemTime::UNIX_EPOCH + Duration::from_millis(1_614_688_496_789);
    let ts = utc_timestamp(t);
    assert_eq!(
        (ts.year, ts.month, ts.day, ts.hour, ts.minute, ts.second),
        (2021, 3, 2, 12, 34, 56)
    );
    assert_eq!(ts.microsecond, 789_000);
}

#[test]
fn remission_when_enabled_is_high_on_painted_lines_and_low_on_asphalt() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    login(&mut s, boot);
    let with_rssi = crate::sensors::lms::config::ScanDataConfig {
        remission: true,
        ..Default::default()
    };
    assert_eq!(
        request(
            &mut s,
            Dialect::ColaB,
            &Request::WriteScanDataConfig(with_rssi),
            boot
        ),
        [Reply::ScanDataConfigWritten]
    );
    let [Reply::Scan { scan, .. }] = &request(&mut s, Dialect::ColaB, &Request::PollScan, boot)[..]
    else {
        panic!("no scan")
    };
    let rssi = scan.channel_8bit(b"RSSI1").expect("RSSI1 8-bit channel");
    let dist = scan.channel_16bit(b"DIST1").unwrap();
    assert_eq!(rssi.values.len(), dist.values.len());
    // Scanner at y = 0, 2.3 m up; the centre line (y = 0) is straight down, outside the
    // −45…225° field. The edge line at y = −3.5 m is seen at atan2(−2.3, −3.5) = 213.3°,
    // the asphalt at y = −2.5 m at 222.6°, beams 517 and 535 at 0.5°.
    let road = FlatRoad::default();
    let beam = |y: f64| ((-2.3f64).atan2(y).to_degrees().rem_euclid(360.0) + 45.0) / 0.5;
    let line_beam = beam(-road.lane_width_m).round() as usize;
    let asphalt_beam = beam(-2.5).round() as usize;
    assert_eq!(rssi.values[line_beam], remission_u8(road.line_remission));
    assert_eq!(
        rssi.values[asphalt_beam],
        remission_u8(road.asphalt_remission)
    );
    assert!(rssi.values[line_beam] > 5 * rssi.values[asphalt_beam]);
}

#[test]
fn device_status_is_01_for_the_first_7_scans_after_a_configuration() {
    let (lms, boot) = lms(ScannerModel::Lms111);
    let mut s = lms.open_session();
    request(
        &mut s,
        Dialect::ColaB,
        &Request::SubscribeScanData { enabled: true },
        boot,
    );
    let sent = run_for(&mut s, boot, Duration::from_millis(200));
    let status: Vec<[u8; 2]> = sent
        .iter()
        .map(|(d, p)| match Reply::decode(p, *d).unwrap() {
            Reply::Scan { scan, .. } => scan.device_status,
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(status.len(), 10);
    assert!(status[..7].iter().all(|s| *s == [1, 0]), "{status:?}");
    assert!(status[7..].iter().all(|s| *s == [0, 0]), "{status:?}");
}
