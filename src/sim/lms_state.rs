//! What an emulated SICK scanner remembers: access level, scan configuration, output range,
//! scan content, measuring flags, clocks; and how it turns the scene into beam values.
//!
//! Units are those of the telegrams (reference §4): frequencies in 1/100 Hz, angles and steps
//! in 1/10000°, distances in mm.

use std::time::Instant;

use super::noise::Noise;
use super::raycast::{self, Mount, WorkingRange};
use super::slice::Slice;
use super::world_source::WorldSource;
use crate::sensors::lms::command::{
    AUTHORIZED_CLIENT_HASH, LEVEL_AUTHORIZED_CLIENT, LEVEL_SERVICE, SERVICE_HASH,
};
use crate::sensors::lms::config::{OutputRange, ScanConfig, ScanDataConfig};
use crate::sensors::lms::device::Model;
use crate::sensors::lms::scandata::{ANGLE_UNITS_PER_DEG, SCAN_FREQUENCY_UNITS_PER_HZ};

/// LMS111 working range, m: 0.5 m … 20 m (LMS111-10100 datasheet, operating range).
pub const LMS111_RANGE: WorkingRange = WorkingRange {
    min_m: 0.5,
    max_m: 20.0,
};
/// LMS400 working range, m: 0.7 … 3 m (reference §7).
pub const LMS400_RANGE: WorkingRange = WorkingRange {
    min_m: 0.7,
    max_m: 3.0,
};

/// Serial number reported in LMDscandata; the real LMS111 capture's (reference §3).
pub const LMS111_SERIAL_NUMBER: u32 = 18_090_362;
/// Serial number of the emulated LMS400 (emulator choice; no capture exists).
pub const LMS400_SERIAL_NUMBER: u32 = 4_000_001;

/// The LMS111's power-on scan configuration: 50 Hz, 0.5°, −45…225° (reference §4, §7).
pub const LMS111_DEFAULT_SCAN: ScanConfig = ScanConfig {
    scan_frequency_centihz: 5000,
    sectors: 1,
    angular_step_1e4deg: 5000,
    start_angle_1e4deg: -450_000,
    stop_angle_1e4deg: 2_250_000,
};

/// The LMS400's usual configuration in the thesis: 370 Hz, 0.25°, 55…125° (reference §7).
pub const LMS400_DEFAULT_SCAN: ScanConfig = ScanConfig {
    scan_frequency_centihz: 37_000,
    sectors: 1,
    angular_step_1e4deg: 2500,
    start_angle_1e4deg: 550_000,
    stop_angle_1e4deg: 1_250_000,
};

/// Scan frequency in Hz of a configuration.
pub fn frequency_hz(scan: &ScanConfig) -> f64 {
    f64::from(scan.scan_frequency_centihz) / SCAN_FREQUENCY_UNITS_PER_HZ
}

/// The output window that sends the whole field of `scan`.
pub fn full_output(scan: &ScanConfig) -> OutputRange {
    OutputRange {
        sectors: scan.sectors,
        angular_step_1e4deg: scan.angular_step_1e4deg,
        start_angle_1e4deg: scan.start_angle_1e4deg,
        stop_angle_1e4deg: scan.stop_angle_1e4deg,
    }
}

/// The beams of one scan as sent: first angle, step, and per-beam values.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamValues {
    pub start_angle_1e4deg: i32,
    pub step_tenmdeg: u32,
    /// Distance per beam, mm; 0 = no echo (as the device reports it).
    pub distance_mm: Vec<u16>,
    /// Remission per beam, 0…1 (the device scales it to its channel width).
    pub remission: Vec<f64>,
}

/// Mutable state of one emulated device, shared by its sessions.
#[derive(Debug)]
pub struct DeviceState {
    /// 0 until a successful `SetAccessMode`; `Run` drops it back to 0.
    pub access_level: u8,
    /// Host dialect chosen with `sWN EIHstCola` (reference §1).
    pub host_cola_b: bool,
    pub scan: ScanConfig,
    pub output: OutputRange,
    pub content: ScanDataConfig,
    /// The laser measures (`LMCstartmeas` / `LMCstopmeas`).
    pub measuring: bool,
    /// Logged in and not yet `Run`: an LMS1xx pauses its output (reference §10, OI4k).
    pub config_mode: bool,
    /// When the current scan configuration took effect: scan counters count from here.
    pub measure_start: Instant,
    /// Times `mEEwriteall` was called (kept for inspection).
    pub eeprom_writes: u32,
    pub noise: Noise,
}

/// An emulated scanner: model, where it sits in which scene, and its state.
#[derive(Debug)]
pub struct Device {
    pub model: Model,
    pub mount: Mount,
    pub scene: Slice,
    /// Power-on instant: origin of the µs clocks.
    pub boot: Instant,
    pub serial_number: u32,
    pub state: DeviceState,
    /// When set, scans come from the simulated vehicle in a scene instead of `scene`.
    pub world: Option<WorldSource>,
}

impl Device {
    /// A device just powered on, with its default configuration.
    pub fn new(model: Model, mount: Mount, scene: Slice, noise: Noise, boot: Instant) -> Self {
        let scan = match model {
            Model::Lms111 => LMS111_DEFAULT_SCAN,
            Model::Lms400 => LMS400_DEFAULT_SCAN,
        };
        Self {
            model,
            mount,
            scene,
            boot,
            serial_number: match model {
                Model::Lms111 => LMS111_SERIAL_NUMBER,
                Model::Lms400 => LMS400_SERIAL_NUMBER,
            },
            world: None,
            state: DeviceState {
                access_level: 0,
                host_cola_b: true,
                scan,
                output: full_output(&scan),
                content: ScanDataConfig::default(),
                measuring: true,
                config_mode: false,
                measure_start: boot,
                eeprom_writes: 0,
                noise,
            },
        }
    }

    /// The model's login: level and hash that open configuration (reference §5).
    pub fn accepts_login(&self, level: u8, hash: u32) -> bool {
        match self.model {
            Model::Lms111 => level == LEVEL_AUTHORIZED_CLIENT && hash == AUTHORIZED_CLIENT_HASH,
            Model::Lms400 => level == LEVEL_SERVICE && hash == SERVICE_HASH,
        }
    }

    /// The access level needed to change the configuration.
    pub fn config_level(&self) -> u8 {
        match self.model {
            Model::Lms111 => LEVEL_AUTHORIZED_CLIENT,
            Model::Lms400 => LEVEL_SERVICE,
        }
    }

    pub fn working_range(&self) -> WorkingRange {
        match self.model {
            Model::Lms111 => LMS111_RANGE,
            Model::Lms400 => LMS400_RANGE,
        }
    }

    /// µs since power-on on the device's 32-bit clock (wraps after ≈ 71.6 min, as a u32 does).
    pub fn clock_us(&self, at: Instant) -> u32 {
        let us = at.saturating_duration_since(self.boot).as_micros();
        (us % (1u128 << 32)) as u32
    }

    /// Index of the scan due at `at` since the configuration took effect.
    pub fn scan_index(&self, at: Instant) -> u64 {
        let elapsed_s = at
            .saturating_duration_since(self.state.measure_start)
            .as_secs_f64();
        (elapsed_s * frequency_hz(&self.state.scan)) as u64
    }

    /// Applies a new scan configuration (already validated) and restarts the scan counter.
    pub fn apply_scan(&mut self, scan: ScanConfig, now: Instant) {
        self.state.scan = scan;
        self.state.output = full_output(&scan);
        self.state.measure_start = now;
    }

    /// Beam angles sent: the scan field's beams that fall inside the output window.
    ///
    /// The real LMS111 reports an output window a few 1/10000° inside the field
    /// (−449997…2249997, reference §4) yet sends all 541 beams, so a beam within half a step
    /// of the window still counts.
    pub fn beam_grid(&self) -> (i32, u32, usize) {
        let scan = self.state.scan;
        let out = self.state.output;
        let step = i64::from(scan.angular_step_1e4deg.max(1));
        let half = step / 2;
        let (field_start, field_stop) = (
            i64::from(scan.start_angle_1e4deg),
            i64::from(scan.stop_angle_1e4deg),
        );
        let lo = i64::from(out.start_angle_1e4deg).max(field_start) - half;
        let hi = i64::from(out.stop_angle_1e4deg).min(field_stop) + half;
        let total = ((field_stop - field_start) / step + 1).max(0);
        let first = (0..total).find(|i| field_start + i * step >= lo);
        let Some(first) = first else {
            return (scan.start_angle_1e4deg, scan.angular_step_1e4deg, 0);
        };
        let count = (first..total)
            .take_while(|i| field_start + i * step <= hi)
            .count();
        let start = i32::try_from(field_start + first * step).unwrap_or(scan.start_angle_1e4deg);
        (start, scan.angular_step_1e4deg, count)
    }

    /// Measures one scan of the scene with the current configuration, taken at `at`.
    pub fn measure(&mut self, at: Instant) -> BeamValues {
        let (start, step, count) = self.beam_grid();
        if let Some(world) = &self.world {
            let (distance_mm, remission) = world.measure(
                at,
                f64::from(start) / ANGLE_UNITS_PER_DEG,
                f64::from(step) / ANGLE_UNITS_PER_DEG,
                count,
                &mut self.state.noise,
            );
            return BeamValues {
                start_angle_1e4deg: start,
                step_tenmdeg: step,
                distance_mm,
                remission,
            };
        }
        let samples = raycast::scan(
            &self.scene,
            &self.mount,
            f64::from(start) / ANGLE_UNITS_PER_DEG,
            f64::from(step) / ANGLE_UNITS_PER_DEG,
            count,
            self.working_range(),
            &mut self.state.noise,
        );
        BeamValues {
            start_angle_1e4deg: start,
            step_tenmdeg: step,
            distance_mm: samples.iter().map(|s| distance_mm(s.range_m)).collect(),
            remission: samples.iter().map(|s| s.remission).collect(),
        }
    }
}

/// A range as the device's 16-bit mm value; no echo → 0, as SICK scanners report it.
pub fn distance_mm(range_m: Option<f64>) -> u16 {
    range_m.map_or(0, |m| {
        (m * 1000.0).round().clamp(1.0, f64::from(u16::MAX)) as u16
    })
}

/// Remission 0…1 as an 8-bit channel value (full scale 255; emulator scaling).
pub fn remission_u8(remission: f64) -> u8 {
    (remission.clamp(0.0, 1.0) * f64::from(u8::MAX)).round() as u8
}

/// Remission 0…1 as a 16-bit channel value (full scale 65535; emulator scaling).
pub fn remission_u16(remission: f64) -> u16 {
    (remission.clamp(0.0, 1.0) * f64::from(u16::MAX)).round() as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::config::ScannerConfig;
    use crate::sim::slice::FlatRoad;

    fn device(model: Model) -> Device {
        let config = ScannerConfig::new(model.into(), "127.0.0.1:0".parse().unwrap());
        Device::new(
            model,
            config.mount(),
            FlatRoad::default().slice(),
            Noise::off(),
            Instant::now(),
        )
    }

    #[test]
    fn lms111_default_sends_541_beams_and_1081_at_quarter_degree() {
        let mut d = device(Model::Lms111);
        assert_eq!(d.beam_grid(), (-450_000, 5000, 541));
        // The real device's slightly narrower output window still gives 541 beams.
        d.state.output.start_angle_1e4deg = -449_997;
        d.state.output.stop_angle_1e4deg = 2_249_997;
        assert_eq!(d.beam_grid().2, 541);
        let quarter = ScanConfig {
            scan_frequency_centihz: 2500,
            angular_step_1e4deg: 2500,
            ..LMS111_DEFAULT_SCAN
        };
        d.apply_scan(quarter, Instant::now());
        let beams = d.measure(Instant::now());
        assert_eq!(beams.distance_mm.len(), 1081);
        // Beam 540 points straight up at the 5 m ceiling from 2.3 m.
        assert_eq!(beams.distance_mm[540], 2700);
        // Edge beams look 45° below horizontal at the road: 2.3 m / cos 45°.
        assert_eq!(beams.distance_mm[0], (2300.0 * 2f64.sqrt()).round() as u16);
    }

    #[test]
    fn output_window_narrows_the_beams() {
        let mut d = device(Model::Lms111);
        d.state.output.start_angle_1e4deg = 0;
        d.state.output.stop_angle_1e4deg = 1_800_000;
        assert_eq!(d.beam_grid(), (0, 5000, 361));
    }

    #[test]
    fn lms400_at_500_hz_0_3636_deg_looks_down_within_its_range() {
        let mut d = device(Model::Lms400);
        d.apply_scan(
            ScanConfig {
                scan_frequency_centihz: 50_000,
                angular_step_1e4deg: 3636,
                ..LMS400_DEFAULT_SCAN
            },
            Instant::now(),
        );
        let beams = d.measure(Instant::now());
        // 70° / 0.3636° = 192.5 → beams 0…192.
        assert_eq!(beams.distance_mm.len(), 193);
        let h_mm = (crate::sim::config::FRAME_HEIGHT_M
            - crate::sim::config::LMS400_VERTICAL_OFFSET_M)
            * 1000.0;
        for (i, &mm) in beams.distance_mm.iter().enumerate() {
            let offset_deg = 55.0 + i as f64 * 0.3636 - 90.0;
            let expected = h_mm / offset_deg.to_radians().cos();
            if expected <= 3000.0 {
                assert!(
                    (f64::from(mm) - expected).abs() <= 0.5,
                    "beam {i}: {mm} vs {expected}"
                );
            } else {
                assert_eq!(mm, 0, "beam {i} beyond 3 m must be 0");
            }
        }
    }

    #[test]
    fn logins_are_model_specific_and_clocks_wrap() {
        let d = device(Model::Lms111);
        assert!(d.accepts_login(3, 0xF472_4744));
        assert!(!d.accepts_login(3, 0x1234_5678));
        assert!(!d.accepts_login(4, 0x81BE_23AA));
        assert!(device(Model::Lms400).accepts_login(4, 0x81BE_23AA));
        let t = d.boot + std::time::Duration::from_micros((1u64 << 32) + 5);
        assert_eq!(d.clock_us(t), 5);
    }
}
