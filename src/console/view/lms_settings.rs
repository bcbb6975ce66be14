//! LMS settings panel: model, scan frequency and angular resolution per scanner, the draft the
//! keys are preparing, the seconds until a reconfigured scanner's data are valid (settling), and
//! the device's answer to the last change (also in the event log).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::{opt, panel};
use crate::console::model::Model;

pub struct LmsSettings<'a>(pub &'a Model);

impl Widget for LmsSettings<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "LMS settings");
        let mut lines = Vec::new();
        if let Some(st) = &m.status {
            for (i, s) in st.scanners().enumerate() {
                let sel = i == m.selected_scanner;
                let lms = s.lms.unwrap_or_default();
                // One row per scanner, so both fit at 80×24 (29 columns inside): the draft
                // replaces the selected scanner's settings; the settling time follows them.
                let mut row = vec![
                    Span::styled(if sel { "▶" } else { " " }, t.title),
                    Span::styled(format!("{:<7}", s.kind.name().to_uppercase()), t.label),
                ];
                match m.draft.filter(|_| sel) {
                    Some(d) => row.push(Span::styled(
                        format!("→ {} Hz {}° Enter", d.frequency_hz, d.resolution_deg),
                        t.warn,
                    )),
                    None => row.push(Span::styled(
                        format!(
                            "{:>4} Hz {:>6}°",
                            opt(lms.frequency_hz, 0),
                            opt(lms.resolution_deg, 4)
                        ),
                        t.value,
                    )),
                }
                if let Some(left) = m.settling_s(&s.name) {
                    row.push(Span::styled(format!(" {left:.0} s"), t.warn));
                }
                lines.push(Line::from(row));
            }
        }
        match &m.settings_answer {
            Some(Ok(a)) => lines.push(Line::styled(a.clone(), t.ok)),
            Some(Err(e)) => lines.push(Line::styled(e.clone(), t.bad)),
            None => {}
        }
        Paragraph::new(lines)
            .wrap(Wrap { trim: true })
            .block(block)
            .render(area, buf);
    }
}
