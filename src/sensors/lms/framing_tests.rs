//! Unit tests of `framing`.
use super::*;

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// Reference §2 test vectors, from the real LMS111 capture.
#[test]
fn reference_vectors_frame_exactly() {
    let mut login = b"sMN SetAccessMode ".to_vec();
    login.extend_from_slice(&hex("03 F4724744"));
    assert_eq!(
        encode_frame(Dialect::ColaB, &login),
        hex("02020202 00000017 734d4e205365744163636573734d6f6465 20 03 f4724744 b3")
    );
    let mut answer = b"sAN SetAccessMode ".to_vec();
    answer.push(1);
    assert_eq!(
        encode_frame(Dialect::ColaB, &answer),
        hex("02020202 00000013 73414e205365744163636573734d6f6465 20 01 38")
    );
    assert_eq!(
        encode_frame(Dialect::ColaB, b"sMN Run"),
        hex("02020202 00000007 734d4e2052756e 19")
    );
    assert_eq!(
        encode_frame(Dialect::ColaB, b"sAN Run \x01"),
        hex("02020202 00000009 73414e2052756e20 01 34")
    );
    assert_eq!(
        encode_frame(Dialect::ColaA, b"sRN SCdevicestate"),
        b"\x02sRN SCdevicestate\x03".to_vec()
    );
}

#[test]
fn split_across_pushes_and_many_per_push() {
    let a = encode_frame(Dialect::ColaB, b"sMN Run");
    let b = encode_frame(Dialect::ColaA, b"sAN Run 1");
    let stream: Vec<u8> = [a.clone(), b.clone(), a.clone()].concat();
    let mut dec = FrameDecoder::new();
    let mut got = Vec::new();
    for byte in &stream {
        dec.push(std::slice::from_ref(byte));
        got.extend(dec.frames());
    }
    assert_eq!(got.len(), 3);
    assert_eq!(got[1].dialect, Dialect::ColaA);
    assert_eq!(got[1].payload, b"sAN Run 1");
    assert_eq!(got[2].offset, (a.len() + b.len()) as u64);
    let mut dec = FrameDecoder::new();
    dec.push(&stream);
    assert_eq!(dec.frames().count(), 3);
    assert_eq!(dec.stats().bytes_skipped, 0);
    assert_eq!(dec.stats().resyncs, 0);
}

#[test]
fn garbage_and_bad_checksum_resync() {
    let good = encode_frame(Dialect::ColaB, b"sMN Run");
    let mut bad = good.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0xFF;
    let stream: Vec<u8> = [b"xx\x02\x02garbage".to_vec(), bad, good.clone()].concat();
    let mut dec = FrameDecoder::new();
    dec.push(&stream);
    let frames: Vec<_> = dec.frames().collect();
    assert_eq!(frames.len(), 1);
    assert_eq!(frames[0].payload, b"sMN Run");
    let st = dec.stats();
    assert_eq!(st.checksum_errors, 1);
    assert_eq!(st.bytes_skipped + st.frame_bytes, stream.len() as u64);
}

#[test]
fn garbage_length_does_not_stall() {
    // A CoLa-B header with a plausible-size but bogus length and no command prefix.
    let mut stream = hex("02020202 00001000 ff ff ff");
    let good = encode_frame(Dialect::ColaB, b"sMN Run");
    stream.extend_from_slice(&good);
    let mut dec = FrameDecoder::new();
    dec.push(&stream);
    assert_eq!(dec.frames().count(), 1);
    let st = dec.stats();
    assert!(st.bad_headers >= 1);
    assert_eq!((st.resyncs, st.bytes_skipped), (1, 11));
}

#[test]
fn oversize_length_is_a_fault() {
    let mut stream = hex("02020202 7fffffff 73 52 4e");
    stream.extend_from_slice(&encode_frame(Dialect::ColaB, b"sMN Run"));
    let mut dec = FrameDecoder::with_max_payload(1024);
    dec.push(&stream);
    assert_eq!(dec.frames().count(), 1);
    assert_eq!(dec.stats().oversize, 1);
}

#[test]
fn unterminated_cola_a_is_bounded() {
    let mut dec = FrameDecoder::with_max_payload(16);
    dec.push(b"\x02sRA ");
    dec.push(&[b'A'; 100]);
    assert!(dec.next_frame().is_none());
    assert!(dec.buffered() < 20, "buffer {} grew", dec.buffered());
    assert_eq!(dec.stats().oversize, 1);
    dec.push(b"\x02sAN Run 1\x03");
    assert_eq!(dec.next_frame().unwrap().payload, b"sAN Run 1");
}

#[test]
fn lms400_measurement_frame_is_accepted() {
    let mut payload = vec![0x20, 0x00];
    payload.extend_from_slice(&[0; 30]);
    let mut dec = FrameDecoder::new();
    dec.push(&encode_frame(Dialect::ColaB, &payload));
    let f = dec.next_frame().unwrap();
    assert!(f.is_lms400_measurement());
}

#[test]
fn split_frame_reports_faults() {
    let f = encode_frame(Dialect::ColaB, b"sMN Run");
    assert_eq!(
        split_frame(&f, 64).unwrap(),
        (Dialect::ColaB, &b"sMN Run"[..], f.len())
    );
    assert!(matches!(
        split_frame(&f[..5], 64),
        Err(FramingError::Incomplete { .. })
    ));
    let mut bad = f.clone();
    *bad.last_mut().unwrap() = 0;
    assert!(matches!(
        split_frame(&bad, 64),
        Err(FramingError::Checksum { .. })
    ));
    assert!(matches!(
        split_frame(b"x", 64),
        Err(FramingError::NoStx { .. })
    ));
    assert_eq!(
        split_frame(b"\x02sAN Run 1\x03rest", 64).unwrap(),
        (Dialect::ColaA, &b"sAN Run 1"[..], 11)
    );
}
