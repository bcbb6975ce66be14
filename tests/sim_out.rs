//! `roadscan sim --scene S --out RUN.mcap`: the emulated run, faster than
//! real time, reads back with the Python `mcap` package, and holds each sensor's messages at
//! its configured rate over the route (the emulator's defaults: LMS111 50 Hz, LMS400 370 Hz,
//! IMU 100 Hz, odometer line 50 Hz + UBX 10 Hz), counters contiguous.

mod record_support;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use record_support::*;

#[test]
fn emulated_run_has_every_sensor_at_its_rate() {
    let dir = tmp("simout");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/scenes/steel-bridge.toml");
    let out = dir.join("run.mcap");
    let r = Command::new(BIN)
        .arg("sim")
        .arg("--scene")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let info = info_json(&out);
    assert_eq!(info["complete"], true);
    let duration_s = info["duration_s"].as_f64().unwrap();
    assert!(duration_s > 5.0, "{duration_s}");
    for (name, hz) in [
        ("/lms111", 50.0),
        ("/lms400", 370.0),
        ("/imu", 100.0),
        ("/odometer", 60.0),
    ] {
        let c = channel(&info, name);
        let n = c["messages"].as_f64().unwrap();
        let want = hz * duration_s;
        assert!(
            (n - want).abs() <= hz * 0.05 + 2.0,
            "{name}: {n} messages, want ≈ {want}"
        );
    }
    for name in ["/lms111", "/lms400", "/imu"] {
        assert_eq!(channel(&info, name)["lost"], 0, "{name}");
    }
    // The independent reader agrees.
    let script = "import sys,json\nfrom mcap.reader import make_reader\nc={}\nfor s,ch,m in make_reader(open(sys.argv[1],'rb')).iter_messages():\n    c[ch.topic]=c.get(ch.topic,0)+1\nprint(json.dumps(c))";
    let py = Command::new("python3")
        .args(["-c", script])
        .arg(&out)
        .output();
    let py = py.expect("python3 with the `mcap` package is needed (.ci/run installs it)");
    assert!(
        py.status.success(),
        "python mcap: {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let theirs: BTreeMap<String, u64> = serde_json::from_slice(&py.stdout).unwrap();
    for (topic, n) in &theirs {
        assert_eq!(
            channel(&info, topic)["messages"].as_u64(),
            Some(*n),
            "{topic}"
        );
    }
    // Never overwritten.
    let again = Command::new(BIN)
        .arg("sim")
        .arg("--scene")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}
