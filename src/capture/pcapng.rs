//! A small reader of Wireshark captures: pcapng (and classic pcap), both byte orders.
//!
//! pcapng blocks [IETF draft-ietf-opsawg-pcapng §4]: every block is `type u32 · total
//! length u32 · body · total length u32`, padded to 32 bits, in the byte order the Section
//! Header Block's magic 0x1A2B3C4D announces. Read here: Section Header (0x0A0D0D0A),
//! Interface Description (1: link type, snap length, `if_tsresol`), Enhanced Packet (6),
//! Simple Packet (3) and the obsolete Packet block (2); other blocks are skipped.
//! Classic pcap [tcpdump.org pcap-savefile(5)]: a 24-byte header with magic a1b2c3d4
//! (µs) or a1b23c4d (ns), then 16-byte record headers.

use thiserror::Error;

/// pcapng Section Header Block type, also the file's first four bytes.
pub const PCAPNG_MAGIC: [u8; 4] = [0x0A, 0x0D, 0x0D, 0x0A];
/// The byte-order magic inside the Section Header Block.
const BYTE_ORDER_MAGIC: u32 = 0x1A2B_3C4D;
const BLOCK_SHB: u32 = 0x0A0D_0D0A;
const BLOCK_IDB: u32 = 1;
const BLOCK_PACKET_OBSOLETE: u32 = 2;
const BLOCK_SPB: u32 = 3;
const BLOCK_EPB: u32 = 6;
/// `if_tsresol` option code of the Interface Description Block.
const OPT_IF_TSRESOL: u16 = 9;
/// Classic pcap magics (µs and ns time stamps), as read in the file's own byte order.
const PCAP_MAGIC_US: u32 = 0xA1B2_C3D4;
const PCAP_MAGIC_NS: u32 = 0xA1B2_3C4D;

/// Link-layer types [tcpdump.org link-layer header types].
pub mod link_type {
    /// BSD loopback: 4-byte address family in the capturing host's byte order.
    pub const NULL: u16 = 0;
    pub const ETHERNET: u16 = 1;
    /// Raw IP (version from the first nibble).
    pub const RAW: u16 = 101;
    /// Linux cooked capture v1 (16-byte header, protocol at 14).
    pub const LINUX_SLL: u16 = 113;
    /// OpenBSD loopback: 4-byte address family, big-endian.
    pub const LOOP: u16 = 108;
    pub const IPV4: u16 = 228;
    pub const IPV6: u16 = 229;
    /// Linux cooked capture v2 (20-byte header, protocol at 0).
    pub const LINUX_SLL2: u16 = 276;
}

/// One captured packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet<'a> {
    pub link_type: u16,
    /// Capture time, ns since 1970, when the file gives one.
    pub timestamp_ns: Option<u64>,
    pub data: &'a [u8],
    /// File offset of the block or record holding the packet.
    pub file_offset: usize,
}

/// Errors reading a capture file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PcapngError {
    #[error("not a pcapng or pcap file (first bytes {found:02X?})")]
    NotACapture { found: Vec<u8> },
    #[error("block at offset {offset}: {reason}")]
    BadBlock { offset: usize, reason: String },
    #[error(
        "packet at offset {offset} refers to interface {interface}, but only {known} are described"
    )]
    UnknownInterface {
        offset: usize,
        interface: u32,
        known: usize,
    },
}

#[derive(Debug, Clone, Copy)]
struct Interface {
    link_type: u16,
    snap_len: u32,
    /// Time-stamp units per second.
    ticks_per_s: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Order {
    Little,
    Big,
}

impl Order {
    fn u16(self, b: &[u8], off: usize) -> Option<u16> {
        let s = b.get(off..off.checked_add(2)?)?;
        let a = [s[0], s[1]];
        Some(match self {
            Order::Little => u16::from_le_bytes(a),
            Order::Big => u16::from_be_bytes(a),
        })
    }

    fn u32(self, b: &[u8], off: usize) -> Option<u32> {
        let s = b.get(off..off.checked_add(4)?)?;
        let a = [s[0], s[1], s[2], s[3]];
        Some(match self {
            Order::Little => u32::from_le_bytes(a),
            Order::Big => u32::from_be_bytes(a),
        })
    }
}

/// True when `bytes` start like a pcapng or classic pcap file.
pub fn is_capture(bytes: &[u8]) -> bool {
    bytes.starts_with(&PCAPNG_MAGIC) || pcap_order(bytes).is_some()
}

fn pcap_order(bytes: &[u8]) -> Option<(Order, u64)> {
    let magic_le = Order::Little.u32(bytes, 0)?;
    let magic_be = Order::Big.u32(bytes, 0)?;
    match (magic_le, magic_be) {
        (PCAP_MAGIC_US, _) => Some((Order::Little, 1_000_000)),
        (PCAP_MAGIC_NS, _) => Some((Order::Little, 1_000_000_000)),
        (_, PCAP_MAGIC_US) => Some((Order::Big, 1_000_000)),
        (_, PCAP_MAGIC_NS) => Some((Order::Big, 1_000_000_000)),
        _ => None,
    }
}

/// Reads every packet of a pcapng or classic pcap file held in memory.
pub fn read_packets(bytes: &[u8]) -> Result<Vec<Packet<'_>>, PcapngError> {
    if bytes.starts_with(&PCAPNG_MAGIC) {
        read_pcapng(bytes)
    } else if let Some((order, ticks)) = pcap_order(bytes) {
        read_pcap(bytes, order, ticks)
    } else {
        Err(PcapngError::NotACapture {
            found: bytes.iter().take(4).copied().collect(),
        })
    }
}

fn bad(offset: usize, reason: impl Into<String>) -> PcapngError {
    PcapngError::BadBlock {
        offset,
        reason: reason.into(),
    }
}

fn ts_ns(high: u32, low: u32, ticks_per_s: u64) -> Option<u64> {
    let ticks = (u64::from(high) << 32) | u64::from(low);
    let ns = u128::from(ticks) * 1_000_000_000 / u128::from(ticks_per_s.max(1));
    u64::try_from(ns).ok()
}

fn read_pcapng(bytes: &[u8]) -> Result<Vec<Packet<'_>>, PcapngError> {
    let mut packets = Vec::new();
    let mut interfaces: Vec<Interface> = Vec::new();
    let mut order = Order::Little;
    let mut off = 0usize;
    while off < bytes.len() {
        if bytes.len() - off < 12 {
            return Err(bad(
                off,
                format!("{} trailing bytes, too few for a block", bytes.len() - off),
            ));
        }
        // The SHB announces the byte order of its section, so read it first.
        if Order::Big.u32(bytes, off) == Some(BLOCK_SHB) {
            order = match Order::Little.u32(bytes, off + 8) {
                Some(BYTE_ORDER_MAGIC) => Order::Little,
                _ if Order::Big.u32(bytes, off + 8) == Some(BYTE_ORDER_MAGIC) => Order::Big,
                _ => return Err(bad(off, "section header without byte-order magic")),
            };
            interfaces.clear();
        }
        let block_type = order.u32(bytes, off).ok_or_else(|| bad(off, "truncated"))?;
        let total = order
            .u32(bytes, off + 4)
            .ok_or_else(|| bad(off, "truncated"))? as usize;
        if total < 12 || !total.is_multiple_of(4) || total > bytes.len() - off {
            return Err(bad(
                off,
                format!(
                    "block length {total} invalid (file has {} bytes left)",
                    bytes.len() - off
                ),
            ));
        }
        if order.u32(bytes, off + total - 4) != Some(total as u32) {
            return Err(bad(
                off,
                "trailing block length differs from the leading one",
            ));
        }
        let body = &bytes[off + 8..off + total - 4];
        match block_type {
            BLOCK_SHB => {}
            BLOCK_IDB => interfaces.push(parse_idb(body, order, off)?),
            BLOCK_EPB | BLOCK_PACKET_OBSOLETE => {
                // EPB: interface u32; obsolete: interface u16 + drops u16. Then ts, lengths.
                let iface_id = if block_type == BLOCK_EPB {
                    order.u32(body, 0)
                } else {
                    order.u16(body, 0).map(u32::from)
                }
                .ok_or_else(|| bad(off, "truncated packet block"))?;
                let (hi, lo, cap) = (order.u32(body, 4), order.u32(body, 8), order.u32(body, 12));
                let (Some(hi), Some(lo), Some(cap)) = (hi, lo, cap) else {
                    return Err(bad(off, "truncated packet block"));
                };
                let iface = interface(&interfaces, iface_id, off)?;
                let data = body
                    .get(20..20 + cap as usize)
                    .ok_or_else(|| bad(off, format!("captured length {cap} exceeds the block")))?;
                packets.push(Packet {
                    link_type: iface.link_type,
                    timestamp_ns: ts_ns(hi, lo, iface.ticks_per_s),
                    data,
                    file_offset: off,
                });
            }
            BLOCK_SPB => {
                let iface = interface(&interfaces, 0, off)?;
                let orig = order
                    .u32(body, 0)
                    .ok_or_else(|| bad(off, "truncated simple packet"))?;
                let mut len = (orig as usize).min(body.len().saturating_sub(4));
                if iface.snap_len > 0 {
                    len = len.min(iface.snap_len as usize);
                }
                packets.push(Packet {
                    link_type: iface.link_type,
                    timestamp_ns: None,
                    data: &body[4..4 + len],
                    file_offset: off,
                });
            }
            _ => {}
        }
        off += total;
    }
    Ok(packets)
}

fn interface(interfaces: &[Interface], id: u32, offset: usize) -> Result<Interface, PcapngError> {
    interfaces
        .get(id as usize)
        .copied()
        .ok_or(PcapngError::UnknownInterface {
            offset,
            interface: id,
            known: interfaces.len(),
        })
}

fn parse_idb(body: &[u8], order: Order, off: usize) -> Result<Interface, PcapngError> {
    let link_type = order
        .u16(body, 0)
        .ok_or_else(|| bad(off, "truncated interface block"))?;
    let snap_len = order
        .u32(body, 4)
        .ok_or_else(|| bad(off, "truncated interface block"))?;
    let mut ticks_per_s = 1_000_000u64;
    let mut o = 8;
    while let (Some(code), Some(len)) = (order.u16(body, o), order.u16(body, o + 2)) {
        if code == 0 {
            break;
        }
        let len = usize::from(len);
        if code == OPT_IF_TSRESOL && len >= 1 {
            if let Some(&r) = body.get(o + 4) {
                let exp = u32::from(r & 0x7F);
                ticks_per_s = if r & 0x80 == 0 {
                    10u64.checked_pow(exp).unwrap_or(u64::MAX)
                } else {
                    2u64.checked_pow(exp).unwrap_or(u64::MAX)
                };
            }
        }
        o += 4 + len.div_ceil(4) * 4;
    }
    Ok(Interface {
        link_type,
        snap_len,
        ticks_per_s,
    })
}

fn read_pcap(bytes: &[u8], order: Order, ticks_per_s: u64) -> Result<Vec<Packet<'_>>, PcapngError> {
    let link_type = order
        .u32(bytes, 20)
        .ok_or_else(|| bad(0, "truncated pcap header"))? as u16;
    let mut packets = Vec::new();
    let mut off = 24;
    while off < bytes.len() {
        let (Some(sec), Some(frac), Some(cap)) = (
            order.u32(bytes, off),
            order.u32(bytes, off + 4),
            order.u32(bytes, off + 8),
        ) else {
            return Err(bad(off, "truncated pcap record header"));
        };
        let start = off + 16;
        let data = bytes
            .get(start..start + cap as usize)
            .ok_or_else(|| bad(off, format!("captured length {cap} exceeds the file")))?;
        let ns_per_tick = 1_000_000_000 / ticks_per_s;
        packets.push(Packet {
            link_type,
            timestamp_ns: u64::from(sec)
                .checked_mul(1_000_000_000)
                .and_then(|s| s.checked_add(u64::from(frac) * ns_per_tick)),
            data,
            file_offset: off,
        });
        off = start + cap as usize;
    }
    Ok(packets)
}
