//! The console's view: `Widget for &Model`, one file per panel, laid out for 80×24 and up.

pub mod banner;
pub mod cross_section;
pub mod events;
pub mod help;
pub mod lms_settings;
pub mod nav;
pub mod recording;
pub mod remission;
pub mod sensors;
pub mod spacing;

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget};

use super::model::Model;

/// `-` for a missing value, else the value with `decimals`.
pub fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |x| format!("{x:.decimals$}"))
}

/// A titled panel frame in the model's theme.
pub fn panel<'a>(model: &Model, title: &'a str) -> Block<'a> {
    Block::bordered().title(Span::styled(title, model.theme.title))
}

impl Widget for &Model {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let note_h = u16::from(self.note.is_some());
        let [top, body, note_area] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Min(0),
            Constraint::Length(note_h),
        ])
        .areas(area);
        // The alarm banner takes the title bar's row while it shows, so no panel shrinks and
        // both scanners' settings rows still fit at 80×24.
        if banner::visible(self) {
            banner::Banner(self).render(top, buf);
        } else {
            title_bar(self, top, buf);
        }
        if self.note.is_some() {
            Paragraph::new(Line::from(vec![
                Span::styled("note> ", self.theme.title),
                Span::raw(self.note.clone().unwrap_or_default()),
                Span::raw("_"),
            ]))
            .render(note_area, buf);
        }
        let [upper, middle, strip, lower] = Layout::vertical([
            Constraint::Length(8),
            Constraint::Min(6),
            Constraint::Length(4),
            Constraint::Length(4),
        ])
        .areas(body);
        let [sensors_area, nav_area] =
            Layout::horizontal([Constraint::Min(48), Constraint::Length(31)]).areas(upper);
        sensors::Sensors(self).render(sensors_area, buf);
        nav::Nav(self).render(nav_area, buf);
        let [section_area, right] =
            Layout::horizontal([Constraint::Min(48), Constraint::Length(31)]).areas(middle);
        cross_section::CrossSection(self).render(section_area, buf);
        let [settings_area, spacing_area] =
            Layout::vertical([Constraint::Fill(1), Constraint::Length(3)]).areas(right);
        lms_settings::LmsSettings(self).render(settings_area, buf);
        spacing::Spacing(self).render(spacing_area, buf);
        remission::Remission(self).render(strip, buf);
        let [rec_area, events_area] =
            Layout::horizontal([Constraint::Length(40), Constraint::Min(39)]).areas(lower);
        recording::Recording(self).render(rec_area, buf);
        events::Events(self).render(events_area, buf);
        if self.help {
            help::Help(self).render(area, buf);
        }
    }
}

fn title_bar(model: &Model, area: Rect, buf: &mut Buffer) {
    let t = &model.theme;
    let mut spans = vec![Span::styled(" roadscan console ", t.title)];
    match (&model.status, &model.link_error) {
        (_, Some(e)) => spans.push(Span::styled(format!("no recorder: {e}"), t.bad)),
        (None, None) => spans.push(Span::styled("connecting…", t.warn)),
        (Some(s), None) if s.recording => spans.push(Span::styled("● REC", t.bad)),
        (Some(_), None) => spans.push(Span::styled("not recording", t.warn)),
    }
    if model.low_bandwidth {
        spans.push(Span::styled("  low-bandwidth", t.warn));
    }
    spans.push(Span::styled("  ? help  q detach", t.dim));
    Paragraph::new(Line::from(spans)).render(area, buf);
}

#[cfg(test)]
pub(crate) mod test_support {
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    use crate::console::model::Model;

    /// Draws `widget` of `model` into a `w`×`h` terminal and returns the screen text.
    pub fn screen(
        w: u16,
        h: u16,
        draw: impl Fn(&Model, &mut ratatui::Frame<'_>),
        model: &Model,
    ) -> String {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        t.draw(|f| draw(model, f)).unwrap();
        let buf = t.backend().buffer().clone();
        let mut s = String::new();
        for y in 0..h {
            for x in 0..w {
                s.push_str(buf[(x, y)].symbol());
            }
            s.push('\n');
        }
        s
    }
}
