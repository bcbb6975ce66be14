//! Sensors panel: link state, rate against the configured rate, lost telegrams, last error
//! and the health of each clock's alignment to host time.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, Row, Table, Widget};

use super::{opt, panel};
use crate::console::model::{LinkState, Model, SensorStatus};

pub struct Sensors<'a>(pub &'a Model);

fn rate_ok(s: &SensorStatus) -> bool {
    match (s.rate_hz, s.configured_rate_hz) {
        (Some(r), Some(c)) if c > 0.0 => (r / c - 1.0).abs() < 0.1,
        (Some(_), None) => true,
        _ => false,
    }
}

/// The state as the status JSON names it.
fn state_name(s: LinkState) -> &'static str {
    match s {
        LinkState::Connecting => "connecting",
        LinkState::Streaming => "streaming",
        LinkState::Silent => "silent",
        LinkState::Error => "error",
    }
}

impl Widget for Sensors<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let t = &m.theme;
        let block = panel(m, "Sensors");
        let Some(st) = &m.status else {
            Line::styled("waiting for the recorder", t.dim).render(block.inner(area), buf);
            block.render(area, buf);
            return;
        };
        let rows = st.sensors.iter().map(|s| {
            let state_style = match s.state {
                LinkState::Streaming => t.ok,
                LinkState::Error => t.bad,
                LinkState::Connecting | LinkState::Silent => t.warn,
            };
            let clock = st.timesync.iter().find(|c| c.clock == s.name);
            let sync = match clock {
                Some(c) if c.healthy => Span::styled(format!("±{}ms", opt(c.jitter_ms, 1)), t.ok),
                Some(_) => Span::styled("unsync", t.warn),
                None => Span::styled("-", t.dim),
            };
            let rate = format!("{}/{}", opt(s.rate_hz, 0), opt(s.configured_rate_hz, 0));
            Row::new(vec![
                Cell::from(s.name.to_uppercase()),
                Cell::from(Span::styled(state_name(s.state), state_style)),
                Cell::from(Span::styled(
                    rate,
                    if rate_ok(s) { t.value } else { t.warn },
                )),
                Cell::from(Span::styled(
                    s.lost.to_string(),
                    if s.lost > 0 { t.warn } else { t.value },
                )),
                Cell::from(sync),
                Cell::from(Span::styled(s.error.clone().unwrap_or_default(), t.bad)),
            ])
        });
        Table::new(
            rows,
            [
                Constraint::Length(8),
                Constraint::Length(9),
                Constraint::Length(8),
                Constraint::Length(4),
                Constraint::Length(7),
                Constraint::Min(0),
            ],
        )
        .header(Row::new(["sensor", "state", "Hz/cfg", "lost", "sync", "error"]).style(t.label))
        .column_spacing(1)
        .block(block)
        .render(area, buf);
    }
}
