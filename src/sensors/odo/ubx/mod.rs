//! u-blox UBX protocol: framing in [`framing`], one file per message family.
//!
//! roadscan reads wheel ticks (ESF-MEAS) and the receiver's own IMU (ESF-MEAS/ESF-RAW) from a
//! u-blox dead-reckoning receiver; NAV-PVT gives its fix. Other messages pass through by name.

pub mod esf;
pub mod esf_status;
pub mod framing;
pub mod nav_pvt;

use thiserror::Error;

pub use framing::{UbxFrame, UbxFramer, UbxFramingError, UbxStats};

/// A frame with a sound checksum whose payload does not fit its message layout.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum UbxMessageError {
    #[error("{message}: payload length expected {expected}, got {got}")]
    Length {
        message: &'static str,
        expected: usize,
        got: usize,
    },
}

pub(crate) fn read_u16(
    message: &'static str,
    p: &[u8],
    off: usize,
) -> Result<u16, UbxMessageError> {
    match p.get(off..off + 2) {
        Some(&[a, b]) => Ok(u16::from_le_bytes([a, b])),
        _ => Err(UbxMessageError::Length {
            message,
            expected: off + 2,
            got: p.len(),
        }),
    }
}

pub(crate) fn read_u32(
    message: &'static str,
    p: &[u8],
    off: usize,
) -> Result<u32, UbxMessageError> {
    match p.get(off..off + 4) {
        Some(&[a, b, c, d]) => Ok(u32::from_le_bytes([a, b, c, d])),
        _ => Err(UbxMessageError::Length {
            message,
            expected: off + 4,
            got: p.len(),
        }),
    }
}

/// ESF class [reference §2].
pub const CLASS_ESF: u8 = 0x10;
/// NAV class.
pub const CLASS_NAV: u8 = 0x01;

#[derive(Debug, Clone, PartialEq)]
pub enum UbxMessage {
    EsfMeas(esf::EsfMeas),
    EsfRaw(Vec<esf::EsfRawSample>),
    EsfStatus(esf_status::EsfStatus),
    NavPvt(Box<nav_pvt::NavPvt>),
    /// Any other message: class, id and payload length only.
    Other {
        class: u8,
        id: u8,
        len: usize,
    },
}

/// Message name as u-blox writes it (`ESF-MEAS`), or `0xCC-0xII` when unknown here.
pub fn message_name(class: u8, id: u8) -> String {
    let known = match (class, id) {
        (0x01, 0x03) => "NAV-STATUS",
        (0x01, 0x04) => "NAV-DOP",
        (0x01, 0x07) => "NAV-PVT",
        (0x01, 0x20) => "NAV-TIMEGPS",
        (0x01, 0x21) => "NAV-TIMEUTC",
        (0x01, 0x35) => "NAV-SAT",
        (0x01, 0x01) => "NAV-POSECEF",
        (0x01, 0x02) => "NAV-POSLLH",
        (0x01, 0x11) => "NAV-VELECEF",
        (0x01, 0x12) => "NAV-VELNED",
        (0x01, 0x26) => "NAV-TIMELS",
        (0x01, 0x61) => "NAV-EOE",
        (0x01, 0x05) => "NAV-ATT",
        (0x05, 0x00) => "ACK-NAK",
        (0x05, 0x01) => "ACK-ACK",
        (0x0A, 0x04) => "MON-VER",
        (0x10, 0x02) => "ESF-MEAS",
        (0x10, 0x03) => "ESF-RAW",
        (0x10, 0x10) => "ESF-STATUS",
        (0x10, 0x14) => "ESF-ALG",
        (0x10, 0x15) => "ESF-INS",
        (0x28, 0x00) => "HNR-PVT",
        (0x28, 0x01) => "HNR-ATT",
        (0x28, 0x02) => "HNR-INS",
        _ => "",
    };
    if known.is_empty() {
        format!("{class:#04x}-{id:#04x}")
    } else {
        known.to_owned()
    }
}

/// The message in one recorded UBX frame (as the recorder's splitter cut it): the one way the
/// recorder's stamps, its live status and the workbench read one. `None` unless the frame
/// checks and its payload fits its layout.
pub fn decode_recorded(frame: &[u8]) -> Option<UbxMessage> {
    let mut framer = UbxFramer::new();
    framer.push(frame);
    decode(&framer.try_read()?.ok()?).ok()
}

/// Decode a checked frame's payload.
pub fn decode(frame: &UbxFrame) -> Result<UbxMessage, UbxMessageError> {
    let p = &frame.payload;
    Ok(match (frame.class, frame.id) {
        (CLASS_ESF, 0x02) => UbxMessage::EsfMeas(esf::parse_meas(p)?),
        (CLASS_ESF, 0x03) => UbxMessage::EsfRaw(esf::parse_raw(p)?),
        (CLASS_ESF, 0x10) => UbxMessage::EsfStatus(esf_status::parse(p)?),
        (CLASS_NAV, 0x07) => UbxMessage::NavPvt(Box::new(nav_pvt::parse(p)?)),
        (class, id) => UbxMessage::Other {
            class,
            id,
            len: p.len(),
        },
    })
}
