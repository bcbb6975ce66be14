//! GPS receiver model: NMEA 0183 GGA, RMC, VTG, GSA, GST and ZDA once per epoch, with a
//! correlated position error, and no fix inside outage zones and tunnels.
//!
//! The position error is a first-order Gauss–Markov process per axis (east, north, up) with
//! the configured 1σ and correlation time, the usual model of SPS/SBAS error; velocity gets
//! white noise. The world frame maps to WGS-84 by the local tangent plane at the scene origin
//! (meridian and prime-vertical radii there); the truth file uses the same mapping.

use crate::sensors::gps::nmea::encode;
use crate::sensors::gps::nmea::gga::Gga;
use crate::sensors::gps::nmea::gsa::Gsa;
use crate::sensors::gps::nmea::gst::Gst;
use crate::sensors::gps::nmea::rmc::Rmc;
use crate::sensors::gps::nmea::vtg::Vtg;
use crate::sensors::gps::nmea::zda::Zda;
use crate::sim::noise::Rng;
use crate::sim::scene::Origin;
use crate::sim::settings::GpsSettings;
use crate::sim::vehicle::VehicleState;

use super::utc_parts;

/// WGS-84 semi-major axis, m, and flattening (NIMA TR8350.2 §3).
pub const WGS84_A_M: f64 = 6_378_137.0;
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// Metres per second in a knot (1852 m / 3600 s, exact).
pub const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;
/// Talker of the emulated receiver (a GPS-only receiver).
pub const TALKER: &str = "GP";
/// PRNs reported in GSA (emulator choice).
const PRNS: [u16; 12] = [2, 5, 6, 9, 12, 13, 17, 19, 24, 25, 28, 29];

/// Latitude, longitude (degrees) and ellipsoidal height (m) of an ENU point near `origin`.
pub fn geodetic_from_enu(origin: &Origin, enu_m: [f64; 3]) -> (f64, f64, f64) {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let lat0 = origin.lat_deg.to_radians();
    let w = (1.0 - e2 * lat0.sin().powi(2)).sqrt();
    let meridian_m = WGS84_A_M * (1.0 - e2) / (w * w * w);
    let prime_m = WGS84_A_M / w;
    (
        origin.lat_deg + (enu_m[1] / meridian_m).to_degrees(),
        origin.lon_deg + (enu_m[0] / (prime_m * lat0.cos())).to_degrees(),
        origin.height_m + enu_m[2],
    )
}

/// Course over ground, degrees true, of an ENU velocity.
pub fn course_deg(v: [f64; 3]) -> f64 {
    v[0].atan2(v[1]).to_degrees().rem_euclid(360.0)
}

#[derive(Debug, Clone)]
pub struct GpsModel {
    pub settings: GpsSettings,
    noise_scale: f64,
    rng: Rng,
    error_m: [f64; 3],
    last_t_s: Option<f64>,
}

impl GpsModel {
    pub fn new(settings: GpsSettings, noise_scale: f64, rng: Rng) -> Self {
        Self {
            settings,
            noise_scale,
            rng,
            error_m: [0.0; 3],
            last_t_s: None,
        }
    }

    fn advance_error(&mut self, t_s: f64) {
        let s = self.settings;
        let sig = [
            s.sigma_horizontal_m,
            s.sigma_horizontal_m,
            s.sigma_vertical_m,
        ]
        .map(|x| x * self.noise_scale);
        match self.last_t_s {
            None => {
                for (e, sg) in self.error_m.iter_mut().zip(sig) {
                    *e = self.rng.normal() * sg;
                }
            }
            Some(last) => {
                let phi = (-(t_s - last) / s.correlation_s.max(1e-6)).exp();
                let q = (1.0 - phi * phi).sqrt();
                for (e, sg) in self.error_m.iter_mut().zip(sig) {
                    *e = phi * *e + q * sg * self.rng.normal();
                }
            }
        }
        self.last_t_s = Some(t_s);
    }

    /// The sentences of one epoch at `t_ns` (UTC), each with CR LF.
    pub fn epoch(
        &mut self,
        t_ns: u64,
        state: &VehicleState,
        origin: &Origin,
        blocked: bool,
    ) -> Vec<Vec<u8>> {
        let s = self.settings;
        self.advance_error(state.t_s);
        let (date, time) = utc_parts(t_ns);
        let enu = [0, 1, 2].map(|k| state.position_enu_m[k] + self.error_m[k]);
        let (lat, lon, h) = geodetic_from_enu(origin, enu);
        let sv = s.sigma_speed_mps * self.noise_scale;
        let vel = [0, 1, 2].map(|k| state.velocity_enu_mps[k] + sv * self.rng.normal());
        let ground_mps = vel[0].hypot(vel[1]);
        let fix = !blocked;
        let some = |x| fix.then_some(x);
        let gga = Gga {
            utc_time: Some(time),
            lat_deg: some(lat),
            lon_deg: some(lon),
            fix_quality: Some(u8::from(fix)),
            satellites: Some(if fix { s.satellites } else { 0 }),
            hdop: some(s.hdop),
            alt_m: some(h - s.geoid_separation_m),
            geoid_sep_m: some(s.geoid_separation_m),
            dgps_age_s: None,
            dgps_station: None,
        };
        let rmc = Rmc {
            utc_time: Some(time),
            status: Some(if fix { 'A' } else { 'V' }),
            lat_deg: some(lat),
            lon_deg: some(lon),
            speed_kn: some(ground_mps / MPS_PER_KNOT),
            course_deg: some(course_deg(vel)),
            date: Some(date),
            magvar_deg: None,
            mode: Some(if fix { 'A' } else { 'N' }),
            nav_status: None,
        };
        let vtg = Vtg {
            course_true_deg: some(course_deg(vel)),
            course_magnetic_deg: None,
            speed_kn: some(ground_mps / MPS_PER_KNOT),
            speed_kmh: some(ground_mps * 3.6),
            mode: Some(if fix { 'A' } else { 'N' }),
        };
        let n = usize::from(s.satellites).min(PRNS.len());
        let gsa = Gsa {
            selection: Some('A'),
            fix_type: Some(if fix { 3 } else { 1 }),
            satellite_ids: if fix { PRNS[..n].to_vec() } else { Vec::new() },
            pdop: some(s.hdop * 1.8),
            hdop: some(s.hdop),
            vdop: some(s.hdop * 1.5),
            system_id: None,
        };
        let sh = s.sigma_horizontal_m * self.noise_scale;
        let gst = Gst {
            utc_time: Some(time),
            rms: some(sh),
            sigma_major_m: some(sh),
            sigma_minor_m: some(sh),
            orientation_deg: some(0.0),
            sigma_lat_m: some(sh),
            sigma_lon_m: some(sh),
            sigma_alt_m: some(s.sigma_vertical_m * self.noise_scale),
        };
        let zda = Zda {
            utc_time: Some(time),
            date: Some(date),
            zone_hours: Some(0),
            zone_minutes: Some(0),
        };
        [
            encode::gga(TALKER, &gga),
            encode::rmc(TALKER, &rmc),
            encode::vtg(TALKER, &vtg),
            encode::gsa(TALKER, &gsa),
            encode::gst(TALKER, &gst),
            encode::zda(TALKER, &zda),
        ]
        .into_iter()
        .map(String::into_bytes)
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_minute_of_latitude_is_about_a_nautical_mile() {
        let o = Origin {
            lat_deg: 45.0,
            lon_deg: 0.0,
            height_m: 0.0,
            heading_deg: 0.0,
        };
        // WGS-84 meridian arc at 45°: 1 852.25 m per minute (a nautical mile was defined near it).
        let (lat, lon, _) = geodetic_from_enu(&o, [0.0, 1852.25, 0.0]);
        assert!(((lat - 45.0) * 60.0 - 1.0).abs() < 1e-4 && lon == 0.0);
        assert!((course_deg([1.0, 0.0, 0.0]) - 90.0).abs() < 1e-12);
    }
}
