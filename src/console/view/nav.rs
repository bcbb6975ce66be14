//! Navigation panel: GPS fix, quality, satellites, HDOP; IMU attitude; odometer speed and
//! distance.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{opt, panel};
use crate::console::model::Model;

pub struct Nav<'a>(pub &'a Model);

/// GGA fix quality names [NMEA 0183 GGA field 6].
pub fn fix_name(q: Option<u8>) -> &'static str {
    match q {
        None => "-",
        Some(0) => "none",
        Some(1) => "GPS",
        Some(2) => "DGPS",
        Some(3) => "PPS",
        Some(4) => "RTK",
        Some(5) => "float",
        Some(6) => "dead-r",
        Some(_) => "other",
    }
}

impl Widget for Nav<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Navigation");
        let default = Default::default();
        let st = m.status.as_ref().unwrap_or(&default);
        let g = &st.nav.gps;
        let fix_style = match g.fix_quality {
            Some(1..=5) => t.ok,
            _ => t.bad,
        };
        let l = |k: &'static str| Span::styled(k, t.label);
        let v = |s: String| Span::styled(s, t.value);
        let kmh = |mps: Option<f64>| opt(mps.map(|x| x * 3.6), 1);
        let lines = vec![
            Line::from(vec![
                l("fix "),
                Span::styled(fix_name(g.fix_quality), fix_style),
                l(" sat "),
                v(g.satellites.map_or("-".into(), |s| s.to_string())),
                l(" hdop "),
                v(opt(g.hdop, 1)),
            ]),
            Line::from(vec![
                l("lat "),
                v(opt(g.lat_deg, 6)),
                l(" lon "),
                v(opt(g.lon_deg, 6)),
            ]),
            Line::from(vec![
                l("utc "),
                v(g.utc_time.clone().unwrap_or("-".into())),
                l(" "),
                v(kmh(g.speed_mps)),
                l(" km/h"),
            ]),
            Line::from(vec![
                l("imu r "),
                v(opt(st.nav.imu.roll_deg, 1)),
                l(" p "),
                v(opt(st.nav.imu.pitch_deg, 1)),
                l(" y "),
                v(opt(st.nav.imu.yaw_deg, 1)),
            ]),
            Line::from(vec![
                l("odo "),
                v(kmh(st.nav.odometer.speed_mps)),
                l(" km/h "),
                v(opt(st.nav.odometer.distance_m, 1)),
                l(" m"),
            ]),
        ];
        Paragraph::new(lines).block(block).render(area, buf);
    }
}
