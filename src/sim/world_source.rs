//! Live scans from the simulated vehicle: the served LMS measures the scene where the
//! vehicle is at the current real time, paced from a start instant and looping the route.

use std::sync::Arc;
use std::time::Instant;

use super::lms_state::distance_mm;
use super::noise::Noise;
use super::sensors::lms::cast_beam;
use super::settings::ScannerSettings;
use super::world::WorldModel;

/// Where a live scanner takes its scans from.
#[derive(Debug, Clone)]
pub struct WorldSource {
    pub model: Arc<WorldModel>,
    pub scanner: ScannerSettings,
    /// Real instant of simulated time 0.
    pub start: Instant,
}

impl WorldSource {
    /// Simulated time at `at`: since `start`, modulo the route's duration (the vehicle loops).
    pub fn sim_time_s(&self, at: Instant) -> f64 {
        let t = at.saturating_duration_since(self.start).as_secs_f64();
        let d = self.model.duration_s();
        if d > 0.0 {
            t.rem_euclid(d)
        } else {
            0.0
        }
    }

    /// One scan of `count` beams from device angle `start_deg` by `step_deg` at `at`: mm
    /// distances (0 = no echo) and remissions. Range noise comes from the device's `noise`
    /// (its configured σ); the datasheet's beam, range and remission behaviour from the model.
    pub fn measure(
        &self,
        at: Instant,
        start_deg: f64,
        step_deg: f64,
        count: usize,
        noise: &mut Noise,
    ) -> (Vec<u16>, Vec<f64>) {
        let (_, slice, origin, rotation) =
            self.model.scanner_view(self.sim_time_s(at), &self.scanner);
        (0..count)
            .map(|i| {
                match cast_beam(
                    &slice,
                    origin,
                    rotation + start_deg + i as f64 * step_deg,
                    &self.scanner,
                ) {
                    Some((range, rho)) => (distance_mm(Some(range + noise.sample_m())), rho),
                    None => (0, 0.0),
                }
            })
            .unzip()
    }
}
