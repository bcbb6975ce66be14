//! `roadscan sim --scene` as a process: the state file names the ptys and ports, the GPS pty
//! carries checksummed NMEA in real time, the LMS answers, SIGTERM stops it and removes the
//! state file; `--truth` alone writes the truth and exits.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scene(name: &str) -> String {
    format!("{}/samples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn live_scene_serves_ptys_and_writes_then_removes_its_state_file() {
    let dir = std::env::temp_dir().join(format!("roadscan-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = dir.join("sim.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_roadscan"))
        .args([
            "sim",
            "--scene",
            &scene("urban-street"),
            "--lms111",
            "127.0.0.1:0",
            "--lms400",
            "127.0.0.1:0",
            "--camera",
            "127.0.0.1:0",
            "--state",
        ])
        .arg(&state)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !state.exists() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state).unwrap()).unwrap();
    assert_eq!(json["scene"], "urban-street");
    let lms: std::net::SocketAddr = json["lms111"][0].as_str().unwrap().parse().unwrap();
    assert!(std::net::TcpStream::connect(lms).is_ok());
    let mut gps = std::fs::File::open(json["gps"].as_str().unwrap()).unwrap();
    let mut text = Vec::new();
    let mut buf = [0u8; 4096];
    while !String::from_utf8_lossy(&text).contains("$GPRMC")
        && t0.elapsed() < Duration::from_secs(20)
    {
        let n = gps.read(&mut buf).unwrap();
        text.extend_from_slice(&buf[..n]);
    }
    let text = String::from_utf8_lossy(&text).into_owned();
    let line = text.lines().find(|l| l.starts_with("$GPRMC")).unwrap();
    assert!(nmea::parse_str(line.trim_end()).is_ok(), "{line}");
    // SAFETY: signalling our own child by its pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    assert!(!state.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn truth_alone_writes_and_exits() {
    let out = std::env::temp_dir().join(format!("roadscan-truth-{}.json", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_roadscan"))
        .args(["sim", "--scene", &scene("steel-bridge"), "--truth"])
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(json["structures"][0]["kind"], "steel_bridge");
    assert_eq!(json["structures"][0]["lanes"].as_array().unwrap().len(), 3);
    let _ = std::fs::remove_file(&out);
}
