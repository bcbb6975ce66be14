//! Field access shared by the sentence decoders: empty means `None`, malformed is an error.

use super::SentenceError;

/// Time of day in UTC as sent (`hhmmss.sss`), kept exact: no float rounding of the fraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct UtcTimeOfDay {
    pub hour: u8,
    pub minute: u8,
    /// 0–60 (60 only in a leap second).
    pub second: u8,
    pub nanosecond: u32,
}

impl UtcTimeOfDay {
    /// `hh:mm:ss.fff` (milliseconds, or nanoseconds when the receiver sent finer digits).
    pub fn iso(&self) -> String {
        if self.nanosecond.is_multiple_of(1_000_000) {
            format!(
                "{:02}:{:02}:{:02}.{:03}",
                self.hour,
                self.minute,
                self.second,
                self.nanosecond / 1_000_000
            )
        } else {
            format!(
                "{:02}:{:02}:{:02}.{:09}",
                self.hour, self.minute, self.second, self.nanosecond
            )
        }
    }

    pub fn seconds_of_day(&self) -> f64 {
        f64::from(self.hour) * 3600.0
            + f64::from(self.minute) * 60.0
            + f64::from(self.second)
            + f64::from(self.nanosecond) * 1e-9
    }
}

/// Calendar date (UTC).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct UtcDate {
    pub year: u16,
    pub month: u8,
    pub day: u8,
}

/// ISO 8601 UTC instant `YYYY-MM-DDThh:mm:ss.fffZ`.
pub fn iso_datetime(date: UtcDate, time: UtcTimeOfDay) -> String {
    format!(
        "{:04}-{:02}-{:02}T{}Z",
        date.year,
        date.month,
        date.day,
        time.iso()
    )
}

/// The comma-separated fields after the address, with the sentence name for error messages.
pub struct Fields<'a> {
    sentence: &'static str,
    parts: Vec<&'a str>,
}

impl<'a> Fields<'a> {
    /// `data` is the body after the address field and its comma.
    pub fn new(sentence: &'static str, data: &'a str) -> Self {
        Self {
            sentence,
            parts: data.split(',').collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.parts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// Raw text of field `i`, `None` when absent or empty.
    pub fn str(&self, i: usize) -> Option<&'a str> {
        self.parts.get(i).copied().filter(|s| !s.is_empty())
    }

    fn bad(&self, i: usize, field: &'static str, expected: &'static str) -> SentenceError {
        SentenceError::BadField {
            sentence: self.sentence,
            field,
            index: i,
            expected,
            got: self.parts.get(i).copied().unwrap_or_default().to_owned(),
        }
    }

    pub fn f64(&self, i: usize, field: &'static str) -> Result<Option<f64>, SentenceError> {
        match self.str(i) {
            None => Ok(None),
            Some(s) => s
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| self.bad(i, field, "a decimal number")),
        }
    }

    pub fn uint<T: std::str::FromStr>(
        &self,
        i: usize,
        field: &'static str,
    ) -> Result<Option<T>, SentenceError> {
        match self.str(i) {
            None => Ok(None),
            Some(s) => s
                .parse::<T>()
                .map(Some)
                .map_err(|_| self.bad(i, field, "an unsigned integer")),
        }
    }

    /// Single character flag (status, mode, unit letters).
    pub fn char(&self, i: usize, field: &'static str) -> Result<Option<char>, SentenceError> {
        match self.str(i) {
            None => Ok(None),
            Some(s) => {
                let mut chars = s.chars();
                match (chars.next(), chars.next()) {
                    (Some(c), None) => Ok(Some(c)),
                    _ => Err(self.bad(i, field, "one character")),
                }
            }
        }
    }

    /// `(d)ddmm.mmmm` at `i` and hemisphere letter at `i + 1` → signed degrees (N/E positive).
    /// `degree_digits` is 2 for latitude, 3 for longitude [reference §1].
    pub fn angle(
        &self,
        i: usize,
        field: &'static str,
        degree_digits: usize,
    ) -> Result<Option<f64>, SentenceError> {
        let (Some(value), hemi) = (self.str(i), self.str(i + 1)) else {
            return Ok(None);
        };
        let expected = if degree_digits == 2 {
            "ddmm.mmmm"
        } else {
            "dddmm.mmmm"
        };
        let bad = || self.bad(i, field, expected);
        let int_len = value.find('.').unwrap_or(value.len());
        if int_len < degree_digits + 2 || !value.is_ascii() {
            return Err(bad());
        }
        let (deg_text, min_text) = value.split_at(int_len - 2);
        let degrees: f64 = deg_text.parse().map_err(|_| bad())?;
        let minutes: f64 = min_text.parse().map_err(|_| bad())?;
        if !(0.0..60.0).contains(&minutes) || deg_text.starts_with(['-', '+']) {
            return Err(bad());
        }
        let magnitude = degrees + minutes / 60.0;
        let sign = match (hemi, degree_digits) {
            (Some("N"), 2) | (Some("E"), 3) => 1.0,
            (Some("S"), 2) | (Some("W"), 3) => -1.0,
            _ => {
                return Err(self.bad(
                    i + 1,
                    if degree_digits == 2 { "N/S" } else { "E/W" },
                    "a hemisphere letter",
                ))
            }
        };
        Ok(Some(sign * magnitude))
    }

    /// `hhmmss[.s…]`.
    pub fn time(&self, i: usize) -> Result<Option<UtcTimeOfDay>, SentenceError> {
        let Some(s) = self.str(i) else {
            return Ok(None);
        };
        let bad = || self.bad(i, "utc", "hhmmss.ss");
        let (whole, frac) = s.split_once('.').unwrap_or((s, ""));
        if whole.len() != 6 || !whole.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        let two = |k: usize| whole.get(k..k + 2).and_then(|t| t.parse::<u8>().ok());
        let (Some(hour), Some(minute), Some(second)) = (two(0), two(2), two(4)) else {
            return Err(bad());
        };
        if hour > 23 || minute > 59 || second > 60 {
            return Err(bad());
        }
        if frac.len() > 9 || !frac.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        let mut nanosecond = 0u32;
        for k in 0..9 {
            let digit = frac.as_bytes().get(k).map_or(0, |c| u32::from(c - b'0'));
            nanosecond = nanosecond * 10 + digit;
        }
        Ok(Some(UtcTimeOfDay {
            hour,
            minute,
            second,
            nanosecond,
        }))
    }
}

/// Checked calendar date; `field` names the source for the error.
pub fn date(
    sentence: &'static str,
    field: &'static str,
    year: u16,
    month: u8,
    day: u8,
) -> Result<UtcDate, SentenceError> {
    if !(1..=12).contains(&month) || !(1..=31).contains(&day) {
        return Err(SentenceError::BadField {
            sentence,
            field,
            index: 0,
            expected: "a calendar date",
            got: format!("{year:04}-{month:02}-{day:02}"),
        });
    }
    Ok(UtcDate { year, month, day })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_follow_degrees_then_minutes() {
        let f = Fields::new("T", "4134.49821229,N,09345.03351845,W,4807.038,S");
        let lat = f.angle(0, "lat", 2).unwrap().unwrap();
        assert!((lat - (41.0 + 34.49821229 / 60.0)).abs() < 1e-12);
        let lon = f.angle(2, "lon", 3).unwrap().unwrap();
        assert!((lon + (93.0 + 45.03351845 / 60.0)).abs() < 1e-12);
        assert!(f.angle(4, "lat", 2).unwrap().unwrap() < 0.0);
        assert!(Fields::new("T", "12.5,N").angle(0, "lat", 2).is_err());
        assert!(Fields::new("T", "4807.038,X").angle(0, "lat", 2).is_err());
        assert_eq!(Fields::new("T", ",N").angle(0, "lat", 2).unwrap(), None);
    }

    #[test]
    fn time_keeps_the_fraction_exactly() {
        let t = Fields::new("T", "132820.60").time(0).unwrap().unwrap();
        assert_eq!(
            (t.hour, t.minute, t.second, t.nanosecond),
            (13, 28, 20, 600_000_000)
        );
        assert_eq!(t.iso(), "13:28:20.600");
        assert!(Fields::new("T", "2460.0").time(0).is_err());
        assert!(Fields::new("T", "256000").time(0).is_err());
        assert!(Fields::new("T", "12000x").time(0).is_err());
    }
}
