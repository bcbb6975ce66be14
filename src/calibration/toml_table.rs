//! The survey file's `[calibration]` table into a [`Calibration`]: integers and floats alike,
//! every error naming its key.

use std::collections::BTreeMap;

use super::{
    Calibration, CalibrationError, Camera, Gnss, Imu, Mount, Odometer, OdometerSource,
    RangeBiasTable, Scanner, VERSION,
};
use crate::survey::LmsModel;

/// What a named sensor is, as the survey's `[[lms]]` and `[[serial]]` lists say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorRole {
    Scanner(LmsModel),
    Imu,
    Gnss,
    Odometer(Option<OdometerSource>),
    Camera,
}

const MOUNT_KEYS: [&str; 6] = ["x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg"];
const SCANNER_KEYS: &str = "model, x_m, y_m, z_m, roll_deg, pitch_deg, yaw_deg, range_bias";
const IMU_KEYS: &str = "x_m, y_m, z_m, roll_deg, pitch_deg, yaw_deg";
const GNSS_KEYS: &str = "antenna_x_m, antenna_y_m, antenna_z_m";
const ODOMETER_KEYS: &str = "ticks_per_m, source";
const CAMERA_KEYS: &str = "kind, width_px, height_px, fx_px, fy_px, cx_px, cy_px, distortion, \
                           x_m, y_m, z_m, roll_deg, pitch_deg, yaw_deg";

fn malformed(key: String, expected: &'static str, got: &toml::Value) -> CalibrationError {
    let mut got = got.to_string();
    if got.len() > 40 {
        got.truncate(got.char_indices().nth(40).map_or(got.len(), |(i, _)| i));
        got.push('…');
    }
    CalibrationError::Malformed { key, expected, got }
}

/// A number (TOML integer or float), finite.
fn number(t: &toml::Table, at: &str, k: &str) -> Result<Option<f64>, CalibrationError> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
        Some(toml::Value::Float(f)) if f.is_finite() => Ok(Some(*f)),
        Some(v) => Err(malformed(format!("{at}.{k}"), "a number", v)),
    }
}

fn numbers(t: &toml::Table, at: &str, k: &str) -> Result<Option<Vec<f64>>, CalibrationError> {
    let key = || format!("{at}.{k}");
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| match v {
                toml::Value::Integer(i) => Ok(*i as f64),
                toml::Value::Float(f) if f.is_finite() => Ok(*f),
                v => Err(malformed(key(), "an array of numbers", v)),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some),
        Some(v) => Err(malformed(key(), "an array of numbers", v)),
    }
}

fn text<'a>(t: &'a toml::Table, at: &str, k: &str) -> Result<Option<&'a str>, CalibrationError> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(v) => Err(malformed(format!("{at}.{k}"), "a string", v)),
    }
}

fn only(t: &toml::Table, at: &str, known: &'static str) -> Result<(), CalibrationError> {
    let allowed: Vec<&str> = known.split(", ").collect();
    match t.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(CalibrationError::Unknown {
            key: format!("{at}.{k}"),
            known,
        }),
        None => Ok(()),
    }
}

/// A mount from the six keys: `None` when none is given; y, z and roll required (x, pitch
/// and yaw default to 0) when `strict`, all default to 0 otherwise.
fn mount(t: &toml::Table, at: &str, strict: bool) -> Result<Option<Mount>, CalibrationError> {
    if !MOUNT_KEYS.iter().any(|k| t.contains_key(*k)) {
        return Ok(None);
    }
    let get = |k: &str, required: bool| -> Result<f64, CalibrationError> {
        match number(t, at, k)? {
            Some(v) => Ok(v),
            None if required => Err(CalibrationError::Missing {
                key: format!("{at}.{k}"),
                why: "a scanner's mount needs y_m, z_m and roll_deg",
            }),
            None => Ok(0.0),
        }
    };
    Ok(Some(Mount {
        x_m: get("x_m", false)?,
        y_m: get("y_m", strict)?,
        z_m: get("z_m", strict)?,
        roll_deg: get("roll_deg", strict)?,
        pitch_deg: get("pitch_deg", false)?,
        yaw_deg: get("yaw_deg", false)?,
    }))
}

fn model(s: &str) -> Option<LmsModel> {
    match s {
        "lms111" => Some(LmsModel::Lms111),
        "lms400" => Some(LmsModel::Lms400),
        _ => None,
    }
}

/// What `[calibration.<name>]` is: the survey's word, else its own `model`/`kind` key, else
/// (runs and files written before sensors were named freely) its name.
fn role_of(
    name: &str,
    t: &toml::Table,
    known: &BTreeMap<String, SensorRole>,
) -> Result<SensorRole, CalibrationError> {
    let own = match text(t, name, "model")? {
        Some(m) => Some(SensorRole::Scanner(model(m).ok_or_else(|| {
            malformed(
                format!("{name}.model"),
                "lms111 or lms400",
                &toml::Value::String(m.into()),
            )
        })?)),
        None => match text(t, name, "kind")? {
            Some("camera") => Some(SensorRole::Camera),
            Some(k) => {
                return Err(malformed(
                    format!("{name}.kind"),
                    "camera",
                    &toml::Value::String(k.into()),
                ))
            }
            None => None,
        },
    };
    match (known.get(name), own) {
        (Some(&a), Some(b)) if a != b => Err(CalibrationError::Malformed {
            key: format!("{name}.model"),
            expected: "the model the survey's sensor list gives",
            got: format!("{b:?}, the sensor list says {a:?}"),
        }),
        (Some(&a), _) => Ok(a),
        (None, Some(b)) => Ok(b),
        (None, None) => match name {
            "lms111" => Ok(SensorRole::Scanner(LmsModel::Lms111)),
            "lms400" => Ok(SensorRole::Scanner(LmsModel::Lms400)),
            "imu" => Ok(SensorRole::Imu),
            "gps" | "gnss" => Ok(SensorRole::Gnss),
            "odometer" => Ok(SensorRole::Odometer(None)),
            _ => Err(CalibrationError::Missing {
                key: format!("{name}.model"),
                why: "not a sensor of the survey's [[lms]] or [[serial]] lists: give \
                      model = \"lms111\" | \"lms400\" or kind = \"camera\"",
            }),
        },
    }
}

/// The `[calibration]` table; `known` gives each survey sensor's role by name.
pub fn from_table(
    table: &toml::Table,
    known: &BTreeMap<String, SensorRole>,
) -> Result<Calibration, CalibrationError> {
    let mut cal = Calibration {
        version: VERSION,
        ..Calibration::default()
    };
    for (name, v) in table {
        let toml::Value::Table(t) = v else {
            return Err(malformed(name.clone(), "a table [calibration.<sensor>]", v));
        };
        match role_of(name, t, known)? {
            SensorRole::Scanner(m) => {
                only(t, name, SCANNER_KEYS)?;
                let range_bias = match t.get("range_bias") {
                    None => None,
                    Some(toml::Value::Table(b)) => {
                        let at = format!("{name}.range_bias");
                        only(b, &at, "angles_deg, bias_mm")?;
                        let need = |k: &str| {
                            numbers(b, &at, k)?.ok_or(CalibrationError::Missing {
                                key: format!("{at}.{k}"),
                                why: "a range-bias table needs angles_deg and bias_mm",
                            })
                        };
                        let table = RangeBiasTable {
                            angles_deg: need("angles_deg")?,
                            bias_mm: need("bias_mm")?,
                        };
                        table.validate(&at)?;
                        Some(table)
                    }
                    Some(v) => {
                        return Err(malformed(
                            format!("{name}.range_bias"),
                            "a table (angles_deg, bias_mm)",
                            v,
                        ))
                    }
                };
                cal.scanners.insert(
                    name.clone(),
                    Scanner {
                        model: m,
                        mount: mount(t, name, true)?,
                        range_bias,
                    },
                );
            }
            SensorRole::Imu => {
                only(t, name, IMU_KEYS)?;
                cal.imu = Some(Imu {
                    sensor: name.clone(),
                    mount: mount(t, name, false)?.unwrap_or_default(),
                });
            }
            SensorRole::Gnss => {
                only(t, name, GNSS_KEYS)?;
                let n = |k| number(t, name, k).map(Option::unwrap_or_default);
                cal.gnss = Some(Gnss {
                    sensor: name.clone(),
                    antenna_x_m: n("antenna_x_m")?,
                    antenna_y_m: n("antenna_y_m")?,
                    antenna_z_m: n("antenna_z_m")?,
                });
            }
            SensorRole::Odometer(from_survey) => {
                only(t, name, ODOMETER_KEYS)?;
                let key = format!("{name}.ticks_per_m");
                let ticks_per_m = match number(t, name, "ticks_per_m")? {
                    Some(v) if v > 0.0 => v,
                    Some(v) => {
                        return Err(CalibrationError::Malformed {
                            key,
                            expected: "a positive number",
                            got: v.to_string(),
                        })
                    }
                    None => {
                        return Err(CalibrationError::Missing {
                            key,
                            why: "wheel ticks per metre",
                        })
                    }
                };
                let source = match text(t, name, "source")? {
                    Some("counter-line") => Some(OdometerSource::CounterLine),
                    Some("ubx-esf") => Some(OdometerSource::UbxEsf),
                    Some(s) => {
                        return Err(malformed(
                            format!("{name}.source"),
                            "counter-line or ubx-esf",
                            &toml::Value::String(s.into()),
                        ))
                    }
                    None => from_survey,
                };
                cal.odometer = Some(Odometer {
                    sensor: name.clone(),
                    source,
                    ticks_per_m,
                });
            }
            SensorRole::Camera => {
                only(t, name, CAMERA_KEYS)?;
                let px = |k: &str| -> Result<Option<u32>, CalibrationError> {
                    match t.get(k) {
                        None => Ok(None),
                        Some(toml::Value::Integer(i)) => {
                            u32::try_from(*i).map(Some).map_err(|_| {
                                malformed(
                                    format!("{name}.{k}"),
                                    "a pixel count",
                                    &toml::Value::Integer(*i),
                                )
                            })
                        }
                        Some(v) => Err(malformed(format!("{name}.{k}"), "a pixel count", v)),
                    }
                };
                cal.cameras.insert(
                    name.clone(),
                    Camera {
                        width_px: px("width_px")?,
                        height_px: px("height_px")?,
                        fx_px: number(t, name, "fx_px")?,
                        fy_px: number(t, name, "fy_px")?,
                        cx_px: number(t, name, "cx_px")?,
                        cy_px: number(t, name, "cy_px")?,
                        distortion: numbers(t, name, "distortion")?.unwrap_or_default(),
                        mount: mount(t, name, false)?,
                    },
                );
            }
        }
    }
    Ok(cal)
}

/// Earlier runs' flattened record (`lms111.range_bias.angles_deg = "[166.0, …]"`) back
/// into a table; a value that is not TOML stays a string (and its key's check names it).
pub fn unflatten(flat: &BTreeMap<String, String>) -> toml::Table {
    let mut root = toml::Table::new();
    for (key, text) in flat {
        let value = toml::from_str::<toml::Table>(&format!("v = {text}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(text.clone()));
        let parts: Vec<&str> = key.split('.').collect();
        insert(&mut root, &parts, value);
    }
    root
}

/// `value` at the dotted path `parts` of `table`, tables made on the way.
fn insert(table: &mut toml::Table, parts: &[&str], value: toml::Value) {
    match parts {
        [] => {}
        [leaf] => {
            table.insert((*leaf).to_owned(), value);
        }
        [head, rest @ ..] => {
            let entry = table
                .entry((*head).to_owned())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if !entry.is_table() {
                *entry = toml::Value::Table(toml::Table::new());
            }
            if let toml::Value::Table(t) = entry {
                insert(t, rest, value);
            }
        }
    }
}
