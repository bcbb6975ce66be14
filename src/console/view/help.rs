//! Help overlay: the key map and what the symbols mean, over the middle of the screen.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Widget};

use super::panel;
use crate::console::keys::{HELP, LEGEND};
use crate::console::model::Model;

pub struct Help<'a>(pub &'a Model);

impl Widget for Help<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let m = self.0;
        let h = ((HELP.len() + 1 + LEGEND.len()) as u16 + 2).min(area.height);
        let w = 52.min(area.width);
        let r = Rect {
            x: area.x + (area.width - w) / 2,
            y: area.y + (area.height - h) / 2,
            width: w,
            height: h,
        };
        Clear.render(r, buf);
        let row = |(k, d): &(&str, &'static str)| {
            Line::from(vec![
                Span::styled(format!("{k:>8}  "), m.theme.title),
                Span::styled(*d, m.theme.value),
            ])
        };
        let lines: Vec<Line> = HELP
            .iter()
            .map(row)
            .chain(std::iter::once(Line::raw("")))
            .chain(LEGEND.iter().map(row))
            .collect();
        Paragraph::new(lines)
            .block(panel(m, "Keys (? closes)"))
            .render(r, buf);
    }
}
