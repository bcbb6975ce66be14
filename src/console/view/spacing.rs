//! Scan spacing at the current speed: the gap between LMS400 scans along the road is
//! speed / scan frequency [thesis §3.7, Table 3.2], with a warning past the configured maximum.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::panel;
use crate::console::model::Model;
use crate::run::schema::SensorKind;

pub struct Spacing<'a>(pub &'a Model);

/// Gap between consecutive scans, mm, for a speed in km/h and a scan frequency in Hz.
pub fn gap_mm(speed_kmh: f64, frequency_hz: f64) -> Option<f64> {
    (frequency_hz > 0.0 && speed_kmh.is_finite() && speed_kmh >= 0.0)
        .then(|| speed_kmh / 3.6 / frequency_hz * 1000.0)
}

impl Widget for Spacing<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Scan spacing");
        let max = m.max_gap_mm();
        let mut lines = Vec::new();
        if let Some(st) = &m.status {
            let kmh = st.speed_mps().map(|v| v * 3.6);
            // The LMS400's spacing is the one with a limit [thesis §3.7]; the LMS111's only
            // without an LMS400 (one row: the panel fits 80×24).
            let lms400 = st.scanners().any(|s| s.kind == SensorKind::Lms400);
            for s in st
                .scanners()
                .filter(|s| !lms400 || s.kind == SensorKind::Lms400)
            {
                let f = s.lms.and_then(|l| l.frequency_hz).or(s.rate_hz);
                let gap = kmh.zip(f).and_then(|(v, f)| gap_mm(v, f));
                let (text, style) = match gap {
                    Some(g) if s.kind == SensorKind::Lms400 && g > max => {
                        (format!("{g:.0} mm > {max:.0} SLOW DOWN"), t.bad)
                    }
                    Some(g) => (format!("{g:.0} mm"), t.value),
                    None => ("-".into(), t.dim),
                };
                lines.push(Line::from(vec![
                    Span::styled(format!("{:<7}", s.kind.name().to_uppercase()), t.label),
                    Span::styled(text, style),
                ]));
            }
        }
        Paragraph::new(lines).block(block).render(area, buf);
    }
}

#[cfg(test)]
mod tests {
    use super::gap_mm;

    /// Thesis Table 3.2 ("LMS-400 gap between scans"), speeds 45…80 km/h; the printed mm are
    /// the computed gaps truncated to whole mm, except 65 km/h at 370 Hz, printed 59 where
    /// 65/3.6/370 gives 48.8 (a misprint: the row rises by 4 mm per 5 km/h elsewhere).
    const SPEEDS_KMH: [f64; 8] = [45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0];
    const GAP_370_MM: [f64; 8] = [33.0, 37.0, 41.0, 45.0, 59.0, 52.0, 56.0, 60.0];
    const GAP_500_MM: [f64; 8] = [25.0, 27.0, 30.0, 33.0, 36.0, 38.0, 41.0, 44.0];

    #[test]
    fn matches_thesis_table_3_2() {
        for (i, v) in SPEEDS_KMH.iter().enumerate() {
            let g500 = gap_mm(*v, 500.0).unwrap();
            assert_eq!(g500.floor(), GAP_500_MM[i], "500 Hz at {v} km/h: {g500}");
            let g370 = gap_mm(*v, 370.0).unwrap();
            if *v == 65.0 {
                assert!((g370 - 48.8).abs() < 0.1, "{g370}");
            } else {
                assert_eq!(g370.floor(), GAP_370_MM[i], "370 Hz at {v} km/h: {g370}");
            }
        }
        assert_eq!(gap_mm(60.0, 0.0), None);
    }
}
