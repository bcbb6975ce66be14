//! Status and control of the recorder over a Unix domain socket: the protocol types, the
//! server the recorder runs, and a blocking client. See `docs/control-protocol.md`.

pub mod client;
pub mod protocol;
pub mod server;

pub use client::{ClientError, ControlClient};
pub use protocol::{parse_request, Reply, Request};
pub use server::{bind, default_socket, ControlError};
