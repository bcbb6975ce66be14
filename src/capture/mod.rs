//! Capture files: reading Wireshark pcapng/pcap and rebuilding TCP byte streams from them.
//!
//! Pure functions over bytes in memory; `roadscan decode` reads the file and calls these.

pub mod pcapng;
pub mod tcp;

pub use pcapng::{is_capture, read_packets, Packet, PcapngError};
pub use tcp::{parse_segment, Reassembler, Segment, Stream, StreamStats};
