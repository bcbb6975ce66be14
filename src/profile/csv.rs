//! CSV profiles with a header that names each column and its unit:
//! `distance_m,elevation_mm` or `distance_m,left_mm,right_mm` (suffixes `_mm`, `_m`, `_in`,
//! `_ft`, `_mils`). The distance column may be left out if the interval is declared.

use std::fmt::Write as _;
use std::path::Path;

use super::{number, LengthUnit, Profile, ProfileError, Raw, Track};

/// Splits `name_unit` into the name and unit, e.g. `left_mm` → ("left", mm).
fn split_unit(column: &str) -> Option<(&str, LengthUnit)> {
    let (name, unit) = column.rsplit_once('_')?;
    Some((name, unit.parse().ok()?))
}

/// Parses CSV text.
pub(crate) fn parse(text: &str, file: &Path) -> Result<Raw, ProfileError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(ProfileError::Empty {
            file: file.to_path_buf(),
        });
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut distance: Option<(usize, LengthUnit)> = None;
    let mut heights: Vec<(usize, LengthUnit)> = Vec::new();
    let mut raw = Raw::default();
    for (c, column) in columns.iter().enumerate() {
        let Some((name, unit)) = split_unit(column) else {
            return Err(ProfileError::BadHeader {
                file: file.to_path_buf(),
                line: header_line,
                field: format!("column {}", c + 1),
                expected: "a name with a unit suffix such as distance_m or left_mm",
                got: (*column).to_string(),
            });
        };
        let lower = name.to_ascii_lowercase();
        if matches!(lower.as_str(), "distance" | "station" | "x" | "chainage") {
            distance = Some((c, unit));
        } else {
            let name = lower
                .strip_suffix("_elevation")
                .or_else(|| lower.strip_suffix("_height"))
                .unwrap_or(&lower);
            raw.tracks.push(Track {
                name: name.to_string(),
                elevation_mm: Vec::new(),
            });
            heights.push((c, unit));
        }
    }
    if heights.is_empty() {
        return Err(ProfileError::BadHeader {
            file: file.to_path_buf(),
            line: header_line,
            field: "header".to_string(),
            expected: "at least one height column such as elevation_mm",
            got: header.to_string(),
        });
    }
    let mut x = Vec::new();
    for (lineno, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != columns.len() {
            return Err(ProfileError::FieldCount {
                file: file.to_path_buf(),
                line: lineno,
                expected: columns.len(),
                got: fields.len(),
            });
        }
        if let Some((c, unit)) = distance {
            x.push(number(fields[c], file, lineno, columns[c])? * unit.m());
        }
        for (track, &(c, unit)) in raw.tracks.iter_mut().zip(&heights) {
            track
                .elevation_mm
                .push(number(fields[c], file, lineno, columns[c])? * unit.mm());
        }
        raw.line_of.push(lineno);
    }
    if distance.is_some() {
        raw.distance_m = Some(x);
    }
    Ok(raw)
}

/// Writes a profile as CSV (`distance_m,<track>_mm,…`), with shortest round-trip numbers.
#[must_use]
pub fn write(profile: &Profile) -> String {
    let mut out = String::from("distance_m");
    for t in &profile.tracks {
        let _ = write!(out, ",{}_mm", t.name);
    }
    out.push('\n');
    for i in 0..profile.samples() {
        let _ = write!(out, "{}", profile.start_m + i as f64 * profile.interval_m);
        for t in &profile.tracks {
            if let Some(v) = t.elevation_mm.get(i) {
                let _ = write!(out, ",{v}");
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_units_convert_and_errors_name_the_field() {
        let raw = parse(
            "distance_ft,left_in,right_mm\n0,1,2\n1,2,3\n",
            Path::new("a.csv"),
        )
        .unwrap();
        assert_eq!(raw.distance_m, Some(vec![0.0, 0.3048]));
        assert_eq!(raw.tracks[0].name, "left");
        assert_eq!(raw.tracks[0].elevation_mm, vec![25.4, 50.8]);
        let err = parse(
            "distance_m,elevation_mm\n0,1\n0.1,oops\n",
            Path::new("a.csv"),
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.csv:3: field elevation_mm: expected a number, got \"oops\""
        );
        let err = parse("distance,elevation\n", Path::new("a.csv")).unwrap_err();
        assert!(
            matches!(err, ProfileError::BadHeader { line: 1, .. }),
            "{err}"
        );
        let err = parse("distance_m,elevation_mm\n0\n", Path::new("a.csv")).unwrap_err();
        assert!(matches!(
            err,
            ProfileError::FieldCount {
                line: 2,
                expected: 2,
                got: 1,
                ..
            }
        ));
    }
}
