//! UBX decoding against gpsd's decoding of two real u-blox dead-reckoning logs
//! (tests/data/gpsd-ubx-dr): ESF-MEAS/ESF-RAW sensor values, NAV-PVT fixes, wheel ticks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roadscan::sensors::nav_decode::{decode_nav_to_json_lines, NavFormat};
use serde_json::Value;

fn path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/gpsd-ubx-dr")
        .join(name)
}

fn decode(name: &str) -> (Vec<Value>, Value) {
    let bytes = std::fs::read(path(name)).unwrap();
    let mut out = Vec::new();
    decode_nav_to_json_lines(NavFormat::Ubx, &bytes, &mut out).unwrap();
    let mut values: Vec<Value> = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let summary = values.pop().unwrap();
    (values, summary)
}

fn chk(name: &str) -> Vec<Value> {
    std::fs::read_to_string(path(&format!("{name}.chk")))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// gpsd IMU key → our measurement key.
const IMU_KEYS: &[(&str, &str)] = &[
    ("acc_x", "acc_x_mps2"),
    ("acc_y", "acc_y_mps2"),
    ("acc_z", "acc_z_mps2"),
    ("gyro_x", "gyro_x_deg_s"),
    ("gyro_y", "gyro_y_deg_s"),
    ("gyro_z", "gyro_z_deg_s"),
    ("gyro_temp", "gyro_temp_deg_c"),
];

/// gpsd prints acc/gyro with 5 decimals and temperature with 2.
fn tol(key: &str) -> f64 {
    if key == "gyro_temp" {
        0.005 + 1e-9
    } else {
        0.5e-5 + 1e-9
    }
}

#[derive(Default, Debug)]
struct Tally {
    matched: u64,
    not_carried: u64,
    mismatched: Vec<String>,
}

/// Compare every gpsd IMU record of `msg` with our measurements at the same time tag.
fn compare_imu(log: &str, msg: &str, ours: &BTreeMap<u64, Vec<Value>>) -> Tally {
    let mut t = Tally::default();
    for rec in chk(log)
        .iter()
        .filter(|r| r["class"] == "IMU" && r["msg"] == msg)
    {
        let tag = rec["timeTag"].as_u64().unwrap();
        let Some(measurements) = ours.get(&tag) else {
            t.mismatched.push(format!("no {msg} with time tag {tag}"));
            continue;
        };
        for (gk, ok) in IMU_KEYS {
            let Some(want) = rec[*gk].as_f64() else {
                continue;
            };
            match measurements.iter().find_map(|m| m[*ok].as_f64()) {
                None => t.not_carried += 1,
                Some(got) if (got - want).abs() <= tol(gk) => t.matched += 1,
                Some(got) => t
                    .mismatched
                    .push(format!("{msg} {tag} {gk}: gpsd {want}, ours {got}")),
            }
        }
    }
    t
}

#[test]
fn neo_m8l_esf_meas_matches_gpsd_and_ticks_are_consistent() {
    let (values, summary) = decode("ublox-neo-m8l.log");
    assert_eq!(summary["checksum_errors"], 0);
    assert_eq!(summary["decode_errors"], 0);
    assert_eq!(summary["by_type"]["ESF-MEAS"], 612, "README: ESF-MEAS ×612");
    assert_eq!(summary["by_type"]["NAV-PVT"], 19, "README: NAV-PVT ×19");
    let meas: Vec<&Value> = values
        .iter()
        .filter(|v| v["message"] == "ESF-MEAS")
        .collect();
    let mut by_tag: BTreeMap<u64, Vec<Value>> = BTreeMap::new();
    for m in &meas {
        let tag = m["time_tag_ms"].as_u64().unwrap();
        by_tag
            .entry(tag)
            .or_default()
            .extend(m["measurements"].as_array().unwrap().iter().cloned());
    }
    let t = compare_imu("ublox-neo-m8l.log", "UBX-ESF-MEAS", &by_tag);
    eprintln!("NEO-M8L ESF-MEAS vs gpsd: {t:?}");
    assert!(
        t.mismatched.is_empty(),
        "{:?}",
        &t.mismatched[..t.mismatched.len().min(5)]
    );
    assert!(
        t.matched >= 551 * 3,
        "every gpsd acc/gyro record compared: {}",
        t.matched
    );

    // Two's complement settles the sign question: a slow car never turns at > 100 deg/s,
    // which sign-magnitude reading of the negative samples would give.
    let gyro_max = meas
        .iter()
        .flat_map(|m| m["measurements"].as_array().unwrap())
        .filter_map(|x| {
            ["gyro_x_deg_s", "gyro_y_deg_s", "gyro_z_deg_s"]
                .iter()
                .find_map(|k| x[*k].as_f64())
        })
        .fold(0.0f64, |a, g| a.max(g.abs()));
    assert!(gyro_max < 100.0, "max |gyro| {gyro_max} deg/s");

    // Wheel ticks (data type 10): one message per ~100 ms, time tags rising, counts monotone
    // (the vehicle crept at < 2 m/s; this log's counter stays at 0, gpsd prints none).
    let ticks: Vec<(u64, u64, bool)> = meas
        .iter()
        .filter_map(|m| {
            let x = m["measurements"]
                .as_array()?
                .iter()
                .find(|x| x["data_type"] == 10)?;
            Some((
                m["time_tag_ms"].as_u64()?,
                x["ticks"].as_u64()?,
                x["backward"].as_bool()?,
            ))
        })
        .collect();
    assert_eq!(ticks.len(), 190);
    for w in ticks.windows(2) {
        let dt = w[1].0 - w[0].0;
        assert!((50..=150).contains(&dt), "tick message spacing {dt} ms");
        assert!(w[1].1 >= w[0].1, "tick count decreased");
    }
    assert!(ticks.iter().all(|t| !t.2), "no backward motion in this log");
    // gpsd's timeTag-only IMU records are these tick messages.
    let gpsd_tick_tags: Vec<u64> = chk("ublox-neo-m8l.log")
        .iter()
        .filter(|r| r["msg"] == "UBX-ESF-MEAS" && r.as_object().unwrap().len() == 3)
        .map(|r| r["timeTag"].as_u64().unwrap())
        .collect();
    assert!(!gpsd_tick_tags.is_empty());
    for tag in gpsd_tick_tags {
        assert!(
            ticks.iter().any(|t| t.0 == tag),
            "gpsd tick record {tag} not a type-10 message"
        );
    }
}

#[test]
fn neo_m8u_esf_raw_matches_gpsd() {
    let (values, summary) = decode("ublox-neo-m8u.log");
    assert_eq!(summary["checksum_errors"], 0);
    assert_eq!(summary["by_type"]["ESF-RAW"], 29, "README: ESF-RAW ×29");
    assert_eq!(summary["by_type"]["ESF-MEAS"], 58, "README: ESF-MEAS ×58");
    let mut raw: BTreeMap<u64, Vec<Value>> = BTreeMap::new();
    let mut meas: BTreeMap<u64, Vec<Value>> = BTreeMap::new();
    for v in &values {
        if v["message"] == "ESF-RAW" {
            for s in v["samples"].as_array().unwrap() {
                raw.entry(s["sensor_time_tag"].as_u64().unwrap())
                    .or_default()
                    .push(s.clone());
            }
        } else if v["message"] == "ESF-MEAS" {
            let tag = v["time_tag_ms"].as_u64().unwrap();
            meas.entry(tag)
                .or_default()
                .extend(v["measurements"].as_array().unwrap().iter().cloned());
        }
    }
    let t = compare_imu("ublox-neo-m8u.log", "UBX-ESF-RAW", &raw);
    eprintln!("NEO-M8U ESF-RAW vs gpsd: {t:?}");
    assert!(
        t.mismatched.is_empty(),
        "{:?}",
        &t.mismatched[..t.mismatched.len().min(5)]
    );
    assert!(t.matched >= 830 * 7, "{}", t.matched);
    let t = compare_imu("ublox-neo-m8u.log", "UBX-ESF-MEAS", &meas);
    eprintln!("NEO-M8U ESF-MEAS vs gpsd: {t:?}");
    assert!(
        t.mismatched.is_empty(),
        "{:?}",
        &t.mismatched[..t.mismatched.len().min(5)]
    );
    assert!(t.matched >= 100, "{}", t.matched);
}

#[test]
fn nav_pvt_fixes_are_gpsd_tpv_reports() {
    for log in ["ublox-neo-m8l.log", "ublox-neo-m8u.log"] {
        let (values, _) = decode(log);
        let tpv: Vec<Value> = chk(log)
            .into_iter()
            .filter(|r| r["class"] == "TPV")
            .collect();
        let pvts: Vec<&Value> = values
            .iter()
            .filter(|v| v["message"] == "NAV-PVT")
            .collect();
        assert!(!pvts.is_empty());
        let mut found_count = 0;
        for p in &pvts {
            let found = tpv.iter().any(|r| {
                r["time"] == p["utc"]
                    && (r["lat"].as_f64().unwrap() - p["lat_deg"].as_f64().unwrap()).abs() < 1e-9
                    && (r["lon"].as_f64().unwrap() - p["lon_deg"].as_f64().unwrap()).abs() < 1e-9
                    && (r["altMSL"].as_f64().unwrap() - p["alt_m"].as_f64().unwrap()).abs() < 1e-4
                    && (r["altHAE"].as_f64().unwrap() - p["height_ellipsoid_m"].as_f64().unwrap())
                        .abs()
                        < 1e-4
                    && (r["speed"].as_f64().unwrap() - p["speed_mps"].as_f64().unwrap()).abs()
                        < 1e-3
            });
            found_count += usize::from(found);
        }
        // gpsd emits no NAV-PVT-based TPV for the first cycle of each log, and reports the
        // fused HNR-PVT instead at 15:32:00 in the NEO-M8L; every other NAV-PVT is a gpsd TPV
        // field for field.
        eprintln!(
            "{log}: {found_count} of {} NAV-PVT found in gpsd TPV",
            pvts.len()
        );
        assert!(
            found_count + 2 >= pvts.len(),
            "{log}: only {found_count} of {} NAV-PVT match",
            pvts.len()
        );
    }
}

#[test]
fn esf_status_lists_the_sensors_esf_meas_carries() {
    for (log, fusion_mode) in [("ublox-neo-m8l.log", 1), ("ublox-neo-m8u.log", 0)] {
        let (values, _) = decode(log);
        let meas_types: std::collections::BTreeSet<u64> = values
            .iter()
            .filter(|v| v["message"] == "ESF-MEAS")
            .flat_map(|v| {
                v["measurements"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|m| m["data_type"].as_u64().unwrap())
            })
            .collect();
        let statuses: Vec<&Value> = values
            .iter()
            .filter(|v| v["message"] == "ESF-STATUS")
            .collect();
        assert!(!statuses.is_empty());
        for s in statuses {
            // gpsd reports status 6 (GNSS + dead reckoning) for the M8L: fusion mode 1.
            assert_eq!(s["fusion_mode"], fusion_mode, "{log}");
            for sensor in s["sensors"].as_array().unwrap() {
                let t = sensor["data_type"].as_u64().unwrap();
                assert!(
                    meas_types.contains(&t),
                    "{log}: ESF-STATUS sensor type {t} never in ESF-MEAS {meas_types:?}"
                );
                // ESF-MEAS arrives at about 10 Hz in both logs (README).
                assert!((8..=12).contains(&sensor["freq_hz"].as_u64().unwrap()));
            }
        }
    }
}
