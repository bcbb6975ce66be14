//! Arbitrary bytes in arbitrary chunks through `FrameDecoder`, every frame decoded as a
//! reply, a request and a scan in both dialects. Run: `cargo fuzz run frame_decoder`.

#![no_main]

use libfuzzer_sys::fuzz_target;
use roadscan::sensors::lms::{Dialect, FrameDecoder, Lms400Scan, Reply, Request, ScanData};

fuzz_target!(|data: &[u8]| {
    // The first byte picks the chunk size and the second the payload bound, so the fuzzer
    // explores chunking and the oversize path too.
    let (chunk, max, bytes) = match data {
        [c, m, rest @ ..] => (usize::from(*c).max(1), 16 + usize::from(*m) * 64, rest),
        _ => return,
    };
    let mut decoder = FrameDecoder::with_max_payload(max);
    let mut scan = ScanData::default();
    let mut frames = 0u64;
    for piece in bytes.chunks(chunk) {
        decoder.push(piece);
        while let Some(frame) = decoder.next_frame() {
            frames += 1;
            assert!(frame.payload.len() <= max);
            assert!(decoder.buffered() <= bytes.len());
            for dialect in [Dialect::ColaA, Dialect::ColaB] {
                let _ = Reply::decode(&frame.payload, dialect);
                let _ = Request::decode(&frame.payload, dialect);
                let _ = scan.decode_into(&frame.payload, dialect);
            }
            let _ = Lms400Scan::decode(&frame.payload);
        }
    }
    decoder.finish();
    let stats = decoder.stats();
    assert_eq!(stats.frames, frames);
    assert_eq!(stats.frame_bytes + stats.bytes_skipped, bytes.len() as u64);
});
