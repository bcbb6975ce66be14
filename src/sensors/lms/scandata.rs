//! `LMDscandata`: one scan of an LMS1xx/LMS5xx, streamed (`sSN`) or polled (`sRA`).
//!
//! Layout (reference §3; sick_scan_xd `sick_lmd_scandata_parser.cpp`; verified on every
//! frame of the real LMS111 and LMS511 captures, which decode with 0 trailing bytes):
//!
//! ```text
//! sSN LMDscandata␠ version u16 · device no u16 · serial u32 · status u8[2] ·
//! telegram ctr u16 · scan ctr u16 · time since power-up µs u32 · time of transmission µs u32 ·
//! inputs u8[2] · outputs u8[2] · reserved/layer angle u16 · scan freq 1/100 Hz u32 ·
//! measurement freq 100 Hz u32 · E u16 · E × (position u32, speed u16) ·
//! N16 u16 · N16 × channel(u16 data) · N8 u16 · N8 × channel(u8 data) ·
//! position flag u16 [6 × f32, u8] · name flag u16 [u8 len, chars] · comment flag u16 [u8 len, chars] ·
//! time flag u16 [year u16, month, day, hour, min, sec u8, µs u32] ·
//! event flag u16 [type char[4], encoder u32, time µs u32, angle i32]
//! channel = name char[5] · scale f32 · offset f32 · start angle i32 (1/10000°) ·
//!           step u16 (1/10000°) · count u16 · data
//! ```

use std::borrow::Cow;

use thiserror::Error;

use super::framing::Dialect;
use super::header::{split_header, HeaderError, Kind};
use super::value::{ArgReader, ArgWriter, ValueError};

/// Variable name of the scan telegram [reference §3].
pub const LMDSCANDATA: &str = "LMDscandata";
/// Angles in telegrams are in 1/10 000 degree [reference §3].
pub const ANGLE_UNITS_PER_DEG: f64 = 10_000.0;
/// Scan frequency unit: 1/100 Hz [reference §3].
pub const SCAN_FREQUENCY_UNITS_PER_HZ: f64 = 100.0;
/// Measurement frequency unit: 100 Hz [reference §3].
pub const MEASUREMENT_FREQUENCY_HZ_PER_UNIT: f64 = 100.0;

/// Streamed (`sSN LMDscandata`) or polled (`sRA LMDscandata`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScanSource {
    #[default]
    Stream,
    Poll,
}

impl ScanSource {
    pub fn kind(self) -> Kind {
        match self {
            ScanSource::Stream => Kind::EventData,
            ScanSource::Poll => Kind::ReadAnswer,
        }
    }
}

/// One encoder block entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Encoder {
    pub position_ticks: u32,
    pub speed_ticks_per_mm: u16,
}

/// One output channel (`DIST1`…`DIST5`, `RSSI1`…`RSSI5`) with raw values as sent.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Channel<T> {
    /// Five ASCII characters, e.g. `DIST1`.
    pub name: [u8; 5],
    pub scale_factor: f32,
    pub scale_offset: f32,
    /// Angle of the first value, 1/10 000 °.
    pub start_angle_1e4deg: i32,
    /// Angle between values, 1/10 000 °.
    pub angular_step_1e4deg: u16,
    /// Raw values; value·scale_factor + scale_offset is mm for DIST channels.
    pub values: Vec<T>,
}

impl<T: Copy + Into<f64>> Channel<T> {
    /// The name as text (lossy for non-ASCII bytes).
    pub fn name_str(&self) -> Cow<'_, str> {
        String::from_utf8_lossy(&self.name)
    }

    pub fn start_angle_deg(&self) -> f64 {
        f64::from(self.start_angle_1e4deg) / ANGLE_UNITS_PER_DEG
    }

    pub fn angular_step_deg(&self) -> f64 {
        f64::from(self.angular_step_1e4deg) / ANGLE_UNITS_PER_DEG
    }

    /// Angle of value `i`, degrees (device frame).
    pub fn angle_deg(&self, i: usize) -> f64 {
        self.start_angle_deg() + i as f64 * self.angular_step_deg()
    }

    /// Value `i` scaled (mm for DIST channels), `None` past the end.
    pub fn scaled(&self, i: usize) -> Option<f64> {
        self.values
            .get(i)
            .map(|&v| v.into() * f64::from(self.scale_factor) + f64::from(self.scale_offset))
    }
}

/// The optional position block.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Position {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub x_rotation: f32,
    pub y_rotation: f32,
    pub z_rotation: f32,
    pub rotation_type: u8,
}

/// The optional time-stamp block (device clock, as set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Timestamp {
    pub year: u16,
    pub month: u8,
    pub day: u8,
    pub hour: u8,
    pub minute: u8,
    pub second: u8,
    pub microsecond: u32,
}

/// The optional event block (e.g. `FDIN`, a digital input edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanEvent {
    pub event_type: [u8; 4],
    pub encoder_position_ticks: u32,
    pub time_us: u32,
    pub angle_1e4deg: i32,
}

/// One decoded `LMDscandata` telegram; every field of reference §3.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanData {
    pub version: u16,
    pub device_number: u16,
    pub serial_number: u32,
    /// `00 00` ok; LMS111 sends `01 00` for its first scans [reference §10].
    pub device_status: [u8; 2],
    pub telegram_counter: u16,
    pub scan_counter: u16,
    pub time_since_startup_us: u32,
    pub time_of_transmission_us: u32,
    pub digital_inputs: [u8; 2],
    pub digital_outputs: [u8; 2],
    /// Reserved on single-layer devices (0); layer angle on multi-layer ones.
    pub layer_angle: u16,
    /// 1/100 Hz (5000 = 50 Hz).
    pub scan_frequency_centihz: u32,
    /// In units of 100 Hz (360 = 36 kHz).
    pub measurement_frequency_100hz: u32,
    pub encoders: Vec<Encoder>,
    pub channels_16bit: Vec<Channel<u16>>,
    pub channels_8bit: Vec<Channel<u8>>,
    pub position: Option<Position>,
    pub device_name: Option<String>,
    pub comment: Option<String>,
    pub timestamp: Option<Timestamp>,
    pub event: Option<ScanEvent>,
}

/// Errors while decoding a scan.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ScanDataError {
    #[error(transparent)]
    Header(#[from] HeaderError),
    #[error("not a scan telegram: {kind} {name}")]
    NotScanData { kind: Kind, name: String },
    #[error(transparent)]
    Value(#[from] ValueError),
    #[error("{block} flag at offset {offset} is {value}, expected 0 or 1")]
    BadFlag {
        block: &'static str,
        offset: usize,
        value: u16,
    },
}

impl ScanData {
    /// Scan frequency in Hz.
    pub fn scan_frequency_hz(&self) -> f64 {
        f64::from(self.scan_frequency_centihz) / SCAN_FREQUENCY_UNITS_PER_HZ
    }

    /// Measurement frequency in Hz.
    pub fn measurement_frequency_hz(&self) -> f64 {
        f64::from(self.measurement_frequency_100hz) * MEASUREMENT_FREQUENCY_HZ_PER_UNIT
    }

    /// The first 16-bit channel with this name (e.g. `b"DIST1"`).
    pub fn channel_16bit(&self, name: &[u8; 5]) -> Option<&Channel<u16>> {
        self.channels_16bit.iter().find(|c| &c.name == name)
    }

    /// The first 8-bit channel with this name (e.g. `b"RSSI1"`).
    pub fn channel_8bit(&self, name: &[u8; 5]) -> Option<&Channel<u8>> {
        self.channels_8bit.iter().find(|c| &c.name == name)
    }

    /// Decodes a whole `sSN`/`sRA LMDscandata` payload.
    pub fn decode(payload: &[u8], dialect: Dialect) -> Result<ScanData, ScanDataError> {
        let mut scan = ScanData::default();
        scan.decode_into(payload, dialect)?;
        Ok(scan)
    }

    /// Decodes into `self`, reusing its buffers (no allocation once warmed up). On error
    /// `self` holds partial data and must not be used.
    pub fn decode_into(
        &mut self,
        payload: &[u8],
        dialect: Dialect,
    ) -> Result<ScanSource, ScanDataError> {
        let header = split_header(payload, dialect)?;
        let source = match (header.kind, header.name) {
            (Kind::EventData, LMDSCANDATA) => ScanSource::Stream,
            (Kind::ReadAnswer, LMDSCANDATA) => ScanSource::Poll,
            (kind, name) => {
                return Err(ScanDataError::NotScanData {
                    kind,
                    name: name.to_owned(),
                })
            }
        };
        let mut r = ArgReader::new(dialect, header.args, header.args_offset);
        self.decode_args(&mut r)?;
        r.finish()?;
        Ok(source)
    }

    /// Decodes the fields after the header.
    pub fn decode_args(&mut self, r: &mut ArgReader<'_>) -> Result<(), ScanDataError> {
        self.version = r.u16("version")?;
        self.device_number = r.u16("device_number")?;
        self.serial_number = r.u32("serial_number")?;
        self.device_status = [r.u8("device_status")?, r.u8("device_status")?];
        self.telegram_counter = r.u16("telegram_counter")?;
        self.scan_counter = r.u16("scan_counter")?;
        self.time_since_startup_us = r.u32("time_since_startup_us")?;
        self.time_of_transmission_us = r.u32("time_of_transmission_us")?;
        self.digital_inputs = [r.u8("digital_inputs")?, r.u8("digital_inputs")?];
        self.digital_outputs = [r.u8("digital_outputs")?, r.u8("digital_outputs")?];
        self.layer_angle = r.u16("layer_angle")?;
        self.scan_frequency_centihz = r.u32("scan_frequency")?;
        self.measurement_frequency_100hz = r.u32("measurement_frequency")?;
        let n_enc = r.u16("num_encoders")?;
        self.encoders.clear();
        for _ in 0..n_enc {
            self.encoders.push(Encoder {
                position_ticks: r.u32("encoder_position")?,
                speed_ticks_per_mm: r.u16("encoder_speed")?,
            });
        }
        let n16 = usize::from(r.u16("num_16bit_channels")?);
        self.channels_16bit.truncate(n16);
        for i in 0..n16 {
            let ch = slot(&mut self.channels_16bit, i);
            let n = decode_channel_header(r, ch)?;
            r.u16_values_into(n, &mut ch.values, "channel_16bit_data")?;
        }
        let n8 = usize::from(r.u16("num_8bit_channels")?);
        self.channels_8bit.truncate(n8);
        for i in 0..n8 {
            let ch = slot(&mut self.channels_8bit, i);
            let n = decode_channel_header(r, ch)?;
            r.u8_values_into(n, &mut ch.values, "channel_8bit_data")?;
        }
        self.position = if flag(r, "position")? {
            Some(Position {
                x: r.f32("position_x")?,
                y: r.f32("position_y")?,
                z: r.f32("position_z")?,
                x_rotation: r.f32("position_x_rotation")?,
                y_rotation: r.f32("position_y_rotation")?,
                z_rotation: r.f32("position_z_rotation")?,
                rotation_type: r.u8("position_rotation_type")?,
            })
        } else {
            None
        };
        self.device_name = if flag(r, "device_name")? {
            Some(r.string_u8_len("device_name")?)
        } else {
            None
        };
        self.comment = if flag(r, "comment")? {
            Some(r.string_u8_len("comment")?)
        } else {
            None
        };
        self.timestamp = if flag(r, "time")? {
            Some(Timestamp {
                year: r.u16("time_year")?,
                month: r.u8("time_month")?,
                day: r.u8("time_day")?,
                hour: r.u8("time_hour")?,
                minute: r.u8("time_minute")?,
                second: r.u8("time_second")?,
                microsecond: r.u32("time_microsecond")?,
            })
        } else {
            None
        };
        self.event = if flag(r, "event")? {
            Some(ScanEvent {
                event_type: r.chars::<4>("event_type")?,
                encoder_position_ticks: r.u32("event_encoder_position")?,
                time_us: r.u32("event_time_us")?,
                angle_1e4deg: r.i32("event_angle")?,
            })
        } else {
            None
        };
        Ok(())
    }

    /// Encodes the whole payload (`sSN`/`sRA LMDscandata ...`).
    pub fn encode(&self, dialect: Dialect, source: ScanSource) -> Vec<u8> {
        let mut w = ArgWriter::new(dialect, source.kind(), LMDSCANDATA);
        self.encode_args(&mut w);
        w.finish()
    }

    /// Encodes into a reused buffer (the emulator's hot path).
    pub fn encode_into(&self, dialect: Dialect, source: ScanSource, buf: Vec<u8>) -> Vec<u8> {
        let mut w = ArgWriter::with_buffer(dialect, source.kind(), LMDSCANDATA, buf);
        self.encode_args(&mut w);
        w.finish()
    }

    /// Writes the fields after the header.
    pub fn encode_args(&self, w: &mut ArgWriter) {
        w.u16(self.version)
            .u16(self.device_number)
            .u32(self.serial_number)
            .u8(self.device_status[0])
            .u8(self.device_status[1])
            .u16(self.telegram_counter)
            .u16(self.scan_counter)
            .u32(self.time_since_startup_us)
            .u32(self.time_of_transmission_us)
            .u8(self.digital_inputs[0])
            .u8(self.digital_inputs[1])
            .u8(self.digital_outputs[0])
            .u8(self.digital_outputs[1])
            .u16(self.layer_angle)
            .u32(self.scan_frequency_centihz)
            .u32(self.measurement_frequency_100hz)
            .u16(count_u16(self.encoders.len()));
        for e in self.encoders.iter().take(usize::from(u16::MAX)) {
            w.u32(e.position_ticks).u16(e.speed_ticks_per_mm);
        }
        w.u16(count_u16(self.channels_16bit.len()));
        for ch in self.channels_16bit.iter().take(usize::from(u16::MAX)) {
            let n = encode_channel_header(w, ch);
            w.u16_values(&ch.values[..n]);
        }
        w.u16(count_u16(self.channels_8bit.len()));
        for ch in self.channels_8bit.iter().take(usize::from(u16::MAX)) {
            let n = encode_channel_header(w, ch);
            w.u8_values(&ch.values[..n]);
        }
        w.u16(u16::from(self.position.is_some()));
        if let Some(p) = &self.position {
            w.f32(p.x)
                .f32(p.y)
                .f32(p.z)
                .f32(p.x_rotation)
                .f32(p.y_rotation)
                .f32(p.z_rotation)
                .u8(p.rotation_type);
        }
        w.u16(u16::from(self.device_name.is_some()));
        if let Some(name) = &self.device_name {
            w.string_u8_len(name);
        }
        w.u16(u16::from(self.comment.is_some()));
        if let Some(comment) = &self.comment {
            w.string_u8_len(comment);
        }
        w.u16(u16::from(self.timestamp.is_some()));
        if let Some(t) = &self.timestamp {
            w.u16(t.year)
                .u8(t.month)
                .u8(t.day)
                .u8(t.hour)
                .u8(t.minute)
                .u8(t.second)
                .u32(t.microsecond);
        }
        w.u16(u16::from(self.event.is_some()));
        if let Some(e) = &self.event {
            w.chars(&e.event_type)
                .u32(e.encoder_position_ticks)
                .u32(e.time_us)
                .i32(e.angle_1e4deg);
        }
    }
}

fn count_u16(n: usize) -> u16 {
    u16::try_from(n).unwrap_or(u16::MAX)
}

/// The element `i` of `v`, growing `v` by defaults if needed (buffer reuse across scans).
fn slot<T: Default>(v: &mut Vec<T>, i: usize) -> &mut T {
    if v.len() <= i {
        v.resize_with(i + 1, T::default);
    }
    &mut v[i]
}

/// Reads a block flag: u16 0 or 1.
fn flag(r: &mut ArgReader<'_>, block: &'static str) -> Result<bool, ScanDataError> {
    let offset = r.offset();
    match r.u16(block)? {
        0 => Ok(false),
        1 => Ok(true),
        value => Err(ScanDataError::BadFlag {
            block,
            offset,
            value,
        }),
    }
}

/// Reads a channel's 21-byte header; returns the value count.
fn decode_channel_header<T>(
    r: &mut ArgReader<'_>,
    ch: &mut Channel<T>,
) -> Result<usize, ScanDataError> {
    ch.name = r.chars::<5>("channel_name")?;
    ch.scale_factor = r.f32("channel_scale_factor")?;
    ch.scale_offset = r.f32("channel_scale_offset")?;
    ch.start_angle_1e4deg = r.i32("channel_start_angle")?;
    ch.angular_step_1e4deg = r.u16("channel_angular_step")?;
    Ok(usize::from(r.u16("channel_num_data")?))
}

/// Writes a channel header; returns how many values fit the u16 count.
fn encode_channel_header<T>(w: &mut ArgWriter, ch: &Channel<T>) -> usize {
    let n = ch.values.len().min(usize::from(u16::MAX));
    w.chars(&ch.name)
        .f32(ch.scale_factor)
        .f32(ch.scale_offset)
        .i32(ch.start_angle_1e4deg)
        .u16(ch.angular_step_1e4deg)
        .u16(n as u16);
    n
}

#[cfg(test)]
#[path = "scandata_tests.rs"]
mod tests;
