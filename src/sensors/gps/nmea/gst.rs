//! GST — GNSS pseudorange error statistics [reference §1, "NMEA Revealed" GST].
//!
//! ```text
//! $--GST,hhmmss.ss,rms,maj,min,ori,lat,lon,alt*hh
//!        0         1   2   3   4   5   6   7
//! ```

use super::fields::{Fields, UtcTimeOfDay};
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Gst {
    pub utc_time: Option<UtcTimeOfDay>,
    /// RMS of the range residuals (ZED-F9P puts large integers here; kept as sent).
    pub rms: Option<f64>,
    pub sigma_major_m: Option<f64>,
    pub sigma_minor_m: Option<f64>,
    /// Orientation of the semi-major axis, degrees true.
    pub orientation_deg: Option<f64>,
    pub sigma_lat_m: Option<f64>,
    pub sigma_lon_m: Option<f64>,
    pub sigma_alt_m: Option<f64>,
}

pub fn parse(data: &str) -> Result<Gst, SentenceError> {
    let f = Fields::new("GST", data);
    Ok(Gst {
        utc_time: f.time(0)?,
        rms: f.f64(1, "rms")?,
        sigma_major_m: f.f64(2, "sigma_major")?,
        sigma_minor_m: f.f64(3, "sigma_minor")?,
        orientation_deg: f.f64(4, "orientation")?,
        sigma_lat_m: f.f64(5, "sigma_lat")?,
        sigma_lon_m: f.f64(6, "sigma_lon")?,
        sigma_alt_m: f.f64(7, "sigma_alt")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quectel_sentence() {
        // quectel-L70.log (gpsd test/daemon), gpsd reports rms 4.0, lat 6.8, lon 7.2, alt 14.
        let g = parse("150119.000,004.0,008.7,004.7,132.3,006.8,007.2,00014").unwrap();
        assert_eq!(g.rms, Some(4.0));
        assert_eq!(g.orientation_deg, Some(132.3));
        assert_eq!(g.sigma_alt_m, Some(14.0));
        let f9p = parse("003956.00,235111,,,,2.3,3.5,4.0").unwrap();
        assert_eq!(f9p.sigma_major_m, None);
    }
}
