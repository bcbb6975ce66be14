//! The field console: a ratatui TUI a crew drives the survey from, over SSH. It attaches to
//! the recorder's control socket (docs/control-protocol.md) and never owns the recording:
//! closing it or losing the link leaves the recorder running.
//!
//! Model/update/view: [`model::Model`] holds the state, [`update::update`] is the only place
//! it changes (pure, unit-tested), [`view`] draws it (`Widget for &Model`). The terminal and
//! the `select!` loop live in the `roadscan console` verb.

pub mod keys;
pub mod model;
pub mod msg;
pub mod theme;
pub mod update;
pub mod view;

#[cfg(test)]
mod console_tests;

pub use model::{Model, RecorderStatus};
pub use msg::{Cmd, Msg};
pub use update::update;
