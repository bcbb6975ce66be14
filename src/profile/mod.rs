//! Longitudinal road profiles and their file formats: CSV with a header, ProVAL/UMTRI ERD text,
//! and the headerless column text of the EN 13036-5 reference profiles.
//!
//! Readers parse text into a [`Profile`] (heights in mm, uniform interval in m); they do no
//! analysis. Every error names the file, and where it has one the line and field.

pub mod columns;
pub mod csv;
pub mod erd;
pub mod spacing;
pub mod units;

use std::path::{Path, PathBuf};

pub use spacing::{resample_linear, uniform_interval, SpacingIssue};
pub use units::LengthUnit;

/// One wheel path (or any longitudinal line) of heights.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Name from the file ("left", "right", "elevation", …).
    pub name: String,
    /// Heights, mm, one per sample.
    pub elevation_mm: Vec<f64>,
}

/// A uniformly sampled profile with one or more tracks of equal length.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Distance of the first sample, m.
    pub start_m: f64,
    /// Sampling interval, m.
    pub interval_m: f64,
    /// The tracks, all with the same number of samples.
    pub tracks: Vec<Track>,
    /// How the interval was established.
    pub spacing: Spacing,
}

/// Where the sampling interval of a [`Profile`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// Measured from a uniform distance column.
    Uniform,
    /// Stated by the file header (ERD) or by the user, no distance column.
    Declared,
    /// Declared by the user over an irregular distance column, which was ignored (the thesis'
    /// practice of using the mean scan-line spacing).
    DeclaredOverIrregular,
    /// Linearly resampled from an irregular distance column.
    Resampled,
}

impl Profile {
    /// Number of samples per track.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.tracks.first().map_or(0, |t| t.elevation_mm.len())
    }

    /// Distance of the last sample, m.
    #[must_use]
    pub fn end_m(&self) -> f64 {
        self.start_m + self.samples().saturating_sub(1) as f64 * self.interval_m
    }

    /// Where segment 1 starts: 0 when the first sample sits one interval after zero (files such
    /// as the EN 13036-5 references leave out the point at x = 0, so segment 1 is (0, 20]),
    /// otherwise the first sample.
    #[must_use]
    pub fn segment_origin_m(&self) -> f64 {
        if (self.start_m - self.interval_m).abs() <= spacing::STEP_TOLERANCE * self.interval_m {
            0.0
        } else {
            self.start_m
        }
    }
}

/// Largest ratio of mean measured spacing to resampled interval accepted by `--resample`.
pub const MAX_UPSAMPLING: f64 = 16.0;

/// Profile file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated with a header naming columns and units (`distance_m,left_mm,right_mm`).
    Csv,
    /// UMTRI ERD text (`ERDFILEV2.00` … `END`, then numbers), as read by ProVAL and RoadRuf.
    Erd,
    /// Headerless whitespace columns: distance (m) then one or more heights (EN 13036-5 layout).
    Columns,
}

/// Reader options for what a file may not say itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReadOptions {
    /// Sampling interval declared by the user, m: replaces the distance column.
    pub interval_m: Option<f64>,
    /// Resample an irregular distance column linearly to its mean (or declared) interval.
    pub resample: bool,
    /// Height unit of headerless columns (default mm).
    pub column_unit: Option<LengthUnit>,
}

/// Why a profile file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// File.
        file: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The file is not text.
    #[error("{file}: not UTF-8 text (byte {offset})")]
    NotText {
        /// File.
        file: PathBuf,
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// No data rows.
    #[error("{file}: no profile samples")]
    Empty {
        /// File.
        file: PathBuf,
    },
    /// A field is not a number.
    #[error("{file}:{line}: field {field}: expected a number, got {got:?}")]
    BadNumber {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Field name or 1-based column.
        field: String,
        /// The text found.
        got: String,
    },
    /// A row has the wrong number of fields.
    #[error("{file}:{line}: expected {expected} fields, got {got}")]
    FieldCount {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Fields expected.
        expected: usize,
        /// Fields found.
        got: usize,
    },
    /// A header line is missing or malformed.
    #[error("{file}:{line}: {field}: expected {expected}, got {got:?}")]
    BadHeader {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Header field.
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The text found.
        got: String,
    },
    /// ERD data count differs from the header.
    #[error("{file}: header declares {expected} values ({channels} channels × {scans} scans), data has {got}")]
    CountMismatch {
        /// File.
        file: PathBuf,
        /// Channels declared.
        channels: usize,
        /// Scans declared.
        scans: usize,
        /// Values expected.
        expected: usize,
        /// Values found.
        got: usize,
    },
    /// Distances do not increase.
    #[error("{file}:{line}: distance {got_m} m is not above the previous {previous_m} m")]
    NotIncreasing {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Previous distance, m.
        previous_m: f64,
        /// This distance, m.
        got_m: f64,
    },
    /// Distances are not uniformly spaced.
    #[error("{file}:{line}: irregular spacing: step {got_m} m, mean interval {expected_m} m (declare --interval or use --resample)")]
    NonUniform {
        /// File.
        file: PathBuf,
        /// 1-based line where the odd step ends.
        line: usize,
        /// Mean interval, m.
        expected_m: f64,
        /// The step found, m.
        got_m: f64,
    },
    /// No distances and no declared interval.
    #[error("{file}: no distance column or DX; declare the sampling interval (--interval)")]
    NoInterval {
        /// File.
        file: PathBuf,
    },
    /// The declared interval is not positive.
    #[error("{file}: sampling interval must be a positive length in m, got {got_m}")]
    BadInterval {
        /// File.
        file: PathBuf,
        /// Interval, m.
        got_m: f64,
    },
    /// ERD with its data in a separate binary file.
    #[error("{file}: binary ERD data ({bin}) is not supported; export the profile as ERD text")]
    BinaryErd {
        /// File.
        file: PathBuf,
        /// The .bin file.
        bin: PathBuf,
    },
}

/// Raw parse result before spacing is settled. `line_of` maps each sample to its 1-based line.
#[derive(Debug, Default)]
pub(crate) struct Raw {
    pub distance_m: Option<Vec<f64>>,
    pub interval_m: Option<f64>,
    pub start_m: Option<f64>,
    pub tracks: Vec<Track>,
    pub line_of: Vec<usize>,
}

/// Guesses the format from the extension, then from the first meaningful line.
#[must_use]
pub fn detect(path: &Path, text: &str) -> Format {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("csv") => return Format::Csv,
        Some("erd") => return Format::Erd,
        _ => {}
    }
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    if first.to_ascii_uppercase().starts_with("ERDFILE") {
        Format::Erd
    } else if first.contains(',') && first.chars().any(|c| c.is_ascii_alphabetic()) {
        Format::Csv
    } else {
        Format::Columns
    }
}

/// Reads a profile file, detecting its format.
pub fn read(path: &Path, options: &ReadOptions) -> Result<Profile, ProfileError> {
    let bytes = std::fs::read(path).map_err(|source| ProfileError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let text = std::str::from_utf8(&bytes).map_err(|e| ProfileError::NotText {
        file: path.to_path_buf(),
        offset: e.valid_up_to(),
    })?;
    parse(text, detect(path, text), path, options)
}

/// Parses profile text of a known format; `file` is only used in errors.
pub fn parse(
    text: &str,
    format: Format,
    file: &Path,
    options: &ReadOptions,
) -> Result<Profile, ProfileError> {
    let raw = match format {
        Format::Csv => csv::parse(text, file)?,
        Format::Erd => erd::parse(text, file)?,
        Format::Columns => {
            columns::parse(text, file, options.column_unit.unwrap_or(LengthUnit::Mm))?
        }
    };
    settle(raw, file, options)
}

/// Fixes the interval: declared by the user, by the header, or measured from distances.
fn settle(raw: Raw, file: &Path, options: &ReadOptions) -> Result<Profile, ProfileError> {
    let file_buf = || file.to_path_buf();
    let n = raw.tracks.first().map_or(0, |t| t.elevation_mm.len());
    if n == 0 {
        return Err(ProfileError::Empty { file: file_buf() });
    }
    if let Some(dx) = options.interval_m {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(ProfileError::BadInterval {
                file: file_buf(),
                got_m: dx,
            });
        }
    }
    let line = |i: usize| raw.line_of.get(i).copied().unwrap_or(0);
    let Some(x) = raw.distance_m else {
        let dx = options
            .interval_m
            .or(raw.interval_m)
            .ok_or(ProfileError::NoInterval { file: file_buf() })?;
        if !(dx.is_finite() && dx > 0.0) {
            return Err(ProfileError::BadInterval {
                file: file_buf(),
                got_m: dx,
            });
        }
        return Ok(Profile {
            start_m: raw.start_m.unwrap_or(0.0),
            interval_m: dx,
            tracks: raw.tracks,
            spacing: Spacing::Declared,
        });
    };
    let start_m = x.first().copied().unwrap_or(0.0);
    let to_error = |issue: SpacingIssue| match issue {
        SpacingIssue::NotIncreasing {
            index,
            previous_m,
            got_m,
        } => ProfileError::NotIncreasing {
            file: file_buf(),
            line: line(index),
            previous_m,
            got_m,
        },
        SpacingIssue::NonUniform {
            index,
            expected_m,
            got_m,
        } => ProfileError::NonUniform {
            file: file_buf(),
            line: line(index),
            expected_m,
            got_m,
        },
    };
    match spacing::uniform_interval(&x) {
        Ok(dx) => {
            let interval_m = if n < 2 {
                options
                    .interval_m
                    .ok_or(ProfileError::NoInterval { file: file_buf() })?
            } else {
                options.interval_m.unwrap_or(dx)
            };
            let spacing = if options.interval_m.is_some() {
                Spacing::Declared
            } else {
                Spacing::Uniform
            };
            Ok(Profile {
                start_m,
                interval_m,
                tracks: raw.tracks,
                spacing,
            })
        }
        Err(issue @ SpacingIssue::NotIncreasing { .. }) => Err(to_error(issue)),
        Err(_) if options.resample => {
            let mean = spacing::mean_interval(&x).map_err(to_error)?;
            let dx = options.interval_m.unwrap_or(mean);
            // Resampling far below the measured spacing invents data (and memory): refuse it.
            if dx < mean / MAX_UPSAMPLING {
                return Err(ProfileError::BadInterval {
                    file: file_buf(),
                    got_m: dx,
                });
            }
            let tracks = raw
                .tracks
                .into_iter()
                .map(|t| Track {
                    elevation_mm: resample_linear(&x, &t.elevation_mm, dx),
                    name: t.name,
                })
                .collect();
            Ok(Profile {
                start_m,
                interval_m: dx,
                tracks,
                spacing: Spacing::Resampled,
            })
        }
        Err(issue) => match options.interval_m {
            Some(dx) => Ok(Profile {
                start_m,
                interval_m: dx,
                tracks: raw.tracks,
                spacing: Spacing::DeclaredOverIrregular,
            }),
            None => Err(to_error(issue)),
        },
    }
}

/// Parses one numeric field, naming it in the error.
pub(crate) fn number(
    text: &str,
    file: &Path,
    line: usize,
    field: &str,
) -> Result<f64, ProfileError> {
    let t = text.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ProfileError::BadNumber {
            file: file.to_path_buf(),
            line,
            field: field.to_string(),
            got: t.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_by_extension_then_content() {
        assert_eq!(detect(Path::new("a.CSV"), ""), Format::Csv);
        assert_eq!(detect(Path::new("a.erd"), ""), Format::Erd);
        assert_eq!(detect(Path::new("a.txt"), "ERDFILEV2.00\n"), Format::Erd);
        assert_eq!(
            detect(Path::new("a.txt"), "distance_m,elevation_mm\n"),
            Format::Csv
        );
        assert_eq!(detect(Path::new("a.txt"), "0.050\t-0.9\n"), Format::Columns);
    }

    #[test]
    fn irregular_distances_are_refused_declared_or_resampled() {
        let text = "0.0 1\n0.1 2\n0.25 3\n0.3 4\n";
        let f = Path::new("p.txt");
        let err = parse(text, Format::Columns, f, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(err, ProfileError::NonUniform { line: 3, .. }),
            "{err}"
        );
        assert!(err.to_string().starts_with("p.txt:3:"));
        let declared = ReadOptions {
            interval_m: Some(0.1),
            ..ReadOptions::default()
        };
        let p = parse(text, Format::Columns, f, &declared).unwrap();
        assert_eq!(
            (p.interval_m, p.spacing),
            (0.1, Spacing::DeclaredOverIrregular)
        );
        let resample = ReadOptions {
            resample: true,
            ..ReadOptions::default()
        };
        let p = parse(text, Format::Columns, f, &resample).unwrap();
        assert_eq!(p.spacing, Spacing::Resampled);
        assert_eq!(p.samples(), 4);
        let dup = "0.0 1\n0.1 2\n0.1 3\n";
        assert!(matches!(
            parse(dup, Format::Columns, f, &resample),
            Err(ProfileError::NotIncreasing { line: 3, .. })
        ));
    }

    #[test]
    fn origin_is_zero_when_the_zero_point_is_left_out() {
        let p = Profile {
            start_m: 0.05,
            interval_m: 0.05,
            tracks: vec![],
            spacing: Spacing::Uniform,
        };
        assert_eq!(p.segment_origin_m(), 0.0);
        let p = Profile {
            start_m: 478.0,
            interval_m: 0.25,
            tracks: vec![],
            spacing: Spacing::Uniform,
        };
        assert_eq!(p.segment_origin_m(), 478.0);
    }
}
