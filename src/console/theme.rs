//! Colours for a plain `xterm-256color` and for 16-colour terminals: the palette degrades to
//! the 8 ANSI colours plus bold, never to colours a 16-colour terminal would guess at.

use ratatui::style::{Color, Modifier, Style};

/// How many colours the terminal has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// xterm-256color (indexed colours).
    Indexed256,
    /// The 16 ANSI colours.
    Ansi16,
}

impl Palette {
    /// From `COLORTERM` and `TERM` as a terminal announces itself.
    pub fn detect(term: Option<&str>, colorterm: Option<&str>) -> Self {
        let truecolor = colorterm.is_some_and(|c| !c.is_empty());
        if truecolor || term.is_some_and(|t| t.contains("256")) {
            Palette::Indexed256
        } else {
            Palette::Ansi16
        }
    }
}

/// The console's styles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theme {
    pub palette: Palette,
    pub title: Style,
    pub label: Style,
    pub value: Style,
    pub ok: Style,
    pub warn: Style,
    pub bad: Style,
    pub dim: Style,
    pub banner: Style,
    pub road: Color,
    pub lms111: Color,
    pub lms400: Color,
    pub marking: Color,
}

impl Theme {
    pub fn new(palette: Palette) -> Self {
        match palette {
            Palette::Indexed256 => Self {
                palette,
                title: Style::new()
                    .fg(Color::Indexed(39))
                    .add_modifier(Modifier::BOLD),
                label: Style::new().fg(Color::Indexed(245)),
                value: Style::new().fg(Color::Indexed(255)),
                ok: Style::new().fg(Color::Indexed(70)),
                warn: Style::new().fg(Color::Indexed(214)),
                bad: Style::new()
                    .fg(Color::Indexed(196))
                    .add_modifier(Modifier::BOLD),
                dim: Style::new().fg(Color::Indexed(240)),
                banner: Style::new()
                    .fg(Color::Indexed(231))
                    .bg(Color::Indexed(160))
                    .add_modifier(Modifier::BOLD),
                road: Color::Indexed(244),
                lms111: Color::Indexed(45),
                lms400: Color::Indexed(213),
                marking: Color::Indexed(226),
            },
            Palette::Ansi16 => Self {
                palette,
                title: Style::new().fg(Color::Cyan).add_modifier(Modifier::BOLD),
                label: Style::new(),
                value: Style::new().add_modifier(Modifier::BOLD),
                ok: Style::new().fg(Color::Green),
                warn: Style::new().fg(Color::Yellow),
                bad: Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
                dim: Style::new().fg(Color::DarkGray),
                banner: Style::new()
                    .fg(Color::White)
                    .bg(Color::Red)
                    .add_modifier(Modifier::BOLD),
                road: Color::Gray,
                lms111: Color::Cyan,
                lms400: Color::Magenta,
                marking: Color::Yellow,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_follows_the_terminal() {
        assert_eq!(
            Palette::detect(Some("xterm-256color"), None),
            Palette::Indexed256
        );
        assert_eq!(Palette::detect(Some("xterm"), None), Palette::Ansi16);
        assert_eq!(Palette::detect(Some("linux"), Some("")), Palette::Ansi16);
        assert_eq!(
            Palette::detect(Some("xterm"), Some("truecolor")),
            Palette::Indexed256
        );
    }

    #[test]
    fn sixteen_colours_use_only_ansi_names() {
        let t = Theme::new(Palette::Ansi16);
        for s in [t.title, t.ok, t.warn, t.bad, t.banner] {
            for c in [s.fg, s.bg].into_iter().flatten() {
                assert!(!matches!(c, Color::Indexed(_) | Color::Rgb(..)), "{c:?}");
            }
        }
    }
}
