//! Unit tests of `value`.
use super::*;
use crate::sensors::lms::{Dialect, Kind};

#[test]
fn cola_a_integers_follow_the_reference() {
    let mut w = ArgWriter::new(Dialect::ColaA, Kind::ReadAnswer, "LMPscancfg");
    w.u32(5000).u16(1).u32(5000).i32(-450000).i32(2250000);
    assert_eq!(w.finish(), b"sRA LMPscancfg 1388 1 1388 FFF92230 225510");
    let mut r = ArgReader::new(Dialect::ColaA, b"+2500 -450000 FFF92230 03 1388", 0);
    assert_eq!(r.u32("a").unwrap(), 2500);
    assert_eq!(r.i32("b").unwrap(), -450000);
    assert_eq!(r.i32("c").unwrap(), -450000);
    assert_eq!(r.u8("level").unwrap(), 3);
    assert_eq!(r.u16("d").unwrap(), 5000);
    r.finish().unwrap();
}

#[test]
fn cola_a_floats_and_strings() {
    let mut w = ArgWriter::new(Dialect::ColaA, Kind::ReadAnswer, "X");
    w.f32(1.0).string("1.5.1.115R").string("").u8(7);
    assert_eq!(w.finish(), b"sRA X 3F800000 A 1.5.1.115R 0 7");
    let mut r = ArgReader::new(Dialect::ColaA, b"3F800000 B SN 20439907 0 7", 0);
    assert_eq!(r.f32("f").unwrap(), 1.0);
    assert_eq!(r.string("s").unwrap(), "SN 20439907");
    assert_eq!(r.string("e").unwrap(), "");
    assert_eq!(r.u8("x").unwrap(), 7);
    r.finish().unwrap();
}

#[test]
fn cola_b_binary_layout() {
    let mut w = ArgWriter::new(Dialect::ColaB, Kind::ReadAnswer, "FirmwareVersion");
    w.string("V1.80.2  ");
    assert_eq!(w.finish(), b"sRA FirmwareVersion \x00\x09V1.80.2  ");
    let mut w = ArgWriter::new(Dialect::ColaB, Kind::WriteAnswer, "LMPoutputRange");
    w.ack_space();
    assert_eq!(w.finish(), b"sWA LMPoutputRange ");
    let mut w = ArgWriter::new(Dialect::ColaA, Kind::WriteAnswer, "EIHstCola");
    w.ack_space();
    assert_eq!(w.finish(), b"sWA EIHstCola");
    assert_eq!(ArgWriter::error(Dialect::ColaB, 3), b"sFA\x00\x03");
}

#[test]
fn reader_errors_name_field_and_offset() {
    let mut r = ArgReader::new(Dialect::ColaB, &[0, 1, 2], 10);
    assert_eq!(r.u16("a").unwrap(), 1);
    assert_eq!(
        r.u32("b"),
        Err(ValueError::UnexpectedEnd {
            field: "b",
            offset: 12,
            needed: 3
        })
    );
    let mut r = ArgReader::new(Dialect::ColaA, b"1FF", 0);
    assert!(matches!(r.u8("x"), Err(ValueError::OutOfRange { .. })));
    let mut r = ArgReader::new(Dialect::ColaA, b"zz", 0);
    assert!(matches!(r.u8("x"), Err(ValueError::BadToken { .. })));
    let mut r = ArgReader::new(Dialect::ColaA, b"2", 0);
    assert!(matches!(r.bool("x"), Err(ValueError::OutOfRange { .. })));
    let r = ArgReader::new(Dialect::ColaB, &[1], 4);
    assert_eq!(
        r.finish(),
        Err(ValueError::TrailingBytes {
            offset: 4,
            count: 1
        })
    );
}

#[test]
fn narrow_signed_values_round_trip_in_cola_a() {
    for v in [i16::MIN, -1, 0, 1, i16::MAX] {
        let mut w = ArgWriter::new(Dialect::ColaA, Kind::Read, "x");
        w.i16(v);
        let bytes = w.finish();
        let mut r = ArgReader::new(Dialect::ColaA, &bytes[6..], 6);
        assert_eq!(r.i16("v").unwrap(), v);
    }
    let mut r = ArgReader::new(Dialect::ColaA, b"FF", 0);
    assert_eq!(r.i8("v").unwrap(), -1);
}
