//! Ground truth of an emulated run, computed from the scene geometry alone (never from the
//! emulated scans): clearance per structure and lane, the cross-section by chainage, the
//! surface markings, IRI of the true wheel-path profiles, and the true trajectory at 100 Hz.
//! Schema: `samples/scenes/truth.schema.json`; keys documented in `samples/scenes/README.md`.

use serde::Serialize;

use super::scene::markings::MarkingKind;
use super::scene::structures::{Structure, StructureKind};
use super::sensors::gps::geodetic_from_enu;
use super::sensors::lms::{cast_beam_ray, Device, Ripple};
use super::sensors::Schedule;
use super::world::WorldModel;
use crate::iri::{hri, simulate, IriConfig};

/// Schema identifier written into every truth file.
pub const SCHEMA: &str = "roadscan-sim-truth/1";
/// Trajectory rate of the truth, Hz.
pub const TRAJECTORY_HZ: f64 = 100.0;
/// Clearance search grid: along the road, m, and across, m (feature centres and edges are
/// searched exactly in addition, so the grid only has to catch smooth minima).
pub const CLEARANCE_STEP_S_M: f64 = 0.2;
pub const CLEARANCE_STEP_U_M: f64 = 0.01;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneClearance {
    /// Numbered from the left, from 1.
    pub lane: u32,
    pub min_clearance_m: f64,
    /// From the structure's entrance, m.
    pub chainage_m: f64,
    pub offset_from_left_border_m: f64,
    pub vehicle_lane: bool,
    /// Stretches `[from, to]` of chainage from the entrance, m, where the lane's true
    /// clearance (its minimum across the lane in that cross-section) is within
    /// [`EQUAL_MINIMA_M`] of the lane's minimum, in chainage order; the reported `chainage_m`
    /// lies in one. A flat soffit or a cambered deck has a long one, identical cross beams
    /// one each: "the" chainage of the minimum is then anywhere in them.
    pub equal_minima_m: Vec<[f64; 2]>,
    /// Some beam of this run (either scanner, at the times and angles it was emulated,
    /// within its reach for the surface's remission and incidence) met the lane's
    /// structure within [`IN_VIEW_M`] of the lane's minimum clearance: the minimum was in
    /// view, not in a blind sector, beyond reach or between two scans.
    pub minimum_in_view: bool,
}

/// A beam hit counts as seeing a lane's minimum within this of it, m.
pub const IN_VIEW_M: f64 = 0.005;

/// Clearances within this of a lane's minimum equal it (`equal_minima_m`), m: below the
/// LMS400's 3 mm σ, so no survey can tell them apart.
pub const EQUAL_MINIMA_M: f64 = 0.002;

/// The stretches of `per_s` (`(chainage, clearance)`, chainage increasing) whose clearance
/// is within `within_m` of `min_m`: neighbouring samples that both are, one stretch.
pub fn stretches_within(per_s: &[(f64, f64)], min_m: f64, within_m: f64) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut open = false;
    for &(s, c) in per_s {
        if c <= min_m + within_m {
            match out.last_mut() {
                Some(last) if open => last[1] = s,
                _ => out.push([s, s]),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureTruth {
    pub name: String,
    pub kind: StructureKind,
    /// Entrance chainage on the route, m.
    pub from_m: f64,
    pub length_m: f64,
    /// Clearance on the signs before it, m, if the scene states one.
    pub marked_clearance_m: Option<f64>,
    pub lanes: Vec<LaneClearance>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineTruth {
    pub centre_m: f64,
    pub width_m: f64,
    pub style: super::scene::cross_section::LineStyle,
    pub remission: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurbTruth {
    pub face_m: f64,
    pub height_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionTruth {
    pub from_m: f64,
    pub to_m: f64,
    pub lane_count: u32,
    /// `[from, to]` offsets of each lane from the left border, m.
    pub lanes: Vec<[f64; 2]>,
    pub lines: Vec<LineTruth>,
    pub curbs: Vec<CurbTruth>,
    pub right_border_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkingTruth {
    pub name: String,
    pub kind: MarkingKind,
    pub text: String,
    pub fade: f64,
    pub remission: f64,
    pub from_m: f64,
    pub to_m: f64,
    pub offset_from_m: f64,
    pub offset_to_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IriSegment {
    pub from_m: f64,
    pub to_m: f64,
    pub iri_m_per_km: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelPathIri {
    /// Offset of the path from the left border at the start, m.
    pub offset_m: f64,
    pub iri_m_per_km: f64,
    pub per_10m: Vec<IriSegment>,
    pub per_100m: Vec<IriSegment>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IriTruth {
    pub interval_m: f64,
    pub left: WheelPathIri,
    pub right: WheelPathIri,
    /// HRI: the IRI of the two paths' point-by-point mean profile.
    pub hri_m_per_km: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseTruth {
    pub t_ns: u64,
    pub chainage_m: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub height_m: f64,
    pub east_m: f64,
    pub north_m: f64,
    pub up_m: f64,
    pub velocity_enu_mps: [f64; 3],
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

/// Name of the range-bias model in the truth: `amplitude · sin(2θ + phase)` over the device
/// beam angle θ, added to the true range.
pub const RANGE_BIAS_MODEL: &str = "a_sin_2theta_plus_phi";

/// A scanner unit's true systematic range error, as emulated in this run (after
/// `noise_scale`). For tests of calibrations only: a real run has no such truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeBiasTruth {
    pub model: &'static str,
    pub amplitude_mm: f64,
    pub phase_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScannerTruth {
    pub serial_number: u32,
    pub range_bias: RangeBiasTruth,
}

/// The emulated scanners' true errors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorsTruth {
    pub lms111: ScannerTruth,
    pub lms400: ScannerTruth,
}

impl SensorsTruth {
    fn of(m: &WorldModel) -> SensorsTruth {
        let k = m.settings.noise_scale;
        let unit = |device: Device, systematic_mm: f64| {
            let r = Ripple::of_unit(device, systematic_mm);
            ScannerTruth {
                serial_number: device.serial_number(),
                range_bias: RangeBiasTruth {
                    model: RANGE_BIAS_MODEL,
                    amplitude_mm: k * r.amplitude_m * 1000.0,
                    phase_rad: r.phase_rad,
                },
            }
        };
        SensorsTruth {
            lms111: unit(Device::Lms111, m.settings.lms111.systematic_mm),
            lms400: unit(Device::Lms400, m.settings.lms400.systematic_mm),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutageTruth {
    pub from_m: f64,
    pub to_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    pub schema: &'static str,
    pub scene: String,
    pub seed: u64,
    pub start_utc: String,
    pub duration_s: f64,
    pub route_length_m: f64,
    pub vehicle_lane: u32,
    pub structures: Vec<StructureTruth>,
    pub sections: Vec<SectionTruth>,
    pub markings: Vec<MarkingTruth>,
    pub iri: Option<IriTruth>,
    /// Chainage ranges without GPS fix (outage zones and tunnels).
    pub gps_outages: Vec<OutageTruth>,
    pub trajectory: Vec<PoseTruth>,
    /// The scanners' true range errors (tests of calibrations only).
    pub sensors: SensorsTruth,
    /// The emulated camera (scenes with a `[camera]`): intrinsics, mount, pose per frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<super::camera::CameraTruth>,
}

impl Truth {
    pub fn compute(m: &WorldModel) -> Truth {
        let scene = &m.scene;
        let structures = scene
            .structures
            .iter()
            .map(|st| structure_truth(m, st))
            .collect();
        let len = scene.length_m();
        let sections = scene
            .cross_section
            .iter()
            .enumerate()
            .map(|(i, cs)| {
                let l = cs.layout();
                let to_m = scene.cross_section.get(i + 1).map_or(len, |n| n.from_m);
                SectionTruth {
                    from_m: cs.from_m,
                    to_m,
                    lane_count: cs.lanes,
                    lanes: l.lanes.iter().map(|&(a, b)| [a, b]).collect(),
                    lines: l
                        .lines
                        .iter()
                        .map(|x| LineTruth {
                            centre_m: x.centre_m,
                            width_m: x.width_m,
                            style: x.style,
                            remission: cs.line_remission(),
                        })
                        .collect(),
                    curbs: l
                        .curbs
                        .iter()
                        .map(|c| CurbTruth {
                            face_m: c.face_m,
                            height_m: c.height_m,
                        })
                        .collect(),
                    right_border_m: l.right_border_m,
                }
            })
            .collect();
        let markings = scene
            .markings
            .iter()
            .map(|mk| {
                let (s0, s1, u0, u1) = mk.bounds();
                MarkingTruth {
                    name: mk.name.clone(),
                    kind: mk.kind,
                    text: mk.text.clone(),
                    fade: mk.fade,
                    remission: mk.effective_remission(),
                    from_m: s0,
                    to_m: s1,
                    offset_from_m: u0,
                    offset_to_m: u1,
                }
            })
            .collect();
        let mut gps_outages: Vec<OutageTruth> = scene
            .gps_outages
            .iter()
            .map(|o| OutageTruth {
                from_m: o.from_m,
                to_m: o.to_m,
            })
            .collect();
        gps_outages.extend(
            scene
                .structures
                .iter()
                .filter(|s| s.kind == StructureKind::Tunnel)
                .map(|s| OutageTruth {
                    from_m: s.from_m,
                    to_m: s.from_m + s.length_m,
                }),
        );
        Truth {
            schema: SCHEMA,
            scene: scene.name.clone(),
            seed: m.seed,
            start_utc: scene.start_utc.clone(),
            duration_s: m.duration_s(),
            route_length_m: len,
            vehicle_lane: scene.vehicle.lane,
            structures,
            sections,
            markings,
            iri: iri_truth(m),
            gps_outages,
            trajectory: trajectory(m),
            sensors: SensorsTruth::of(m),
            camera: scene
                .camera
                .as_ref()
                .map(|c| super::camera::camera_truth(m, c)),
        }
    }
}

/// Minimum clearance of each lane under `st`, by dense sampling of the geometry.
pub fn structure_truth(m: &WorldModel, st: &Structure) -> StructureTruth {
    let scene = &m.scene;
    let layout = scene.section_at(st.from_m + st.length_m / 2.0).layout();
    let mut ss: Vec<f64> = (0..=(st.length_m / CLEARANCE_STEP_S_M).floor() as usize)
        .map(|k| k as f64 * CLEARANCE_STEP_S_M)
        .collect();
    ss.extend(st.candidate_chainages());
    ss.sort_by(f64::total_cmp);
    ss.dedup();
    let lanes = layout
        .lanes
        .iter()
        .enumerate()
        .map(|(i, &(a, b))| {
            let mut us: Vec<f64> = (0..=((b - a) / CLEARANCE_STEP_U_M).round() as usize)
                .map(|k| (a + k as f64 * CLEARANCE_STEP_U_M).min(b))
                .collect();
            us.extend(st.candidate_offsets(a, b));
            us.sort_by(f64::total_cmp);
            us.dedup();
            let mut best = (f64::INFINITY, 0.0, a);
            let mut per_s: Vec<(f64, f64)> = Vec::with_capacity(ss.len());
            for &s in &ss {
                let (ul, ur) = m.ground.path_offsets(scene, st.from_m + s);
                let mut lowest = f64::INFINITY;
                for &u in &us {
                    if let Some(z) = st.underside(s, u) {
                        let c = z - m.ground.z_between_m(st.from_m + s, u, ul, ur);
                        lowest = lowest.min(c);
                        if c < best.0 {
                            best = (c, s, u);
                        }
                    }
                }
                per_s.push((s, lowest));
            }
            let lane = i as u32 + 1;
            LaneClearance {
                lane,
                min_clearance_m: best.0,
                chainage_m: best.1,
                offset_from_left_border_m: best.2,
                vehicle_lane: lane == scene.vehicle.lane,
                equal_minima_m: stretches_within(&per_s, best.0, EQUAL_MINIMA_M),
                minimum_in_view: false,
            }
        })
        .collect::<Vec<LaneClearance>>();
    let mut lanes = lanes;
    let minima: Vec<f64> = lanes.iter().map(|l| l.min_clearance_m).collect();
    for (l, seen) in lanes
        .iter_mut()
        .zip(minima_in_view(m, st, &layout.lanes, &minima))
    {
        l.minimum_in_view = seen;
    }
    StructureTruth {
        name: st.name.clone(),
        kind: st.kind,
        from_m: st.from_m,
        length_m: st.length_m,
        marked_clearance_m: st.marked_clearance_m,
        lanes,
    }
}

/// Per lane (`lanes`: `(from, to)` offsets, `minima` their minimum clearances), whether a
/// beam of the run met the structure within [`IN_VIEW_M`] of the minimum: every scan of each
/// enabled scanner replayed at its emulated time (the run's own schedule, noise-free rays
/// through the same beam model and reach limit), hits on the structure's underside kept.
fn minima_in_view(
    m: &WorldModel,
    st: &Structure,
    lanes: &[(f64, f64)],
    minima: &[f64],
) -> Vec<bool> {
    let mut seen = vec![false; lanes.len()];
    let end_ns = (m.duration_s() * 1e9) as u64;
    let (s0, s1) = (st.from_m, st.from_m + st.length_m);
    for sc in [m.settings.lms111, m.settings.lms400] {
        if !sc.enabled || sc.rate_hz <= 0.0 || sc.step_deg <= 0.0 {
            continue;
        }
        let beams = ((sc.stop_deg - sc.start_deg) / sc.step_deg).round() as usize + 1;
        let mut sched = Schedule::new(sc.rate_hz);
        loop {
            let t_ns = sched.next_ns();
            sched.k += 1;
            if t_ns > end_ns {
                break;
            }
            let t_s = t_ns as f64 * 1e-9;
            let s_m = m.trajectory.at(t_s).s_m;
            if !(s0..=s1).contains(&s_m) {
                continue;
            }
            let (_, slice, origin, rotation) = m.scanner_view(t_s, &sc);
            let (ul, ur) = m.ground.path_offsets(&m.scene, s_m);
            for i in 0..beams {
                let a = rotation + sc.start_deg + i as f64 * sc.step_deg;
                if a.to_radians().sin() <= 0.0 {
                    continue;
                }
                let Some((range, _, ray)) = cast_beam_ray(&slice, origin, a, &sc) else {
                    continue;
                };
                let (sin, cos) = ray.to_radians().sin_cos();
                let (u, z) = (origin.y_m + range * cos, origin.z_m + range * sin);
                let Some(under) = st.underside(s_m - s0, u) else {
                    continue;
                };
                // The structure, not a wall or the road.
                if (z - under).abs() > 0.01 {
                    continue;
                }
                let c = z - m.ground.z_between_m(s_m, u, ul, ur);
                for (k, &(a_u, b_u)) in lanes.iter().enumerate() {
                    if (a_u..=b_u).contains(&u)
                        && minima.get(k).is_some_and(|&mk| c <= mk + IN_VIEW_M)
                    {
                        if let Some(f) = seen.get_mut(k) {
                            *f = true;
                        }
                    }
                }
            }
        }
    }
    seen
}

fn iri_truth(m: &WorldModel) -> Option<IriTruth> {
    let p = &m.ground.paths;
    let end = m.scene.length_m();
    let (ul, ur) = m.ground.path_offsets(&m.scene, 0.0);
    let path = |heights: &[f64], offset_m| -> Option<WheelPathIri> {
        let run = simulate(heights, p.interval_m, &IriConfig::default()).ok()?;
        let seg = |len| -> Option<Vec<IriSegment>> {
            Some(
                run.segments(len, 0.0, end)
                    .ok()?
                    .into_iter()
                    .map(|s| IriSegment {
                        from_m: s.start_m,
                        to_m: s.end_m,
                        iri_m_per_km: s.iri_m_per_km,
                    })
                    .collect(),
            )
        };
        Some(WheelPathIri {
            offset_m,
            iri_m_per_km: run.iri_m_per_km(),
            per_10m: seg(10.0)?,
            per_100m: seg(100.0)?,
        })
    };
    Some(IriTruth {
        interval_m: p.interval_m,
        left: path(&p.left_mm, ul)?,
        right: path(&p.right_mm, ur)?,
        hri_m_per_km: hri(&p.left_mm, &p.right_mm, p.interval_m, &IriConfig::default())
            .ok()?
            .iri_m_per_km(),
    })
}

fn trajectory(m: &WorldModel) -> Vec<PoseTruth> {
    let n = (m.duration_s() * TRAJECTORY_HZ).floor() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 / TRAJECTORY_HZ;
            let st = m.trajectory.at(t);
            let (lat, lon, h) = geodetic_from_enu(&m.scene.origin, st.position_enu_m);
            let [e, n_, u] = st.position_enu_m;
            PoseTruth {
                t_ns: m.t0_ns + (t * 1e9).round() as u64,
                chainage_m: st.s_m,
                lat_deg: lat,
                lon_deg: lon,
                height_m: h,
                east_m: e,
                north_m: n_,
                up_m: u,
                velocity_enu_mps: st.velocity_enu_mps,
                roll_deg: st.roll_rad.to_degrees(),
                pitch_deg: st.pitch_rad.to_degrees(),
                yaw_deg: super::vehicle::wrap(st.yaw_rad).to_degrees(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_minima_are_the_stretches_within_the_margin() {
        // A flat stretch 2–3 m, a single beam at 6 m, a rise in between.
        let per_s = [
            (0.0, 5.10),
            (2.0, 5.001),
            (2.5, 5.000),
            (3.0, 5.0015),
            (4.0, 5.05),
            (6.0, 5.0018),
            (7.0, f64::INFINITY),
        ];
        assert_eq!(
            stretches_within(&per_s, 5.0, EQUAL_MINIMA_M),
            vec![[2.0, 3.0], [6.0, 6.0]]
        );
        assert!(stretches_within(&[], 5.0, 0.002).is_empty());
    }
}
