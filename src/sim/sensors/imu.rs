//! IMU model: an Xsens MTi in MTData2 over Xbus, reporting packet counter, sample time,
//! UTC time, orientation (Euler, ENU), specific force and rate of turn in its frame, which is
//! mounted aligned with the vehicle frame (x forward, y left, z up).
//!
//! Errors: a turn-on bias per axis (drawn once per run) plus white noise per sample, for the
//! gyroscopes and the accelerometers; white noise on the orientation output. All scaled by
//! `noise_scale`.

use crate::sensors::imu::mtdata2::{self, Mtdata2Packet, XsensUtc, SAMPLE_TIME_FINE_HZ};
use crate::sensors::imu::xbus::{self, BUS_ID_MASTER, MID_MTDATA2};
use crate::sim::noise::Rng;
use crate::sim::settings::ImuSettings;
use crate::sim::vehicle::{wrap, VehicleState};

use super::utc_parts;

/// MTData2 identifiers with float32 precision and the ENU frame (low nibble 0) [reference §3].
pub const ID_EULER_ENU_F32: u16 = 0x2030;
pub const ID_ACCELERATION_F32: u16 = 0x4020;
pub const ID_RATE_OF_TURN_F32: u16 = 0x8020;
/// Xsens UtcTime flags: bit 2 UTC valid, bit 1 time of week valid, bit 0 week valid (MT
/// Low-Level Communication Protocol, UtcTime).
pub const UTC_FLAGS_VALID: u8 = 0b0000_0111;

#[derive(Debug, Clone)]
pub struct ImuModel {
    pub settings: ImuSettings,
    noise_scale: f64,
    rng: Rng,
    gyro_bias_rad_s: [f64; 3],
    accel_bias_mps2: [f64; 3],
    counter: u16,
}

impl ImuModel {
    pub fn new(settings: ImuSettings, noise_scale: f64, mut rng: Rng) -> Self {
        let gb = settings.gyro_bias_deg_s.to_radians() * noise_scale;
        let ab = settings.accel_bias_mps2 * noise_scale;
        let gyro_bias_rad_s = [0; 3].map(|_| rng.normal() * gb);
        let accel_bias_mps2 = [0; 3].map(|_| rng.normal() * ab);
        Self {
            settings,
            noise_scale,
            rng,
            gyro_bias_rad_s,
            accel_bias_mps2,
            counter: 0,
        }
    }

    /// The gyro bias drawn for this run, rad/s (for tests and the truth).
    pub fn gyro_bias_rad_s(&self) -> [f64; 3] {
        self.gyro_bias_rad_s
    }

    pub fn accel_bias_mps2(&self) -> [f64; 3] {
        self.accel_bias_mps2
    }

    /// One MTData2 frame for the state at `t_ns`; `since_power_on_s` drives SampleTimeFine.
    pub fn sample(&mut self, t_ns: u64, since_power_on_s: f64, state: &VehicleState) -> Vec<u8> {
        let s = self.settings;
        let k = self.noise_scale;
        let gn = s.gyro_noise_deg_s.to_radians() * k;
        let an = s.accel_noise_mps2 * k;
        let en = s.euler_noise_deg * k;
        let rate = state.rate_vehicle_rad_s;
        let gyro = [0, 1, 2].map(|i| rate[i] + self.gyro_bias_rad_s[i] + gn * self.rng.normal());
        let f = state.specific_force_vehicle_mps2();
        let acc = [0, 1, 2].map(|i| f[i] + self.accel_bias_mps2[i] + an * self.rng.normal());
        let euler = [
            state.roll_rad.to_degrees() + en * self.rng.normal(),
            state.pitch_rad.to_degrees() + en * self.rng.normal(),
            wrap(state.yaw_rad).to_degrees() + en * self.rng.normal(),
        ];
        let (date, time) = utc_parts(t_ns);
        let packets = [
            Mtdata2Packet::PacketCounter(self.counter),
            Mtdata2Packet::SampleTimeFine(
                ((since_power_on_s * f64::from(SAMPLE_TIME_FINE_HZ)).round() as u64 & 0xFFFF_FFFF)
                    as u32,
            ),
            Mtdata2Packet::UtcTime(XsensUtc {
                nanosecond: time.nanosecond,
                year: date.year,
                month: date.month,
                day: date.day,
                hour: time.hour,
                minute: time.minute,
                second: time.second,
                flags: UTC_FLAGS_VALID,
            }),
            Mtdata2Packet::Vector {
                id: ID_EULER_ENU_F32,
                values: euler.to_vec(),
            },
            Mtdata2Packet::Vector {
                id: ID_ACCELERATION_F32,
                values: acc.to_vec(),
            },
            Mtdata2Packet::Vector {
                id: ID_RATE_OF_TURN_F32,
                values: gyro.to_vec(),
            },
        ];
        self.counter = self.counter.wrapping_add(1);
        // Both encoders fail only on malformed packets or > 4 kB payloads; ours are neither.
        let payload = mtdata2::encode(&packets).unwrap_or_default();
        xbus::encode(BUS_ID_MASTER, MID_MTDATA2, &payload).unwrap_or_default()
    }
}
