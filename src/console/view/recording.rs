//! Recording panel: run file, size, duration, free disk and the time left at the current
//! data rate.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::panel;
use crate::console::model::Model;

pub struct Recording<'a>(pub &'a Model);

/// `h:mm:ss`.
pub fn hms(s: f64) -> String {
    let s = s.max(0.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Bytes with a decimal unit.
pub fn size(b: f64) -> String {
    match b {
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b => format!("{:.0} kB", b / 1e3),
    }
}

impl Widget for Recording<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Recording");
        let Some(st) = &m.status else {
            block.render(area, buf);
            return;
        };
        let file = st
            .run
            .as_deref()
            .and_then(|r| std::path::Path::new(r).file_name())
            .map_or("-".into(), |f| f.to_string_lossy().into_owned());
        let l = |k: &'static str| Span::styled(k, t.label);
        let v = |s: String| Span::styled(s, t.value);
        let lines = vec![
            Line::from(vec![
                Span::styled(
                    if st.recording { "● " } else { "○ " },
                    if st.recording { t.bad } else { t.dim },
                ),
                v(file),
                l(" "),
                v(st.duration_s.map_or("-".into(), hms)),
            ]),
            // At most 38 columns (the panel's inside at 80×24): size, free disk, time left.
            Line::from(vec![
                v(st.file_bytes.map_or("-".into(), |b| size(b as f64))),
                l(" free "),
                v(st.free_disk_bytes.map_or("-".into(), |b| size(b as f64))),
                l(" left "),
                v(m.time_left_s()
                    .map_or("-".into(), |s| format!("{:.0} h", s / 3600.0))),
            ]),
        ];
        Paragraph::new(lines).block(block).render(area, buf);
    }
}
