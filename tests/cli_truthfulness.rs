//! `roadscan` tells the truth on the command line: no file replaced without `--force` (exit 4,
//! the file as it was), `record --detach` returns only once the recorder records or with its
//! reason, `decode` that finds nothing fails and says what it expected, an OS error is said
//! once, and a reader that closes the pipe ends a verb quietly.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn roadscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_roadscan"))
}

fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let out = roadscan().args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadscan-cli-truth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("samples/scenes")
        .join(name)
        .display()
        .to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn sim_truth_is_not_replaced_without_force() {
    let truth = tmp("exists.json");
    std::fs::write(&truth, "keep").unwrap();
    let tunnel = scene("moore-park-tunnel.toml");
    let (code, _, err) = run(&["sim", "--scene", &tunnel, "--truth", s(&truth)]);
    assert_eq!(code, Some(4), "{err}");
    assert!(err.contains(s(&truth)) && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&truth).unwrap(), "keep");
    let (code, _, err) = run(&["sim", "--scene", &tunnel, "--truth", s(&truth), "--force"]);
    assert_eq!(code, Some(0), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    assert!(v.get("structures").is_some(), "the truth was written: {v}");
}

#[test]
fn an_existing_run_is_never_replaced_by_sim_out() {
    let run_path = tmp("old.mcap");
    std::fs::write(&run_path, "an old run").unwrap();
    let tunnel = scene("moore-park-tunnel.toml");
    for force in [false, true] {
        let mut args = vec!["sim", "--scene", &tunnel, "--out", s(&run_path)];
        if force {
            args.push("--force");
        }
        let (code, _, err) = run(&args);
        assert_eq!(code, Some(4), "{err}");
        assert!(err.contains("never overwritten"), "{err}");
        assert_eq!(std::fs::read_to_string(&run_path).unwrap(), "an old run");
    }
}

#[test]
fn record_detach_onto_an_existing_run_fails_with_the_reason() {
    let run_path = tmp("detach-old.mcap");
    std::fs::write(&run_path, "an old run").unwrap();
    let survey = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/survey.toml");
    let socket = tmp("detach-old.sock");
    let (code, out, err) = run(&[
        "record",
        "--config",
        s(&survey),
        "--out",
        s(&run_path),
        "--socket",
        s(&socket),
        "--detach",
    ]);
    assert_ne!(code, Some(0), "{out}{err}");
    assert!(!out.contains("recorder started"), "{out}");
    assert!(
        err.contains("never overwritten") && err.contains(s(&run_path)),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&run_path).unwrap(), "an old run");
}

/// Sensors that never answer (an address nobody listens on): `--detach` says which, exits
/// non-zero, and the recorder it started stays reachable (and is stopped here).
#[test]
fn record_detach_waits_for_the_sensors_and_names_the_silent_ones() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let silent = listener.local_addr().unwrap();
    drop(listener);
    // The sample survey, its scanners at an address nobody listens on, its serial sensors on
    // an emulator that does not run.
    let sample =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/survey.toml"))
            .unwrap();
    let survey = tmp("silent.toml");
    std::fs::write(
        &survey,
        sample
            .replace("127.0.0.1:2111", &silent.to_string())
            .replace("127.0.0.1:2112", &silent.to_string()),
    )
    .unwrap();
    let run_path = tmp("silent.mcap");
    let _ = std::fs::remove_file(&run_path);
    let socket = tmp("silent.sock");
    let (code, out, err) = run(&[
        "record",
        "--config",
        s(&survey),
        "--out",
        s(&run_path),
        "--socket",
        s(&socket),
        "--sim-state",
        s(&tmp("no-emulator.json")),
        "--detach",
        "--ready-timeout",
        "2",
    ]);
    let (stop, _, stop_err) = run(&["stop", "--socket", s(&socket)]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(err.contains("lms111"), "the silent sensor is named: {err}");
    assert!(!out.contains("recorder started"), "{out}");
    assert_eq!(stop, Some(0), "the recorder it started answers: {stop_err}");
}

#[test]
fn decode_of_a_file_without_frames_fails_and_says_what_it_expected() {
    let junk = tmp("junk.bin");
    std::fs::write(&junk, b"no telegram in here, only text\n").unwrap();
    let (code, _, err) = run(&["decode", s(&junk)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("no SICK telegram") && err.contains("CoLa-B"),
        "{err}"
    );
    let (code, _, err) = run(&["decode", "--format", "nmea", s(&junk)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("NMEA 0183"), "{err}");
}

#[test]
fn an_os_error_is_said_once() {
    for args in [
        &["info", "/nonexistent/run.mcap"][..],
        &["decode", "/nonexistent/capture.bin"][..],
        &["recover", "/nonexistent/run.mcap"][..],
    ] {
        let (code, _, err) = run(args);
        assert_ne!(code, Some(0), "{args:?}");
        let said = err.matches("No such file").count();
        assert_eq!(said, 1, "{args:?}: {err}");
    }
}

/// `roadscan decode CAPTURE | head`: the reader gone before the first line is written.
#[test]
fn a_closed_pipe_ends_decode_quietly() {
    let bin = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sick/20210302_lms111.sensor2host.bin");
    let mut child = roadscan()
        .args(["decode", s(&bin)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert_ne!(status.code(), Some(101), "{err}");
    assert!(err.is_empty(), "quiet: {err}");
}
