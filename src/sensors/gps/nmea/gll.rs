//! GLL — geographic position, latitude/longitude [reference §1, "NMEA Revealed" GLL].
//!
//! ```text
//! $--GLL,ddmm.mm,a,dddmm.mm,a,hhmmss.ss,A,m*hh
//!        0       1 2        3 4         5 6
//! ```

use super::fields::{Fields, UtcTimeOfDay};
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Gll {
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub utc_time: Option<UtcTimeOfDay>,
    pub status: Option<char>,
    pub mode: Option<char>,
}

pub fn parse(data: &str) -> Result<Gll, SentenceError> {
    let f = Fields::new("GLL", data);
    Ok(Gll {
        lat_deg: f.angle(0, "lat", 2)?,
        lon_deg: f.angle(2, "lon", 3)?,
        utc_time: f.time(4)?,
        status: f.char(5, "status")?,
        mode: f.char(6, "mode")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        let g = parse("4916.45,N,12311.12,W,225444,A").unwrap();
        assert!((g.lat_deg.unwrap() - (49.0 + 16.45 / 60.0)).abs() < 1e-12);
        assert!(g.lon_deg.unwrap() < 0.0);
        assert_eq!(g.status, Some('A'));
    }
}
