//! NMEA 0183 sentence encoder: the decoders' structs back to sentences, checksum and CR LF.
//!
//! Field layouts are those the decoders read (one file per sentence, NMEA 0183 v4.11 order);
//! empty fields stand for `None`. Latitude and longitude go out as `ddmm.mmmmmm` /
//! `dddmm.mmmmmm` (6 decimals of a minute ≈ 2 mm, as high-precision receivers such as the
//! ZED-F9P send), time as `hhmmss.ss` [reference/gnss-imu-odometer.md §1].

use super::framing::checksum;
use super::gga::Gga;
use super::gsa::{Gsa, GSA_SATELLITE_SLOTS};
use super::gst::Gst;
use super::rmc::Rmc;
use super::vtg::Vtg;
use super::zda::Zda;
use super::{UtcDate, UtcTimeOfDay};

/// Decimals of a minute of arc in latitude / longitude fields.
const MINUTE_DECIMALS: usize = 6;

/// `$<talker><kind>,<fields>*hh\r\n`.
pub fn sentence(talker: &str, kind: &str, fields: &[String]) -> String {
    let body = format!("{talker}{kind},{}", fields.join(","));
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

fn opt<T>(v: Option<T>, f: impl Fn(T) -> String) -> String {
    v.map(f).unwrap_or_default()
}

fn time(t: Option<UtcTimeOfDay>) -> String {
    opt(t, |t| {
        // Centiseconds, truncated as receivers do.
        let cs = t.nanosecond / 10_000_000;
        format!("{:02}{:02}{:02}.{:02}", t.hour, t.minute, t.second, cs)
    })
}

/// Angle as `[d]ddmm.mmmmmm,H` (two fields).
fn angle(deg: Option<f64>, degree_digits: usize, positive: char, negative: char) -> [String; 2] {
    match deg {
        Some(d) if d.is_finite() => {
            let hemi = if d < 0.0 { negative } else { positive };
            let a = d.abs();
            let scale = 10f64.powi(MINUTE_DECIMALS as i32);
            // Round on the total minutes so 59.9999999' carries into the degrees.
            let total_min = (a * 60.0 * scale).round() / scale;
            let whole = (total_min / 60.0).floor();
            let minutes = total_min - whole * 60.0;
            [
                format!(
                    "{:0dw$}{:0mw$.prec$}",
                    whole as u32,
                    minutes,
                    dw = degree_digits,
                    mw = 3 + MINUTE_DECIMALS,
                    prec = MINUTE_DECIMALS
                ),
                hemi.to_string(),
            ]
        }
        _ => [String::new(), String::new()],
    }
}

fn num(v: Option<f64>, decimals: usize) -> String {
    opt(v, |x| format!("{x:.decimals$}"))
}

fn date_ddmmyy(d: Option<UtcDate>) -> String {
    opt(d, |d| {
        format!("{:02}{:02}{:02}", d.day, d.month, d.year % 100)
    })
}

/// GGA: time, lat, N/S, lon, E/W, quality, satellites, HDOP, altitude, M, geoid, M, age, station.
pub fn gga(talker: &str, g: &Gga) -> String {
    let [lat, ns] = angle(g.lat_deg, 2, 'N', 'S');
    let [lon, ew] = angle(g.lon_deg, 3, 'E', 'W');
    let fields = [
        time(g.utc_time),
        lat,
        ns,
        lon,
        ew,
        opt(g.fix_quality, |q| q.to_string()),
        opt(g.satellites, |n| format!("{n:02}")),
        num(g.hdop, 2),
        num(g.alt_m, 3),
        if g.alt_m.is_some() {
            "M".into()
        } else {
            String::new()
        },
        num(g.geoid_sep_m, 3),
        if g.geoid_sep_m.is_some() {
            "M".into()
        } else {
            String::new()
        },
        num(g.dgps_age_s, 1),
        opt(g.dgps_station, |s| format!("{s:04}")),
    ];
    sentence(talker, "GGA", &fields)
}

/// RMC (NMEA 4.1 layout): time, status, lat, N/S, lon, E/W, speed kn, course, date, magvar,
/// E/W, mode, navigational status.
pub fn rmc(talker: &str, r: &Rmc) -> String {
    let [lat, ns] = angle(r.lat_deg, 2, 'N', 'S');
    let [lon, ew] = angle(r.lon_deg, 3, 'E', 'W');
    let (magvar, magvar_ew) = match r.magvar_deg {
        Some(m) => (
            format!("{:.1}", m.abs()),
            if m < 0.0 { "W" } else { "E" }.into(),
        ),
        None => (String::new(), String::new()),
    };
    let mut fields = vec![
        time(r.utc_time),
        opt(r.status, String::from),
        lat,
        ns,
        lon,
        ew,
        num(r.speed_kn, 3),
        num(r.course_deg, 2),
        date_ddmmyy(r.date),
        magvar,
        magvar_ew,
        opt(r.mode, String::from),
    ];
    if let Some(nav) = r.nav_status {
        fields.push(nav.to_string());
    }
    sentence(talker, "RMC", &fields)
}

/// VTG: course true, T, course magnetic, M, speed kn, N, speed km/h, K, mode.
pub fn vtg(talker: &str, v: &Vtg) -> String {
    let unit = |x: Option<f64>, u: &str| {
        if x.is_some() {
            u.to_owned()
        } else {
            String::new()
        }
    };
    let fields = [
        num(v.course_true_deg, 2),
        unit(v.course_true_deg, "T"),
        num(v.course_magnetic_deg, 2),
        unit(v.course_magnetic_deg, "M"),
        num(v.speed_kn, 3),
        unit(v.speed_kn, "N"),
        num(v.speed_kmh, 3),
        unit(v.speed_kmh, "K"),
        opt(v.mode, String::from),
    ];
    sentence(talker, "VTG", &fields)
}

/// GSA: selection, fix type, 12 satellite slots, PDOP, HDOP, VDOP (and system id, NMEA 4.11).
pub fn gsa(talker: &str, g: &Gsa) -> String {
    let mut fields = vec![
        opt(g.selection, String::from),
        opt(g.fix_type, |f| f.to_string()),
    ];
    for slot in 0..GSA_SATELLITE_SLOTS {
        fields.push(opt(g.satellite_ids.get(slot), |id| format!("{id:02}")));
    }
    fields.push(num(g.pdop, 2));
    fields.push(num(g.hdop, 2));
    fields.push(num(g.vdop, 2));
    if let Some(id) = g.system_id {
        fields.push(format!("{id:X}"));
    }
    sentence(talker, "GSA", &fields)
}

/// GST: time, RMS, σ major, σ minor, orientation, σ lat, σ lon, σ alt.
pub fn gst(talker: &str, g: &Gst) -> String {
    let fields = [
        time(g.utc_time),
        num(g.rms, 3),
        num(g.sigma_major_m, 3),
        num(g.sigma_minor_m, 3),
        num(g.orientation_deg, 1),
        num(g.sigma_lat_m, 3),
        num(g.sigma_lon_m, 3),
        num(g.sigma_alt_m, 3),
    ];
    sentence(talker, "GST", &fields)
}

/// ZDA: time, day, month, year, zone hours, zone minutes.
pub fn zda(talker: &str, z: &Zda) -> String {
    let fields = [
        time(z.utc_time),
        opt(z.date, |d| format!("{:02}", d.day)),
        opt(z.date, |d| format!("{:02}", d.month)),
        opt(z.date, |d| format!("{:04}", d.year)),
        opt(z.zone_hours, |h| format!("{h:02}")),
        opt(z.zone_minutes, |m| format!("{m:02}")),
    ];
    sentence(talker, "ZDA", &fields)
}

#[cfg(test)]
mod tests {
    use super::super::framing::check;
    use super::super::{parse, SentenceData};
    use super::*;

    fn decode(s: &str) -> SentenceData {
        let frame = check(s.trim_end().as_bytes()).unwrap();
        parse(&frame).unwrap().data
    }

    const T: UtcTimeOfDay = UtcTimeOfDay {
        hour: 1,
        minute: 2,
        second: 3,
        nanosecond: 450_000_000,
    };

    #[test]
    fn gga_round_trips_through_the_decoder() {
        let g = Gga {
            utc_time: Some(T),
            lat_deg: Some(-33.891_234_567),
            lon_deg: Some(151.219_876_543),
            fix_quality: Some(1),
            satellites: Some(9),
            hdop: Some(0.9),
            alt_m: Some(41.25),
            geoid_sep_m: Some(22.1),
            dgps_age_s: None,
            dgps_station: None,
        };
        let s = gga("GP", &g);
        assert!(s.ends_with("\r\n") && s.starts_with("$GPGGA,010203.45,3353.474074,S,"));
        let SentenceData::Gga(back) = decode(&s) else {
            panic!("{s}")
        };
        // 1e-6 minute = 1.7e-8 degree.
        assert!((back.lat_deg.unwrap() - g.lat_deg.unwrap()).abs() < 2e-8);
        assert!((back.lon_deg.unwrap() - g.lon_deg.unwrap()).abs() < 2e-8);
        assert_eq!(back.utc_time, g.utc_time);
        assert_eq!(back.fix_quality, Some(1));
        assert_eq!(back.alt_m, Some(41.25));
    }

    #[test]
    fn no_fix_gga_has_empty_position_fields() {
        let g = Gga {
            utc_time: Some(T),
            lat_deg: None,
            lon_deg: None,
            fix_quality: Some(0),
            satellites: Some(0),
            hdop: None,
            alt_m: None,
            geoid_sep_m: None,
            dgps_age_s: None,
            dgps_station: None,
        };
        let s = gga("GP", &g);
        assert!(s.starts_with("$GPGGA,010203.45,,,,,0,00,,,,,,,*"), "{s}");
        let SentenceData::Gga(back) = decode(&s) else {
            panic!()
        };
        assert_eq!(back, g);
    }

    #[test]
    fn minutes_carry_into_degrees() {
        let [lat, _] = angle(Some(10.999_999_999_9), 2, 'N', 'S');
        assert_eq!(lat, "1100.000000");
    }

    #[test]
    fn rmc_vtg_gsa_gst_zda_round_trip() {
        let date = UtcDate {
            year: 2026,
            month: 3,
            day: 2,
        };
        let r = Rmc {
            utc_time: Some(T),
            status: Some('A'),
            lat_deg: Some(1.5),
            lon_deg: Some(-0.25),
            speed_kn: Some(32.397),
            course_deg: Some(271.5),
            date: Some(date),
            magvar_deg: None,
            mode: Some('A'),
            nav_status: None,
        };
        assert_eq!(decode(&rmc("GP", &r)), SentenceData::Rmc(r));
        let v = Vtg {
            course_true_deg: Some(271.5),
            course_magnetic_deg: None,
            speed_kn: Some(32.397),
            speed_kmh: Some(60.0),
            mode: Some('A'),
        };
        assert_eq!(decode(&vtg("GP", &v)), SentenceData::Vtg(v));
        let g = Gsa {
            selection: Some('A'),
            fix_type: Some(3),
            satellite_ids: vec![2, 5, 12, 29],
            pdop: Some(1.8),
            hdop: Some(0.9),
            vdop: Some(1.5),
            system_id: None,
        };
        assert_eq!(decode(&gsa("GP", &g)), SentenceData::Gsa(g));
        let st = Gst {
            utc_time: Some(T),
            rms: Some(1.2),
            sigma_major_m: Some(0.8),
            sigma_minor_m: Some(0.8),
            orientation_deg: Some(0.0),
            sigma_lat_m: Some(0.8),
            sigma_lon_m: Some(0.8),
            sigma_alt_m: Some(1.5),
        };
        assert_eq!(decode(&gst("GP", &st)), SentenceData::Gst(st));
        let z = Zda {
            utc_time: Some(T),
            date: Some(date),
            zone_hours: Some(0),
            zone_minutes: Some(0),
        };
        assert_eq!(decode(&zda("GP", &z)), SentenceData::Zda(z));
    }
}
