//! Configuration records carried by requests and answers: scan configuration
//! (`mLMPsetscancfg`/`LMPscancfg`), output range (`LMPoutputRange`) and scan content
//! (`LMDscandatacfg`). Field layouts from reference §4.

use super::value::{ArgReader, ArgWriter, ValueError};

/// Scan frequency and angular sector (`mLMPsetscancfg` arguments, `LMPscancfg` value):
/// u32 freq, u16 sectors, u32 resolution, i32 start, i32 stop [reference §4].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanConfig {
    /// 1/100 Hz (5000 = 50 Hz).
    pub scan_frequency_centihz: u32,
    /// Number of sectors (1 on the LMS111).
    pub sectors: u16,
    /// Angular step, 1/10 000 °.
    pub angular_step_1e4deg: u32,
    /// Start angle, 1/10 000 °.
    pub start_angle_1e4deg: i32,
    /// Stop angle, 1/10 000 °.
    pub stop_angle_1e4deg: i32,
}

impl ScanConfig {
    pub fn decode_args(r: &mut ArgReader<'_>) -> Result<Self, ValueError> {
        Ok(Self {
            scan_frequency_centihz: r.u32("scan_frequency")?,
            sectors: r.u16("sectors")?,
            angular_step_1e4deg: r.u32("angular_step")?,
            start_angle_1e4deg: r.i32("start_angle")?,
            stop_angle_1e4deg: r.i32("stop_angle")?,
        })
    }

    /// Hex form (answers, `sRA LMPscancfg 1388 1 1388 FFF92230 225510`).
    pub fn encode_args(&self, w: &mut ArgWriter) {
        w.u32(self.scan_frequency_centihz)
            .u16(self.sectors)
            .u32(self.angular_step_1e4deg)
            .i32(self.start_angle_1e4deg)
            .i32(self.stop_angle_1e4deg);
    }

    /// Signed-decimal form of the request (`+5000 +1 +5000 -450000 +2250000`), as SICK's
    /// examples and sick_scan_xd send it; identical to [`encode_args`](Self::encode_args) in CoLa-B.
    pub fn encode_request_args(&self, w: &mut ArgWriter) {
        w.u32_signed_decimal(self.scan_frequency_centihz)
            .u16_signed_decimal(self.sectors)
            .u32_signed_decimal(self.angular_step_1e4deg)
            .i32_signed_decimal(self.start_angle_1e4deg)
            .i32_signed_decimal(self.stop_angle_1e4deg);
    }
}

/// `LMPoutputRange`: u16 sectors, u32 resolution, i32 start, i32 stop [reference §4].
/// Real LMS111: `0001 00001388 FFF92233 0022550D` (−44.9997° … 224.9997°).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OutputRange {
    pub sectors: u16,
    pub angular_step_1e4deg: u32,
    pub start_angle_1e4deg: i32,
    pub stop_angle_1e4deg: i32,
}

impl OutputRange {
    pub fn decode_args(r: &mut ArgReader<'_>) -> Result<Self, ValueError> {
        Ok(Self {
            sectors: r.u16("sectors")?,
            angular_step_1e4deg: r.u32("angular_step")?,
            start_angle_1e4deg: r.i32("start_angle")?,
            stop_angle_1e4deg: r.i32("stop_angle")?,
        })
    }

    pub fn encode_args(&self, w: &mut ArgWriter) {
        w.u16(self.sectors)
            .u32(self.angular_step_1e4deg)
            .i32(self.start_angle_1e4deg)
            .i32(self.stop_angle_1e4deg);
    }
}

/// `LMDscandatacfg`: what each scan telegram carries; 13 bytes in CoLa-B [reference §4].
/// Real LMS111: `01 00 00 00 00 00 00 00 00 00 01 00 01` (DIST1, no RSSI, time block on).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanDataConfig {
    /// Output channel bytes (`01 00` = channel 1).
    pub output_channel: [u8; 2],
    /// Send remission (RSSI) channels.
    pub remission: bool,
    /// Remission resolution: false = 8-bit, true = 16-bit.
    pub remission_16bit: bool,
    /// Unit (0 = digits).
    pub unit: u8,
    /// Encoder bytes (`00 00` = none).
    pub encoder: [u8; 2],
    pub position: bool,
    pub device_name: bool,
    pub comment: bool,
    pub time: bool,
    /// Send every n-th scan (1 = all).
    pub output_rate: u16,
}

impl Default for ScanDataConfig {
    /// The real LMS111 capture's configuration.
    fn default() -> Self {
        Self {
            output_channel: [1, 0],
            remission: false,
            remission_16bit: false,
            unit: 0,
            encoder: [0, 0],
            position: false,
            device_name: false,
            comment: false,
            time: true,
            output_rate: 1,
        }
    }
}

impl ScanDataConfig {
    pub fn decode_args(r: &mut ArgReader<'_>) -> Result<Self, ValueError> {
        Ok(Self {
            output_channel: [r.u8("output_channel")?, r.u8("output_channel")?],
            remission: r.bool("remission")?,
            remission_16bit: r.bool("remission_resolution")?,
            unit: r.u8("unit")?,
            encoder: [r.u8("encoder")?, r.u8("encoder")?],
            position: r.bool("position")?,
            device_name: r.bool("device_name")?,
            comment: r.bool("comment")?,
            time: r.bool("time")?,
            output_rate: r.u16("output_rate")?,
        })
    }

    /// Hex form (answers).
    pub fn encode_args(&self, w: &mut ArgWriter) {
        self.encode_flags(w);
        w.u16(self.output_rate);
    }

    /// Request form: CoLa-A writes the rate as `+n` like SICK's examples.
    pub fn encode_request_args(&self, w: &mut ArgWriter) {
        self.encode_flags(w);
        w.u16_signed_decimal(self.output_rate);
    }

    fn encode_flags(&self, w: &mut ArgWriter) {
        w.u8(self.output_channel[0])
            .u8(self.output_channel[1])
            .bool(self.remission)
            .bool(self.remission_16bit)
            .u8(self.unit)
            .u8(self.encoder[0])
            .u8(self.encoder[1])
            .bool(self.position)
            .bool(self.device_name)
            .bool(self.comment)
            .bool(self.time);
    }
}
