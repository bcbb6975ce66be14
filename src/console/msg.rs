//! Messages into `update` (keys, frame ticks, the recorder's status stream, answers) and the
//! commands `update` hands back for the loop to carry out.

use crossterm::event::KeyEvent;

use super::model::RecorderStatus;
use crate::control::Request;

#[derive(Debug, Clone)]
pub enum Msg {
    Key(KeyEvent),
    /// A frame is due; `draw_ms` is how long the last frame took to reach the terminal.
    Tick {
        draw_ms: f64,
        now_s: f64,
    },
    Status {
        status: Box<RecorderStatus>,
        now_s: f64,
    },
    /// The subscription broke (the recorder ended or is not there).
    LinkLost(String),
    /// The recorder's answer to a request the console sent.
    Answer {
        what: Answered,
        result: Result<String, String>,
    },
}

/// Which request an answer belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answered {
    Settings,
    Event,
}

/// Side effects `update` asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Cmd {
    Send {
        request: Request,
        what: Answered,
    },
    /// Ring the terminal bell.
    Bell,
    /// Change the subscription rate (low-bandwidth mode on/off).
    Resubscribe {
        rate_hz: f64,
    },
    Quit,
}
