//! GGA — Global Positioning System fix data [reference/gnss-imu-odometer.md §1, "NMEA Revealed" GGA].
//!
//! ```text
//! $--GGA,hhmmss.ss,ddmm.mm,a,dddmm.mm,a,q,nn,h.h,alt,M,sep,M,age,sta*hh
//!        0         1       2 3        4 5 6  7   8   9 10  11 12  13
//! ```

use super::fields::{Fields, UtcTimeOfDay};
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Gga {
    /// Time of day only; GGA carries no date.
    pub utc_time: Option<UtcTimeOfDay>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    /// 0 no fix, 1 GPS, 2 DGPS, 3 PPS, 4 RTK fixed, 5 RTK float, 6 dead reckoning, 7 manual, 8 simulation.
    pub fix_quality: Option<u8>,
    pub satellites: Option<u16>,
    pub hdop: Option<f64>,
    /// Altitude above the geoid (mean sea level).
    pub alt_m: Option<f64>,
    /// Geoid separation N: ellipsoid height = `alt_m + geoid_sep_m`.
    pub geoid_sep_m: Option<f64>,
    pub dgps_age_s: Option<f64>,
    pub dgps_station: Option<u16>,
}

pub fn parse(data: &str) -> Result<Gga, SentenceError> {
    let f = Fields::new("GGA", data);
    Ok(Gga {
        utc_time: f.time(0)?,
        lat_deg: f.angle(1, "lat", 2)?,
        lon_deg: f.angle(3, "lon", 3)?,
        fix_quality: f.uint(5, "quality")?,
        satellites: f.uint(6, "satellites")?,
        hdop: f.f64(7, "hdop")?,
        alt_m: f.f64(8, "altitude")?,
        geoid_sep_m: f.f64(10, "geoid_separation")?,
        dgps_age_s: f.f64(12, "dgps_age")?,
        dgps_station: f.uint(13, "dgps_station")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        // NMEA Revealed GGA example: 48°07.038' N 11°31.000' E, 8 satellites, 545.4 m.
        let g = parse("123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,").unwrap();
        assert!((g.lat_deg.unwrap() - (48.0 + 7.038 / 60.0)).abs() < 1e-12);
        assert!((g.lon_deg.unwrap() - (11.0 + 31.0 / 60.0)).abs() < 1e-12);
        assert_eq!(g.fix_quality, Some(1));
        assert_eq!(g.satellites, Some(8));
        assert_eq!(g.alt_m, Some(545.4));
        assert_eq!(g.geoid_sep_m, Some(46.9));
        assert_eq!(g.dgps_age_s, None);
    }

    #[test]
    fn empty_fix_is_none_not_zero() {
        let g = parse(",,,,,0,00,99.99,,,,,,").unwrap();
        assert_eq!(g.lat_deg, None);
        assert_eq!(g.alt_m, None);
        assert_eq!(g.fix_quality, Some(0));
    }

    #[test]
    fn malformed_field_names_itself() {
        let e = parse("123519,4807.038,N,01131.000,E,1,08,0.9,5x5.4,M,46.9,M,,").unwrap_err();
        assert!(matches!(
            e,
            SentenceError::BadField {
                field: "altitude",
                index: 8,
                ..
            }
        ));
    }
}
