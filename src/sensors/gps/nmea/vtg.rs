//! VTG — course over ground and ground speed [reference §1, "NMEA Revealed" VTG].
//!
//! ```text
//! $--VTG,x.x,T,x.x,M,x.x,N,x.x,K,m*hh     (NMEA 2.3+; mode letter optional)
//!        0   1 2   3 4   5 6   7 8
//! $--VTG,x.x,x.x,x.x,x.x*hh               (old form without unit letters: field 1 ≠ `T`)
//! ```

use super::fields::Fields;
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct Vtg {
    pub course_true_deg: Option<f64>,
    pub course_magnetic_deg: Option<f64>,
    pub speed_kn: Option<f64>,
    pub speed_kmh: Option<f64>,
    pub mode: Option<char>,
}

pub fn parse(data: &str) -> Result<Vtg, SentenceError> {
    let f = Fields::new("VTG", data);
    let with_units = f.str(1) == Some("T") || f.len() >= 8;
    if with_units {
        Ok(Vtg {
            course_true_deg: f.f64(0, "course_true")?,
            course_magnetic_deg: f.f64(2, "course_magnetic")?,
            speed_kn: f.f64(4, "speed_kn")?,
            speed_kmh: f.f64(6, "speed_kmh")?,
            mode: f.char(8, "mode")?,
        })
    } else {
        Ok(Vtg {
            course_true_deg: f.f64(0, "course_true")?,
            course_magnetic_deg: f.f64(1, "course_magnetic")?,
            speed_kn: f.f64(2, "speed_kn")?,
            speed_kmh: f.f64(3, "speed_kmh")?,
            mode: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms() {
        // NMEA Revealed VTG examples.
        let v = parse("054.7,T,034.4,M,005.5,N,010.2,K").unwrap();
        assert_eq!(v.course_true_deg, Some(54.7));
        assert_eq!(v.speed_kmh, Some(10.2));
        let old = parse("054.7,034.4,005.5,010.2").unwrap();
        assert_eq!(old.speed_kn, Some(5.5));
        assert_eq!(old.course_magnetic_deg, Some(34.4));
    }
}
