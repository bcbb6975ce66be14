//! `roadscan decode --format nmea|ubx` as a process on the real receiver logs: every gpsd
//! fix (`.chk`, gpsd's own decoding) appears among the printed sentences, and the u-blox
//! ESF logs print their wheel ticks.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn data(dir: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(dir)
}

fn decode(file: &std::path::Path, format: &str) -> Vec<Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_roadscan"))
        .arg("decode")
        .arg(file)
        .args(["--format", format])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn nmea_cli_finds_every_gpsd_fix() {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(data("gpsd-nmea"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "log"))
        .collect();
    logs.sort();
    assert!(logs.len() >= 5, "gpsd logs missing in tests/data/gpsd-nmea");
    let mut fixes = 0;
    for log in logs {
        let lines = decode(&log, "nmea");
        let got: Vec<(f64, f64)> = lines
            .iter()
            .filter_map(|v| Some((v.get("lat_deg")?.as_f64()?, v.get("lon_deg")?.as_f64()?)))
            .collect();
        let chk = std::fs::read_to_string(log.with_extension("log.chk")).unwrap();
        for line in chk.lines().filter(|l| l.starts_with('{')) {
            let Ok(j) = serde_json::from_str::<Value>(line) else {
                continue;
            };
            if j["class"] != "TPV" {
                continue;
            }
            let (Some(lat), Some(lon)) = (j["lat"].as_f64(), j["lon"].as_f64()) else {
                continue;
            };
            fixes += 1;
            assert!(
                got.iter()
                    .any(|(a, b)| (a - lat).abs() < 1e-7 && (b - lon).abs() < 1e-7),
                "{}: gpsd fix {lat},{lon} not decoded",
                log.display()
            );
        }
        assert_eq!(lines.last().unwrap()["type"], "summary");
    }
    assert!(fixes > 50, "only {fixes} fixes compared");
}

#[test]
fn ubx_cli_prints_wheel_ticks() {
    let dir = data("gpsd-ubx-dr");
    let mut seen = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "log") {
            continue;
        }
        let text = decode(&p, "ubx")
            .iter()
            .map(Value::to_string)
            .collect::<String>();
        if text.contains("ESF-MEAS") && text.contains("\"ticks\"") {
            seen += 1;
        }
    }
    assert!(
        seen > 0,
        "no ESF-MEAS wheel ticks decoded from {}",
        dir.display()
    );
}
