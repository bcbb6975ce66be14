//! The raw echoes a range-bias calibration compares: every LMS111 overhead echo as the
//! scanner measured it (no spot correction, no range correction) and the LMS400 echoes taken
//! within a few milliseconds of it, both in the vehicle frame, with chainage from the
//! odometer. Memory stays bounded: LMS400 scans far in time from every LMS111 scan are
//! dropped as they are read.

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

use roadscan::monitor::cartesian::{to_vehicle, vehicle_from_scanner, PolarScan, ScanPoint};
use roadscan::run::schema::META_CALIBRATION;
use roadscan::sensors::lms::lms400::LMS400_DISTANCE_SCALING_PER_M;
use roadscan::sensors::odo::chainage;
use roadscan::sensors::odo::reading::OdometerReading;

use super::range_bias::{Beam, RefPoint};
use super::{Calibration, CalibrationChoice};
use crate::run_input::{self, Input, RunInputError};
use crate::survey::{chainage_at, is_overhead, MIN_OVERHEAD_M};

/// LMS400 scans within this time of an LMS111 scan are kept, ns (at 60 km/h, 4 ms is 7 cm;
/// the LMS400 scans every 2.7 ms).
pub const PAIR_WINDOW_NS: u64 = 4_000_000;

/// Beams and reference echoes of a run, chainage set; references sorted by chainage.
#[derive(Debug, Default, Clone)]
pub struct Echoes {
    pub beams: Vec<Beam>,
    pub refs: Vec<RefPoint>,
    /// Receive time of the first LMS111 scan, ns (UTC).
    pub first_t_ns: Option<u64>,
}

#[derive(Debug, Default)]
struct Pending {
    beams: Vec<(u64, Beam)>,
    refs: Vec<(u64, RefPoint)>,
    recent400: VecDeque<(u64, Vec<RefPoint>)>,
    last111_ns: Option<u64>,
    first111_ns: Option<u64>,
    odometer: Vec<(u64, OdometerReading)>,
    points: Vec<ScanPoint>,
    ranges: Vec<f32>,
}

/// Reads the echoes of the run at `path`, its calibration (the mounts and the odometer
/// scale; a range-bias table in it is not applied) chosen by `choice` as for every analysis.
pub fn collect_echoes(path: &Path, choice: &CalibrationChoice) -> Result<Echoes, RunInputError> {
    let mut run_flat: Option<BTreeMap<String, String>> = None;
    let mut cal: Option<Calibration> = None;
    let mut failed: Option<RunInputError> = None;
    let mut p = Pending::default();
    run_input::read(path, |input| {
        if failed.is_some() {
            return;
        }
        if let Input::Metadata { name, metadata } = &input {
            if *name == META_CALIBRATION && cal.is_none() {
                run_flat = Some((*metadata).clone());
            }
            return;
        }
        let cal = match cal {
            Some(c) => c,
            None => match choice.resolve(path, run_flat.as_ref()) {
                Ok(c) => *cal.insert(c),
                Err(e) => {
                    failed = Some(RunInputError::Calibration(Box::new(e)));
                    return;
                }
            },
        };
        push(&mut p, &cal, input);
    })?;
    if let Some(e) = failed {
        return Err(e);
    }
    let ticks_per_m = cal.map_or(f64::NAN, |c| c.ticks_per_m);
    Ok(finish(p, ticks_per_m))
}

fn push(p: &mut Pending, cal: &Calibration, input: Input<'_>) {
    let t111 = vehicle_from_scanner(&cal.lms111);
    let t400 = cal.lms400.map(|m| vehicle_from_scanner(&m));
    let (oy, oz) = t111.origin();
    match input {
        Input::Lms111 { t_ns, scan } => {
            let Some(dist) = scan.channel_16bit(b"DIST1") else {
                return;
            };
            p.ranges.clear();
            p.ranges.extend(
                (0..dist.values.len()).map(|i| (dist.scaled(i).unwrap_or(0.0) / 1000.0) as f32),
            );
            let polar = PolarScan {
                start_angle_deg: dist.start_angle_deg(),
                step_deg: dist.angular_step_deg(),
                ranges_m: &p.ranges,
                remission: &[],
            };
            to_vehicle(&polar, &t111, &mut p.points);
            for q in p.points.iter().filter(|q| is_overhead(q)) {
                p.beams.push((
                    t_ns,
                    Beam {
                        s_m: f64::NAN,
                        device_deg: dist.angle_deg(q.index as usize),
                        origin_y_m: oy,
                        origin_z_m: oz,
                        y_m: q.y_m,
                        z_m: q.z_m,
                    },
                ));
            }
            p.first111_ns.get_or_insert(t_ns);
            p.last111_ns = Some(t_ns);
            while let Some((t, pts)) = p.recent400.pop_front() {
                if t_ns.abs_diff(t) <= PAIR_WINDOW_NS {
                    p.refs.extend(pts.into_iter().map(|r| (t, r)));
                }
            }
        }
        Input::Lms400 { t_ns, scan } => {
            let Some(t400) = &t400 else {
                return;
            };
            p.ranges.clear();
            let scale = f64::from(scan.distance_scaling) / LMS400_DISTANCE_SCALING_PER_M;
            p.ranges.extend(
                scan.distances
                    .iter()
                    .map(|&d| (f64::from(d) * scale) as f32),
            );
            let polar = PolarScan {
                start_angle_deg: f64::from(scan.start_angle_1e4deg) / 1e4,
                step_deg: f64::from(scan.angular_step_1e4deg) / 1e4,
                ranges_m: &p.ranges,
                remission: &[],
            };
            to_vehicle(&polar, t400, &mut p.points);
            let pts: Vec<RefPoint> = p
                .points
                .iter()
                .filter(|q| q.z_m > MIN_OVERHEAD_M)
                .map(|q| RefPoint {
                    s_m: f64::NAN,
                    y_m: q.y_m,
                    z_m: q.z_m,
                })
                .collect();
            if pts.is_empty() {
                return;
            }
            if p.last111_ns
                .is_some_and(|t| t_ns.abs_diff(t) <= PAIR_WINDOW_NS)
            {
                p.refs.extend(pts.into_iter().map(|r| (t_ns, r)));
            } else {
                while p
                    .recent400
                    .front()
                    .is_some_and(|(t, _)| t_ns.saturating_sub(*t) > PAIR_WINDOW_NS)
                {
                    p.recent400.pop_front();
                }
                p.recent400.push_back((t_ns, pts));
            }
        }
        Input::Odometer { t_ns, reading } => p.odometer.push((t_ns, reading)),
        Input::Imu { .. } | Input::Event { .. } | Input::Metadata { .. } => {}
    }
}

fn finish(p: Pending, ticks_per_m: f64) -> Echoes {
    let odo = chainage::track(&p.odometer, ticks_per_m, 0.0)
        .unwrap_or_default()
        .points;
    let beams = p
        .beams
        .into_iter()
        .filter_map(|(t, b)| {
            Some(Beam {
                s_m: chainage_at(&odo, t)?,
                ..b
            })
        })
        .collect();
    let mut refs: Vec<RefPoint> = p
        .refs
        .into_iter()
        .filter_map(|(t, r)| {
            Some(RefPoint {
                s_m: chainage_at(&odo, t)?,
                ..r
            })
        })
        .collect();
    refs.sort_by(|a, b| a.s_m.total_cmp(&b.s_m));
    Echoes {
        beams,
        refs,
        first_t_ns: p.first111_ns,
    }
}
