//! Arbitrary bytes in arbitrary chunks through the MJPEG response-head check, the chunked
//! decoder and the part parser: nothing panics, no more bytes come out than went in, and the
//! chunking changes nothing.
//! Run: `cargo fuzz run mjpeg_parts`.

#![no_main]

use libfuzzer_sys::fuzz_target;
use roadscan::sensors::camera::chunked::ChunkedDecoder;
use roadscan::sensors::camera::http::{head_end, parse_response_head};
use roadscan::sensors::camera::{PartParser, Piece};

fuzz_target!(|data: &[u8]| {
    let (chunk, bytes) = match data {
        [c, rest @ ..] => (usize::from(*c).max(1), rest),
        _ => return,
    };
    if let Some(end) = head_end(bytes) {
        let _ = parse_response_head(&bytes[..end]);
    }
    let mut chunked = ChunkedDecoder::default();
    let mut out = Vec::new();
    for piece in bytes.chunks(chunk) {
        if chunked.push(piece, &mut out).is_err() {
            break;
        }
    }
    let mut whole = PartParser::new("b");
    let mut expected = whole.push(bytes);
    expected.extend(whole.finish());
    let mut split = PartParser::new("b");
    let mut got = Vec::new();
    for piece in bytes.chunks(chunk) {
        got.extend(split.push(piece));
    }
    got.extend(split.finish());
    assert_eq!(got, expected);
    let kept: usize = got
        .iter()
        .map(|p| match p {
            Piece::Frame(f) => f.jpeg.len(),
            Piece::Unframed { bytes, .. } => bytes.len(),
        })
        .sum();
    assert!(kept <= bytes.len());
});
