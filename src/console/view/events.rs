//! Event log: the recorder's recent events (marks, alarms, gaps, reconnects) and the
//! console's own lines, newest at the bottom.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};
use serde_json::Value;

use super::panel;
use crate::console::model::Model;

pub struct Events<'a>(pub &'a Model);

/// One recorder event as a short line.
pub fn describe(e: &Value) -> String {
    let s = |k: &str| e.get(k).and_then(Value::as_str).unwrap_or("");
    let mut line = s("kind").to_owned();
    for k in ["sensor", "label", "text"] {
        if !s(k).is_empty() {
            line.push(' ');
            line.push_str(s(k));
        }
    }
    if let Some(c) = e.get("chainage_m").and_then(Value::as_f64) {
        line.push_str(&format!(" @{c:.0}m"));
    }
    line
}

impl Widget for Events<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Events");
        let rows = usize::from(block.inner(area).height);
        let recorder = m.status.iter().flat_map(|s| s.events.iter()).map(|e| {
            let style = match e.get("kind").and_then(Value::as_str) {
                Some("alarm" | "error") => t.bad,
                Some("gap" | "sensor_disconnected") => t.warn,
                Some("mark") => t.ok,
                _ => t.value,
            };
            Line::styled(describe(e), style)
        });
        let own = m.log.iter().map(|l| Line::styled(format!("› {l}"), t.dim));
        // The recorder's events last: they are the run's record, the console's lines are asides.
        let mut lines: Vec<Line> = own.chain(recorder).collect();
        let skip = lines.len().saturating_sub(rows);
        lines.drain(..skip);
        Paragraph::new(lines).block(block).render(area, buf);
    }
}
