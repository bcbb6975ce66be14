//! Keyboard map: every key the console knows, as an [`Action`]; the help overlay lists them.

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

use super::model::Structure;

/// What a key asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Quit,
    ToggleHelp,
    ToggleLowBandwidth,
    NextScanner,
    NextFrequency,
    NextResolution,
    ApplySettings,
    CancelSettings,
    Structure(Structure),
    LaneChange,
    StartNote,
    /// Typing in the note prompt.
    NoteChar(char),
    NoteBackspace,
    NoteSubmit,
    NoteCancel,
}

/// Keys and what they do, for the help overlay (key, description).
pub const HELP: &[(&str, &str)] = &[
    ("t", "tunnel start / end"),
    ("b", "bridge start / end"),
    ("g", "barrier (guard rail) start / end"),
    ("l", "lane change"),
    ("n", "note (type, Enter records, Esc cancels)"),
    ("Tab", "select scanner"),
    ("f / r", "next scan frequency / resolution"),
    ("Enter", "apply the scanner settings"),
    ("Esc", "discard the settings draft"),
    ("L", "low-bandwidth mode on / off"),
    ("? F1", "this help"),
    ("q", "detach (recording goes on)"),
];

/// What the screen's symbols mean, for the help overlay (symbol, meaning).
pub const LEGEND: &[(&str, &str)] = &[
    ("◆", "a scanner, at its mount (scan colour)"),
    ("▲", "a marking in the latest LMS111 scan"),
    ("| ^", "strip: painted line | other marking"),
    ("Markings", "offset m (+ left of centre), f fade"),
    ("N s", "LMS settling: data valid in N s"),
    ("amber", "rate off the survey's rate_hz, lost"),
];

/// Maps a key to an action; `typing` is true while the note prompt is open.
pub fn action(key: KeyEvent, typing: bool) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(Action::Quit);
    }
    if typing {
        return match key.code {
            KeyCode::Enter => Some(Action::NoteSubmit),
            KeyCode::Esc => Some(Action::NoteCancel),
            KeyCode::Backspace => Some(Action::NoteBackspace),
            KeyCode::Char(c) => Some(Action::NoteChar(c)),
            _ => None,
        };
    }
    Some(match key.code {
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Char('?') | KeyCode::F(1) => Action::ToggleHelp,
        KeyCode::Char('L') => Action::ToggleLowBandwidth,
        KeyCode::Tab => Action::NextScanner,
        KeyCode::Char('f') => Action::NextFrequency,
        KeyCode::Char('r') => Action::NextResolution,
        KeyCode::Enter => Action::ApplySettings,
        KeyCode::Esc => Action::CancelSettings,
        KeyCode::Char('t') => Action::Structure(Structure::Tunnel),
        KeyCode::Char('b') => Action::Structure(Structure::Bridge),
        KeyCode::Char('g') => Action::Structure(Structure::Barrier),
        KeyCode::Char('l') => Action::LaneChange,
        KeyCode::Char('n') => Action::StartNote,
        _ => return None,
    })
}
