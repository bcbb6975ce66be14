//! The `roadscan sim` and `roadscan lms` verbs as a user runs them: separate processes,
//! real sockets, exit codes and printed output.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

const RS: &str = env!("CARGO_BIN_EXE_roadscan");

/// `roadscan sim` on free ports; returns the process and the printed LMS111/LMS400 addresses.
fn start_sim() -> (Child, String, String) {
    let mut child = Command::new(RS)
        .args([
            "sim",
            "--lms111",
            "127.0.0.1:0",
            "--lms400",
            "127.0.0.1:0",
            "--no-noise",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut addr = |model: &str| {
        let line = lines.next().unwrap().unwrap();
        let (name, addr) = line.split_once(" listening on ").unwrap();
        assert_eq!(name, model, "{line}");
        addr.to_owned()
    };
    let (a, b) = (addr("Lms111"), addr("Lms400"));
    (child, a, b)
}

fn lms(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(RS).arg("lms").args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn sim_and_lms_verbs_configure_scan_refuse_and_stream() {
    let (mut sim, lms111, lms400) = start_sim();
    let (ok, out, err) = lms(&[&lms111, "ident"]);
    assert!(ok, "{err}");
    assert!(out.contains("LMS111"), "{out}");

    let (ok, out, err) = lms(&[
        &lms111,
        "config",
        "--frequency",
        "25",
        "--resolution",
        "0.25",
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("sAN mLMPsetscancfg 0"), "{out}");
    assert!(out.contains("25 Hz, 0.25°"), "{out}");

    let raw = std::env::temp_dir().join(format!("roadscan-lms-cli-{}.bin", std::process::id()));
    let (ok, out, err) = lms(&[&lms111, "scan", "--raw", raw.to_str().unwrap()]);
    assert!(ok, "{err}");
    let scan: serde_json::Value = serde_json::from_str(&out).unwrap();
    // `roadscan decode` of the saved frame prints the same telegram.
    let decoded = Command::new(RS).arg("decode").arg(&raw).output().unwrap();
    let _ = std::fs::remove_file(&raw);
    assert!(
        decoded.status.success(),
        "{}",
        String::from_utf8_lossy(&decoded.stderr)
    );
    let first = String::from_utf8(decoded.stdout).unwrap();
    let first: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    for key in [
        "type",
        "telegram_counter",
        "scan_counter",
        "time_since_startup_us",
        "channels",
    ] {
        assert_eq!(scan[key], first[key], "{key}");
    }
    assert_eq!(scan["type"], "LMDscandata");
    assert_eq!(scan["channels"][0]["name"], "DIST1");
    let values = scan["channels"][0]["values"].as_array().unwrap();
    assert_eq!(values.len(), 1081);
    // Noise off: beam 540 looks straight up at the ceiling, 5 m − 2.3 m.
    assert_eq!(values[540], 2700);

    let (ok, _, err) = lms(&[
        &lms111,
        "config",
        "--frequency",
        "50",
        "--resolution",
        "0.25",
    ]);
    assert!(!ok, "50 Hz/0.25° accepted");
    assert!(
        err.contains("50 Hz/0.25°") && err.contains("25 Hz/0.25° and 50 Hz/0.5°"),
        "{err}"
    );

    let (ok, out, err) = lms(&[
        &lms400,
        "--model",
        "lms400",
        "stream",
        "--seconds",
        "1",
        "--json",
        "--frequency",
        "200",
        "--resolution",
        "0.5",
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(summary["lost"], 0, "{out}");
    let rate = summary["rate_hz"].as_f64().unwrap();
    assert!((rate - 200.0).abs() < 4.0, "{out}");

    sim.kill().unwrap();
    sim.wait().unwrap();
}

#[test]
fn lms_fails_with_a_clear_message_when_nobody_listens() {
    // Port 9 (discard) on loopback: nothing listens there in a test environment.
    let (ok, _, err) = lms(&["127.0.0.1:9", "--timeout-ms", "500", "ident"]);
    assert!(!ok);
    assert!(err.contains("cannot connect to 127.0.0.1:9"), "{err}");
}
