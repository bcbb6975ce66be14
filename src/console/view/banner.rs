//! The marker-fade alarm banner: flashing (steady in low-bandwidth mode) for a few seconds
//! after the recorder reports a new alarm.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Modifier;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};

use crate::console::model::Model;

/// Whether the banner takes a line now.
pub fn visible(model: &Model) -> bool {
    model.banner_frames > 0
}

pub struct Banner<'a>(pub &'a Model);

impl Widget for Banner<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        if !visible(m) || area.height == 0 {
            return;
        }
        let Some(a) = m
            .status
            .as_ref()
            .and_then(|s| s.live.as_ref())
            .and_then(|l| l.alarm.as_ref())
        else {
            return;
        };
        let mut style = m.theme.banner;
        if !m.low_bandwidth && m.frame % 2 == 1 {
            style = style.add_modifier(Modifier::REVERSED);
        }
        let pos = match (a.lat_deg, a.lon_deg) {
            (Some(la), Some(lo)) => format!("{la:.6},{lo:.6}"),
            _ => "no fix".into(),
        };
        let text = format!(
            " MARKER FADE {:.2}>{:.2} at {:+.1} m rem {:.2} ch {} {pos} ",
            a.hit.fade,
            a.hit.threshold,
            a.hit.lateral_m,
            a.hit.remission,
            a.chainage_m.map_or("-".into(), |c| format!("{c:.0} m")),
        );
        Paragraph::new(Line::styled(text, style))
            .style(style)
            .render(area, buf);
    }
}
