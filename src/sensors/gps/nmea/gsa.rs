//! GSA — DOP and active satellites [reference §1, "NMEA Revealed" GSA].
//!
//! ```text
//! $--GSA,a,x,id,id,id,id,id,id,id,id,id,id,id,id,p.p,h.h,v.v,s*hh
//!        0 1 2 … 13 (12 satellite slots)        14  15  16  17 (NMEA 4.11 system ID)
//! ```

use super::fields::Fields;
use super::SentenceError;

/// Number of satellite-ID slots in a GSA sentence.
pub const GSA_SATELLITE_SLOTS: usize = 12;

#[derive(Debug, Clone, PartialEq)]
pub struct Gsa {
    /// `M` manual, `A` automatic 2-D/3-D.
    pub selection: Option<char>,
    /// 1 no fix, 2 2-D, 3 3-D.
    pub fix_type: Option<u8>,
    /// Satellites used in the solution (empty slots left out).
    pub satellite_ids: Vec<u16>,
    pub pdop: Option<f64>,
    pub hdop: Option<f64>,
    pub vdop: Option<f64>,
    /// NMEA 4.11: 1 GPS, 2 GLONASS, 3 Galileo, 4 BeiDou.
    pub system_id: Option<u8>,
}

pub fn parse(data: &str) -> Result<Gsa, SentenceError> {
    let f = Fields::new("GSA", data);
    let mut satellite_ids = Vec::new();
    for i in 2..2 + GSA_SATELLITE_SLOTS {
        if let Some(id) = f.uint(i, "satellite_id")? {
            satellite_ids.push(id);
        }
    }
    let dop = 2 + GSA_SATELLITE_SLOTS;
    Ok(Gsa {
        selection: f.char(0, "selection")?,
        fix_type: f.uint(1, "fix_type")?,
        satellite_ids,
        pdop: f.f64(dop, "pdop")?,
        hdop: f.f64(dop + 1, "hdop")?,
        vdop: f.f64(dop + 2, "vdop")?,
        system_id: f.uint(dop + 3, "system_id")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_revealed_example() {
        let g = parse("A,3,04,05,,09,12,,,24,,,,,2.5,1.3,2.1").unwrap();
        assert_eq!(g.fix_type, Some(3));
        assert_eq!(g.satellite_ids, vec![4, 5, 9, 12, 24]);
        assert_eq!((g.pdop, g.hdop, g.vdop), (Some(2.5), Some(1.3), Some(2.1)));
        assert_eq!(g.system_id, None);
    }
}
