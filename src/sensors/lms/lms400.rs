//! The legacy LMS400 measurement frame: a CoLa-B frame whose payload has no command prefix.
//!
//! Layout (reference §8, from Player `lms400_cola.cc` and asr_sick_lms_400, which read the
//! header by `memcpy` on x86, hence **little-endian**; no SICK document or capture exists):
//!
//! ```text
//! off 0  format u16 (0x20 dist+rem, 0x21 dist, 0x22 rem) · 2 distance scaling u16 ·
//!     4  start angle i32 (1/10000°) · 8 step u16 (1/10000°) · 10 N u16 ·
//!     12 scan frequency u16 · 14 remission scaling u16 · 16 remission start u16 ·
//!     18 remission end u16 · 20 N × (dist u16 if 0x20/0x21, rem u8 if 0x20/0x22) ·
//!     trailer: u16 words; ASR reads the encoder position after 3 words (+6),
//!     Player reads the scan counter at +14 (after the 0x20 point block)
//! ```

use thiserror::Error;

/// Header size [reference §8].
pub const LMS400_HEADER_BYTES: usize = 20;
/// Trailer size this codec writes and requires: 8 u16 words, the last being the counter
/// Player reads at `20 + 3N + 14` [reference §8].
pub const LMS400_TRAILER_BYTES: usize = 16;
/// Trailer offset of the encoder position (ASR: after 3 × u16) [reference §8].
const TRAILER_ENCODER_OFFSET: usize = 6;
/// Trailer offset of the scan counter (Player: `+14`) [reference §8].
const TRAILER_COUNTER_OFFSET: usize = 14;
/// Range in m = raw · DistanceScaling / this; with scaling 1 a raw unit is 1 mm [reference §8].
pub const LMS400_DISTANCE_SCALING_PER_M: f64 = 1000.0;

/// What each point carries [reference §8].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Lms400Format {
    /// 0x20: u16 distance and u8 remission.
    DistanceRemission,
    /// 0x21: u16 distance only.
    Distance,
    /// 0x22: u8 remission only.
    Remission,
}

impl Lms400Format {
    pub fn code(self) -> u16 {
        match self {
            Lms400Format::DistanceRemission => 0x20,
            Lms400Format::Distance => 0x21,
            Lms400Format::Remission => 0x22,
        }
    }

    pub fn from_code(code: u16) -> Option<Self> {
        match code {
            0x20 => Some(Lms400Format::DistanceRemission),
            0x21 => Some(Lms400Format::Distance),
            0x22 => Some(Lms400Format::Remission),
            _ => None,
        }
    }

    pub fn has_distance(self) -> bool {
        matches!(
            self,
            Lms400Format::DistanceRemission | Lms400Format::Distance
        )
    }

    pub fn has_remission(self) -> bool {
        matches!(
            self,
            Lms400Format::DistanceRemission | Lms400Format::Remission
        )
    }

    /// Bytes per point.
    pub fn point_bytes(self) -> usize {
        usize::from(self.has_distance()) * 2 + usize::from(self.has_remission())
    }
}

/// One LMS400 measurement frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lms400Scan {
    pub format: Lms400Format,
    /// Range in m = raw · distance_scaling / 1000.
    pub distance_scaling: u16,
    pub start_angle_1e4deg: i32,
    pub angular_step_1e4deg: u16,
    /// Unit not stated by the sources (Hz assumed) [reference §8].
    pub scan_frequency: u16,
    pub remission_scaling: u16,
    pub remission_start: u16,
    pub remission_end: u16,
    /// Raw distances (empty for format 0x22).
    pub distances: Vec<u16>,
    /// Raw remissions (empty for format 0x21).
    pub remissions: Vec<u8>,
    /// Trailer bytes as received (≥ 16); see [`Lms400Scan::scan_counter`].
    pub trailer: Vec<u8>,
}

/// Errors decoding an LMS400 frame. Offsets count from the payload start.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Lms400Error {
    #[error("LMS400 frame: {len} bytes, at least {needed} needed for {what}")]
    TooShort {
        what: &'static str,
        len: usize,
        needed: usize,
    },
    #[error("LMS400 frame: format 0x{found:04X} at offset 0, expected 0x20, 0x21 or 0x22")]
    BadFormat { found: u16 },
}

fn le16(b: &[u8], off: usize) -> u16 {
    match b.get(off..off + 2) {
        Some(s) => u16::from_le_bytes([s[0], s[1]]),
        None => 0,
    }
}

impl Lms400Scan {
    /// A zeroed 16-byte trailer holding `scan_counter` and `encoder_position` where Player
    /// and ASR read them.
    pub fn trailer_with(scan_counter: u16, encoder_position: u16) -> Vec<u8> {
        let mut t = vec![0u8; LMS400_TRAILER_BYTES];
        t[TRAILER_ENCODER_OFFSET..TRAILER_ENCODER_OFFSET + 2]
            .copy_from_slice(&encoder_position.to_le_bytes());
        t[TRAILER_COUNTER_OFFSET..TRAILER_COUNTER_OFFSET + 2]
            .copy_from_slice(&scan_counter.to_le_bytes());
        t
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        if self.format.has_distance() {
            self.distances.len()
        } else {
            self.remissions.len()
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The u16 Player reads at trailer offset 14.
    pub fn scan_counter(&self) -> u16 {
        le16(&self.trailer, TRAILER_COUNTER_OFFSET)
    }

    /// The u16 ASR reads at trailer offset 6.
    pub fn encoder_position(&self) -> u16 {
        le16(&self.trailer, TRAILER_ENCODER_OFFSET)
    }

    /// Range of point `i` in metres, `None` without distances or past the end.
    pub fn range_m(&self, i: usize) -> Option<f64> {
        self.distances.get(i).map(|&d| {
            f64::from(d) * f64::from(self.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M
        })
    }

    /// Angle of point `i`, degrees.
    pub fn angle_deg(&self, i: usize) -> f64 {
        (f64::from(self.start_angle_1e4deg) + i as f64 * f64::from(self.angular_step_1e4deg))
            / 10_000.0
    }

    /// Decodes a measurement payload (the CoLa-B frame's payload).
    pub fn decode(payload: &[u8]) -> Result<Self, Lms400Error> {
        if payload.len() < LMS400_HEADER_BYTES {
            return Err(Lms400Error::TooShort {
                what: "the header",
                len: payload.len(),
                needed: LMS400_HEADER_BYTES,
            });
        }
        let code = le16(payload, 0);
        let format = Lms400Format::from_code(code).ok_or(Lms400Error::BadFormat { found: code })?;
        let n = usize::from(le16(payload, 10));
        let points_end = LMS400_HEADER_BYTES + n * format.point_bytes();
        let needed = points_end + LMS400_TRAILER_BYTES;
        if payload.len() < needed {
            return Err(Lms400Error::TooShort {
                what: "points and trailer",
                len: payload.len(),
                needed,
            });
        }
        let start = payload
            .get(4..8)
            .map_or(0, |s| i32::from_le_bytes([s[0], s[1], s[2], s[3]]));
        let points = &payload[LMS400_HEADER_BYTES..points_end];
        let mut distances = Vec::new();
        let mut remissions = Vec::new();
        match format {
            Lms400Format::DistanceRemission => {
                distances.reserve(n);
                remissions.reserve(n);
                for p in points.chunks_exact(3) {
                    distances.push(u16::from_le_bytes([p[0], p[1]]));
                    remissions.push(p[2]);
                }
            }
            Lms400Format::Distance => {
                distances.extend(
                    points
                        .chunks_exact(2)
                        .map(|p| u16::from_le_bytes([p[0], p[1]])),
                );
            }
            Lms400Format::Remission => remissions.extend_from_slice(points),
        }
        Ok(Self {
            format,
            distance_scaling: le16(payload, 2),
            start_angle_1e4deg: start,
            angular_step_1e4deg: le16(payload, 8),
            scan_frequency: le16(payload, 12),
            remission_scaling: le16(payload, 14),
            remission_start: le16(payload, 16),
            remission_end: le16(payload, 18),
            distances,
            remissions,
            trailer: payload[points_end..].to_vec(),
        })
    }

    /// Encodes the payload. The point count is the distance count (or remission count for
    /// 0x22); a shorter companion vector is padded with zeros. The trailer is padded to 16 bytes.
    pub fn encode(&self) -> Vec<u8> {
        let n = self.len().min(usize::from(u16::MAX));
        let mut out = Vec::with_capacity(LMS400_HEADER_BYTES + n * 3 + LMS400_TRAILER_BYTES);
        out.extend_from_slice(&self.format.code().to_le_bytes());
        out.extend_from_slice(&self.distance_scaling.to_le_bytes());
        out.extend_from_slice(&self.start_angle_1e4deg.to_le_bytes());
        out.extend_from_slice(&self.angular_step_1e4deg.to_le_bytes());
        out.extend_from_slice(&(n as u16).to_le_bytes());
        out.extend_from_slice(&self.scan_frequency.to_le_bytes());
        out.extend_from_slice(&self.remission_scaling.to_le_bytes());
        out.extend_from_slice(&self.remission_start.to_le_bytes());
        out.extend_from_slice(&self.remission_end.to_le_bytes());
        for i in 0..n {
            if self.format.has_distance() {
                let d = self.distances.get(i).copied().unwrap_or(0);
                out.extend_from_slice(&d.to_le_bytes());
            }
            if self.format.has_remission() {
                out.push(self.remissions.get(i).copied().unwrap_or(0));
            }
        }
        out.extend_from_slice(&self.trailer);
        if self.trailer.len() < LMS400_TRAILER_BYTES {
            out.resize(out.len() + LMS400_TRAILER_BYTES - self.trailer.len(), 0);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(format: Lms400Format) -> Lms400Scan {
        Lms400Scan {
            format,
            distance_scaling: 1,
            start_angle_1e4deg: 550000,
            angular_step_1e4deg: 2500,
            scan_frequency: 370,
            remission_scaling: 1,
            remission_start: 0,
            remission_end: 0,
            distances: if format.has_distance() {
                vec![700, 2999, 1500]
            } else {
                vec![]
            },
            remissions: if format.has_remission() {
                vec![10, 200, 0]
            } else {
                vec![]
            },
            trailer: Lms400Scan::trailer_with(4242, 17),
        }
    }

    /// Hand-assembled bytes following reference §8 (LE header, 3 B per 0x20 point).
    #[test]
    fn decodes_hand_written_frame() {
        let mut p = vec![0x20, 0x00, 0x01, 0x00];
        p.extend_from_slice(&550000i32.to_le_bytes());
        p.extend_from_slice(&[0xC4, 0x09, 0x02, 0x00, 0x72, 0x01, 0x01, 0x00, 0, 0, 0, 0]);
        p.extend_from_slice(&[0xBC, 0x02, 0x0A, 0xB7, 0x0B, 0xC8]);
        let mut trailer = [0u8; 16];
        trailer[14] = 0x92;
        trailer[15] = 0x10;
        p.extend_from_slice(&trailer);
        let s = Lms400Scan::decode(&p).unwrap();
        assert_eq!(s.distances, vec![700, 2999]);
        assert_eq!(s.remissions, vec![10, 200]);
        assert_eq!(s.angular_step_1e4deg, 2500);
        assert_eq!(s.scan_frequency, 370);
        assert_eq!(s.scan_counter(), 0x1092);
        assert_eq!(s.range_m(0), Some(0.7));
        assert_eq!(s.angle_deg(1), 55.25);
        // Player's counter offset: 20 + 3N + 14.
        assert_eq!(u16::from_le_bytes([p[20 + 6 + 14], p[20 + 6 + 15]]), 0x1092);
    }

    #[test]
    fn round_trips_every_format() {
        for f in [
            Lms400Format::DistanceRemission,
            Lms400Format::Distance,
            Lms400Format::Remission,
        ] {
            let s = scan(f);
            let bytes = s.encode();
            assert_eq!(bytes.len(), 20 + 3 * f.point_bytes() + 16);
            assert_eq!(Lms400Scan::decode(&bytes).unwrap(), s);
            assert_eq!(Lms400Scan::decode(&bytes).unwrap().scan_counter(), 4242);
        }
    }

    #[test]
    fn rejects_short_and_unknown() {
        assert!(matches!(
            Lms400Scan::decode(&[0x20, 0]),
            Err(Lms400Error::TooShort { .. })
        ));
        let mut b = scan(Lms400Format::Distance).encode();
        b[0] = 0x23;
        assert!(matches!(
            Lms400Scan::decode(&b),
            Err(Lms400Error::BadFormat { found: 0x23 })
        ));
        let b = scan(Lms400Format::Distance).encode();
        assert!(matches!(
            Lms400Scan::decode(&b[..b.len() - 1]),
            Err(Lms400Error::TooShort { .. })
        ));
    }
}
