//! Where `device = "sim"` points: the emulator's state file names its pseudo-terminals.
//!
//! The file is JSON written by `roadscan sim --scene S`. The path of a sensor kind is looked
//! up as `<kind>` at the top level or inside `ptys`/`serial`/`devices`, either a string or an
//! object with `path`/`device`/`pty`; `odometer` also answers to `odo`.

use std::path::{Path, PathBuf};

use serde_json::Value;
use thiserror::Error;

use crate::run::schema::SensorKind;

/// File name of the emulator's state file in the runtime directory.
pub const STATE_FILE_NAME: &str = "sim.json";

#[derive(Debug, Error)]
pub enum SimStateError {
    #[error("emulator state file {path} cannot be read ({source}); is `roadscan sim --scene …` running?")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("emulator state file {path} is not JSON: {reason}")]
    Parse { path: PathBuf, reason: String },
    #[error("emulator state file {path} names no {kind} device")]
    Missing { path: PathBuf, kind: &'static str },
}

/// The runtime directory roadscan uses: `$XDG_RUNTIME_DIR/roadscan`, else
/// `/tmp/roadscan-$UID` (the control socket lives here too).
pub fn runtime_dir() -> PathBuf {
    match std::env::var_os("XDG_RUNTIME_DIR").filter(|v| !v.is_empty()) {
        Some(dir) => PathBuf::from(dir).join("roadscan"),
        None => {
            // SAFETY: getuid has no preconditions and cannot fail.
            let uid = unsafe { libc::getuid() };
            PathBuf::from(format!("/tmp/roadscan-{uid}"))
        }
    }
}

/// The emulator's default state file (as `roadscan sim --scene` writes it):
/// `$XDG_RUNTIME_DIR/roadscan/sim.json`, else `/tmp/roadscan-sim-$UID.json`.
pub fn default_state_file() -> PathBuf {
    match std::env::var_os("XDG_RUNTIME_DIR").filter(|v| !v.is_empty()) {
        Some(dir) => PathBuf::from(dir).join("roadscan").join(STATE_FILE_NAME),
        None => {
            // SAFETY: getuid has no preconditions and cannot fail.
            let uid = unsafe { libc::getuid() };
            PathBuf::from(format!("/tmp/roadscan-sim-{uid}.json"))
        }
    }
}

/// Device path of `kind` in the state file at `path`.
pub fn device_for(path: &Path, kind: SensorKind) -> Result<PathBuf, SimStateError> {
    let text = std::fs::read_to_string(path).map_err(|source| SimStateError::Read {
        path: path.into(),
        source,
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| SimStateError::Parse {
        path: path.into(),
        reason: e.to_string(),
    })?;
    find_device(&v, kind)
        .map(PathBuf::from)
        .ok_or(SimStateError::Missing {
            path: path.into(),
            kind: kind.name(),
        })
}

/// `host:port` the emulator serves scanner `kind` on (the first, when it serves several).
pub fn address_for(path: &Path, kind: SensorKind) -> Result<String, SimStateError> {
    let text = std::fs::read_to_string(path).map_err(|source| SimStateError::Read {
        path: path.into(),
        source,
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| SimStateError::Parse {
        path: path.into(),
        reason: e.to_string(),
    })?;
    let entry = v.get(kind.name());
    let first = entry
        .and_then(Value::as_array)
        .and_then(|a| a.first())
        .or(entry);
    first.and_then(as_path).ok_or(SimStateError::Missing {
        path: path.into(),
        kind: kind.name(),
    })
}

fn find_device(v: &Value, kind: SensorKind) -> Option<String> {
    let names: &[&str] = match kind {
        SensorKind::Odometer => &["odometer", "odo"],
        other => &[other.name()],
    };
    let scopes = [
        Some(v),
        v.get("ptys"),
        v.get("serial"),
        v.get("devices"),
        v.get("sensors"),
    ];
    for scope in scopes.into_iter().flatten() {
        for name in names {
            if let Some(entry) = scope.get(*name) {
                if let Some(s) = as_path(entry) {
                    return Some(s);
                }
            }
        }
        // A list of {"kind"/"name": …, "path": …}.
        if let Some(list) = scope.as_array() {
            for e in list {
                let k = e
                    .get("kind")
                    .or_else(|| e.get("name"))
                    .or_else(|| e.get("sensor"))
                    .and_then(Value::as_str);
                if k.is_some_and(|k| names.contains(&k.to_ascii_lowercase().as_str())) {
                    if let Some(s) = as_path(e) {
                        return Some(s);
                    }
                }
            }
        }
    }
    None
}

fn as_path(entry: &Value) -> Option<String> {
    if let Some(s) = entry.as_str() {
        return Some(s.to_owned());
    }
    ["path", "device", "pty"]
        .iter()
        .find_map(|k| entry.get(*k).and_then(Value::as_str).map(str::to_owned))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn finds_devices_in_the_usual_shapes() {
        let a = json!({"gps": "/dev/pts/3", "imu": {"path": "/dev/pts/4"}});
        assert_eq!(
            find_device(&a, SensorKind::Gps).as_deref(),
            Some("/dev/pts/3")
        );
        assert_eq!(
            find_device(&a, SensorKind::Imu).as_deref(),
            Some("/dev/pts/4")
        );
        let b = json!({"ptys": [{"sensor": "Odometer", "pty": "/dev/pts/9"}]});
        assert_eq!(
            find_device(&b, SensorKind::Odometer).as_deref(),
            Some("/dev/pts/9")
        );
        assert_eq!(find_device(&b, SensorKind::Gps), None);
    }
}
