//! ERD text files (UMTRI Engineering Research Division format; RoadRuf manual Appendix A),
//! the profile format ProVAL, RoadRuf and the LTPP database exchange.
//!
//! Layout, as in LTPP profile files:
//! ```text
//! ERDFILEV2.00
//!       3,   6295,     -1,      1,      5,       0.0250,     -1,
//! TITLE   LTPP SPS Section 06B410SF: Run 1
//! SHORTNAMLeft    Right   Center
//! UNITSNAMmm      mm      mm
//! XUNITS  m
//! END
//!  0.0 0.0 0.0
//! ```
//! Line 1 identifies the format; line 2 holds, comma-separated, the number of channels, the
//! number of scans (samples), three format fields, the interval of the independent variable
//! (field 6) and one more format field. Keyword lines (an 8-character keyword, then the value)
//! follow until `END`; unknown keywords are ignored. The data are text numbers, one scan after
//! another. Binary ERD (numbers in a `.bin` file beside the header) is not read.
//!
//! `XSTART` (distance of the first scan) is a roadscan keyword; other readers skip it.

use std::fmt::Write as _;
use std::path::Path;

use super::{number, LengthUnit, Profile, ProfileError, Raw, Track};

/// First characters of an ERD file (RoadRuf manual App. A: "ERDFILEV2.00").
pub const MAGIC: &str = "ERDFILEV2.00";
/// Width of a keyword field, characters.
const KEYWORD_WIDTH: usize = 8;

/// Parses ERD text.
pub(crate) fn parse(text: &str, file: &Path) -> Result<Raw, ProfileError> {
    let bad =
        |line: usize, field: &str, expected: &'static str, got: &str| ProfileError::BadHeader {
            file: file.to_path_buf(),
            line,
            field: field.to_string(),
            expected,
            got: got.to_string(),
        };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, first) = lines.next().ok_or(ProfileError::Empty {
        file: file.to_path_buf(),
    })?;
    if !first
        .trim_start()
        .to_ascii_uppercase()
        .starts_with("ERDFILE")
    {
        return Err(bad(1, "format", "ERDFILEV2.00", first.trim()));
    }
    let (fl, format_line) = lines
        .next()
        .ok_or_else(|| bad(2, "format line", "NCHAN, NSCAN, …, DX, …", ""))?;
    let fields: Vec<&str> = format_line
        .split(',')
        .map(str::trim)
        .filter(|f| !f.is_empty())
        .collect();
    if fields.len() < 6 {
        return Err(bad(
            fl,
            "format line",
            "7 comma-separated numbers (NCHAN, NSCAN, …, DX, …)",
            format_line.trim(),
        ));
    }
    let count = |i: usize, name: &str| -> Result<usize, ProfileError> {
        fields[i]
            .parse::<usize>()
            .map_err(|_| ProfileError::BadNumber {
                file: file.to_path_buf(),
                line: fl,
                field: name.to_string(),
                got: fields[i].to_string(),
            })
    };
    let channels = count(0, "NCHAN")?;
    let scans = count(1, "NSCAN")?;
    let dx_raw = number(fields[5], file, fl, "DX")?;
    if channels == 0 {
        return Err(bad(fl, "NCHAN", "at least 1 channel", fields[0]));
    }
    let mut names: Vec<String> = (1..=channels).map(|c| format!("channel{c}")).collect();
    let mut units = vec![LengthUnit::Mm; channels];
    let mut x_unit = LengthUnit::M;
    let mut start = None;
    let mut data_from = None;
    for (lineno, line) in lines.by_ref() {
        let keyword = line
            .get(..KEYWORD_WIDTH.min(line.len()))
            .unwrap_or(line)
            .trim()
            .to_ascii_uppercase();
        let value = line.get(KEYWORD_WIDTH..).unwrap_or("").trim();
        match keyword.as_str() {
            "END" => {
                data_from = Some(lineno);
                break;
            }
            "SHORTNAM" => {
                for (slot, name) in names.iter_mut().zip(value.split_whitespace()) {
                    *slot = name.to_ascii_lowercase();
                }
            }
            "UNITSNAM" => {
                for (c, (slot, unit)) in units.iter_mut().zip(value.split_whitespace()).enumerate()
                {
                    *slot = unit.parse().map_err(|()| ProfileError::BadHeader {
                        file: file.to_path_buf(),
                        line: lineno,
                        field: format!("UNITSNAM channel {}", c + 1),
                        expected: "a length unit (mm, m, in, ft, mils)",
                        got: unit.to_string(),
                    })?;
                }
            }
            "XUNITS" | "GENUNITS" => {
                x_unit = value
                    .parse()
                    .map_err(|()| bad(lineno, &keyword, "a length unit (m, ft)", value))?;
            }
            "XSTART" => start = Some(number(value, file, lineno, "XSTART")?),
            _ => {}
        }
    }
    if data_from.is_none() {
        return Err(bad(
            text.lines().count(),
            "END",
            "an END line closing the header",
            "",
        ));
    };
    let mut values = Vec::with_capacity(channels * scans);
    let mut lines_of_values = Vec::with_capacity(channels * scans);
    for (lineno, line) in lines {
        for token in line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
        {
            let c = values.len() % channels;
            values.push(number(
                token,
                file,
                lineno,
                &format!("{} ({})", names[c], units[c]),
            )?);
            lines_of_values.push(lineno);
        }
    }
    if values.is_empty() && scans > 0 {
        let bin = file.with_extension(format!(
            "{}bin",
            file.extension()
                .and_then(|e| e.to_str())
                .map(|e| format!("{e}."))
                .unwrap_or_default()
        ));
        return Err(ProfileError::BinaryErd {
            file: file.to_path_buf(),
            bin,
        });
    }
    if values.len() != channels * scans {
        return Err(ProfileError::CountMismatch {
            file: file.to_path_buf(),
            channels,
            scans,
            expected: channels * scans,
            got: values.len(),
        });
    }
    let mut raw = Raw {
        interval_m: Some(dx_raw * x_unit.m()),
        start_m: start.map(|s| s * x_unit.m()),
        ..Raw::default()
    };
    raw.tracks = names
        .into_iter()
        .enumerate()
        .map(|(c, name)| Track {
            name,
            elevation_mm: values
                .iter()
                .skip(c)
                .step_by(channels)
                .map(|v| v * units[c].mm())
                .collect(),
        })
        .collect();
    raw.line_of = lines_of_values.iter().step_by(channels).copied().collect();
    Ok(raw)
}

/// Writes a profile as ERD text, heights in mm, distances in m, one scan per line.
#[must_use]
pub fn write(profile: &Profile, title: &str) -> String {
    let nchan = profile.tracks.len();
    let mut out = String::new();
    let _ = writeln!(out, "{MAGIC}");
    let _ = writeln!(
        out,
        "{nchan:>7},{:>7},{:>7},{:>7},{:>7},{:>13},{:>7},",
        profile.samples(),
        -1,
        1,
        5,
        profile.interval_m,
        -1
    );
    let _ = writeln!(out, "{:<8}{}", "TITLE", title.replace(['\n', '\r'], " "));
    let row = |f: &dyn Fn(&Track) -> String| {
        profile
            .tracks
            .iter()
            .map(|t| format!("{:<8}", f(t)))
            .collect::<String>()
    };
    let _ = writeln!(
        out,
        "{:<8}{}",
        "SHORTNAM",
        row(&|t| t.name.replace(char::is_whitespace, "_")).trim_end()
    );
    let _ = writeln!(
        out,
        "{:<8}{}",
        "UNITSNAM",
        row(&|_| "mm".to_string()).trim_end()
    );
    let _ = writeln!(out, "GENNAME Distance");
    let _ = writeln!(out, "XUNITS  m");
    let _ = writeln!(out, "{:<8}{}", "XSTART", profile.start_m);
    let _ = writeln!(out, "END");
    for i in 0..profile.samples() {
        let scan: Vec<String> = profile
            .tracks
            .iter()
            .filter_map(|t| t.elevation_mm.get(i))
            .map(|v| format!("{v}"))
            .collect();
        let _ = writeln!(out, " {}", scan.join(" "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const LTPP_LIKE: &str = "ERDFILEV2.00\n      2,      4,     -1,      1,      5,       0.0250,     -1,\nTITLE   LTPP-like test\nSHORTNAMLeft    Right\nUNITSNAMmm      in\nXUNITS  m\nDATE    11/Apr/1997\n\nEND\n 0.0 1.0\n 0.5 1.5\n 1.0 2.0\n 1.5 2.5\n";

    #[test]
    fn reads_ltpp_style_header_and_data() {
        let raw = parse(LTPP_LIKE, Path::new("r.erd")).unwrap();
        assert_eq!(raw.interval_m, Some(0.025));
        assert_eq!(raw.tracks.len(), 2);
        assert_eq!(raw.tracks[0].name, "left");
        assert_eq!(raw.tracks[0].elevation_mm, vec![0.0, 0.5, 1.0, 1.5]);
        for (got, want) in raw.tracks[1]
            .elevation_mm
            .iter()
            .zip([25.4, 38.1, 50.8, 63.5])
        {
            assert!((got - want).abs() < 1e-12);
        }
        assert_eq!(raw.line_of, vec![10, 11, 12, 13]);
    }

    #[test]
    fn bad_erd_names_line_and_field() {
        let short = LTPP_LIKE.replace(" 1.5 2.5\n", "");
        let err = parse(&short, Path::new("r.erd")).unwrap_err();
        assert!(
            matches!(
                err,
                ProfileError::CountMismatch {
                    expected: 8,
                    got: 6,
                    ..
                }
            ),
            "{err}"
        );
        let bad = LTPP_LIKE.replace(" 1.0 2.0", " 1.0 2,0x");
        let err = parse(&bad, Path::new("r.erd")).unwrap_err();
        assert_eq!(
            err.to_string(),
            "r.erd:12: field left (mm): expected a number, got \"0x\""
        );
        let no_end = LTPP_LIKE.replace("END\n", "");
        assert!(matches!(
            parse(&no_end, Path::new("r.erd")),
            Err(ProfileError::BadHeader { .. })
        ));
        let unit = LTPP_LIKE.replace("mm      in", "mm      furlong");
        let err = parse(&unit, Path::new("r.erd")).unwrap_err();
        assert!(
            err.to_string().contains("r.erd:5: UNITSNAM channel 2"),
            "{err}"
        );
        let binary = LTPP_LIKE.split("END\n").next().unwrap().to_string() + "END\n";
        assert!(matches!(
            parse(&binary, Path::new("r.erd")),
            Err(ProfileError::BinaryErd { .. })
        ));
        assert!(parse("HELLO\n", Path::new("r.erd")).is_err());
    }
}
