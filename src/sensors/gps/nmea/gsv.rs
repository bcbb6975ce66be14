//! GSV — satellites in view [reference §1, "NMEA Revealed" GSV].
//!
//! ```text
//! $--GSV,n,i,nn,id,el,az,snr,id,el,az,snr,…,sig*hh
//!        0 1 2  3  4  5  6   (up to 4 blocks of 4)  [NMEA 4.10 signal ID when the count is odd]
//! ```

use super::fields::Fields;
use super::SentenceError;

#[derive(Debug, Clone, PartialEq)]
pub struct GsvSatellite {
    pub id: Option<u16>,
    pub elevation_deg: Option<f64>,
    pub azimuth_deg: Option<f64>,
    /// Empty when the satellite is not tracked.
    pub snr_db: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Gsv {
    pub sentence_count: Option<u8>,
    pub sentence_index: Option<u8>,
    pub satellites_in_view: Option<u16>,
    pub satellites: Vec<GsvSatellite>,
    pub signal_id: Option<String>,
}

pub fn parse(data: &str) -> Result<Gsv, SentenceError> {
    let f = Fields::new("GSV", data);
    let blocks = f.len().saturating_sub(3) / 4;
    let mut satellites = Vec::with_capacity(blocks);
    for b in 0..blocks {
        let i = 3 + 4 * b;
        let sat = GsvSatellite {
            id: f.uint(i, "satellite_id")?,
            elevation_deg: f.f64(i + 1, "elevation")?,
            azimuth_deg: f.f64(i + 2, "azimuth")?,
            snr_db: f.f64(i + 3, "snr")?,
        };
        if sat.id.is_some() {
            satellites.push(sat);
        }
    }
    let trailing = f.len().saturating_sub(3) % 4 == 1;
    Ok(Gsv {
        sentence_count: f.uint(0, "sentence_count")?,
        sentence_index: f.uint(1, "sentence_index")?,
        satellites_in_view: f.uint(2, "satellites_in_view")?,
        satellites,
        signal_id: if trailing {
            f.str(f.len() - 1).map(str::to_owned)
        } else {
            None
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        let g = parse("2,1,08,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45").unwrap();
        assert_eq!(g.satellites_in_view, Some(8));
        assert_eq!(g.satellites.len(), 4);
        assert_eq!(g.satellites[1].azimuth_deg, Some(308.0));
        assert_eq!(g.signal_id, None);
        let with_signal = parse("1,1,01,05,40,083,,1").unwrap();
        assert_eq!(with_signal.satellites[0].snr_db, None);
        assert_eq!(with_signal.signal_id.as_deref(), Some("1"));
    }
}
