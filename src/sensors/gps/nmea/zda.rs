//! ZDA — time and date [reference §1, "NMEA Revealed" ZDA].
//!
//! ```text
//! $--ZDA,hhmmss.ss,dd,mm,yyyy,zh,zm*hh
//!        0         1  2  3    4  5
//! ```

use super::fields::{date, Fields, UtcDate, UtcTimeOfDay};
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Zda {
    pub utc_time: Option<UtcTimeOfDay>,
    pub date: Option<UtcDate>,
    /// Local zone hours (−13…13).
    pub zone_hours: Option<i8>,
    pub zone_minutes: Option<u8>,
}

pub fn parse(data: &str) -> Result<Zda, SentenceError> {
    let f = Fields::new("ZDA", data);
    let day: Option<u8> = f.uint(1, "day")?;
    let month: Option<u8> = f.uint(2, "month")?;
    let year: Option<u16> = f.uint(3, "year")?;
    let date = match (year, month, day) {
        (Some(y), Some(m), Some(d)) => Some(date("ZDA", "date", y, m, d)?),
        _ => None,
    };
    let zone_hours = match f.str(4) {
        None => None,
        Some(s) => Some(s.parse::<i8>().map_err(|_| SentenceError::BadField {
            sentence: "ZDA",
            field: "zone_hours",
            index: 4,
            expected: "a signed integer",
            got: s.to_owned(),
        })?),
    };
    Ok(Zda {
        utc_time: f.time(0)?,
        date,
        zone_hours,
        zone_minutes: f.uint(5, "zone_minutes")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        let z = parse("160012.71,11,03,2004,-1,00").unwrap();
        assert_eq!(
            z.date,
            Some(UtcDate {
                year: 2004,
                month: 3,
                day: 11
            })
        );
        assert_eq!(z.zone_hours, Some(-1));
        assert_eq!(z.utc_time.unwrap().nanosecond, 710_000_000);
        assert!(parse("160012.71,11,13,2004,,").is_err());
    }
}
