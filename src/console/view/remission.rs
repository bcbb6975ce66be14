//! Remission strip across the road: the LMS111's road echoes shaded by remission, the
//! detected lines and markings ticked with their lateral distance from the centre line.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::cross_section::HALF_WIDTH_M;
use super::panel;
use crate::console::model::{LiveView, Model};

pub struct Remission<'a>(pub &'a Model);

/// Shades from dark road to bright paint.
const SHADES: [char; 5] = [' ', '░', '▒', '▓', '█'];
/// Echoes within this height of the road count as road surface, mm.
const ROAD_BAND_MM: i32 = 300;

/// Column of a lateral position on a strip `width` wide spanning ±[`HALF_WIDTH_M`] (left on
/// the left).
pub fn column(lateral_m: f64, width: usize) -> Option<usize> {
    let f = (HALF_WIDTH_M - lateral_m) / (2.0 * HALF_WIDTH_M);
    (0.0..1.0)
        .contains(&f)
        .then_some((f * width as f64) as usize)
}

/// The shaded strip: mean remission of the LMS111 road echoes in each column.
pub fn strip(live: &LiveView, width: usize) -> String {
    let mut sum = vec![0.0_f64; width];
    let mut n = vec![0_u32; width];
    for s in live.scans.iter().filter(|s| s.model == "LMS111") {
        for p in &s.points {
            if p[1].abs() > ROAD_BAND_MM || p[2] < 0 {
                continue;
            }
            if let Some(c) = column(f64::from(p[0]) / 1e3, width) {
                sum[c] += f64::from(p[2]) / 255.0;
                n[c] += 1;
            }
        }
    }
    (0..width)
        .map(|c| {
            if n[c] == 0 {
                '·'
            } else {
                let r = sum[c] / f64::from(n[c]);
                SHADES[((r * 1.25 * SHADES.len() as f64) as usize).min(SHADES.len() - 1)]
            }
        })
        .collect()
}

impl Widget for Remission<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let inner_w = usize::from(area.width.saturating_sub(2));
        let live = m.status.as_ref().and_then(|s| s.live.as_ref());
        let mut title = String::from("Remission & markings");
        let mut lines = Vec::new();
        if let Some(l) = live {
            let mut ticks = vec![' '; inner_w];
            let mut labels = Vec::new();
            for k in &l.markings {
                if let Some(c) = column(k.lateral_m, inner_w) {
                    ticks[c] = if k.is_line { '|' } else { '^' };
                }
                labels.push(format!(
                    "{:+.2}{}",
                    k.lateral_m,
                    k.fade.map_or(String::new(), |f| format!(" f{f:.1}"))
                ));
            }
            if !labels.is_empty() {
                title = format!("Markings m: {}", labels.join(" "));
            }
            lines.push(Line::styled(strip(l, inner_w), t.value));
            lines.push(Line::from(Span::styled(
                ticks.into_iter().collect::<String>(),
                t.warn,
            )));
        }
        title.truncate(inner_w.saturating_sub(2));
        Paragraph::new(lines)
            .block(panel(m, "").title(Span::styled(title, t.title)))
            .render(area, buf);
    }
}
