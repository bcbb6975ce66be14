//! Civil UTC dates and times to and from the Unix epoch: the one place roadscan converts
//! them (the recorder's stamps, NMEA and UBX time, the emulator's telegrams, run names).
//! Proleptic Gregorian calendar on the POSIX time scale (no leap seconds), as the host clock
//! counts; the day conversions are H. Hinnant's, "chrono-Compatible Low-Level Date
//! Algorithms" (`days_from_civil`, `civil_from_days`).

/// Seconds in a civil day on the POSIX time scale.
pub const SECONDS_PER_DAY: i64 = 86_400;

/// A civil UTC date and time of day, to the second.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CivilTime {
    pub year: i64,
    /// 1–12.
    pub month: u8,
    /// 1–31.
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
}

/// Days from 1970-01-01 to `y`-`m`-`d` (`m` 1–12, `d` 1–31; not checked here).
pub fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Year, month (1–12) and day (1–31) of the date `days` after 1970-01-01.
pub fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// Seconds since the Unix epoch of a civil time; `None` when a field is out of range
/// (second 60, a leap second, is accepted and counts as the next second's start).
pub fn unix_seconds(t: CivilTime) -> Option<i64> {
    if !(1..=12).contains(&t.month)
        || !(1..=31).contains(&t.day)
        || t.hour > 23
        || t.minute > 59
        || t.second > 60
    {
        return None;
    }
    let days = days_from_civil(t.year, i64::from(t.month), i64::from(t.day));
    Some(
        days * SECONDS_PER_DAY
            + i64::from(t.hour) * 3600
            + i64::from(t.minute) * 60
            + i64::from(t.second),
    )
}

/// The civil time of `secs` since the Unix epoch (negative: before 1970).
pub fn civil_from_unix_seconds(secs: i64) -> CivilTime {
    let (days, rem) = (
        secs.div_euclid(SECONDS_PER_DAY),
        secs.rem_euclid(SECONDS_PER_DAY),
    );
    let (year, month, day) = civil_from_days(days);
    CivilTime {
        year,
        month: month as u8,
        day: day as u8,
        hour: (rem / 3600) as u8,
        minute: (rem % 3600 / 60) as u8,
        second: (rem % 60) as u8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_dates() {
        // 2000-03-01 is day 11017; 2026-12-12 is day 20799 (`date -d … +%s` / 86400).
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(2026, 12, 12), 20_799);
        // 1994-03-23T12:35:19Z = 764426119 s (`date -d 1994-03-23T12:35:19Z +%s`).
        let t = CivilTime {
            year: 1994,
            month: 3,
            day: 23,
            hour: 12,
            minute: 35,
            second: 19,
        };
        assert_eq!(unix_seconds(t), Some(764_426_119));
        assert_eq!(civil_from_unix_seconds(764_426_119), t);
        assert_eq!(unix_seconds(CivilTime { month: 13, ..t }), None);
        assert_eq!(civil_from_unix_seconds(-1).year, 1969);
    }

    #[test]
    fn days_round_trip_over_four_centuries() {
        for z in (-800_000..800_000).step_by(7) {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
    }
}
