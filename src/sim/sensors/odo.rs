//! Wheel odometer model: cumulative ticks with a scale error, sent as the plain `$PRSODO`
//! counter line and as u-blox UBX ESF-MEAS (single-tick data type 10 and speed type 11), the
//! two forms roadscan reads (shared/data/nav/README.md §2, reference §2).

use crate::sensors::odo::counter_line::{self, CounterLine, Direction};
use crate::sensors::odo::ubx::esf::{NUM_MEAS_SHIFT, SPEED_MPS_PER_LSB, TICK_COUNT_MASK};
use crate::sensors::odo::ubx::framing;
use crate::sensors::odo::ubx::CLASS_ESF;
use crate::sim::settings::OdometerSettings;
use crate::sim::vehicle::VehicleState;

/// UBX ESF-MEAS message id [reference §2].
pub const ID_ESF_MEAS: u8 = 0x02;
/// ESF data types: single wheel tick, speed [reference §2].
pub const TYPE_SINGLE_TICK: u32 = 10;
pub const TYPE_SPEED: u32 = 11;

#[derive(Debug, Clone)]
pub struct OdoModel {
    pub settings: OdometerSettings,
    noise_scale: f64,
}

impl OdoModel {
    pub fn new(settings: OdometerSettings, noise_scale: f64) -> Self {
        Self {
            settings,
            noise_scale,
        }
    }

    /// Effective ticks per true metre (scale error included).
    pub fn ticks_per_m(&self) -> f64 {
        self.settings.ticks_per_m * (1.0 + self.settings.scale_error * self.noise_scale)
    }

    /// Cumulative ticks at the state.
    pub fn ticks(&self, state: &VehicleState) -> u64 {
        (state.distance_m * self.ticks_per_m()).floor().max(0.0) as u64
    }

    /// `$PRSODO,<ms since power-on>,<ticks>,F`.
    pub fn counter_line(&self, since_power_on_ms: u64, state: &VehicleState) -> Vec<u8> {
        let line = CounterLine {
            time_ms: since_power_on_ms,
            ticks: (self.ticks(state) & 0xFFFF_FFFF) as u32,
            direction: Some(Direction::Forward),
        };
        counter_line::encode(&line).into_bytes()
    }

    /// UBX ESF-MEAS with the tick count (23 bits) and the speed.
    pub fn esf_meas(&self, since_power_on_ms: u64, state: &VehicleState) -> Vec<u8> {
        let ticks = (self.ticks(state) as u32) & TICK_COUNT_MASK;
        let speed = ((state.speed_mps() * (1.0 + self.settings.scale_error * self.noise_scale))
            / SPEED_MPS_PER_LSB)
            .round() as u32
            & TICK_COUNT_MASK;
        let words = [(TYPE_SINGLE_TICK << 24) | ticks, (TYPE_SPEED << 24) | speed];
        let mut p = Vec::with_capacity(16);
        p.extend_from_slice(&((since_power_on_ms & 0xFFFF_FFFF) as u32).to_le_bytes());
        p.extend_from_slice(&((words.len() as u16) << NUM_MEAS_SHIFT).to_le_bytes());
        p.extend_from_slice(&0u16.to_le_bytes());
        for w in words {
            p.extend_from_slice(&w.to_le_bytes());
        }
        framing::encode(CLASS_ESF, ID_ESF_MEAS, &p)
    }
}
