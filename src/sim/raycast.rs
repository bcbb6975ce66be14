//! What a scanner mounted in a scene measures: one ray per beam, limited to its working range.

use super::noise::Noise;
use super::slice::{Point, Slice};

/// Where a scanner sits in the cross-section and how it is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Position of the scanner's optical centre, m.
    pub position: Point,
    /// Slice angle of the device's 0° beam, degrees (from +y towards +z).
    ///
    /// 0 for an LMS111 mounted upright (device 90° = straight up); 180 for a scanner turned
    /// upside down, whose device 90° then points at the road.
    pub rotation_deg: f64,
}

impl Mount {
    /// Slice angle of the beam at `device_angle_deg`.
    pub fn scene_angle_deg(&self, device_angle_deg: f64) -> f64 {
        self.rotation_deg + device_angle_deg
    }
}

/// The distances a device reports at all (datasheet working range), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkingRange {
    pub min_m: f64,
    pub max_m: f64,
}

/// One beam's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Measured distance, m; `None` when nothing was met within the working range.
    pub range_m: Option<f64>,
    /// Remission of the surface hit, 0…1; 0 when nothing was met.
    pub remission: f64,
}

/// Cast one ray per device angle `start_deg + i·step_deg`, `i < count`, with noise added.
pub fn scan(
    scene: &Slice,
    mount: &Mount,
    start_deg: f64,
    step_deg: f64,
    count: usize,
    range: WorkingRange,
    noise: &mut Noise,
) -> Vec<Sample> {
    (0..count)
        .map(|i| {
            let device_deg = start_deg + i as f64 * step_deg;
            let hit = scene.cast(mount.position, mount.scene_angle_deg(device_deg));
            match hit {
                Some(hit) => {
                    let measured_m = hit.range_m + noise.sample_m();
                    if (range.min_m..=range.max_m).contains(&measured_m) {
                        Sample {
                            range_m: Some(measured_m),
                            remission: hit.remission,
                        }
                    } else {
                        Sample {
                            range_m: None,
                            remission: 0.0,
                        }
                    }
                }
                None => Sample {
                    range_m: None,
                    remission: 0.0,
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::slice::FlatRoad;

    const LMS111_RANGE: WorkingRange = WorkingRange {
        min_m: 0.5,
        max_m: 20.0,
    };

    #[test]
    fn upright_lms111_sees_the_road_at_its_edge_beams() {
        let road = FlatRoad::default();
        let mount = Mount {
            position: Point { y_m: 0.0, z_m: 2.3 },
            rotation_deg: 0.0,
        };
        // 1081 beams −45…225° at 0.25°; beam 0 (−45°) and 1080 (225°) are 45° off straight down.
        let samples = scan(
            &road.slice(),
            &mount,
            -45.0,
            0.25,
            1081,
            LMS111_RANGE,
            &mut Noise::off(),
        );
        assert_eq!(samples.len(), 1081);
        let expected_m = 2.3 / 45.0_f64.to_radians().cos();
        for edge in [samples[0], samples[1080]] {
            assert!((edge.range_m.unwrap() - expected_m).abs() < 1e-9);
        }
        // Beam 540 is 90°: the ceiling, 5.0 − 2.3 m above.
        assert!((samples[540].range_m.unwrap() - 2.7).abs() < 1e-9);
    }

    #[test]
    fn upside_down_lms400_sees_the_road_within_its_working_range_and_drops_the_rest() {
        let road = FlatRoad::default();
        let mount = Mount {
            position: Point { y_m: 0.0, z_m: 2.3 },
            rotation_deg: 180.0,
        };
        let range = WorkingRange {
            min_m: 0.7,
            max_m: 3.0,
        };
        let samples = scan(
            &road.slice(),
            &mount,
            55.0,
            0.5,
            141,
            range,
            &mut Noise::off(),
        );
        for (i, sample) in samples.iter().enumerate() {
            let offset_deg = 55.0 + i as f64 * 0.5 - 90.0;
            let expected_m = 2.3 / offset_deg.to_radians().cos();
            assert!(
                (sample.range_m.unwrap() - expected_m).abs() < 1e-9,
                "beam {i}"
            );
        }
        // Mounted 2.9 m high, beams more than acos(2.9/3) ≈ 15° off centre exceed 3 m: no echo.
        let high = Mount {
            position: Point { y_m: 0.0, z_m: 2.9 },
            ..mount
        };
        let samples = scan(
            &road.slice(),
            &high,
            55.0,
            0.5,
            141,
            range,
            &mut Noise::off(),
        );
        assert!(samples[70].range_m.is_some());
        assert_eq!(samples[0].range_m, None);
        assert_eq!(samples[0].remission, 0.0);
    }
}
