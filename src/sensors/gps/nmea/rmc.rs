//! RMC — recommended minimum specific GNSS data [reference §1, "NMEA Revealed" RMC].
//!
//! ```text
//! $--RMC,hhmmss.ss,A,ddmm.mm,a,dddmm.mm,a,x.x,x.x,ddmmyy,x.x,a,m,s*hh
//!        0         1 2       3 4        5 6   7   8      9   10 11 12
//! ```

use super::fields::{date, Fields, UtcDate, UtcTimeOfDay};
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Rmc {
    pub utc_time: Option<UtcTimeOfDay>,
    /// `A` valid, `V` void/warning.
    pub status: Option<char>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub speed_kn: Option<f64>,
    /// Course over ground, degrees true (track, not heading).
    pub course_deg: Option<f64>,
    pub date: Option<UtcDate>,
    /// Magnetic variation, east positive.
    pub magvar_deg: Option<f64>,
    /// FAA mode letter (NMEA 2.3+).
    pub mode: Option<char>,
    /// Navigational status (NMEA 4.1+).
    pub nav_status: Option<char>,
}

/// Two-digit RMC years: 80–99 are 19xx, 00–79 are 20xx (gpsd's pivot; GPS began in 1980).
pub const RMC_CENTURY_PIVOT_YY: u16 = 80;

pub fn parse(data: &str) -> Result<Rmc, SentenceError> {
    let f = Fields::new("RMC", data);
    let date = match f.str(8) {
        None => None,
        Some(s) => Some(parse_ddmmyy(s)?),
    };
    let magvar_deg = match (f.f64(9, "magvar")?, f.char(10, "magvar_ew")?) {
        (Some(v), Some('W')) => Some(-v),
        (Some(v), _) => Some(v),
        (None, _) => None,
    };
    Ok(Rmc {
        utc_time: f.time(0)?,
        status: f.char(1, "status")?,
        lat_deg: f.angle(2, "lat", 2)?,
        lon_deg: f.angle(4, "lon", 3)?,
        speed_kn: f.f64(6, "speed")?,
        course_deg: f.f64(7, "course")?,
        date,
        magvar_deg,
        mode: f.char(11, "mode")?,
        nav_status: f.char(12, "nav_status")?,
    })
}

fn parse_ddmmyy(s: &str) -> Result<UtcDate, SentenceError> {
    let bad = || SentenceError::BadField {
        sentence: "RMC",
        field: "date",
        index: 8,
        expected: "ddmmyy",
        got: s.to_owned(),
    };
    if s.len() != 6 || !s.bytes().all(|c| c.is_ascii_digit()) {
        return Err(bad());
    }
    let two = |k: usize| s.get(k..k + 2).and_then(|t| t.parse::<u8>().ok());
    let (Some(day), Some(month), Some(yy)) = (two(0), two(2), two(4)) else {
        return Err(bad());
    };
    let yy = u16::from(yy);
    let year = if yy >= RMC_CENTURY_PIVOT_YY {
        1900 + yy
    } else {
        2000 + yy
    };
    date("RMC", "date", year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        // NMEA Revealed: 022.4 kn, 084.4°, 23 March 1994, 3.1° W.
        let r = parse("123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W").unwrap();
        assert_eq!(r.status, Some('A'));
        assert_eq!(r.speed_kn, Some(22.4));
        assert_eq!(r.course_deg, Some(84.4));
        assert_eq!(
            r.date,
            Some(UtcDate {
                year: 1994,
                month: 3,
                day: 23
            })
        );
        assert_eq!(r.magvar_deg, Some(-3.1));
        assert_eq!(r.mode, None);
    }

    #[test]
    fn bad_date_is_an_error() {
        assert!(parse("123519,A,,,,,,,320394,,").is_err());
        assert!(parse("123519,A,,,,,,,2303x4,,").is_err());
    }
}
