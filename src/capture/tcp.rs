//! Link layer → IPv4/IPv6 → TCP parsing and per-direction stream reassembly by sequence number.
//!
//! Headers: Ethernet II with 802.1Q tags [IEEE 802.3/802.1Q], IPv4 [RFC 791], IPv6 with its
//! common extension headers [RFC 8200], TCP [RFC 9293]. IP fragments are not reassembled
//! (counted and skipped); TCP segments are ordered by sequence number relative to the first
//! one seen (or the SYN), retransmitted bytes are dropped, holes are counted.

use std::collections::BTreeMap;
use std::net::IpAddr;

use super::pcapng::{link_type, Packet};

const ETHERTYPE_IPV4: u16 = 0x0800;
const ETHERTYPE_IPV6: u16 = 0x86DD;
const ETHERTYPE_VLAN: u16 = 0x8100;
const ETHERTYPE_QINQ: u16 = 0x88A8;
const IP_PROTO_TCP: u8 = 6;
/// IPv6 extension headers skipped on the way to TCP [RFC 8200 §4]: hop-by-hop, routing,
/// destination options. Fragment (44) is not reassembled.
const IPV6_EXT_HEADERS: [u8; 3] = [0, 43, 60];
const IPV6_FRAGMENT: u8 = 44;
const TCP_FLAG_SYN: u8 = 0x02;
/// BSD loopback address families for IPv4 and the IPv6 values used by BSDs and Linux.
const AF_INET: u32 = 2;
const AF_INET6: [u32; 4] = [10, 24, 28, 30];

/// One TCP endpoint.
pub type Endpoint = (IpAddr, u16);

/// A TCP segment taken from a packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment<'a> {
    pub src: Endpoint,
    pub dst: Endpoint,
    pub seq: u32,
    pub syn: bool,
    pub payload: &'a [u8],
    pub timestamp_ns: Option<u64>,
}

/// Why a packet gave no TCP segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Skip {
    UnsupportedLink,
    NotIp,
    NotTcp,
    Fragment,
    Truncated,
}

fn be16(b: &[u8], o: usize) -> Option<u16> {
    b.get(o..o + 2).map(|s| u16::from_be_bytes([s[0], s[1]]))
}

fn be32(b: &[u8], o: usize) -> Option<u32> {
    b.get(o..o + 4)
        .map(|s| u32::from_be_bytes([s[0], s[1], s[2], s[3]]))
}

/// Extracts the TCP segment of a captured packet.
pub fn parse_segment<'a>(packet: &Packet<'a>) -> Result<Segment<'a>, Skip> {
    let d = packet.data;
    let ip = match packet.link_type {
        link_type::ETHERNET => {
            let mut o = 12;
            let mut ethertype = be16(d, o).ok_or(Skip::Truncated)?;
            while ethertype == ETHERTYPE_VLAN || ethertype == ETHERTYPE_QINQ {
                o += 4;
                ethertype = be16(d, o).ok_or(Skip::Truncated)?;
            }
            if ethertype != ETHERTYPE_IPV4 && ethertype != ETHERTYPE_IPV6 {
                return Err(Skip::NotIp);
            }
            d.get(o + 2..).ok_or(Skip::Truncated)?
        }
        link_type::RAW | link_type::IPV4 | link_type::IPV6 => d,
        link_type::NULL | link_type::LOOP => {
            let family = d.get(..4).ok_or(Skip::Truncated)?;
            let le = u32::from_le_bytes([family[0], family[1], family[2], family[3]]);
            let be = u32::from_be_bytes([family[0], family[1], family[2], family[3]]);
            let known = |f: u32| f == AF_INET || AF_INET6.contains(&f);
            if !known(le) && !known(be) {
                return Err(Skip::NotIp);
            }
            &d[4..]
        }
        link_type::LINUX_SLL => d.get(16..).ok_or(Skip::Truncated)?,
        link_type::LINUX_SLL2 => d.get(20..).ok_or(Skip::Truncated)?,
        _ => return Err(Skip::UnsupportedLink),
    };
    let (src_ip, dst_ip, tcp) = parse_ip(ip)?;
    let src_port = be16(tcp, 0).ok_or(Skip::Truncated)?;
    let dst_port = be16(tcp, 2).ok_or(Skip::Truncated)?;
    let seq = be32(tcp, 4).ok_or(Skip::Truncated)?;
    let data_offset = usize::from(*tcp.get(12).ok_or(Skip::Truncated)? >> 4) * 4;
    let flags = *tcp.get(13).ok_or(Skip::Truncated)?;
    if data_offset < 20 {
        return Err(Skip::Truncated);
    }
    let payload = tcp.get(data_offset..).ok_or(Skip::Truncated)?;
    Ok(Segment {
        src: (src_ip, src_port),
        dst: (dst_ip, dst_port),
        seq,
        syn: flags & TCP_FLAG_SYN != 0,
        payload,
        timestamp_ns: packet.timestamp_ns,
    })
}

/// Returns source, destination and the TCP bytes (trimmed to the IP length).
fn parse_ip(ip: &[u8]) -> Result<(IpAddr, IpAddr, &[u8]), Skip> {
    match ip.first().map(|b| b >> 4) {
        Some(4) => {
            let ihl = usize::from(ip[0] & 0x0F) * 4;
            let total = usize::from(be16(ip, 2).ok_or(Skip::Truncated)?);
            let frag = be16(ip, 6).ok_or(Skip::Truncated)?;
            if frag & 0x3FFF != 0 {
                return Err(Skip::Fragment);
            }
            if *ip.get(9).ok_or(Skip::Truncated)? != IP_PROTO_TCP {
                return Err(Skip::NotTcp);
            }
            let src: [u8; 4] = ip
                .get(12..16)
                .and_then(|s| s.try_into().ok())
                .ok_or(Skip::Truncated)?;
            let dst: [u8; 4] = ip
                .get(16..20)
                .and_then(|s| s.try_into().ok())
                .ok_or(Skip::Truncated)?;
            let end = total.min(ip.len());
            let tcp = ip.get(ihl..end).ok_or(Skip::Truncated)?;
            Ok((IpAddr::from(src), IpAddr::from(dst), tcp))
        }
        Some(6) => {
            let payload_len = usize::from(be16(ip, 4).ok_or(Skip::Truncated)?);
            let mut next = *ip.get(6).ok_or(Skip::Truncated)?;
            let src: [u8; 16] = ip
                .get(8..24)
                .and_then(|s| s.try_into().ok())
                .ok_or(Skip::Truncated)?;
            let dst: [u8; 16] = ip
                .get(24..40)
                .and_then(|s| s.try_into().ok())
                .ok_or(Skip::Truncated)?;
            let end = (40 + payload_len).min(ip.len());
            let mut o = 40;
            while IPV6_EXT_HEADERS.contains(&next) {
                next = *ip.get(o).ok_or(Skip::Truncated)?;
                o += (usize::from(*ip.get(o + 1).ok_or(Skip::Truncated)?) + 1) * 8;
            }
            if next == IPV6_FRAGMENT {
                return Err(Skip::Fragment);
            }
            if next != IP_PROTO_TCP {
                return Err(Skip::NotTcp);
            }
            let tcp = ip.get(o..end).ok_or(Skip::Truncated)?;
            Ok((IpAddr::from(src), IpAddr::from(dst), tcp))
        }
        _ => Err(Skip::NotIp),
    }
}

/// Counters of a reassembled stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    pub segments: u64,
    /// Bytes seen again (retransmissions, overlaps) and dropped.
    pub duplicate_bytes: u64,
    /// Holes (missing sequence ranges) in the stream.
    pub gaps: u64,
    pub missing_bytes: u64,
}

/// One direction of one TCP connection, reassembled.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stream {
    pub src: Endpoint,
    pub dst: Endpoint,
    pub bytes: Vec<u8>,
    pub stats: StreamStats,
}

/// Collects segments per direction and reassembles them by sequence number.
#[derive(Debug, Default)]
pub struct Reassembler {
    /// Per flow, in order of first appearance: (src, dst), base sequence, segments by
    /// offset from the base.
    flows: Vec<Flow>,
}

#[derive(Debug)]
struct Flow {
    src: Endpoint,
    dst: Endpoint,
    base: u32,
    /// Offset relative to `base` → payloads (several when a retransmission differs in size).
    segments: BTreeMap<u64, Vec<Vec<u8>>>,
    count: u64,
}

impl Reassembler {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one segment (empty payloads only anchor the sequence base with their SYN).
    pub fn add(&mut self, seg: &Segment<'_>) {
        let idx = match self
            .flows
            .iter()
            .position(|f| f.src == seg.src && f.dst == seg.dst)
        {
            Some(i) => i,
            None => {
                self.flows.push(Flow {
                    src: seg.src,
                    dst: seg.dst,
                    // A SYN consumes one sequence number before the data.
                    base: if seg.syn {
                        seg.seq.wrapping_add(1)
                    } else {
                        seg.seq
                    },
                    segments: BTreeMap::new(),
                    count: 0,
                });
                self.flows.len() - 1
            }
        };
        let Some(flow) = self.flows.get_mut(idx) else {
            return;
        };
        flow.count += 1;
        if seg.payload.is_empty() {
            return;
        }
        let seq = if seg.syn {
            seg.seq.wrapping_add(1)
        } else {
            seg.seq
        };
        // Relative offset with wrap-around; data before the base (rare: capture started
        // mid-retransmission) is treated as a duplicate and dropped.
        let rel = seq.wrapping_sub(flow.base);
        if rel > u32::MAX / 2 {
            return;
        }
        flow.segments
            .entry(u64::from(rel))
            .or_default()
            .push(seg.payload.to_vec());
    }

    /// The reassembled streams, in order of first appearance.
    pub fn finish(self) -> Vec<Stream> {
        self.flows
            .into_iter()
            .map(|flow| {
                let mut bytes = Vec::new();
                // Logical stream position (sequence offset) reached so far.
                let mut next = 0u64;
                let mut stats = StreamStats {
                    segments: flow.count,
                    ..StreamStats::default()
                };
                for (off, payloads) in flow.segments {
                    for p in payloads {
                        let end = off + p.len() as u64;
                        if end <= next {
                            stats.duplicate_bytes += p.len() as u64;
                            continue;
                        }
                        if off > next {
                            stats.gaps += 1;
                            stats.missing_bytes += off - next;
                            // Keep going: the frame decoder resynchronises after the hole.
                            bytes.extend_from_slice(&p);
                        } else {
                            let skip = (next - off) as usize;
                            stats.duplicate_bytes += skip as u64;
                            bytes.extend_from_slice(p.get(skip..).unwrap_or_default());
                        }
                        next = end;
                    }
                }
                Stream {
                    src: flow.src,
                    dst: flow.dst,
                    bytes,
                    stats,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::Ipv4Addr;

    fn seg(seq: u32, syn: bool, payload: &[u8]) -> Segment<'_> {
        Segment {
            src: (IpAddr::V4(Ipv4Addr::new(192, 168, 0, 1)), 2111),
            dst: (IpAddr::V4(Ipv4Addr::new(192, 168, 0, 100)), 40000),
            seq,
            syn,
            payload,
            timestamp_ns: None,
        }
    }

    #[test]
    fn orders_by_sequence_across_the_wrap() {
        let mut r = Reassembler::new();
        let isn = u32::MAX - 2;
        r.add(&seg(isn, true, b""));
        // Data starts at isn + 1 = MAX - 1 and wraps after two bytes.
        r.add(&seg(0, false, b"cd"));
        r.add(&seg(u32::MAX - 1, false, b"ab"));
        r.add(&seg(u32::MAX - 1, false, b"abc")); // retransmission, longer
        r.add(&seg(2, false, b"ef"));
        let s = &r.finish()[0];
        assert_eq!(s.bytes, b"abcdef");
        assert_eq!(s.stats.duplicate_bytes, 2 + 1);
        assert_eq!(s.stats.gaps, 0);
        assert_eq!(s.stats.segments, 5);
    }

    #[test]
    fn ipv4_fragments_and_non_tcp_are_skipped() {
        let mut ip = vec![0x45, 0, 0, 40, 0, 0, 0x20, 0, 64, 6, 0, 0];
        ip.extend_from_slice(&[10, 0, 0, 1, 10, 0, 0, 2]);
        ip.resize(40, 0);
        let p = Packet {
            link_type: link_type::RAW,
            timestamp_ns: None,
            data: &ip,
            file_offset: 0,
        };
        assert_eq!(parse_segment(&p), Err(Skip::Fragment));
        let mut udp = ip.clone();
        udp[6] = 0;
        udp[9] = 17;
        let p = Packet { data: &udp, ..p };
        assert_eq!(parse_segment(&p), Err(Skip::NotTcp));
    }
}
