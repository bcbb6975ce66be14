//! Test support: a tiny pcapng writer and packet builders, written from the pcapng draft
//! (draft-ietf-opsawg-pcapng §4) and RFC 791/8200/9293, to turn real telegram streams into
//! capture fixtures.

#![allow(dead_code)]

use std::path::PathBuf;

pub fn data_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sick")
        .join(file)
}

pub fn read_fixture(file: &str) -> Vec<u8> {
    let path = data_path(file);
    std::fs::read(&path).unwrap_or_else(|e| panic!("fixture {} missing: {e}", path.display()))
}

pub struct PcapngWriter {
    big_endian: bool,
    out: Vec<u8>,
}

impl PcapngWriter {
    pub fn new(big_endian: bool) -> Self {
        let mut w = Self {
            big_endian,
            out: Vec::new(),
        };
        let mut body = Vec::new();
        w.put32(&mut body, 0x1A2B_3C4D);
        w.put16(&mut body, 1);
        w.put16(&mut body, 0);
        body.extend_from_slice(&(-1i64).to_le_bytes());
        w.block(0x0A0D_0D0A, &body);
        w
    }

    fn put16(&self, b: &mut Vec<u8>, v: u16) {
        b.extend_from_slice(&if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        });
    }

    fn put32(&self, b: &mut Vec<u8>, v: u32) {
        b.extend_from_slice(&if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        });
    }

    fn block(&mut self, block_type: u32, body: &[u8]) {
        let padded = body.len().div_ceil(4) * 4;
        let total = (12 + padded) as u32;
        let mut b = Vec::new();
        self.put32(&mut b, block_type);
        self.put32(&mut b, total);
        b.extend_from_slice(body);
        b.resize(8 + padded, 0);
        self.put32(&mut b, total);
        self.out.extend_from_slice(&b);
    }

    /// An Interface Description Block; `tsresol` as the `if_tsresol` option byte.
    pub fn interface(&mut self, link_type: u16, tsresol: Option<u8>) {
        let mut body = Vec::new();
        self.put16(&mut body, link_type);
        self.put16(&mut body, 0);
        self.put32(&mut body, 0);
        if let Some(r) = tsresol {
            self.put16(&mut body, 9);
            self.put16(&mut body, 1);
            body.extend_from_slice(&[r, 0, 0, 0]);
            self.put16(&mut body, 0);
            self.put16(&mut body, 0);
        }
        self.block(1, &body);
    }

    pub fn enhanced_packet(&mut self, interface: u32, ts: u64, data: &[u8]) {
        let mut body = Vec::new();
        self.put32(&mut body, interface);
        self.put32(&mut body, (ts >> 32) as u32);
        self.put32(&mut body, ts as u32);
        self.put32(&mut body, data.len() as u32);
        self.put32(&mut body, data.len() as u32);
        body.extend_from_slice(data);
        self.block(6, &body);
    }

    pub fn simple_packet(&mut self, data: &[u8]) {
        let mut body = Vec::new();
        self.put32(&mut body, data.len() as u32);
        body.extend_from_slice(data);
        self.block(3, &body);
    }

    /// A block type the reader must skip (Name Resolution Block, type 4).
    pub fn name_resolution(&mut self) {
        let mut body = Vec::new();
        self.put16(&mut body, 0);
        self.put16(&mut body, 0);
        self.block(4, &body);
    }

    pub fn finish(self) -> Vec<u8> {
        self.out
    }
}

pub const TCP_SYN: u8 = 0x02;
pub const TCP_ACK: u8 = 0x10;
pub const TCP_PSH_ACK: u8 = 0x18;

pub fn tcp(src_port: u16, dst_port: u16, seq: u32, flags: u8, payload: &[u8]) -> Vec<u8> {
    let mut t = Vec::new();
    t.extend_from_slice(&src_port.to_be_bytes());
    t.extend_from_slice(&dst_port.to_be_bytes());
    t.extend_from_slice(&seq.to_be_bytes());
    t.extend_from_slice(&0u32.to_be_bytes());
    // Data offset 6 words: one 4-byte option (NOPs) to exercise the offset.
    t.push(6 << 4);
    t.push(flags);
    t.extend_from_slice(&[0xFF, 0xFF, 0, 0, 0, 0, 1, 1, 1, 1]);
    t.extend_from_slice(payload);
    t
}

pub fn ipv4(src: [u8; 4], dst: [u8; 4], tcp: &[u8]) -> Vec<u8> {
    let mut ip = vec![0x45, 0];
    ip.extend_from_slice(&((20 + tcp.len()) as u16).to_be_bytes());
    ip.extend_from_slice(&[0, 0, 0x40, 0, 64, 6, 0, 0]);
    ip.extend_from_slice(&src);
    ip.extend_from_slice(&dst);
    ip.extend_from_slice(tcp);
    ip
}

pub fn ipv6(src: [u8; 16], dst: [u8; 16], tcp: &[u8]) -> Vec<u8> {
    // With one hop-by-hop extension header (8 bytes of padding options).
    let mut ip = vec![0x60, 0, 0, 0];
    ip.extend_from_slice(&((8 + tcp.len()) as u16).to_be_bytes());
    ip.push(0);
    ip.push(64);
    ip.extend_from_slice(&src);
    ip.extend_from_slice(&dst);
    ip.extend_from_slice(&[6, 0, 1, 4, 0, 0, 0, 0]);
    ip.extend_from_slice(tcp);
    ip
}

pub fn ethernet(ethertype: u16, vlan: bool, ip: &[u8]) -> Vec<u8> {
    let mut e = vec![
        0x00, 0x06, 0x77, 0x01, 0x02, 0x03, 0x00, 0x11, 0x22, 0x33, 0x44, 0x55,
    ];
    if vlan {
        e.extend_from_slice(&[0x81, 0x00, 0x00, 0x05]);
    }
    e.extend_from_slice(&ethertype.to_be_bytes());
    e.extend_from_slice(ip);
    // Ethernet padding after short frames must be ignored by the IP length.
    e.extend_from_slice(&[0, 0, 0, 0]);
    e
}

/// Deterministic generator (xorshift64*).
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// The link layer a fixture is built with.
#[derive(Clone, Copy, Debug)]
pub enum Link {
    EthernetV4,
    EthernetVlanV6,
    RawV4,
}

pub const SENSOR_V4: [u8; 4] = [192, 168, 0, 1];
pub const HOST_V4: [u8; 4] = [192, 168, 0, 100];
pub const SENSOR_PORT: u16 = 2112;
pub const HOST_PORT: u16 = 57104;

fn v6(last: u8) -> [u8; 16] {
    let mut a = [0u8; 16];
    a[0] = 0xFE;
    a[1] = 0x80;
    a[15] = last;
    a
}

fn packet(link: Link, from_sensor: bool, seq: u32, flags: u8, payload: &[u8]) -> Vec<u8> {
    let (sp, dp) = if from_sensor {
        (SENSOR_PORT, HOST_PORT)
    } else {
        (HOST_PORT, SENSOR_PORT)
    };
    let t = tcp(sp, dp, seq, flags, payload);
    match link {
        Link::EthernetV4 | Link::RawV4 => {
            let (s, d) = if from_sensor {
                (SENSOR_V4, HOST_V4)
            } else {
                (HOST_V4, SENSOR_V4)
            };
            let ip = ipv4(s, d, &t);
            match link {
                Link::RawV4 => ip,
                _ => ethernet(0x0800, false, &ip),
            }
        }
        Link::EthernetVlanV6 => {
            let (s, d) = if from_sensor {
                (v6(1), v6(100))
            } else {
                (v6(100), v6(1))
            };
            ethernet(0x86DD, true, &ipv6(s, d, &t))
        }
    }
}

/// A capture of `stream` sent by the sensor: a SYN-ACK, segments of random size (up to
/// 1460 B) with the sequence numbers wrapping past 2^32, host requests in between, one pair
/// of segments out of order and one segment retransmitted.
pub fn capture_of(stream: &[u8], link: Link, big_endian: bool, seed: u64) -> Vec<u8> {
    let mut rng = Rng(seed);
    let isn = u32::MAX - 5000;
    let mut packets: Vec<Vec<u8>> = vec![packet(link, true, isn, TCP_SYN | TCP_ACK, &[])];
    let mut seq = isn.wrapping_add(1);
    let mut pos = 0;
    let mut host_seq = 77u32;
    while pos < stream.len() {
        let n = (1 + rng.below(1460) as usize).min(stream.len() - pos);
        packets.push(packet(link, true, seq, TCP_PSH_ACK, &stream[pos..pos + n]));
        if rng.below(4) == 0 {
            let req = b"\x02\x02\x02\x02\x00\x00\x00\x07sMN Run\x19";
            packets.push(packet(link, false, host_seq, TCP_PSH_ACK, req));
            host_seq = host_seq.wrapping_add(req.len() as u32);
        }
        seq = seq.wrapping_add(n as u32);
        pos += n;
    }
    let k = packets.len();
    packets.swap(k / 2, k / 2 + 1);
    let dup = packets[k / 3].clone();
    packets.insert(k / 3 + 2, dup);
    let mut w = PcapngWriter::new(big_endian);
    let link_type = match link {
        Link::EthernetV4 | Link::EthernetVlanV6 => 1,
        Link::RawV4 => 101,
    };
    w.interface(link_type, Some(9));
    w.name_resolution();
    for (i, p) in packets.iter().enumerate() {
        w.enhanced_packet(0, 1_614_700_000_000_000_000 + i as u64 * 1_000_000, p);
    }
    w.finish()
}
