//! Typed host → device requests, encoded to and decoded from payloads (the emulator decodes).
//!
//! Names and argument layouts from reference §4 (LMS1xx) and §8 (LMS400 legacy). The LMS400
//! legacy methods (`mLRreqdata`, `mLRstopdata`, `mSCsetscanconfig`) are ASCII inside CoLa-B
//! frames (Player `lms400_cola.cc`), so they are always written and read as CoLa-A text,
//! whatever dialect is passed. For a whole LMS400 session pass [`Dialect::ColaA`] for the
//! payloads and frame them with CoLa-B.

use thiserror::Error;

use super::config::{OutputRange, ScanConfig, ScanDataConfig};
use super::framing::Dialect;
use super::header::{split_header, HeaderError, Kind};
use super::lms400::Lms400Format;
use super::value::{ArgReader, ArgWriter, ValueError};

/// Password hash of user level 3, "authorized client" [reference §5].
pub const AUTHORIZED_CLIENT_HASH: u32 = 0xF472_4744;
/// Password hash of user level 4, "service" (LMS400) [reference §5].
pub const SERVICE_HASH: u32 = 0x81BE_23AA;
/// User level "authorized client" [reference §5].
pub const LEVEL_AUTHORIZED_CLIENT: u8 = 3;
/// User level "service" [reference §5].
pub const LEVEL_SERVICE: u8 = 4;

/// Variable and method names [reference §4, §8].
pub mod names {
    pub const SET_ACCESS_MODE: &str = "SetAccessMode";
    pub const EIHSTCOLA: &str = "EIHstCola";
    pub const SET_SCAN_CFG: &str = "mLMPsetscancfg";
    pub const SCAN_CFG: &str = "LMPscancfg";
    pub const SCAN_DATA_CFG: &str = "LMDscandatacfg";
    pub const OUTPUT_RANGE: &str = "LMPoutputRange";
    pub const EEPROM_WRITE_ALL: &str = "mEEwriteall";
    pub const RUN: &str = "Run";
    pub const START_MEAS: &str = "LMCstartmeas";
    pub const STOP_MEAS: &str = "LMCstopmeas";
    pub const SCAN_DATA: &str = "LMDscandata";
    pub const DEVICE_IDENT: &str = "DeviceIdent";
    pub const FIRMWARE_VERSION: &str = "FirmwareVersion";
    pub const DEVICE_STATE: &str = "SCdevicestate";
    pub const LMS400_REQ_DATA: &str = "mLRreqdata";
    pub const LMS400_STOP_DATA: &str = "mLRstopdata";
    pub const LMS400_SET_SCAN_CFG: &str = "mSCsetscanconfig";
}

/// A request from host to device.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    /// `sMN SetAccessMode <level i8> <hash u32>`.
    SetAccessMode { level: u8, password_hash: u32 },
    /// `sWN EIHstCola 0|1`: the dialect the host will speak.
    SetHostDialect(Dialect),
    /// `sMN mLMPsetscancfg` (LMS1xx).
    SetScanConfig(ScanConfig),
    /// `sRN LMPscancfg`.
    ReadScanConfig,
    /// `sRN LMDscandatacfg`.
    ReadScanDataConfig,
    /// `sWN LMDscandatacfg …`.
    WriteScanDataConfig(ScanDataConfig),
    /// `sRN LMPoutputRange`.
    ReadOutputRange,
    /// `sWN LMPoutputRange …`.
    WriteOutputRange(OutputRange),
    /// `sMN mEEwriteall`: save parameters to EEPROM.
    WriteEeprom,
    /// `sMN Run`: leave configuration, resume measuring.
    Run,
    /// `sMN LMCstartmeas`.
    StartMeasurement,
    /// `sMN LMCstopmeas`.
    StopMeasurement,
    /// `sEN LMDscandata 0|1`: scan streaming off/on.
    SubscribeScanData { enabled: bool },
    /// `sRN LMDscandata`: one scan.
    PollScan,
    /// `sRN DeviceIdent`.
    ReadDeviceIdent,
    /// `sRN FirmwareVersion`.
    ReadFirmwareVersion,
    /// `sRN SCdevicestate`.
    ReadDeviceState,
    /// LMS400 `sMN mLRreqdata <format %x>`: start measurement frames.
    Lms400RequestData { format: Lms400Format },
    /// LMS400 `sMN mLRstopdata`.
    Lms400StopData,
    /// LMS400 `sMN mSCsetscanconfig %+.2f %+.2f %+.2f %+.2f` (Hz, °, start °, span °).
    /// Values are sent with two decimals (0.3636° goes out as `+0.36`).
    Lms400SetScanConfig {
        frequency_hz: f64,
        angular_step_deg: f64,
        start_angle_deg: f64,
        span_deg: f64,
    },
    /// Anything else, passed through: `args` are the bytes after the name's separator.
    Unknown {
        kind: Kind,
        name: String,
        args: Vec<u8>,
    },
}

/// Errors decoding a request.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CommandError {
    #[error(transparent)]
    Header(#[from] HeaderError),
    #[error("{kind} is an answer, not a request")]
    NotARequest { kind: Kind },
    #[error("{kind} {name}: {source}")]
    Value {
        kind: Kind,
        name: String,
        #[source]
        source: ValueError,
    },
    #[error("{kind} {name}: {field} = {value:?} is not valid")]
    BadValue {
        kind: Kind,
        name: String,
        field: &'static str,
        value: String,
    },
}

impl Request {
    /// The command type and name this request is sent as.
    pub fn kind_and_name(&self) -> (Kind, &str) {
        use names::*;
        match self {
            Request::SetAccessMode { .. } => (Kind::Method, SET_ACCESS_MODE),
            Request::SetHostDialect(_) => (Kind::Write, EIHSTCOLA),
            Request::SetScanConfig(_) => (Kind::Method, SET_SCAN_CFG),
            Request::ReadScanConfig => (Kind::Read, SCAN_CFG),
            Request::ReadScanDataConfig => (Kind::Read, SCAN_DATA_CFG),
            Request::WriteScanDataConfig(_) => (Kind::Write, SCAN_DATA_CFG),
            Request::ReadOutputRange => (Kind::Read, OUTPUT_RANGE),
            Request::WriteOutputRange(_) => (Kind::Write, OUTPUT_RANGE),
            Request::WriteEeprom => (Kind::Method, EEPROM_WRITE_ALL),
            Request::Run => (Kind::Method, RUN),
            Request::StartMeasurement => (Kind::Method, START_MEAS),
            Request::StopMeasurement => (Kind::Method, STOP_MEAS),
            Request::SubscribeScanData { .. } => (Kind::Event, SCAN_DATA),
            Request::PollScan => (Kind::Read, SCAN_DATA),
            Request::ReadDeviceIdent => (Kind::Read, DEVICE_IDENT),
            Request::ReadFirmwareVersion => (Kind::Read, FIRMWARE_VERSION),
            Request::ReadDeviceState => (Kind::Read, DEVICE_STATE),
            Request::Lms400RequestData { .. } => (Kind::Method, LMS400_REQ_DATA),
            Request::Lms400StopData => (Kind::Method, LMS400_STOP_DATA),
            Request::Lms400SetScanConfig { .. } => (Kind::Method, LMS400_SET_SCAN_CFG),
            Request::Unknown { kind, name, .. } => (*kind, name.as_str()),
        }
    }

    /// The payload (frame it with [`super::framing::encode_frame`]). Requests without
    /// arguments have no trailing space (`sMN Run`) [reference §2].
    pub fn encode(&self, dialect: Dialect) -> Vec<u8> {
        let (kind, name) = self.kind_and_name();
        let text = dialect_of(name, dialect);
        let mut w = ArgWriter::new(text, kind, name);
        match self {
            Request::SetAccessMode {
                level,
                password_hash,
            } => {
                w.u8(*level).u32(*password_hash);
            }
            Request::SetHostDialect(d) => {
                w.u8(d.eihstcola_value());
            }
            Request::SetScanConfig(cfg) => cfg.encode_request_args(&mut w),
            Request::WriteScanDataConfig(cfg) => cfg.encode_request_args(&mut w),
            Request::WriteOutputRange(range) => range.encode_args(&mut w),
            Request::SubscribeScanData { enabled } => {
                w.bool(*enabled);
            }
            Request::Lms400RequestData { format } => {
                w.u16(format.code());
            }
            Request::Lms400SetScanConfig {
                frequency_hz,
                angular_step_deg,
                start_angle_deg,
                span_deg,
            } => {
                for v in [frequency_hz, angular_step_deg, start_angle_deg, span_deg] {
                    w.raw(format!("{v:+.2}").as_bytes());
                }
            }
            Request::Unknown { args, .. } => {
                if !args.is_empty() {
                    w.raw(args);
                }
            }
            Request::ReadScanConfig
            | Request::ReadScanDataConfig
            | Request::ReadOutputRange
            | Request::WriteEeprom
            | Request::Run
            | Request::StartMeasurement
            | Request::StopMeasurement
            | Request::PollScan
            | Request::ReadDeviceIdent
            | Request::ReadFirmwareVersion
            | Request::ReadDeviceState
            | Request::Lms400StopData => {}
        }
        w.finish()
    }

    /// Parses a request payload. Unrecognised names become [`Request::Unknown`]; a known
    /// name with malformed arguments is an error.
    pub fn decode(payload: &[u8], dialect: Dialect) -> Result<Request, CommandError> {
        use names::*;
        let h = split_header(payload, dialect)?;
        if !h.kind.is_request() {
            return Err(CommandError::NotARequest { kind: h.kind });
        }
        let text = dialect_of(h.name, dialect);
        let mut r = ArgReader::new(text, h.args, h.args_offset);
        let verr = |source| CommandError::Value {
            kind: h.kind,
            name: h.name.to_owned(),
            source,
        };
        let request = match (h.kind, h.name) {
            (Kind::Method, SET_ACCESS_MODE) => Request::SetAccessMode {
                level: r.u8("level").map_err(verr)?,
                password_hash: r.u32("password_hash").map_err(verr)?,
            },
            (Kind::Write, EIHSTCOLA) => {
                let value = r.u8("dialect").map_err(verr)?;
                let d =
                    Dialect::from_eihstcola_value(value).ok_or_else(|| CommandError::BadValue {
                        kind: h.kind,
                        name: h.name.to_owned(),
                        field: "dialect",
                        value: value.to_string(),
                    })?;
                Request::SetHostDialect(d)
            }
            (Kind::Method, SET_SCAN_CFG) => {
                Request::SetScanConfig(ScanConfig::decode_args(&mut r).map_err(verr)?)
            }
            (Kind::Read, SCAN_CFG) => Request::ReadScanConfig,
            (Kind::Read, SCAN_DATA_CFG) => Request::ReadScanDataConfig,
            (Kind::Write, SCAN_DATA_CFG) => {
                Request::WriteScanDataConfig(ScanDataConfig::decode_args(&mut r).map_err(verr)?)
            }
            (Kind::Read, OUTPUT_RANGE) => Request::ReadOutputRange,
            (Kind::Write, OUTPUT_RANGE) => {
                Request::WriteOutputRange(OutputRange::decode_args(&mut r).map_err(verr)?)
            }
            (Kind::Method, EEPROM_WRITE_ALL) => Request::WriteEeprom,
            (Kind::Method, RUN) => Request::Run,
            (Kind::Method, START_MEAS) => Request::StartMeasurement,
            (Kind::Method, STOP_MEAS) => Request::StopMeasurement,
            (Kind::Event, SCAN_DATA) => Request::SubscribeScanData {
                enabled: r.bool("enabled").map_err(verr)?,
            },
            (Kind::Read, SCAN_DATA) => Request::PollScan,
            (Kind::Read, DEVICE_IDENT) => Request::ReadDeviceIdent,
            (Kind::Read, FIRMWARE_VERSION) => Request::ReadFirmwareVersion,
            (Kind::Read, DEVICE_STATE) => Request::ReadDeviceState,
            (Kind::Method, LMS400_REQ_DATA) => {
                let code = r.u16("format").map_err(verr)?;
                let format =
                    Lms400Format::from_code(code).ok_or_else(|| CommandError::BadValue {
                        kind: h.kind,
                        name: h.name.to_owned(),
                        field: "format",
                        value: format!("{code:X}"),
                    })?;
                Request::Lms400RequestData { format }
            }
            (Kind::Method, LMS400_STOP_DATA) => Request::Lms400StopData,
            (Kind::Method, LMS400_SET_SCAN_CFG) => {
                let mut v = [0.0f64; 4];
                for (slot, field) in v
                    .iter_mut()
                    .zip(["frequency", "resolution", "start", "span"])
                {
                    let tok = r.text_token(field).map_err(verr)?;
                    *slot = parse_signed_decimal(tok).ok_or_else(|| CommandError::BadValue {
                        kind: h.kind,
                        name: h.name.to_owned(),
                        field,
                        value: String::from_utf8_lossy(tok).into_owned(),
                    })?;
                }
                Request::Lms400SetScanConfig {
                    frequency_hz: v[0],
                    angular_step_deg: v[1],
                    start_angle_deg: v[2],
                    span_deg: v[3],
                }
            }
            (kind, name) => {
                return Ok(Request::Unknown {
                    kind,
                    name: name.to_owned(),
                    args: r.rest().to_vec(),
                })
            }
        };
        r.finish().map_err(verr)?;
        Ok(request)
    }
}

/// LMS400 legacy methods are ASCII whatever the framing (module doc).
pub(crate) fn dialect_of(name: &str, dialect: Dialect) -> Dialect {
    if is_lms400_legacy(name) {
        Dialect::ColaA
    } else {
        dialect
    }
}

/// The LMS400 legacy method names [reference §8].
pub fn is_lms400_legacy(name: &str) -> bool {
    matches!(
        name,
        names::LMS400_REQ_DATA | names::LMS400_STOP_DATA | names::LMS400_SET_SCAN_CFG
    )
}

/// `+500.00`, `-0.25`, `70` → f64 (finite only).
fn parse_signed_decimal(tok: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(tok).ok()?;
    if s.is_empty()
        || !s
            .bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.'))
    {
        return None;
    }
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::lms::framing::encode_frame;

    fn hex(s: &str) -> Vec<u8> {
        let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    /// Frames recorded from the real LMS111 session (sidecar `session_telegrams`, host → sensor).
    #[test]
    fn real_lms111_requests_are_reproduced_byte_for_byte() {
        let cases = [
            (
                Request::SetAccessMode {
                    level: LEVEL_AUTHORIZED_CLIENT,
                    password_hash: AUTHORIZED_CLIENT_HASH,
                },
                "0202020200000017734d4e205365744163636573734d6f64652003f4724744b3",
            ),
            (Request::Run, "0202020200000007734d4e2052756e19"),
            (
                Request::SetHostDialect(Dialect::ColaB),
                "020202020000000f73574e204549487374436f6c61200109",
            ),
            (
                Request::ReadFirmwareVersion,
                "020202020000001373524e204669726d7761726556657273696f6e24",
            ),
            (
                Request::ReadDeviceState,
                "020202020000001173524e205343646576696365737461746530",
            ),
            (
                Request::ReadOutputRange,
                "020202020000001273524e204c4d506f757470757452616e67655e",
            ),
            (
                Request::WriteScanDataConfig(ScanDataConfig::default()),
                "020202020000002073574e204c4d447363616e64617461636667200100000000000000000001000143",
            ),
            (
                Request::ReadScanDataConfig,
                "020202020000001273524e204c4d447363616e6461746163666767",
            ),
            (
                Request::StartMeasurement,
                "0202020200000010734d4e204c4d4373746172746d65617368",
            ),
            (
                Request::SubscribeScanData { enabled: true },
                "020202020000001173454e204c4d447363616e64617461200133",
            ),
        ];
        for (req, frame_hex) in cases {
            let frame = hex(frame_hex);
            assert_eq!(
                encode_frame(Dialect::ColaB, &req.encode(Dialect::ColaB)),
                frame,
                "{req:?}"
            );
            assert_eq!(
                Request::decode(&frame[8..frame.len() - 1], Dialect::ColaB).unwrap(),
                req
            );
        }
    }

    #[test]
    fn real_lms111_output_range_write() {
        let frame = hex(
            "020202020000002173574e204c4d506f757470757452616e676520000100001388fff922330022550d8c",
        );
        let req = Request::decode(&frame[8..frame.len() - 1], Dialect::ColaB).unwrap();
        assert_eq!(
            encode_frame(Dialect::ColaB, &req.encode(Dialect::ColaB)),
            frame
        );
        assert_eq!(
            req,
            Request::WriteOutputRange(OutputRange {
                sectors: 1,
                angular_step_1e4deg: 5000,
                start_angle_1e4deg: -449997,
                stop_angle_1e4deg: 2249997,
            })
        );
    }

    #[test]
    fn cola_a_requests_follow_the_reference() {
        let cfg = ScanConfig {
            scan_frequency_centihz: 5000,
            sectors: 1,
            angular_step_1e4deg: 5000,
            start_angle_1e4deg: -450000,
            stop_angle_1e4deg: 2250000,
        };
        assert_eq!(
            Request::SetScanConfig(cfg).encode(Dialect::ColaA),
            b"sMN mLMPsetscancfg +5000 +1 +5000 -450000 +2250000"
        );
        assert_eq!(
            Request::decode(
                b"sMN mLMPsetscancfg 1388 1 1388 FFF92230 225510",
                Dialect::ColaA
            )
            .unwrap(),
            Request::SetScanConfig(cfg)
        );
        assert_eq!(
            Request::decode(b"sMN SetAccessMode 03 F4724744", Dialect::ColaA).unwrap(),
            Request::SetAccessMode {
                level: 3,
                password_hash: AUTHORIZED_CLIENT_HASH
            }
        );
        assert_eq!(
            Request::decode(b"sMN SetAccessMode 3 F4724744", Dialect::ColaA).unwrap(),
            Request::SetAccessMode {
                level: 3,
                password_hash: AUTHORIZED_CLIENT_HASH
            }
        );
        assert_eq!(
            Request::decode(b"sWN EIHstCola 0", Dialect::ColaA).unwrap(),
            Request::SetHostDialect(Dialect::ColaA)
        );
    }

    /// Player's LMS400 commands (`%+.2f`, `%x`), ASCII even in CoLa-B framing.
    #[test]
    fn lms400_legacy_requests() {
        let req = Request::Lms400SetScanConfig {
            frequency_hz: 500.0,
            angular_step_deg: 0.25,
            start_angle_deg: 55.0,
            span_deg: 70.0,
        };
        assert_eq!(
            req.encode(Dialect::ColaB),
            b"sMN mSCsetscanconfig +500.00 +0.25 +55.00 +70.00"
        );
        assert_eq!(
            Request::decode(&req.encode(Dialect::ColaB), Dialect::ColaB).unwrap(),
            req
        );
        let req = Request::Lms400RequestData {
            format: Lms400Format::DistanceRemission,
        };
        assert_eq!(req.encode(Dialect::ColaB), b"sMN mLRreqdata 20");
        assert_eq!(
            Request::decode(b"sMN mLRreqdata 21", Dialect::ColaB).unwrap(),
            Request::Lms400RequestData {
                format: Lms400Format::Distance
            }
        );
        assert_eq!(
            Request::Lms400StopData.encode(Dialect::ColaA),
            b"sMN mLRstopdata"
        );
    }

    #[test]
    fn unknown_and_bad_requests() {
        assert_eq!(
            Request::decode(b"sRN ODoprh", Dialect::ColaB).unwrap(),
            Request::Unknown {
                kind: Kind::Read,
                name: "ODoprh".into(),
                args: vec![]
            }
        );
        assert!(matches!(
            Request::decode(b"sAN Run \x01", Dialect::ColaB),
            Err(CommandError::NotARequest { .. })
        ));
        assert!(matches!(
            Request::decode(b"sWN EIHstCola \x05", Dialect::ColaB),
            Err(CommandError::BadValue { .. })
        ));
        assert!(matches!(
            Request::decode(b"sMN SetAccessMode \x03", Dialect::ColaB),
            Err(CommandError::Value { .. })
        ));
        assert!(matches!(
            Request::decode(b"sMN Run \x01", Dialect::ColaB),
            Err(CommandError::Value { .. })
        ));
    }
}
