//! Event log: the recorder's recent events (marks, alarms, gaps, reconnects) and the
//! console's own lines, newest at the bottom. When they do not all fit, the console's lines go
//! first, then the recorder's other events, and the operator's marks last: a burst of alarms
//! never hides the mark the crew just made.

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

/// How long a line is kept when the panel is full: higher stays longer.
const CONSOLE: u8 = 0;
const RECORDER: u8 = 1;
const MARK: u8 = 2;

/// Drops the oldest lines of the lowest keep class until `rows` remain.
fn fit<T>(lines: &mut Vec<(u8, T)>, rows: usize) {
    while lines.len() > rows {
        let lowest = lines.iter().map(|(k, _)| *k).min().unwrap_or(CONSOLE);
        match lines.iter().position(|(k, _)| *k == lowest) {
            Some(i) => {
                lines.remove(i);
            }
            None => break,
        }
    }
}

impl Widget for Events<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Events");
        let rows = usize::from(block.inner(area).height);
        let recorder = m.status.iter().flat_map(|s| s.events.iter()).map(|e| {
            let kind = e.get("kind").and_then(Value::as_str);
            let style = match kind {
                Some("alarm" | "error") => t.bad,
                Some("gap" | "sensor_disconnected") => t.warn,
                Some("mark") => t.ok,
                _ => t.value,
            };
            let keep = if kind == Some("mark") { MARK } else { RECORDER };
            (keep, Line::styled(describe(e), style))
        });
        let own = m
            .log
            .iter()
            .map(|l| (CONSOLE, Line::styled(format!("› {l}"), t.dim)));
        // The recorder's events last: they are the run's record, the console's lines are asides.
        let mut lines: Vec<(u8, Line)> = own.chain(recorder).collect();
        fit(&mut lines, rows);
        Paragraph::new(lines.into_iter().map(|(_, l)| l).collect::<Vec<_>>())
            .block(block)
            .render(area, buf);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_outlast_alarms_and_console_lines() {
        let mut lines = vec![
            (CONSOLE, "c1"),
            (MARK, "m1"),
            (RECORDER, "a1"),
            (RECORDER, "a2"),
            (CONSOLE, "c2"),
            (RECORDER, "a3"),
            (MARK, "m2"),
            (RECORDER, "a4"),
        ];
        fit(&mut lines, 4);
        let kept: Vec<&str> = lines.iter().map(|(_, l)| *l).collect();
        assert_eq!(kept, ["m1", "a3", "m2", "a4"]);
        fit(&mut lines, 1);
        assert_eq!(lines, [(MARK, "m2")]);
    }
}
