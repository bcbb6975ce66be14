//! Headerless column text: distance in m, then one height column (or left and right), separated
//! by tabs or spaces. This is the layout of the EN 13036-5 reference profiles (ERPUG) and of
//! the Šroubek–Šorel profiles; `#` starts a comment line.

use std::path::Path;

use super::{number, LengthUnit, ProfileError, Raw, Track};

/// Parses column text; heights are in `unit` (the layout carries no units).
pub(crate) fn parse(text: &str, file: &Path, unit: LengthUnit) -> Result<Raw, ProfileError> {
    let mut raw = Raw::default();
    let mut x = Vec::new();
    let mut width = None;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|f| !f.is_empty())
            .collect();
        let expected = *width.get_or_insert(fields.len());
        if fields.len() != expected || !(2..=3).contains(&fields.len()) {
            return Err(ProfileError::FieldCount {
                file: file.to_path_buf(),
                line: lineno,
                expected: if (2..=3).contains(&expected) {
                    expected
                } else {
                    2
                },
                got: fields.len(),
            });
        }
        if raw.tracks.is_empty() {
            let names: &[&str] = if fields.len() == 2 {
                &["elevation"]
            } else {
                &["left", "right"]
            };
            raw.tracks = names
                .iter()
                .map(|n| Track {
                    name: (*n).to_string(),
                    elevation_mm: Vec::new(),
                })
                .collect();
        }
        x.push(number(fields[0], file, lineno, "1 (distance, m)")?);
        for (c, (track, field)) in raw.tracks.iter_mut().zip(&fields[1..]).enumerate() {
            let name = format!("{} ({}, {unit})", c + 2, track.name);
            track
                .elevation_mm
                .push(number(field, file, lineno, &name)? * unit.mm());
        }
        raw.line_of.push(lineno);
    }
    raw.distance_m = Some(x);
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_en_layout_and_names_bad_fields() {
        let raw = parse(
            "0.050\t-0.917510\n0.100\t-1.370000\n",
            Path::new("low.txt"),
            LengthUnit::Mm,
        )
        .unwrap();
        assert_eq!(raw.distance_m, Some(vec![0.05, 0.1]));
        assert_eq!(raw.tracks[0].elevation_mm, vec![-0.91751, -1.37]);
        let raw = parse("478.0 583.1370 583.0\n", Path::new("p"), LengthUnit::M).unwrap();
        assert_eq!(raw.tracks.len(), 2);
        assert!((raw.tracks[0].elevation_mm[0] - 583_137.0).abs() < 1e-6);
        let err = parse("0.05 1\n0.10 x1\n", Path::new("low.txt"), LengthUnit::Mm).unwrap_err();
        assert_eq!(
            err.to_string(),
            "low.txt:2: field 2 (elevation, mm): expected a number, got \"x1\""
        );
        let err = parse("0.05 1\n0.10 1 2\n", Path::new("low.txt"), LengthUnit::Mm).unwrap_err();
        assert!(matches!(
            err,
            ProfileError::FieldCount {
                line: 2,
                expected: 2,
                got: 3,
                ..
            }
        ));
    }
}
