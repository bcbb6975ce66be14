//! Arbitrary bytes as a run file through the run reader: it never panics, every skipped
//! region lies inside the file, regions come in file order without overlapping, and the
//! messages counted are the messages visited. Run (seeded with another writer's runs):
//! `mkdir -p fuzz/corpus/run_reader && cp tests/data/mcap/*.mcap fuzz/corpus/run_reader/ &&
//! cargo +nightly fuzz run run_reader -- -max_len=8192`.

#![no_main]

use std::io::Cursor;
use std::path::Path;

use libfuzzer_sys::fuzz_target;
use roadscan::run::reader::read_from;
use roadscan::run::RunItem;

fuzz_target!(|data: &[u8]| {
    let mut visited = 0u64;
    let Ok(outcome) = read_from(Path::new("fuzz.mcap"), Cursor::new(data), |item| {
        if let RunItem::Message { .. } = item {
            visited += 1;
        }
    }) else {
        return;
    };
    assert_eq!(outcome.messages, visited);
    let mut end = 0u64;
    for s in &outcome.skipped {
        assert!(s.offset >= end, "regions overlap or go backwards");
        end = s.offset + s.bytes;
        assert!(end <= data.len() as u64, "region past the end of the file");
    }
});
