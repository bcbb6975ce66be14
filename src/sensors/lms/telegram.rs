//! Typed device → host answers, encoded (emulator) and decoded (client, `roadscan decode`).
//!
//! Answers and their layouts from reference §1, §4, §6 and §8; byte-exact rules from §2:
//! CoLa-B write acks keep a trailing space (`sWA LMPoutputRange␠`), `sFA` carries a u16
//! right after the type. LMS400 legacy answers are ASCII (see [`super::command`]).

use thiserror::Error;

use super::command::{dialect_of, names};
use super::config::{OutputRange, ScanConfig, ScanDataConfig};
use super::framing::Dialect;
use super::header::{split_header, HeaderError, Kind};
use super::lms400::{Lms400Error, Lms400Scan};
use super::scandata::{ScanData, ScanDataError, ScanSource};
use super::sopas_error::SopasError;
use super::value::{ArgReader, ArgWriter, ValueError};

/// `SCdevicestate` value [reference §4].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeviceState {
    Busy,
    Ready,
    Error,
    Other(u8),
}

impl DeviceState {
    pub fn from_code(v: u8) -> Self {
        match v {
            0 => DeviceState::Busy,
            1 => DeviceState::Ready,
            2 => DeviceState::Error,
            v => DeviceState::Other(v),
        }
    }

    pub fn code(self) -> u8 {
        match self {
            DeviceState::Busy => 0,
            DeviceState::Ready => 1,
            DeviceState::Error => 2,
            DeviceState::Other(v) => v,
        }
    }
}

/// `mLMPsetscancfg` status [reference §4].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScanConfigStatus {
    Ok,
    FrequencyError,
    ResolutionError,
    FrequencyAndResolutionError,
    ScanAreaError,
    OtherError,
    Unlisted(u8),
}

impl ScanConfigStatus {
    pub fn from_code(v: u8) -> Self {
        match v {
            0 => Self::Ok,
            1 => Self::FrequencyError,
            2 => Self::ResolutionError,
            3 => Self::FrequencyAndResolutionError,
            4 => Self::ScanAreaError,
            5 => Self::OtherError,
            v => Self::Unlisted(v),
        }
    }

    pub fn code(self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::FrequencyError => 1,
            Self::ResolutionError => 2,
            Self::FrequencyAndResolutionError => 3,
            Self::ScanAreaError => 4,
            Self::OtherError => 5,
            Self::Unlisted(v) => v,
        }
    }
}

/// An answer or event from the device.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// `sAN SetAccessMode 0|1`.
    AccessMode { granted: bool },
    /// `sWA EIHstCola`.
    HostDialectSet,
    /// `sAN mLMPsetscancfg <status> <5 fields>`.
    ScanConfigSet {
        status: ScanConfigStatus,
        config: ScanConfig,
    },
    /// `sRA LMPscancfg`.
    ScanConfig(ScanConfig),
    /// `sWA LMDscandatacfg`.
    ScanDataConfigWritten,
    /// `sRA LMDscandatacfg`.
    ScanDataConfig(ScanDataConfig),
    /// `sRA LMPoutputRange`.
    OutputRange(OutputRange),
    /// `sWA LMPoutputRange`.
    OutputRangeWritten,
    /// `sAN mEEwriteall 0|1`.
    EepromWritten { ok: bool },
    /// `sAN Run 0|1`.
    Run { ok: bool },
    /// `sAN LMCstartmeas <status>`: 0 ok, 1 not allowed.
    MeasurementStarted { status: u8 },
    /// `sAN LMCstopmeas <status>`: 0 ok, 1 not allowed.
    MeasurementStopped { status: u8 },
    /// `sEA LMDscandata 0|1`.
    ScanDataSubscription { enabled: bool },
    /// `sSN LMDscandata` (stream) or `sRA LMDscandata` (poll).
    Scan {
        source: ScanSource,
        scan: Box<ScanData>,
    },
    /// `sRA DeviceIdent <name> <version>`.
    DeviceIdent { name: String, version: String },
    /// `sRA FirmwareVersion <string>`.
    FirmwareVersion(String),
    /// `sRA SCdevicestate`.
    DeviceState(DeviceState),
    /// LMS400 `sMA <method>`: accepted, the `sAN` follows.
    MethodAccepted { name: String },
    /// LMS400 `sAN mLRreqdata <status>`.
    Lms400DataRequested { status: u32 },
    /// LMS400 `sAN mLRstopdata <status>`.
    Lms400DataStopped { status: u32 },
    /// LMS400 `sAN mSCsetscanconfig <err> <freq> <res> <quality 5–10>` (hex; the units of
    /// frequency and resolution are not documented, Player keeps them raw).
    Lms400ScanConfigSet {
        status: u32,
        frequency: u32,
        resolution: u32,
        quality: u32,
    },
    /// LMS400 measurement frame (payload without command prefix).
    Lms400Scan(Box<Lms400Scan>),
    /// `sFA <code>`.
    Error(SopasError),
    /// Any other answer, passed through; `args` are the bytes after the name's separator.
    Unknown {
        kind: Kind,
        name: String,
        args: Vec<u8>,
    },
}

/// Errors decoding an answer.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TelegramError {
    #[error(transparent)]
    Header(#[from] HeaderError),
    #[error("{kind} is a request, not an answer")]
    NotAnAnswer { kind: Kind },
    #[error("{kind} {name}: {source}")]
    Value {
        kind: Kind,
        name: String,
        #[source]
        source: ValueError,
    },
    #[error("LMDscandata: {0}")]
    Scan(#[from] ScanDataError),
    #[error(transparent)]
    Lms400(#[from] Lms400Error),
}

impl Reply {
    /// The command type and name this answer is sent as (`sFA` has an empty name; an LMS400
    /// measurement frame has no header and reports `(EventData, "LMS400 measurement")`).
    pub fn kind_and_name(&self) -> (Kind, &str) {
        use names::*;
        match self {
            Reply::AccessMode { .. } => (Kind::MethodAnswer, SET_ACCESS_MODE),
            Reply::HostDialectSet => (Kind::WriteAnswer, EIHSTCOLA),
            Reply::ScanConfigSet { .. } => (Kind::MethodAnswer, SET_SCAN_CFG),
            Reply::ScanConfig(_) => (Kind::ReadAnswer, SCAN_CFG),
            Reply::ScanDataConfigWritten => (Kind::WriteAnswer, SCAN_DATA_CFG),
            Reply::ScanDataConfig(_) => (Kind::ReadAnswer, SCAN_DATA_CFG),
            Reply::OutputRange(_) => (Kind::ReadAnswer, OUTPUT_RANGE),
            Reply::OutputRangeWritten => (Kind::WriteAnswer, OUTPUT_RANGE),
            Reply::EepromWritten { .. } => (Kind::MethodAnswer, EEPROM_WRITE_ALL),
            Reply::Run { .. } => (Kind::MethodAnswer, RUN),
            Reply::MeasurementStarted { .. } => (Kind::MethodAnswer, START_MEAS),
            Reply::MeasurementStopped { .. } => (Kind::MethodAnswer, STOP_MEAS),
            Reply::ScanDataSubscription { .. } => (Kind::EventAnswer, SCAN_DATA),
            Reply::Scan { source, .. } => (source.kind(), SCAN_DATA),
            Reply::DeviceIdent { .. } => (Kind::ReadAnswer, DEVICE_IDENT),
            Reply::FirmwareVersion(_) => (Kind::ReadAnswer, FIRMWARE_VERSION),
            Reply::DeviceState(_) => (Kind::ReadAnswer, DEVICE_STATE),
            Reply::MethodAccepted { name } => (Kind::MethodAccepted, name.as_str()),
            Reply::Lms400DataRequested { .. } => (Kind::MethodAnswer, LMS400_REQ_DATA),
            Reply::Lms400DataStopped { .. } => (Kind::MethodAnswer, LMS400_STOP_DATA),
            Reply::Lms400ScanConfigSet { .. } => (Kind::MethodAnswer, LMS400_SET_SCAN_CFG),
            Reply::Lms400Scan(_) => (Kind::EventData, "LMS400 measurement"),
            Reply::Error(_) => (Kind::Error, ""),
            Reply::Unknown { kind, name, .. } => (*kind, name.as_str()),
        }
    }

    /// The payload (frame it with [`super::framing::encode_frame`]).
    pub fn encode(&self, dialect: Dialect) -> Vec<u8> {
        match self {
            Reply::Error(e) => return ArgWriter::error(dialect, e.code()),
            Reply::Lms400Scan(scan) => return scan.encode(),
            Reply::Scan { source, scan } => return scan.encode(dialect, *source),
            _ => {}
        }
        let (kind, name) = self.kind_and_name();
        let mut w = ArgWriter::new(dialect_of(name, dialect), kind, name);
        match self {
            Reply::AccessMode { granted } => {
                w.bool(*granted);
            }
            Reply::ScanConfigSet { status, config } => {
                w.u8(status.code());
                config.encode_args(&mut w);
            }
            Reply::ScanConfig(c) => c.encode_args(&mut w),
            Reply::ScanDataConfig(c) => c.encode_args(&mut w),
            Reply::OutputRange(r) => r.encode_args(&mut w),
            Reply::EepromWritten { ok } | Reply::Run { ok } => {
                w.bool(*ok);
            }
            Reply::MeasurementStarted { status } | Reply::MeasurementStopped { status } => {
                w.u8(*status);
            }
            Reply::ScanDataSubscription { enabled } => {
                w.bool(*enabled);
            }
            Reply::DeviceIdent { name, version } => {
                w.string(name).string(version);
            }
            Reply::FirmwareVersion(v) => {
                w.string(v);
            }
            Reply::DeviceState(s) => {
                w.u8(s.code());
            }
            // JV expects the status as eight hex digits (`sAN mLRreqdata 00000000`).
            Reply::Lms400DataRequested { status } | Reply::Lms400DataStopped { status } => {
                w.raw(format!("{status:08X}").as_bytes());
            }
            Reply::Lms400ScanConfigSet {
                status,
                frequency,
                resolution,
                quality,
            } => {
                w.u32(*status)
                    .u32(*frequency)
                    .u32(*resolution)
                    .u32(*quality);
            }
            Reply::HostDialectSet | Reply::ScanDataConfigWritten | Reply::OutputRangeWritten => {
                w.ack_space();
            }
            Reply::Unknown { kind, args, .. } => {
                if args.is_empty() {
                    if *kind == Kind::WriteAnswer {
                        w.ack_space();
                    }
                } else {
                    w.raw(args);
                }
            }
            Reply::MethodAccepted { .. } => {}
            Reply::Error(_) | Reply::Lms400Scan(_) | Reply::Scan { .. } => {}
        }
        w.finish()
    }

    /// Parses an answer payload. An LMS400 measurement payload (no command prefix) becomes
    /// [`Reply::Lms400Scan`]; unrecognised names become [`Reply::Unknown`].
    pub fn decode(payload: &[u8], dialect: Dialect) -> Result<Reply, TelegramError> {
        if matches!(payload, [0x20..=0x22, 0x00, ..]) {
            return Ok(Reply::Lms400Scan(Box::new(Lms400Scan::decode(payload)?)));
        }
        let h = split_header(payload, dialect)?;
        if h.kind.is_request() {
            return Err(TelegramError::NotAnAnswer { kind: h.kind });
        }
        if h.name == names::SCAN_DATA && matches!(h.kind, Kind::EventData | Kind::ReadAnswer) {
            let mut scan = Box::<ScanData>::default();
            let source = scan.decode_into(payload, dialect)?;
            return Ok(Reply::Scan { source, scan });
        }
        // The LMS400 answers ASCII inside CoLa-B frames, errors too (`sFA 3`, Player
        // `ReadResult`); a binary code starting with 0x20 would be ≥ 0x2000, which no source lists.
        let ascii_error = h.kind == Kind::Error
            && dialect == Dialect::ColaB
            && matches!(h.args, [b' ', digits @ ..] if !digits.is_empty() && digits.iter().all(u8::is_ascii_hexdigit));
        let (dialect, args, args_offset) = if ascii_error {
            (Dialect::ColaA, &h.args[1..], h.args_offset + 1)
        } else {
            (dialect_of(h.name, dialect), h.args, h.args_offset)
        };
        let mut r = ArgReader::new(dialect, args, args_offset);
        let verr = |source| TelegramError::Value {
            kind: h.kind,
            name: h.name.to_owned(),
            source,
        };
        let reply = decode_fields(h.kind, h.name, &mut r).map_err(verr)?;
        r.finish().map_err(verr)?;
        Ok(reply)
    }
}

fn decode_fields(kind: Kind, name: &str, r: &mut ArgReader<'_>) -> Result<Reply, ValueError> {
    use names::*;
    Ok(match (kind, name) {
        (Kind::Error, _) => Reply::Error(SopasError::from_code(r.u16("error_code")?)),
        (Kind::MethodAccepted, name) => Reply::MethodAccepted {
            name: name.to_owned(),
        },
        (Kind::MethodAnswer, SET_ACCESS_MODE) => Reply::AccessMode {
            granted: r.bool("granted")?,
        },
        (Kind::WriteAnswer, EIHSTCOLA) => Reply::HostDialectSet,
        (Kind::MethodAnswer, SET_SCAN_CFG) => Reply::ScanConfigSet {
            status: ScanConfigStatus::from_code(r.u8("status")?),
            config: ScanConfig::decode_args(r)?,
        },
        (Kind::ReadAnswer, SCAN_CFG) => Reply::ScanConfig(ScanConfig::decode_args(r)?),
        (Kind::WriteAnswer, SCAN_DATA_CFG) => Reply::ScanDataConfigWritten,
        (Kind::ReadAnswer, SCAN_DATA_CFG) => Reply::ScanDataConfig(ScanDataConfig::decode_args(r)?),
        (Kind::ReadAnswer, OUTPUT_RANGE) => Reply::OutputRange(OutputRange::decode_args(r)?),
        (Kind::WriteAnswer, OUTPUT_RANGE) => Reply::OutputRangeWritten,
        (Kind::MethodAnswer, EEPROM_WRITE_ALL) => Reply::EepromWritten { ok: r.bool("ok")? },
        (Kind::MethodAnswer, RUN) => Reply::Run { ok: r.bool("ok")? },
        (Kind::MethodAnswer, START_MEAS) => Reply::MeasurementStarted {
            status: r.u8("status")?,
        },
        (Kind::MethodAnswer, STOP_MEAS) => Reply::MeasurementStopped {
            status: r.u8("status")?,
        },
        (Kind::EventAnswer, SCAN_DATA) => Reply::ScanDataSubscription {
            enabled: r.bool("enabled")?,
        },
        (Kind::ReadAnswer, DEVICE_IDENT) => Reply::DeviceIdent {
            name: r.string("name")?,
            version: r.string("version")?,
        },
        (Kind::ReadAnswer, FIRMWARE_VERSION) => Reply::FirmwareVersion(r.string("version")?),
        (Kind::ReadAnswer, DEVICE_STATE) => {
            Reply::DeviceState(DeviceState::from_code(r.u8("state")?))
        }
        (Kind::MethodAnswer, LMS400_REQ_DATA) => Reply::Lms400DataRequested {
            status: r.u32("status")?,
        },
        (Kind::MethodAnswer, LMS400_STOP_DATA) => Reply::Lms400DataStopped {
            status: r.u32("status")?,
        },
        (Kind::MethodAnswer, LMS400_SET_SCAN_CFG) => Reply::Lms400ScanConfigSet {
            status: r.u32("status")?,
            frequency: r.u32("frequency")?,
            resolution: r.u32("resolution")?,
            quality: r.u32("quality")?,
        },
        (kind, name) => Reply::Unknown {
            kind,
            name: name.to_owned(),
            args: r.rest().to_vec(),
        },
    })
}

#[cfg(test)]
#[path = "telegram_tests.rs"]
mod tests;
