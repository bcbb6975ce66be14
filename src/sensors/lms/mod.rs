//! SICK LMS111 (LMS1xx family, CoLa-A/CoLa-B) and LMS400 (legacy protocol) telegrams.
//!
//! Sans-I/O codecs, one module per concept: [`framing`] (frames in both dialects, the
//! streaming [`FrameDecoder`]), [`value`] (argument encoding), [`header`] (command type and
//! name), [`command`] (host → device [`Request`]), [`telegram`] (device → host [`Reply`]),
//! [`scandata`] (`LMDscandata`), [`lms400`] (legacy measurement frames), [`config`] (scan and
//! output configuration records), [`device`] (models and valid settings) and
//! [`sopas_error`] (`sFA` codes). The protocol reference is `shared/reference/sick-lms-protocol.md`.
//!
//! ```
//! use roadscan::sensors::lms::{encode_frame, Dialect, FrameDecoder, Reply, Request};
//! let bytes = encode_frame(Dialect::ColaB, &Request::Run.encode(Dialect::ColaB));
//! assert_eq!(bytes, b"\x02\x02\x02\x02\x00\x00\x00\x07sMN Run\x19");
//! let mut decoder = FrameDecoder::new();
//! decoder.push(b"\x02\x02\x02\x02\x00\x00\x00\x09sAN Run \x01\x34");
//! let frame = decoder.next_frame().unwrap();
//! assert_eq!(Reply::decode(&frame.payload, frame.dialect).unwrap(), Reply::Run { ok: true });
//! ```

pub mod client;
pub mod command;
pub mod config;
pub mod datasheet;
pub mod device;
pub mod framing;
pub mod header;
pub mod lms400;
pub mod scandata;
pub mod sopas_error;
pub mod telegram;
pub mod value;

pub use command::{CommandError, Request};
pub use config::{OutputRange, ScanConfig, ScanDataConfig};
pub use device::{
    validate, validate_scan_config, validate_with_field, Model, ScanSettings, SettingsError,
};
pub use framing::{
    encode_frame, encode_frame_into, split_frame, xor_checksum, DecoderStats, Dialect, Frame,
    FrameDecoder, FramingError,
};
pub use header::{split_header, Header, HeaderError, Kind};
pub use lms400::{Lms400Error, Lms400Format, Lms400Scan};
pub use scandata::{
    Channel, Encoder, Position, ScanData, ScanDataError, ScanEvent, ScanSource, Timestamp,
};
pub use sopas_error::SopasError;
pub use telegram::{DeviceState, Reply, ScanConfigStatus, TelegramError};
pub use value::{ArgReader, ArgWriter, ValueError};
