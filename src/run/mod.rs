//! Run files: one MCAP file per survey run, written by a single writer, read back, recovered
//! after a cut or damage and summarised. [`schema`] is the contract every reader relies on.

mod append_file;
pub mod info;
pub mod reader;
pub mod records;
pub mod recover;
pub mod scanner;
pub mod schema;
pub mod stamp;
pub mod writer;

pub use reader::{read_run, ChannelInfo, ReadOutcome, ReaderError, RunItem};
pub use scanner::Skipped;
pub use writer::{
    ChannelId, ChannelSpec, Envelope, RunSender, RunSpec, RunWriter, WriterError, WriterStats,
    WriterSummary,
};
