//! Record scanner over a run file that reads what is readable and skips what is not.
//!
//! The file is walked record by record (opcode u8, length u64 LE, body; [MCAP spec],
//! "Records"). A record is taken only when its length fits the bytes left in the file and
//! [`MAX_RECORD_BYTES`], its body parses exactly ([`super::records`]) and, for a chunk, its
//! records decompress to the size the header states (at most
//! [`MAX_CHUNK_UNCOMPRESSED_BYTES`], into a buffer of that size) with the header's CRC.
//! Anything else starts a skipped region, which ends at the next offset where a record passes
//! the same tests (resynchronisation) or at the end of the file; each region is reported once
//! with its offset, length and why its first record failed.
//!
//! A block duplicated in the file yields each chunk twice: a chunk identical to one already
//! read (same time range, size and CRC) is reported as skipped, so every message comes out
//! once, in file order. Metadata records are deduplicated the same way (name and contents).
//!
//! Memory: a read window of the current record (at most [`MAX_RECORD_BYTES`]) plus one
//! decompressed chunk; nothing is allocated from a length the file states before that length
//! was checked against the file and the limits.
//!
//! [MCAP spec]: https://mcap.dev/spec

use std::collections::HashMap;
use std::io::{self, Read, Seek, SeekFrom};

use serde::Serialize;

use super::records::{self, min_body_bytes, op, ChunkRecord, Record, MAGIC, PREFIX_BYTES};

/// Largest uncompressed chunk accepted: 16 × the writer's chunk size
/// ([`super::writer::CHUNK_SIZE_BYTES`], 4 MiB), room for one oversized message past the
/// writer's limit and for runs other MCAP writers chunked more coarsely.
pub const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 64 << 20;
/// Largest record accepted: a chunk of [`MAX_CHUNK_UNCOMPRESSED_BYTES`] stored uncompressed,
/// plus its header.
pub const MAX_RECORD_BYTES: u64 = MAX_CHUNK_UNCOMPRESSED_BYTES + 4096;
/// Bytes read from the file per request at least.
const READ_BYTES: u64 = 1 << 20;

/// A region of the file that was not read, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Skipped {
    /// File offset of the region's first byte.
    pub offset: u64,
    pub bytes: u64,
    /// Why the record at `offset` was not taken.
    pub reason: String,
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "skipped {} bytes at offset {}: {}",
            self.bytes, self.offset, self.reason
        )
    }
}

/// What the scanner hands on, in file order.
#[derive(Debug)]
pub enum Item<'a> {
    /// A record outside chunks (header, metadata, summary records, footer, …).
    Record {
        offset: u64,
        record: Record<'a>,
    },
    /// A schema, channel or message record from the chunk at `chunk_offset`.
    InChunk {
        chunk_offset: u64,
        record: Record<'a>,
    },
    Skipped(Skipped),
}

/// How the scan ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanEnd {
    pub file_bytes: u64,
    /// The file opened with the MCAP magic.
    pub magic: bool,
    /// Records taken (top-level records and chunks).
    pub records: u64,
}

/// Scans `src` from its start, calling `visit` for every record read and region skipped.
/// Fails only when the length of `src` cannot be learnt; read errors later end the scan with
/// a skipped region naming the offset.
pub fn scan<R: Read + Seek>(src: R, mut visit: impl FnMut(Item<'_>)) -> io::Result<ScanEnd> {
    let mut s = Scanner::new(src)?;
    let magic = matches!(s.window.get(0, MAGIC.len() as u64), Ok(Some(m)) if m == MAGIC);
    let mut end = ScanEnd {
        file_bytes: s.window.len,
        magic,
        records: 0,
    };
    let mut pos = 0u64;
    while pos < s.window.len {
        let next = match s.probed.take() {
            Some((at, next)) if at == pos => Ok(next),
            _ => s.probe(pos),
        };
        match next {
            Ok(next) => {
                s.emit(pos, next, &mut visit);
                end.records += 1;
                pos = next;
            }
            Err(reason) => {
                let resume = s.resync(pos + 1);
                visit(Item::Skipped(Skipped {
                    offset: pos,
                    bytes: resume - pos,
                    reason,
                }));
                pos = resume;
            }
        }
    }
    Ok(end)
}

/// Identity of a chunk's contents, for telling a duplicated copy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct ChunkKey {
    start: u64,
    end: u64,
    size: u64,
    crc: u32,
}

struct Scanner<R> {
    window: Window<R>,
    /// Records of the chunk last probed, decompressed.
    chunk: Vec<u8>,
    zstd: Option<zstd::bulk::Decompressor<'static>>,
    /// The last successful probe: (offset, offset after the record).
    probed: Option<(u64, u64)>,
    chunks_seen: HashMap<ChunkKey, u64>,
    metadata_seen: HashMap<(u32, u64), u64>,
}

impl<R: Read + Seek> Scanner<R> {
    fn new(mut src: R) -> io::Result<Self> {
        let len = src.seek(SeekFrom::End(0))?;
        src.seek(SeekFrom::Start(0))?;
        Ok(Self {
            window: Window {
                src,
                len,
                start: 0,
                buf: Vec::new(),
            },
            chunk: Vec::new(),
            zstd: None,
            probed: None,
            chunks_seen: HashMap::new(),
            metadata_seen: HashMap::new(),
        })
    }

    /// Tests the record at `pos` in full (a chunk is decompressed into `self.chunk` and its
    /// CRC checked); the offset after it, or why it is not a record.
    fn probe(&mut self, pos: u64) -> Result<u64, String> {
        let len = self.window.len;
        let read_err = |e: io::Error| format!("read error: {e}");
        if let Some(m) = self.window.get(pos, MAGIC.len() as u64).map_err(read_err)? {
            if m == MAGIC {
                return Ok(pos + MAGIC.len() as u64);
            }
        }
        let left = len - pos;
        let Some(p) = self.window.get(pos, PREFIX_BYTES).map_err(read_err)? else {
            return Err(format!(
                "{left} bytes at the end of the file, too few for a record"
            ));
        };
        let Some((opcode, body_len)) = records::prefix(p) else {
            return Err("no record prefix".into());
        };
        let body_left = left - PREFIX_BYTES;
        let Some(min) = min_body_bytes(opcode) else {
            return Err(format!("opcode 0x{opcode:02X} is no MCAP record"));
        };
        if body_len < min {
            return Err(format!(
                "record 0x{opcode:02X} of {body_len} bytes is shorter than its fields ({min} bytes)"
            ));
        }
        if body_len > body_left {
            return Err(format!(
                "record 0x{opcode:02X} claims {body_len} bytes, the file has {body_left} left (cut short)"
            ));
        }
        if body_len > MAX_RECORD_BYTES {
            return Err(format!(
                "record 0x{opcode:02X} claims {body_len} bytes, more than the {MAX_RECORD_BYTES} accepted"
            ));
        }
        if opcode == op::CHUNK {
            self.chunk_framing(pos, body_len)
                .map_err(|e| format!("record 0x06: {e}"))?;
        }
        let Self {
            window,
            chunk,
            zstd,
            ..
        } = self;
        // The whole record, so that `emit` finds it in the window.
        let whole = window
            .get(pos, PREFIX_BYTES + body_len)
            .map_err(read_err)?
            .unwrap_or_default();
        let body = whole.get(PREFIX_BYTES as usize..).unwrap_or_default();
        let record =
            records::parse(opcode, body).map_err(|e| format!("record 0x{opcode:02X}: {e}"))?;
        if let Record::Chunk(c) = &record {
            unpack_chunk(c, chunk, zstd)?;
        }
        let next = pos + PREFIX_BYTES + body_len;
        self.probed = Some((pos, next));
        Ok(next)
    }

    /// Checks a chunk's fixed fields against its record length before its body is read, so
    /// that a false candidate met while resynchronising costs no large read.
    fn chunk_framing(&mut self, pos: u64, body_len: u64) -> Result<(), String> {
        /// Start and end time, uncompressed size and CRC, compression string length.
        const FIXED: u64 = 8 + 8 + 8 + 4 + 4;
        let head = self
            .window
            .get(pos + PREFIX_BYTES, FIXED)
            .map_err(|e| format!("read error: {e}"))?
            .unwrap_or_default();
        let name_len = head
            .get(28..32)
            .and_then(|b| b.try_into().ok())
            .map_or(u64::MAX, |b| u64::from(u32::from_le_bytes(b)));
        let expected = name_len
            .checked_add(FIXED + 8)
            .filter(|&n| n <= body_len)
            .ok_or_else(|| {
                format!("compression name of {name_len} bytes in a {body_len}-byte chunk")
            })?;
        let size = self
            .window
            .get(pos + PREFIX_BYTES + expected - 8, 8)
            .map_err(|e| format!("read error: {e}"))?
            .and_then(|b| b.try_into().ok())
            .map_or(u64::MAX, u64::from_le_bytes);
        if size != body_len - expected {
            return Err(format!(
                "chunk records field of {size} bytes in a {body_len}-byte chunk"
            ));
        }
        Ok(())
    }

    /// The first offset from `from` on where a record passes [`Self::probe`], else the end
    /// of the file.
    fn resync(&mut self, from: u64) -> u64 {
        let len = self.window.len;
        let mut q = from;
        while q < len {
            if self.candidate(q) && self.probe(q).is_ok() {
                return q;
            }
            q += 1;
        }
        len
    }

    /// A cheap first test of offset `q`: the magic, or a known opcode whose length fits.
    fn candidate(&mut self, q: u64) -> bool {
        let len = self.window.len;
        let Ok(Some(p)) = self.window.get(q, PREFIX_BYTES.min(len - q)) else {
            return false;
        };
        if p.starts_with(MAGIC) {
            return true;
        }
        let Some((opcode, body_len)) = records::prefix(p) else {
            return false;
        };
        let left = len - q - PREFIX_BYTES;
        min_body_bytes(opcode)
            .is_some_and(|min| body_len >= min && body_len <= left.min(MAX_RECORD_BYTES))
    }

    /// Hands on the record at `pos`, which [`Self::probe`] passed.
    fn emit(&mut self, pos: u64, next: u64, visit: &mut impl FnMut(Item<'_>)) {
        // Every record is longer than the magic.
        if next - pos == MAGIC.len() as u64 {
            if let Ok(Some(m)) = self.window.get(pos, next - pos) {
                if m == MAGIC {
                    return;
                }
            }
        }
        let Self {
            window,
            chunk,
            chunks_seen,
            metadata_seen,
            ..
        } = self;
        let Ok(Some(p)) = window.get(pos, next - pos) else {
            return;
        };
        let Some((opcode, _)) = records::prefix(p) else {
            return;
        };
        let body = p.get(PREFIX_BYTES as usize..).unwrap_or_default();
        let Ok(record) = records::parse(opcode, body) else {
            return;
        };
        let copy_of = |first: u64, what: &str| Skipped {
            offset: pos,
            bytes: next - pos,
            reason: format!("copy of the {what} at offset {first}, read once"),
        };
        match record {
            Record::Chunk(c) => {
                let key = ChunkKey {
                    start: c.message_start_time,
                    end: c.message_end_time,
                    size: c.uncompressed_size,
                    // Checked against the contents in `probe`; computed where the writer left 0.
                    crc: match c.uncompressed_crc {
                        0 => crc32fast::hash(chunk),
                        crc => crc,
                    },
                };
                if let Some(&first) = chunks_seen.get(&key) {
                    visit(Item::Skipped(copy_of(first, "chunk")));
                    return;
                }
                chunks_seen.insert(key, pos);
                chunk_records(pos, next, chunk, visit);
            }
            Record::Metadata { .. } => {
                let key = (crc32fast::hash(body), body.len() as u64);
                if let Some(&first) = metadata_seen.get(&key) {
                    visit(Item::Skipped(copy_of(first, "metadata record")));
                    return;
                }
                metadata_seen.insert(key, pos);
                visit(Item::Record {
                    offset: pos,
                    record,
                });
            }
            record => visit(Item::Record {
                offset: pos,
                record,
            }),
        }
    }
}

/// Decompresses the records of `c` into `out` (capacity: the size the header states, at
/// most [`MAX_CHUNK_UNCOMPRESSED_BYTES`]) and checks size and CRC.
fn unpack_chunk(
    c: &ChunkRecord<'_>,
    out: &mut Vec<u8>,
    zstd: &mut Option<zstd::bulk::Decompressor<'static>>,
) -> Result<(), String> {
    let size = c.uncompressed_size;
    if size > MAX_CHUNK_UNCOMPRESSED_BYTES {
        return Err(format!(
            "chunk uncompressed size {size} bytes exceeds the {MAX_CHUNK_UNCOMPRESSED_BYTES} accepted"
        ));
    }
    let size_usize = usize::try_from(size).map_err(|_| "chunk too large".to_owned())?;
    out.clear();
    match c.compression {
        "" => out.extend_from_slice(c.records),
        "zstd" => {
            let d = match zstd {
                Some(d) => d,
                None => zstd.insert(
                    zstd::bulk::Decompressor::new()
                        .map_err(|e| format!("zstd decompressor: {e}"))?,
                ),
            };
            out.reserve(size_usize);
            d.decompress_to_buffer(c.records, out)
                .map_err(|e| format!("chunk does not decompress: {e}"))?;
        }
        other => return Err(format!("chunk compression {other:?} is not supported")),
    }
    if out.len() as u64 != size {
        return Err(format!(
            "chunk holds {} bytes uncompressed, its header says {size}",
            out.len()
        ));
    }
    if c.uncompressed_crc != 0 {
        let crc = crc32fast::hash(out);
        if crc != c.uncompressed_crc {
            return Err(format!(
                "chunk CRC mismatch (header 0x{:08X}, contents 0x{crc:08X})",
                c.uncompressed_crc
            ));
        }
    }
    Ok(())
}

/// Hands on the schema, channel and message records of a chunk; a record that does not
/// parse ends the chunk with a skipped region (only possible in a chunk without CRC).
fn chunk_records(pos: u64, next: u64, chunk: &[u8], visit: &mut impl FnMut(Item<'_>)) {
    let mut at = 0usize;
    while at < chunk.len() {
        let rest = chunk.get(at..).unwrap_or_default();
        let body = records::prefix(rest).and_then(|(opcode, n)| {
            let n = usize::try_from(n).ok()?;
            let body = rest.get(PREFIX_BYTES as usize..)?.get(..n)?;
            Some((opcode, body))
        });
        let parsed = match body {
            Some((opcode, body)) => records::parse(opcode, body)
                .map(|r| (r, body.len()))
                .map_err(|e| e.to_string()),
            None => Err("record longer than the chunk".into()),
        };
        match parsed {
            Ok((record, n)) => {
                if matches!(
                    record,
                    Record::Message(_) | Record::Channel(_) | Record::Schema { .. }
                ) {
                    visit(Item::InChunk {
                        chunk_offset: pos,
                        record,
                    });
                }
                at += PREFIX_BYTES as usize + n;
            }
            Err(e) => {
                visit(Item::Skipped(Skipped {
                    offset: pos,
                    bytes: next - pos,
                    reason: format!(
                        "chunk contents from byte {at} of {}: {e}; rest of the chunk skipped",
                        chunk.len()
                    ),
                }));
                return;
            }
        }
    }
}

/// Forward-moving read window over `src` (`len` bytes).
struct Window<R> {
    src: R,
    len: u64,
    /// File offset of `buf[0]`.
    start: u64,
    buf: Vec<u8>,
}

impl<R: Read + Seek> Window<R> {
    /// Bytes `off..off + n` of the file; `None` past its end.
    fn get(&mut self, off: u64, n: u64) -> io::Result<Option<&[u8]>> {
        let Some(end) = off.checked_add(n).filter(|&e| e <= self.len) else {
            return Ok(None);
        };
        let buf_end = self.start + self.buf.len() as u64;
        if off < self.start || off > buf_end {
            self.src.seek(SeekFrom::Start(off))?;
            self.buf.clear();
            self.start = off;
        } else if end > buf_end {
            let keep_from = usize::try_from(off - self.start).unwrap_or(self.buf.len());
            self.buf.drain(..keep_from.min(self.buf.len()));
            self.start = off;
        }
        loop {
            let have_end = self.start + self.buf.len() as u64;
            if have_end >= end {
                break;
            }
            let want = (end - have_end).max(READ_BYTES).min(self.len - have_end);
            let old = self.buf.len();
            let want = usize::try_from(want).map_err(io::Error::other)?;
            self.buf.resize(old + want, 0);
            let k = match self.src.read(&mut self.buf[old..]) {
                Ok(k) => k,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => 0,
                Err(e) => {
                    self.buf.truncate(old);
                    return Err(e);
                }
            };
            self.buf.truncate(old + k);
            if k == 0 && self.start + self.buf.len() as u64 == have_end {
                return Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    format!(
                        "file ended at offset {have_end}, expected {} bytes",
                        self.len
                    ),
                ));
            }
        }
        let a = usize::try_from(off - self.start).map_err(io::Error::other)?;
        let n = usize::try_from(n).map_err(io::Error::other)?;
        Ok(self.buf.get(a..a.saturating_add(n)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    fn string(s: &str) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s.as_bytes());
        v
    }

    fn message(seq: u32) -> Vec<u8> {
        let mut b = 1u16.to_le_bytes().to_vec();
        b.extend_from_slice(&seq.to_le_bytes());
        b.extend_from_slice(&u64::from(seq).to_le_bytes());
        b.extend_from_slice(&u64::from(seq).to_le_bytes());
        b.extend_from_slice(format!("payload {seq}").as_bytes());
        record(op::MESSAGE, &b)
    }

    fn chunk(seqs: std::ops::Range<u32>) -> Vec<u8> {
        let inner: Vec<u8> = seqs.clone().flat_map(message).collect();
        let packed = zstd::bulk::compress(&inner, 3).unwrap();
        let mut b = u64::from(seqs.start).to_le_bytes().to_vec();
        b.extend_from_slice(&u64::from(seqs.end).to_le_bytes());
        b.extend_from_slice(&(inner.len() as u64).to_le_bytes());
        b.extend_from_slice(&crc32fast::hash(&inner).to_le_bytes());
        b.extend(string("zstd"));
        b.extend_from_slice(&(packed.len() as u64).to_le_bytes());
        b.extend(packed);
        record(op::CHUNK, &b)
    }

    /// Magic, header, 10 chunks of 10 messages, data end, footer, magic; chunk offsets.
    fn file() -> (Vec<u8>, Vec<usize>) {
        let mut f = MAGIC.to_vec();
        let mut h = string("roadscan");
        h.extend(string("test"));
        f.extend(record(op::HEADER, &h));
        let mut at = Vec::new();
        for i in 0..10 {
            at.push(f.len());
            f.extend(chunk(i * 10..i * 10 + 10));
        }
        f.extend(record(op::DATA_END, &[0; 4]));
        f.extend(record(op::FOOTER, &[0; 20]));
        f.extend_from_slice(MAGIC);
        (f, at)
    }

    fn read(bytes: &[u8]) -> (Vec<u32>, Vec<Skipped>) {
        let mut seqs = Vec::new();
        let mut skipped = Vec::new();
        scan(Cursor::new(bytes), |item| match item {
            Item::InChunk {
                record: Record::Message(m),
                ..
            } => seqs.push(m.sequence),
            Item::Skipped(s) => skipped.push(s),
            _ => {}
        })
        .unwrap();
        (seqs, skipped)
    }

    #[test]
    fn intact_file_reads_whole() {
        let (f, _) = file();
        let (seqs, skipped) = read(&f);
        assert_eq!(seqs, (0..100).collect::<Vec<_>>());
        assert!(skipped.is_empty(), "{skipped:?}");
    }

    #[test]
    fn flipped_chunk_is_skipped_and_the_next_one_found() {
        let (mut f, at) = file();
        // A bit in the compressed data of chunk 3, and the high byte of chunk 6's length.
        f[at[3] + 80] ^= 0x10;
        f[at[6] + 8] ^= 0x01;
        let (seqs, skipped) = read(&f);
        let want: Vec<u32> = (0..100)
            .filter(|s| !(30..40).contains(s) && !(60..70).contains(s))
            .collect();
        assert_eq!(seqs, want);
        assert_eq!(skipped.len(), 2, "{skipped:?}");
        assert_eq!(skipped[0].offset, at[3] as u64);
        assert_eq!(skipped[0].bytes, (at[4] - at[3]) as u64);
        assert_eq!(skipped[1].offset, at[6] as u64);
        assert!(skipped[1].reason.contains("claims"), "{}", skipped[1]);
    }

    #[test]
    fn duplicated_block_gives_every_message_once() {
        let (f, at) = file();
        let (a, b) = (at[2] + 5, at[5] + 7);
        let mut d = f[..b].to_vec();
        d.extend_from_slice(&f[a..b]);
        d.extend_from_slice(&f[b..]);
        let (seqs, skipped) = read(&d);
        assert_eq!(seqs, (0..100).collect::<Vec<_>>());
        assert!(
            skipped
                .iter()
                .any(|s| s.reason.contains("copy of the chunk")),
            "{skipped:?}"
        );
    }

    #[test]
    fn truncated_and_zeroed_files_keep_the_rest() {
        let (f, at) = file();
        let (seqs, skipped) = read(&f[..at[7] + 30]);
        assert_eq!(seqs, (0..70).collect::<Vec<_>>());
        assert_eq!(skipped.len(), 1);
        assert!(skipped[0].reason.contains("cut short"), "{}", skipped[0]);
        let mut z = f.clone();
        z[at[4]..at[4] + 20].fill(0);
        let (seqs, _) = read(&z);
        assert_eq!(
            seqs,
            (0..100)
                .filter(|s| !(40..50).contains(s))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn huge_uncompressed_size_is_refused_before_allocating() {
        let (mut f, at) = file();
        // uncompressed_size of chunk 1 (after prefix, start and end times) set to 2^60.
        let o = at[1] + 9 + 16;
        f[o..o + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
        let (seqs, skipped) = read(&f);
        assert_eq!(seqs.len(), 90);
        assert!(skipped[0].reason.contains("exceeds"), "{}", skipped[0]);
    }

    #[test]
    fn random_bytes_never_panic_and_regions_tile_the_file() {
        let (f, _) = file();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..300 {
            let mut d = f.clone();
            for _ in 0..(next() % 8) {
                let k = (next() % d.len() as u64) as usize;
                d[k] = next() as u8;
            }
            let cut = (next() % (d.len() as u64 + 1)) as usize;
            d.truncate(cut.max(1));
            let mut covered = 0u64;
            let mut end = 0u64;
            let r = scan(Cursor::new(&d), |item| {
                if let Item::Skipped(s) = item {
                    assert!(s.offset >= end && s.offset + s.bytes <= d.len() as u64);
                    end = s.offset + s.bytes;
                    covered += s.bytes;
                }
            })
            .unwrap();
            assert!(covered <= r.file_bytes);
        }
    }
}
