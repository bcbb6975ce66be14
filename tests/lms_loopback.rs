//! The LMS client against the emulator over real TCP loopback sockets.
//!
//! Truth: the emulator's scene ground truth (noise off: ceiling 5 m, road 0 m, scanner
//! 2.3 m), the device's valid-settings table (reference §7), and the wall clock for rates.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use roadscan::sensors::lms::client::{
    check_settings, ClientError, ClientOptions, LmsClient, Scan, ScanStream,
};
use roadscan::sensors::lms::{Dialect, Model, Reply, Request, ScanConfig, ScanConfigStatus};
use roadscan::sim::config::{ScannerConfig, ScannerModel};
use roadscan::sim::lms_device::EmulatedLms;
use roadscan::sim::server::LmsServer;
use roadscan::sim::slice::FlatRoad;

/// An emulated scanner without range noise on a free loopback port (or on `addr`).
async fn emulator(model: ScannerModel, addr: Option<SocketAddr>) -> LmsServer {
    let addr = addr.unwrap_or_else(|| "127.0.0.1:0".parse().unwrap());
    let mut config = ScannerConfig::new(model, addr);
    config.noise_sigma_mm = Some(0.0);
    let device = Arc::new(EmulatedLms::new(
        &config,
        FlatRoad::default().slice(),
        1,
        Instant::now(),
    ));
    LmsServer::spawn(addr, device).await.unwrap()
}

fn options(model: Model, dialect: Dialect) -> ClientOptions {
    ClientOptions::new(model, dialect)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lms400_at_500_hz_streams_10_s_without_loss_within_1_percent_of_the_rate() {
    let server = emulator(ScannerModel::Lms400, None).await;
    let addr = server.local_addr().to_string();
    let settings = check_settings(Model::Lms400, 500.0, 0.3636).unwrap();
    let mut stream = ScanStream::open_with(
        &addr,
        options(Model::Lms400, Dialect::ColaB),
        Some(settings),
    )
    .await
    .unwrap();
    let first = stream.next().await.unwrap();
    let mut last = first.received;
    let until = first.received + Duration::from_secs(10);
    while last < until {
        let telegram = stream.next().await.unwrap();
        if let Scan::Lms400(scan) = &telegram.scan {
            assert_eq!(scan.scan_frequency, 500);
            // 70° at 0.36° (the two decimals the LMS400 command carries): 195 beams.
            assert_eq!(scan.distances.len(), 195);
        } else {
            panic!("not an LMS400 frame");
        }
        last = telegram.received;
    }
    let stats = stream.stats();
    let rate_hz = (stats.received - 1) as f64 / (last - first.received).as_secs_f64();
    stream.close().await;
    server.shutdown().await;
    assert_eq!(stats.lost, 0, "{stats:?}");
    assert_eq!(stats.reconnects, 0, "{stats:?}");
    assert!((rate_hz - 500.0).abs() < 5.0, "rate {rate_hz} Hz");
    println!(
        "LMS400 500 Hz: {rate_hz:.2} Hz over 10 s, {} received, {} lost",
        stats.received, stats.lost
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lms111_at_25_hz_quarter_degree_sends_1081_points_also_to_the_next_connection() {
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr().to_string();
    let mut client = LmsClient::connect(&addr, options(Model::Lms111, Dialect::ColaB))
        .await
        .unwrap();
    let applied = client.configure(25.0, 0.25, false).await.unwrap();
    assert_eq!(applied.read_back.frequency_and_step(), Some((25.0, 0.25)));
    drop(client);
    let mut client = LmsClient::connect(&addr, options(Model::Lms111, Dialect::ColaB))
        .await
        .unwrap();
    let telegram = client.poll_scan().await.unwrap();
    let Scan::Lmd(scan) = &telegram.scan else {
        panic!("not LMDscandata")
    };
    let dist = scan.channel_16bit(b"DIST1").unwrap();
    assert_eq!(dist.values.len(), 1081);
    assert_eq!(dist.start_angle_1e4deg, -450_000);
    assert_eq!(dist.angular_step_1e4deg, 2500);
    // Ground truth of the flat road: straight up (beam 540, 90°) the ceiling 5 m − 2.3 m;
    // the edge beams (−45°, 225°) meet the road 2.3 m below at 45°: 2.3 m · √2.
    assert_eq!(dist.values[540], 2700);
    let edge_mm = (2300.0 * 2f64.sqrt()).round() as u16;
    assert_eq!((dist.values[0], dist.values[1080]), (edge_mm, edge_mm));
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lms111_50_hz_quarter_degree_is_refused_clearly_by_client_and_device() {
    let err = check_settings(Model::Lms111, 50.0, 0.25).unwrap_err();
    assert!(matches!(err, ClientError::InvalidSettings { .. }));
    assert!(err.to_string().contains("50 Hz/0.25°"), "{err}");
    // Sent anyway (bypassing validation), the device answers resolution error 2 and keeps
    // its configuration.
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr().to_string();
    let mut client = LmsClient::connect(&addr, options(Model::Lms111, Dialect::ColaB))
        .await
        .unwrap();
    client.login().await.unwrap();
    let bad = ScanConfig {
        scan_frequency_centihz: 5000,
        sectors: 1,
        angular_step_1e4deg: 2500,
        start_angle_1e4deg: -450_000,
        stop_angle_1e4deg: 2_250_000,
    };
    let answer = client.request(&Request::SetScanConfig(bad)).await.unwrap();
    assert_eq!(
        answer,
        Reply::ScanConfigSet {
            status: ScanConfigStatus::ResolutionError,
            config: bad
        }
    );
    let config = client.read_config().await.unwrap();
    assert_eq!(config.frequency_and_step(), Some((50.0, 0.5)));
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_password_is_denied_and_configuration_then_refused() {
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr().to_string();
    let mut wrong = options(Model::Lms111, Dialect::ColaB);
    wrong.password_hash = 0x1234_5678;
    let mut client = LmsClient::connect(&addr, wrong).await.unwrap();
    let err = client.login().await.unwrap_err();
    assert!(
        matches!(
            err,
            ClientError::LoginRefused {
                hash: 0x1234_5678,
                ..
            }
        ),
        "{err}"
    );
    let err = client
        .request(&Request::SetScanConfig(
            check_settings(Model::Lms111, 25.0, 0.25)
                .unwrap()
                .to_scan_config(),
        ))
        .await
        .unwrap_err();
    assert!(
        matches!(err, ClientError::AccessDenied { code: 1, .. }),
        "{err}"
    );
    // The LMS400's service password is not the LMS111's.
    let mut lms400_login = options(Model::Lms111, Dialect::ColaB);
    (lms400_login.login_level, lms400_login.password_hash) = (4, 0x81BE_23AA);
    let mut client = LmsClient::connect(&addr, lms400_login).await.unwrap();
    assert!(matches!(
        client.login().await,
        Err(ClientError::LoginRefused { .. })
    ));
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stream_reconnects_after_the_emulator_restarts() {
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr();
    let mut opts = options(Model::Lms111, Dialect::ColaB);
    opts.backoff_initial = Duration::from_millis(50);
    opts.backoff_max = Duration::from_millis(400);
    let mut stream = ScanStream::open(&addr.to_string(), opts).await.unwrap();
    for _ in 0..5 {
        stream.next().await.unwrap();
    }
    server.shutdown().await;
    // Down for a while: the client must notice and keep retrying.
    let restart = tokio::spawn(async move {
        tokio::time::sleep(Duration::from_millis(600)).await;
        emulator(ScannerModel::Lms111, Some(addr)).await
    });
    let after = tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            let t = stream.next().await.unwrap();
            if stream.stats().reconnects > 0 {
                return t;
            }
        }
    })
    .await
    .expect("no scan after the emulator came back");
    let Scan::Lmd(scan) = &after.scan else {
        panic!()
    };
    assert_eq!(scan.channel_16bit(b"DIST1").unwrap().values.len(), 541);
    let stats = stream.stats();
    assert_eq!(stats.reconnects, 1, "{stats:?}");
    assert_eq!(
        stats.lost, 0,
        "a reconnect starts a new counter sequence: {stats:?}"
    );
    stream.close().await;
    restart.await.unwrap().shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cola_a_session_configures_and_streams() {
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr().to_string();
    let mut client = LmsClient::connect(&addr, options(Model::Lms111, Dialect::ColaA))
        .await
        .unwrap();
    let id = client.identity().await.unwrap();
    assert_eq!(id.firmware.as_deref(), Some("V1.80.2"));
    client.configure(25.0, 0.25, true).await.unwrap();
    client.start_stream().await.unwrap();
    let mut counters = Vec::new();
    for _ in 0..10 {
        let t = client
            .next_scan(Duration::from_secs(1))
            .await
            .unwrap()
            .unwrap();
        assert_eq!(t.frame.dialect, Dialect::ColaA);
        assert_eq!(t.scan.point_count(), 1081);
        counters.push(t.scan.telegram_counter());
    }
    assert!(
        counters.windows(2).all(|w| w[1] == w[0].wrapping_add(1)),
        "{counters:?}"
    );
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_are_answered_while_scans_stream_and_no_scan_is_lost() {
    let server = emulator(ScannerModel::Lms111, None).await;
    let addr = server.local_addr().to_string();
    let mut client = LmsClient::connect(&addr, options(Model::Lms111, Dialect::ColaB))
        .await
        .unwrap();
    client.start_stream().await.unwrap();
    let mut counters = Vec::new();
    for round in 0..6 {
        if round % 2 == 1 {
            tokio::time::sleep(Duration::from_millis(60)).await;
            let config = client.read_config().await.unwrap();
            assert_eq!(config.frequency_and_step(), Some((50.0, 0.5)));
        }
        for _ in 0..4 {
            let t = client
                .next_scan(Duration::from_secs(1))
                .await
                .unwrap()
                .unwrap();
            counters.push(t.scan.telegram_counter());
        }
    }
    assert!(
        counters.windows(2).all(|w| w[1] == w[0].wrapping_add(1)),
        "{counters:?}"
    );
    assert_eq!(client.link().unexpected_frames, 0);
    server.shutdown().await;
}

/// A fake LMS111 that answers the stream start and then sends scans with `counters`.
async fn fake_device_sending(counters: Vec<u16>) -> SocketAddr {
    use roadscan::sensors::lms::{encode_frame, FrameDecoder, ScanData, ScanSource};
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move {
        let (mut sock, _) = listener.accept().await.unwrap();
        let mut dec = FrameDecoder::new();
        let mut buf = vec![0; 4096];
        loop {
            let n = sock.read(&mut buf).await.unwrap();
            if n == 0 {
                return;
            }
            dec.push(&buf[..n]);
            while let Some(frame) = dec.next_frame() {
                let answer = match Request::decode(&frame.payload, Dialect::ColaB).unwrap() {
                    Request::SetAccessMode { .. } => Reply::AccessMode { granted: true },
                    Request::StartMeasurement => Reply::MeasurementStarted { status: 0 },
                    Request::Run => Reply::Run { ok: true },
                    Request::SubscribeScanData { enabled } => {
                        Reply::ScanDataSubscription { enabled }
                    }
                    other => panic!("unexpected {other:?}"),
                };
                let subscribed = matches!(answer, Reply::ScanDataSubscription { enabled: true });
                sock.write_all(&encode_frame(
                    Dialect::ColaB,
                    &answer.encode(Dialect::ColaB),
                ))
                .await
                .unwrap();
                if subscribed {
                    for &c in &counters {
                        let scan = ScanData {
                            telegram_counter: c,
                            scan_frequency_centihz: 5000,
                            ..Default::default()
                        };
                        let payload = scan.encode(Dialect::ColaB, ScanSource::Stream);
                        sock.write_all(&encode_frame(Dialect::ColaB, &payload))
                            .await
                            .unwrap();
                    }
                }
            }
        }
    });
    addr
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lost_telegrams_are_counted_across_the_u16_wrap() {
    // 65535 missing before 0, 2 and 3 missing before 4: three lost.
    let addr = fake_device_sending(vec![65533, 65534, 0, 1, 4]).await;
    let mut stream = ScanStream::open(&addr.to_string(), options(Model::Lms111, Dialect::ColaB))
        .await
        .unwrap();
    for _ in 0..5 {
        stream.next().await.unwrap();
    }
    let stats = stream.stats();
    assert_eq!(
        (stats.received, stats.lost, stats.reconnects),
        (5, 3, 0),
        "{stats:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_silent_device_times_out_naming_the_command() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    // Accepts and reads, never answers.
    tokio::spawn(async move {
        let (mut sock, _) = listener.accept().await.unwrap();
        let mut sink = Vec::new();
        let _ = tokio::io::AsyncReadExt::read_to_end(&mut sock, &mut sink).await;
    });
    let mut opts = options(Model::Lms111, Dialect::ColaB);
    opts.answer_timeout = Duration::from_millis(200);
    let mut client = LmsClient::connect(&addr, opts).await.unwrap();
    let started = Instant::now();
    let err = client.identity().await.unwrap_err();
    assert!(started.elapsed() >= Duration::from_millis(200));
    assert!(
        matches!(&err, ClientError::Timeout { command, timeout_ms: 200 } if command == "sRN DeviceIdent"),
        "{err}"
    );
}
