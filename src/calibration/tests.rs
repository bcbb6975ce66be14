use std::collections::BTreeMap;
use std::path::PathBuf;

use super::*;
use crate::survey::SurveyFile;

fn survey(text: &str) -> Result<SurveyFile, crate::survey::SurveyError> {
    SurveyFile::from_text(PathBuf::from("s.toml"), text.to_owned())
}

const ROOF: &str = r#"
[[lms]]
name = "roof"
model = "lms111"
address = "sim"
[[serial]]
name = "wheel"
kind = "odometer"
protocol = "ubx"
device = "sim"
[calibration.roof]
y_m = 0.1
z_m = 2
roll_deg = 95
[calibration.wheel]
ticks_per_m = 50
"#;

#[test]
fn integers_are_numbers_and_sensors_are_known_by_the_survey_name() {
    let cal = survey(ROOF).unwrap().calibration;
    let (name, m) = cal.scanner_mount(LmsModel::Lms111).unwrap();
    assert_eq!(
        (name, m.y_m, m.z_m, m.roll_deg, m.x_m),
        ("roof", 0.1, 2.0, 95.0, 0.0)
    );
    let o = cal.odometer.as_ref().unwrap();
    assert_eq!(
        (o.sensor.as_str(), o.source, o.ticks_per_m),
        ("wheel", Some(OdometerSource::UbxEsf), 50.0)
    );
    let e = cal.scanner_mount(LmsModel::Lms400).unwrap_err().to_string();
    assert!(e.contains("lms400"), "{e}");
}

#[test]
fn bad_values_name_their_key() {
    let err = |text: &str| survey(text).unwrap_err().to_string();
    let e = err(&ROOF.replace("roll_deg = 95", "roll_deg = \"up\""));
    assert!(
        e.contains("calibration.roof.roll_deg: expected a number"),
        "{e}"
    );
    let e = err(&ROOF.replace("roll_deg = 95", "rol_deg = 95"));
    assert!(e.contains("calibration.roof.rol_deg: unknown key"), "{e}");
    let e = err(&ROOF.replace("roll_deg = 95", ""));
    assert!(e.contains("calibration.roof.roll_deg: missing"), "{e}");
    let e = err(&ROOF.replace("ticks_per_m = 50", "ticks_per_m = 0"));
    assert!(e.contains("calibration.wheel.ticks_per_m"), "{e}");
    let e = err(&format!("{ROOF}\n[calibration.mystery]\nx_m = 1"));
    assert!(e.contains("calibration.mystery.model"), "{e}");
    let e = err(&format!(
        "{ROOF}\n[calibration.roof.range_bias]\nangles_deg = [1, 2]\nbias_mm = [1]"
    ));
    assert!(e.contains("calibration.roof.range_bias.bias_mm"), "{e}");
    let e = err(&ROOF
        .replace("model = \"lms111\"", "model = \"lms400\"\n")
        .replace(
            "[calibration.roof]",
            "[calibration.roof]\nmodel = \"lms111\"",
        ));
    assert!(e.contains("calibration.roof.model"), "{e}");
}

#[test]
fn the_record_round_trips_through_run_metadata() {
    // Varied mounts: the record keeps every field exactly.
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
    };
    for _ in 0..20 {
        let mut cal = survey(ROOF).unwrap().calibration;
        let m = Mount {
            x_m: next(),
            y_m: next(),
            z_m: next(),
            roll_deg: next() * 18.0,
            pitch_deg: next(),
            yaw_deg: next(),
        };
        cal.scanners.insert(
            "lms400".into(),
            Scanner {
                model: LmsModel::Lms400,
                mount: Some(m),
                range_bias: Some(RangeBiasTable {
                    angles_deg: vec![next() - 20.0, next() + 20.0],
                    bias_mm: vec![next(), next()],
                }),
            },
        );
        cal.cameras.insert(
            "front".into(),
            Camera {
                fx_px: Some(next()),
                distortion: vec![next(), next()],
                mount: Some(m),
                ..Camera::default()
            },
        );
        let back = Calibration::from_metadata(&cal.to_metadata()).unwrap();
        assert_eq!(back, cal);
    }
    let mut meta = survey(ROOF).unwrap().calibration.to_metadata();
    meta.insert(META_VERSION.into(), "7".into());
    let e = Calibration::from_metadata(&meta).unwrap_err().to_string();
    assert!(e.contains("version 7"), "{e}");
}

#[test]
fn earlier_runs_flattened_record_is_read() {
    let flat: BTreeMap<String, String> = [
        ("lms111.y_m", "0.324"),
        ("lms111.z_m", "2.3"),
        ("lms111.roll_deg", "98.0"),
        ("lms111.range_bias.angles_deg", "[180.0, 181.0]"),
        ("lms111.range_bias.bias_mm", "[1.0, 3]"),
        ("lms400.y_m", "-0.324"),
        ("lms400.z_m", "2.2665"),
        ("lms400.roll_deg", "0.0"),
        ("gps.antenna_z_m", "2.5"),
        ("odometer.ticks_per_m", "50.0"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.to_owned()))
    .collect();
    let cal = Calibration::from_metadata(&flat).unwrap();
    let (_, m) = cal.scanner_mount(LmsModel::Lms111).unwrap();
    assert_eq!((m.y_m, m.z_m, m.roll_deg), (0.324, 2.3, 98.0));
    let b = cal.scanners["lms111"].range_bias.clone().unwrap();
    assert_eq!(b.bias_mm, vec![1.0, 3.0]);
    assert_eq!(cal.ticks_per_m(), Some(50.0));
    assert_eq!(cal.gnss.unwrap().antenna_z_m, 2.5);
    let mut bad = flat.clone();
    bad.insert("lms400.y_m".into(), "left".into());
    let e = Calibration::from_metadata(&bad).unwrap_err().to_string();
    assert!(
        e.contains("calibration.lms400.y_m: expected a number"),
        "{e}"
    );
}

#[test]
fn facing_follows_the_roll() {
    let m = |roll_deg| Mount {
        z_m: 2.3,
        roll_deg,
        ..Mount::default()
    };
    // Device 90° is straight up upright, straight down turned over (docs/mounting.md).
    assert!((m(0.0).direction_deg(90.0) - 90.0).abs() < 1e-9);
    assert!(m(180.0).faces_down(90.0, 1e-6));
    assert!(!m(0.0).faces_down(90.0, 60.0));
    assert!(m(150.0).faces_down(90.0, 30.0 + 1e-9));
}
