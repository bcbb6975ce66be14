//! Per-scan reduction of a run, batch by batch: every LMS111 scan through the road monitor,
//! every LMS400 scan to overhead echoes in the vehicle frame, odometer frames to readings and
//! `/events` records parsed. Batches are independent, so they reduce on all cores; the
//! caller joins them in file order.
//!
//! The one state carried from scan to scan is the monitor's stripe tracks (persistence
//! along the road, kept [`WARM_UP_SCANS`] scans at most). A batch therefore starts by running
//! the last [`WARM_UP_SCANS`] LMS111 scans of the batch before it through its own monitor and
//! dropping their results, so every scan meets the tracks it would meet in one sequential
//! pass (to the tracks' exponential smoothing, 0.8^64 ≈ 10⁻⁶ of a stripe's jitter).

use roadscan::monitor::beams::BeamTable;
use roadscan::monitor::cartesian::{vehicle_from_scanner, Transform2};
use roadscan::monitor::{Monitor, MonitorConfig};
use roadscan::sensors::lms::lms400::LMS400_DISTANCE_SCALING_PER_M;
use roadscan::sensors::lms::{Lms400Scan, ScanData};
use roadscan::sensors::odo::reading::{self as odometer_reading, OdometerReading};

use crate::run_input::{self, InputSummary, Source};
use crate::survey::{
    is_overhead, Calibration, OverheadPoint, Section, Section400, SurveyEvent, MIN_OVERHEAD_M,
};

/// LMS111 scans of the previous batch replayed before a batch: more than the monitor's
/// stripe-track memory (40 scans, `TRACK_MEMORY_SCANS` in src/monitor/mod.rs).
pub const WARM_UP_SCANS: usize = 64;

/// One message of a batch; its bytes are `Batch::data[start..end]`.
#[derive(Debug, Clone, Copy)]
pub struct RawFrame {
    pub source: Source,
    pub t_ns: u64,
    pub sequence: u32,
    /// Index into [`Batch::topics`].
    pub topic: u16,
    pub start: usize,
    pub end: usize,
}

/// Consecutive messages of a run, owning their bytes (one allocation per batch, not per
/// message).
#[derive(Debug, Default)]
pub struct Batch {
    pub data: Vec<u8>,
    /// The first `warm_up` frames are LMS111 scans of the previous batch, replayed for the
    /// monitor's tracks only.
    pub frames: Vec<RawFrame>,
    pub warm_up: usize,
    /// Topic names, for error messages.
    pub topics: Vec<String>,
    /// Messages of the run read up to the end of this batch (for progress).
    pub messages_read: u64,
    /// The run's calibration (known from the first message on; a batch is sent only then).
    pub calibration: Option<Calibration>,
}

impl Batch {
    /// Appends one message.
    pub fn push(&mut self, source: Source, t_ns: u64, sequence: u32, topic: u16, bytes: &[u8]) {
        let start = self.data.len();
        self.data.extend_from_slice(bytes);
        self.frames.push(RawFrame {
            source,
            t_ns,
            sequence,
            topic,
            start,
            end: self.data.len(),
        });
    }

    /// The bytes of `f`.
    pub fn bytes(&self, f: &RawFrame) -> &[u8] {
        self.data.get(f.start..f.end).unwrap_or_default()
    }

    /// LMS111 frames in this batch (not counting the replayed ones).
    pub fn lms111_frames(&self) -> usize {
        self.frames
            .iter()
            .skip(self.warm_up)
            .filter(|f| f.source == Source::Lms111)
            .count()
    }

    /// A new batch that starts with the last [`WARM_UP_SCANS`] LMS111 frames of `self`.
    pub fn successor(&self) -> Batch {
        let mut next = Batch {
            topics: self.topics.clone(),
            calibration: self.calibration,
            ..Batch::default()
        };
        let mut tail: Vec<&RawFrame> = self
            .frames
            .iter()
            .rev()
            .filter(|f| f.source == Source::Lms111)
            .take(WARM_UP_SCANS)
            .collect();
        tail.reverse();
        for f in tail {
            next.push(f.source, f.t_ns, f.sequence, f.topic, self.bytes(f));
        }
        next.warm_up = next.frames.len();
        next
    }
}

/// What the analyses need from a run; the rest is not decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// LMS400 overhead echoes (clearance); the road inventory does without.
    pub lms400: bool,
}

impl Default for Needs {
    fn default() -> Self {
        Self { lms400: true }
    }
}

/// A batch reduced.
#[derive(Debug, Default)]
pub struct Reduced {
    pub sections: Vec<Section>,
    pub lms400: Vec<Section400>,
    /// `(t_ns, reading)` of each odometer frame (counter line or UBX ticks).
    pub odometer: Vec<(u64, OdometerReading)>,
    /// `(t_ns, yaw °)` of each IMU orientation.
    pub yaw: Vec<(u64, f64)>,
    pub events: Vec<SurveyEvent>,
    pub counts: InputSummary,
    /// Log times of the first and last decoded message.
    pub first_t_ns: Option<u64>,
    pub last_t_ns: Option<u64>,
}

/// The road monitor as the calibration mounts it.
pub fn monitor_config(cal: &Calibration) -> MonitorConfig {
    MonitorConfig {
        lanes: roadscan::monitor::lanes::LaneConfig {
            lane_width_m: cal.lane_width_m,
            ..Default::default()
        },
        ..MonitorConfig::new(cal.lms111)
    }
}

/// Overhead echoes of one LMS400 scan (Algorithm 1 with the beam directions from `table`:
/// the scanner's angles do not change within a run, so they are computed once, not per scan).
fn lms400_overhead(
    scan: &Lms400Scan,
    table: &mut BeamTable,
    vehicle_from_scanner: &Transform2,
) -> Vec<OverheadPoint> {
    let scale = f64::from(scan.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M;
    let start_deg = f64::from(scan.start_angle_1e4deg) / 1e4;
    let step_deg = f64::from(scan.angular_step_1e4deg) / 1e4;
    let beams = table.get(
        vehicle_from_scanner,
        start_deg,
        step_deg,
        scan.distances.len(),
    );
    let mut out = Vec::new();
    for (i, (&d, b)) in scan.distances.iter().zip(beams).enumerate() {
        let r = (f64::from(d) * scale) as f32;
        if !(r > 0.0 && r.is_finite()) {
            continue;
        }
        let r64 = f64::from(r);
        let (y_m, z_m) = vehicle_from_scanner.apply(r64 * b.device_cos, r64 * b.device_sin);
        if z_m > MIN_OVERHEAD_M {
            out.push(OverheadPoint {
                y_m: y_m as f32,
                h_m: z_m as f32,
                beam: i as u16,
            });
        }
    }
    out
}

/// Subtracts the run's LMS111 range-bias table (measured by `calibrate`, thesis §3.6), if any.
fn correct_range(cal: &Calibration, scan: &mut ScanData) {
    if let Some(bias) = cal.lms111_range_bias.as_ref() {
        bias.apply(scan);
    }
}

/// Reduces `batch` (chainage is filled in later, when the odometer of the whole run is
/// known).
pub fn reduce(batch: &Batch, cal: &Calibration, needs: Needs) -> Reduced {
    let mut monitor = Monitor::new(monitor_config(cal));
    let lms400_transform = cal.lms400.map(|m| vehicle_from_scanner(&m));
    let mut table = BeamTable::default();
    let mut scan = ScanData::default();
    let mut r = Reduced::default();
    for f in batch.frames.iter().take(batch.warm_up) {
        if run_input::decode_lms111(batch.bytes(f), &mut scan).is_ok() {
            correct_range(cal, &mut scan);
            let _ = monitor.process_scan_data(&scan);
        }
    }
    let topic = |f: &RawFrame| {
        batch
            .topics
            .get(usize::from(f.topic))
            .map_or("?", String::as_str)
    };
    // A message that does not decode is counted and named, never fatal.
    let undecodable = |counts: &mut InputSummary, f: &RawFrame, e: &dyn std::fmt::Display| {
        let seq = f.sequence;
        counts.fail(|| format!("{} message {seq}: {e}", topic(f)));
        false
    };
    for f in batch.frames.iter().skip(batch.warm_up) {
        let bytes = batch.bytes(f);
        let decoded = match f.source {
            Source::Lms111 => match run_input::decode_lms111(bytes, &mut scan) {
                Ok(()) => {
                    r.counts.lms111_scans += 1;
                    correct_range(cal, &mut scan);
                    if let Ok(cs) = monitor.process_scan_data(&scan) {
                        let overhead = cs
                            .points
                            .iter()
                            .filter(|p| is_overhead(p))
                            .map(|p| OverheadPoint {
                                y_m: p.y_m as f32,
                                h_m: p.z_m as f32,
                                beam: p.index as u16,
                            })
                            .collect();
                        r.sections.push(Section {
                            t_ns: f.t_ns,
                            chainage_m: None,
                            ground: cs.ground,
                            right: cs.right,
                            left: cs.left,
                            stripes: cs.stripes.clone(),
                            overhead,
                        });
                    }
                    true
                }
                Err(e) => undecodable(&mut r.counts, f, &e),
            },
            Source::Lms400 if needs.lms400 => match run_input::decode_lms400(bytes) {
                Ok(s) => {
                    r.counts.lms400_scans += 1;
                    let overhead = lms400_transform
                        .as_ref()
                        .map_or_else(Vec::new, |t| lms400_overhead(&s, &mut table, t));
                    if !overhead.is_empty() {
                        r.lms400.push(Section400 {
                            t_ns: f.t_ns,
                            chainage_m: None,
                            overhead,
                        });
                    }
                    true
                }
                Err(e) => undecodable(&mut r.counts, f, &e),
            },
            // Not needed: its time still bounds the run.
            Source::Lms400 => true,
            Source::Odometer => match odometer_reading::decode(bytes) {
                Some(reading) => {
                    r.counts.odometer_lines += 1;
                    r.odometer.push((f.t_ns, reading));
                    true
                }
                None => false,
            },
            Source::Imu => match run_input::decode_euler(bytes) {
                Some([_, _, yaw_deg]) => {
                    r.counts.imu_samples += 1;
                    r.yaw.push((f.t_ns, yaw_deg));
                    true
                }
                None => false,
            },
            Source::Events => match std::str::from_utf8(bytes) {
                Ok(json) => {
                    r.events.extend(SurveyEvent::parse(f.t_ns, json));
                    true
                }
                Err(_) => false,
            },
        };
        if decoded {
            r.first_t_ns.get_or_insert(f.t_ns);
            r.last_t_ns = Some(r.last_t_ns.map_or(f.t_ns, |t| t.max(f.t_ns)));
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::monitor::cartesian::{to_vehicle, PolarScan};

    #[test]
    fn the_beam_table_gives_algorithm_1_exactly() {
        let t = vehicle_from_scanner(&roadscan::monitor::cartesian::mounting_from_roll(
            -0.324, 2.2665, 0.0,
        ));
        let scan = Lms400Scan {
            distance_scaling: 1,
            start_angle_1e4deg: 550_000,
            angular_step_1e4deg: 2_500,
            format: roadscan::sensors::lms::Lms400Format::Distance,
            scan_frequency: 500,
            remission_scaling: 1,
            remission_start: 0,
            remission_end: 0,
            distances: (0..280).map(|i| 1_000 + 3 * i as u16).collect(),
            remissions: Vec::new(),
            trailer: vec![0; 16],
        };
        let mut table = BeamTable::default();
        let got = lms400_overhead(&scan, &mut table, &t);
        let ranges: Vec<f32> = scan
            .distances
            .iter()
            .map(|&d| (f64::from(d) / LMS400_DISTANCE_SCALING_PER_M) as f32)
            .collect();
        let mut pts = Vec::new();
        to_vehicle(
            &PolarScan {
                start_angle_deg: 55.0,
                step_deg: 0.25,
                ranges_m: &ranges,
                remission: &[],
            },
            &t,
            &mut pts,
        );
        let want: Vec<OverheadPoint> = pts
            .iter()
            .filter(|p| p.z_m > MIN_OVERHEAD_M)
            .map(|p| OverheadPoint {
                y_m: p.y_m as f32,
                h_m: p.z_m as f32,
                beam: p.index as u16,
            })
            .collect();
        assert!(!want.is_empty());
        assert_eq!(got, want);
    }
}
