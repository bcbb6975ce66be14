//! One pass over a run: every LMS111 scan through the road monitor, every LMS400 scan to the
//! vehicle frame, chainage from the odometer; the per-scan results the analyses share.
//!
//! Heights are above the vehicle frame's `z = 0`: the road under the vehicle at the
//! calibrated mounting height. The scan plane is perpendicular to the direction of travel,
//! so for a vehicle sitting on the road this is the distance perpendicular to the road. The
//! per-scan ground fit gives boundaries, lines and lanes; it is not the height reference,
//! because beam divergence and the scanner's angle-dependent range error bias its level by
//! centimetres at the grazing angles where the LMS111 sees the road.

use std::path::Path;

use rayon::prelude::*;
use roadscan::monitor::curbs::Boundary;
use roadscan::monitor::ground::Ground;
use roadscan::monitor::ScoredStripe;
use roadscan::run::schema::{Event, EventKind};
use roadscan::sensors::odo::chainage::{self, ChainageBreak, MAX_SPEED_MPS, TIMING_SLACK_S};
use roadscan::sensors::odo::reading::OdometerReading;
use roadscan::survey::LaneSetting;
use serde::Serialize;

use crate::calibration::CalibrationChoice;
use crate::lms400_echoes::Echoes400;
use crate::reduce::{self, Batch, Needs, Reduced};
use crate::run_input::{self, InputSummary, RawItem, RunInputError, Source};

pub use crate::calibration::{Calibration, ScannerErrors};

/// Lowest height that counts as overhead structure, m (a 4.3 m truck clears with margin
/// below; nothing on a road is posted lower than 3 m).
pub const MIN_OVERHEAD_M: f64 = 3.0;

/// Whether an LMS111 point is an overhead echo: above [`MIN_OVERHEAD_M`] on a beam pointing
/// upwards (vehicle direction below 180°, not a wall or kerb seen below the horizontal).
pub fn is_overhead(p: &roadscan::monitor::cartesian::ScanPoint) -> bool {
    p.z_m > MIN_OVERHEAD_M && p.direction_deg < 180.0
}

/// An overhead echo in the vehicle frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverheadPoint {
    pub y_m: f32,
    /// Height above the road, m.
    pub h_m: f32,
    /// Beam index in its scan (consecutive beams are neighbours).
    pub beam: u16,
}

/// The top of a raised median or island beyond the right boundary, as one scan saw it: its
/// returns at the face's height running away from the face, then road-level returns beyond
/// (a footpath has none: it runs on, or rises to a wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaisedTop {
    /// Farthest return on the top, vehicle y, m.
    pub far_y_m: f64,
    /// Lateral spacing of the top's last two returns, m: the far edge lies within about this
    /// beyond `far_y_m` (on average half of it).
    pub spacing_m: f64,
}

/// A return on a median's top is within this of the face's height, m (2σ of the LMS111's
/// 12 mm [datasheet] plus the top's crossfall over a metre or two).
const TOP_SLACK_M: f64 = 0.04;
/// Road-level beyond a median: within this of the road line, m (2σ of 12 mm).
const ROAD_LEVEL_M: f64 = 0.025;

/// [`RaisedTop`] beyond `right` in `points` (vehicle frame, beam order), when there is one.
pub fn raised_top(
    points: &[roadscan::monitor::cartesian::ScanPoint],
    ground: &Ground,
    right: &Boundary,
) -> Option<RaisedTop> {
    let mut beyond: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.y_m < right.y_m - 0.02 && p.z_m < 2.0)
        .map(|p| (p.y_m, ground.line.signed_distance(p.y_m, p.z_m)))
        .collect();
    // Nearest the face first.
    beyond.sort_by(|a, b| b.0.total_cmp(&a.0));
    let on_top = |h: f64| (h - right.height_m).abs() < TOP_SLACK_M;
    let start = beyond.iter().position(|&(_, h)| on_top(h))?;
    let run = beyond[start..]
        .iter()
        .take_while(|&&(_, h)| on_top(h))
        .count();
    let top = &beyond[start..start + run];
    let next = beyond.get(start + run)?;
    // Road level right after the top: a median with a carriageway beyond.
    if next.1.abs() >= ROAD_LEVEL_M || run < 2 {
        return None;
    }
    let (far, before) = (top[run - 1].0, top[run - 2].0);
    Some(RaisedTop {
        far_y_m: far,
        spacing_m: before - far,
    })
}

/// One LMS111 scan reduced.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub t_ns: u64,
    /// From the odometer, m; `None` before the first odometer line.
    pub chainage_m: Option<f64>,
    pub ground: Option<Ground>,
    pub right: Option<Boundary>,
    pub left: Option<Boundary>,
    pub stripes: Vec<ScoredStripe>,
    pub overhead: Vec<OverheadPoint>,
    /// A raised median's top beyond the right boundary ([`raised_top`]).
    pub right_top: Option<RaisedTop>,
}

/// One LMS400 scan reduced (only scans with overhead echoes are kept).
#[derive(Debug, Clone, PartialEq)]
pub struct Section400 {
    pub t_ns: u64,
    pub chainage_m: Option<f64>,
    /// Kept compactly: [`Echoes400::points`] gives them in the vehicle frame.
    pub overhead: Echoes400,
}

/// The run, reduced.
#[derive(Debug, Clone)]
pub struct Survey {
    pub calibration: Calibration,
    pub sections: Vec<Section>,
    pub lms400: Vec<Section400>,
    /// `(t_ns, cumulative distance m)` from the odometer.
    pub odometer: Vec<(u64, f64)>,
    /// Where the odometer's count reset or jumped impossibly: the chainage carries on
    /// across, but what lies on either side is not one stretch of road (structures and
    /// inventory stretches split there).
    pub odometer_breaks: Vec<ChainageBreak>,
    /// `(t_ns, yaw °)` from the IMU (ENU, counter-clockwise from east).
    pub yaw: Vec<(u64, f64)>,
    /// The run's `/events` records in file order, chainage filled in.
    pub events: Vec<SurveyEvent>,
    /// The crew's lane setting: the run's `roadscan.route` (`[run] vehicle_lane`, `lanes` of
    /// the survey file), under the workbench's `--vehicle-lane` / `--lanes`.
    pub lane_setting: LaneSetting,
    pub duration_s: f64,
    pub input: InputSummary,
}

/// An event of the run's `/events` channel (operator marks, alarms, gaps, …).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurveyEvent {
    /// Log time, ns.
    pub t_ns: u64,
    /// Chainage on the survey's odometer at `t_ns`; the recorder's own stamp where the
    /// odometer does not reach; `None` without either.
    pub chainage_m: Option<f64>,
    pub kind: EventKind,
    /// Operator's machine label (`bridge_start`, `lane_change`, `note`).
    pub label: Option<String>,
    /// Operator's text (a structure's name, a note).
    pub text: String,
    /// The chainage the recorder stamped (its odometer distance since it started), m.
    pub recorded_chainage_m: Option<f64>,
}

impl Survey {
    /// Whether an odometer break lies in `(t_a_ns, t_b_ns]`: sections on either side are
    /// not one stretch of road.
    pub fn break_between(&self, t_a_ns: u64, t_b_ns: u64) -> bool {
        let (lo, hi) = (t_a_ns.min(t_b_ns), t_a_ns.max(t_b_ns));
        let k = self.odometer_breaks.partition_point(|b| b.t_ns <= lo);
        self.odometer_breaks.get(k).is_some_and(|b| b.t_ns <= hi)
    }
}

impl SurveyEvent {
    /// One `/events` record; `None` when it is not an event (the record stays in the run).
    pub fn parse(t_ns: u64, json: &str) -> Option<Self> {
        let e: Event = serde_json::from_str(json).ok()?;
        Some(Self {
            t_ns,
            chainage_m: None,
            kind: e.kind,
            label: e.label,
            text: e.text,
            recorded_chainage_m: e.chainage_m,
        })
    }
}

/// LMS111 scans per batch: 20 s at 50 Hz, so the replayed warm-up
/// ([`reduce::WARM_UP_SCANS`]) costs a few per cent.
pub const BATCH_SCANS: usize = 1000;
/// A batch closes at this many bytes of messages whatever its scans (LMS400-heavy runs).
const MAX_BATCH_BYTES: usize = 32 << 20;

/// How [`collect_with`] reads a run.
#[derive(Clone, Copy)]
pub struct CollectOptions<'a> {
    pub needs: Needs,
    /// LMS111 scans per batch, the unit of parallel work; results do not depend on the
    /// number of threads, only (through the monitor's warm-up) on this.
    pub batch_scans: usize,
    /// Called after each group of batches with the number of the run's messages reduced so far.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
    /// A run whose LMS111 channel holds no message at all (a roughness-only survey) is read,
    /// with no sections, rather than refused: for callers that have more than the LMS111's
    /// analyses to give. Scans that fail to decode are an error all the same.
    pub lms111_optional: bool,
}

impl Default for CollectOptions<'_> {
    fn default() -> Self {
        Self {
            needs: Needs::default(),
            batch_scans: BATCH_SCANS,
            progress: None,
            lms111_optional: false,
        }
    }
}

/// Joins reduced batches in file order.
struct Join {
    sections: Vec<Section>,
    lms400: Vec<Section400>,
    odometer: Vec<(u64, OdometerReading)>,
    yaw: Vec<(u64, f64)>,
    events: Vec<SurveyEvent>,
    counts: InputSummary,
    first_t_ns: Option<u64>,
    last_t_ns: Option<u64>,
}

impl Join {
    fn new() -> Self {
        Self {
            sections: Vec::new(),
            lms400: Vec::new(),
            odometer: Vec::new(),
            yaw: Vec::new(),
            events: Vec::new(),
            counts: InputSummary::default(),
            first_t_ns: None,
            last_t_ns: None,
        }
    }

    fn add(&mut self, r: Reduced) {
        self.sections.extend(r.sections);
        self.lms400.extend(r.lms400);
        self.yaw.extend(r.yaw);
        self.events.extend(r.events);
        self.counts.absorb(&r.counts);
        self.odometer.extend(r.odometer);
        if self.first_t_ns.is_none() {
            self.first_t_ns = r.first_t_ns;
        }
        self.last_t_ns = self.last_t_ns.max(r.last_t_ns);
    }

    fn finish(
        mut self,
        cal: Calibration,
        lane_setting: LaneSetting,
        mut input: InputSummary,
    ) -> Survey {
        let track = chainage::track(&self.odometer, cal.ticks_per_m, 0.0).unwrap_or_default();
        for s in &mut self.sections {
            s.chainage_m = chainage_at(&track.points, s.t_ns);
        }
        for s in &mut self.lms400 {
            s.chainage_m = chainage_at(&track.points, s.t_ns);
        }
        input.absorb(&self.counts);
        let duration_s = match (self.first_t_ns, self.last_t_ns) {
            (Some(a), Some(b)) => b.saturating_sub(a) as f64 * 1e-9,
            _ => 0.0,
        };
        // The recorder's own stamp where the odometer does not reach, if a vehicle could
        // have travelled that far in the run (an old recorder read counter resets as wraps).
        let possible_m = MAX_SPEED_MPS * (duration_s + TIMING_SLACK_S);
        for e in &mut self.events {
            let recorded = e
                .recorded_chainage_m
                .filter(|c| (0.0..=possible_m).contains(c));
            e.chainage_m = chainage_at(&track.points, e.t_ns).or(recorded);
        }
        Survey {
            calibration: cal,
            sections: self.sections,
            lms400: self.lms400,
            odometer: track.points,
            odometer_breaks: track.breaks,
            yaw: self.yaw,
            events: self.events,
            lane_setting,
            duration_s,
            input,
        }
    }
}

/// Chainage at `t_ns`, linear between odometer lines; `None` outside them.
pub fn chainage_at(odo: &[(u64, f64)], t_ns: u64) -> Option<f64> {
    let k = odo.partition_point(|&(t, _)| t <= t_ns);
    let (a, b) = (odo.get(k.checked_sub(1)?)?, odo.get(k).or(odo.last())?);
    if b.0 == a.0 {
        return Some(a.1);
    }
    let f = (t_ns.saturating_sub(a.0)) as f64 / (b.0 - a.0) as f64;
    Some(a.1 + f.min(1.0) * (b.1 - a.1))
}

/// Reads and reduces the run at `path` with a fixed calibration (whatever the run says).
pub fn collect(path: &Path, cal: Calibration) -> Result<Survey, RunInputError> {
    collect_with(path, cal, &CollectOptions::default())
}

/// [`collect`], reading only what `options` asks for.
pub fn collect_with(
    path: &Path,
    cal: Calibration,
    options: &CollectOptions<'_>,
) -> Result<Survey, RunInputError> {
    collect_inner(path, CalibrationSource::Fixed(Box::new(cal)), options)
}

/// Reads and reduces the run at `path`, its calibration chosen by `choice` from the run's
/// `roadscan.calibration` metadata (written before the first message by the recorder and the
/// emulator) or a survey file (`CalibrationChoice::resolve`).
pub fn collect_run(path: &Path, choice: &CalibrationChoice) -> Result<Survey, RunInputError> {
    collect_run_with(path, choice, &CollectOptions::default())
}

/// [`collect_run`], reading only what `options` asks for.
pub fn collect_run_with(
    path: &Path,
    choice: &CalibrationChoice,
    options: &CollectOptions<'_>,
) -> Result<Survey, RunInputError> {
    collect_inner(path, CalibrationSource::Choice(choice), options)
}

/// The road's left shoulder from the run's `roadscan.route` (`left_shoulder_m`), over the
/// calibration's default; a malformed entry is warned about and left out.
fn route_shoulder(
    path: &Path,
    route: Option<&std::collections::BTreeMap<String, String>>,
) -> Option<f64> {
    let v = route?.get(roadscan::survey::ROUTE_LEFT_SHOULDER)?;
    match v.trim().parse::<f64>() {
        Ok(m) if (0.0..=10.0).contains(&m) => Some(m),
        _ => {
            tracing::warn!(
                "{}: roadscan.route {}: expected metres 0…10, got {v:?}: not used",
                path.display(),
                roadscan::survey::ROUTE_LEFT_SHOULDER
            );
            None
        }
    }
}

/// Where a collection's calibration comes from.
#[derive(Clone)]
enum CalibrationSource<'a> {
    /// Boxed: the calibration carries the range-bias table.
    Fixed(Box<Calibration>),
    /// Resolved at the first message, from the metadata read before it.
    Choice(&'a CalibrationChoice),
}

impl CalibrationSource<'_> {
    /// The lane setting of the run whose `roadscan.route` is `route`, under the choice's
    /// overrides. A malformed entry is warned about and left out (the rest of the run is
    /// still good).
    fn lane_setting(
        &self,
        path: &Path,
        route: Option<&std::collections::BTreeMap<String, String>>,
    ) -> LaneSetting {
        let recorded = match route.map(LaneSetting::from_metadata) {
            Some(Ok(s)) => s,
            Some(Err(e)) => {
                tracing::warn!("{}: {e}: not used", path.display());
                LaneSetting::default()
            }
            None => LaneSetting::default(),
        };
        match self {
            CalibrationSource::Fixed(_) => recorded,
            CalibrationSource::Choice(choice) => recorded.overridden_by(choice.lanes),
        }
    }

    fn resolve(
        &self,
        path: &Path,
        run_flat: Option<&std::collections::BTreeMap<String, String>>,
    ) -> Result<Calibration, RunInputError> {
        match self {
            CalibrationSource::Fixed(cal) => Ok(**cal),
            CalibrationSource::Choice(choice) => choice
                .resolve(path, run_flat)
                .map_err(|e| RunInputError::Calibration(Box::new(e))),
        }
    }
}

/// Reads and reduces the run at `path`: one thread reads and decompresses, batches of
/// scans reduce on all cores (rayon), results join in file order.
fn collect_inner(
    path: &Path,
    source: CalibrationSource<'_>,
    options: &CollectOptions<'_>,
) -> Result<Survey, RunInputError> {
    // Batches reduced together (and queued ahead by the reading thread): two per core, so
    // that unequal batches still keep every core busy.
    let group = 2 * rayon::current_num_threads().max(1);
    let batch_scans = options.batch_scans.max(1);
    let (needs, progress) = (options.needs, options.progress);
    let require_lms111 = !options.lms111_optional;
    std::thread::scope(|scope| {
        // The reader runs one group ahead of the reduction, so that the next group is read
        // while this one reduces (with less, the cores wait for the reader between groups);
        // more would be memory (≈ 13 MB a batch in an LMS400-heavy run) and buy no speed.
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(group);
        let reader = scope.spawn(move || {
            let mut batch = Batch::default();
            let (mut scans, mut read) = (0usize, 0u64);
            let mut run_flat = None;
            let mut route_flat = None;
            let mut cal: Option<Calibration> = None;
            let mut failed: Option<RunInputError> = None;
            let summary = run_input::read_frames(path, require_lms111, |item| {
                let f = match item {
                    RawItem::Frame(f) => f,
                    RawItem::Other => {
                        read += 1;
                        return;
                    }
                    RawItem::Metadata { name, metadata } => {
                        if name == roadscan::run::schema::META_ROUTE {
                            route_flat = Some(metadata.clone());
                        }
                        if name == roadscan::run::schema::META_CALIBRATION {
                            if cal.is_some() {
                                tracing::warn!(
                                    "{}: roadscan.calibration after the first message: not used",
                                    path.display()
                                );
                            } else {
                                run_flat = Some(metadata.clone());
                            }
                        }
                        return;
                    }
                };
                if failed.is_some() {
                    return;
                }
                if cal.is_none() {
                    match source.resolve(path, run_flat.as_ref()) {
                        Ok(c) => {
                            batch.calibration = Some(c);
                            cal = Some(c);
                        }
                        Err(e) => {
                            failed = Some(e);
                            return;
                        }
                    }
                }
                read += 1;
                let topic = match batch.topics.iter().position(|t| t == f.topic) {
                    Some(i) => i,
                    None => {
                        batch.topics.push(f.topic.to_owned());
                        batch.topics.len() - 1
                    }
                };
                let topic = u16::try_from(topic).unwrap_or(u16::MAX);
                if f.source == Source::Lms400
                    && needs.lms400
                    && cal.is_some_and(|c| c.lms400.is_none())
                {
                    failed = Some(RunInputError::Calibration(Box::new(
                        crate::calibration::CalibrationSourceError::NoLms400 { path: path.into() },
                    )));
                    return;
                }
                if f.source == Source::Lms111 && cal.is_some_and(|c| !c.lms111_mounted) {
                    failed = Some(RunInputError::Calibration(Box::new(
                        crate::calibration::CalibrationSourceError::NoLms111 { path: path.into() },
                    )));
                    return;
                }
                let skip = f.source == Source::Lms400 && !needs.lms400;
                let bytes = if skip { &[][..] } else { f.data };
                batch.push(f.source, f.t_ns, f.sequence, topic, bytes);
                scans += usize::from(f.source == Source::Lms111);
                if scans >= batch_scans || batch.data.len() >= MAX_BATCH_BYTES {
                    batch.messages_read = read;
                    let next = batch.successor();
                    // Queued batches hold the run's raw bytes: without the growth's spare
                    // capacity (up to half of a batch).
                    batch.data.shrink_to_fit();
                    // A closed receiver means the reducing side gave up; reading on is
                    // harmless and ends with the file.
                    let _ = tx.send(std::mem::replace(&mut batch, next));
                    scans = 0;
                }
            });
            if batch.frames.len() > batch.warm_up {
                batch.messages_read = read;
                let _ = tx.send(batch);
            }
            let summary = summary?;
            if let Some(e) = failed {
                return Err(e);
            }
            let mut cal = match cal {
                Some(c) => c,
                None => source.resolve(path, run_flat.as_ref())?,
            };
            if let Some(m) = route_shoulder(path, route_flat.as_ref()) {
                cal.left_shoulder_m = m;
            }
            let lanes = source.lane_setting(path, route_flat.as_ref());
            Ok((summary, cal, lanes))
        });
        let mut join = Join::new();
        let mut pending: Vec<Batch> = Vec::with_capacity(group);
        let mut open = true;
        while open {
            match rx.recv() {
                Ok(b) => pending.push(b),
                Err(_) => open = false,
            }
            if pending.len() == group || (!open && !pending.is_empty()) {
                let reduced: Vec<Reduced> = pending
                    .par_iter()
                    .map(|b| match &b.calibration {
                        Some(c) => reduce::reduce(b, c, needs),
                        None => Reduced::default(),
                    })
                    .collect();
                let done = pending.last().map_or(0, |b| b.messages_read);
                for r in reduced {
                    join.add(r);
                }
                pending.clear();
                if let Some(p) = progress {
                    p(done);
                }
            }
        }
        let (summary, cal, lanes) = reader
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        let survey = join.finish(cal, lanes, summary);
        tracing::debug!(
            lms111_sections = survey.sections.len(),
            lms111_echoes = survey
                .sections
                .iter()
                .map(|s| s.overhead.len())
                .sum::<usize>(),
            lms400_sections = survey.lms400.len(),
            lms400_echoes = survey
                .lms400
                .iter()
                .map(|s| s.overhead.len())
                .sum::<usize>(),
            "{}: reduced",
            path.display()
        );
        let silent = survey.input.lms111_scans == 0 && survey.input.decode_failures == 0;
        if !(options.lms111_optional && silent) {
            run_input::check_scans(path, &survey.input)?;
        }
        Ok(survey)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use roadscan::monitor::cartesian::ScanPoint;
    use roadscan::monitor::curbs::BoundaryKind;
    use roadscan::monitor::ground::{Line2, SplitMix64};

    /// Beams every 0.5° from a scanner 2.3 m up at y = 0.3, down to the right, onto the
    /// polyline `pts` (y, z), nearest hit; 1 in 4 beams also 12 mm short or long.
    fn cast(pts: &[(f64, f64)], rng: &mut SplitMix64) -> Vec<ScanPoint> {
        let o = (0.3, 2.3);
        let mut out = Vec::new();
        for i in 0..160u32 {
            let a = (-90.0 - 0.5 * f64::from(i)).to_radians();
            let (dz, dy) = a.sin_cos();
            let hit = pts
                .windows(2)
                .filter_map(|w| {
                    let (ey, ez) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                    let den = dy * ez - dz * ey;
                    let (wy, wz) = (w[0].0 - o.0, w[0].1 - o.1);
                    let t = (wy * ez - wz * ey) / den;
                    let u = (wy * dz - wz * dy) / den;
                    (den.abs() > 1e-12 && t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
                })
                .fold(f64::MAX, f64::min);
            if hit < 20.0 {
                let r = hit + 0.012 * (rng.below(3) as f64 - 1.0);
                out.push(ScanPoint {
                    index: i,
                    y_m: o.0 + r * dy,
                    z_m: o.1 + r * dz,
                    ..ScanPoint::default()
                });
            }
        }
        out
    }

    #[test]
    fn a_median_top_ends_within_a_beam_spacing_of_its_far_side_and_a_footpath_has_none() {
        // Random medians: face 3–7 m right, 0.1–0.35 m high, 0.6–3 m wide.
        let mut rng = SplitMix64::new(12);
        let ground = Ground {
            line: Line2::through((0.0, 0.0), (1.0, 0.0)).unwrap(),
            inliers: 100,
            rms_m: 0.01,
            right_y_m: 0.0,
            left_y_m: 0.0,
        };
        let mut worst: f64 = 0.0;
        for case in 0..60 {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.below(1000) as f64 / 1000.0;
            let (f, h, w) = (-u(3.0, 7.0), u(0.1, 0.35), u(0.6, 3.0));
            let footpath = case % 4 == 3;
            let mut pts = vec![(5.0, 0.0), (f, 0.0), (f, h), (f - w, h)];
            if footpath {
                pts.extend([(f - w - 3.0, h), (f - w - 3.0, h + 3.0)]);
            } else {
                pts.extend([(f - w, 0.0), (f - w - 12.0, 0.0)]);
            }
            let points = cast(&pts, &mut rng);
            let right = Boundary {
                kind: BoundaryKind::Curb,
                y_m: f,
                height_m: h,
                face_points: 3,
            };
            let top = raised_top(&points, &ground, &right);
            if footpath {
                assert!(
                    top.is_none(),
                    "case {case}: a footpath, not a median: {top:?}"
                );
                continue;
            }
            // The far side is in view when a beam passes over it onto the road.
            let t = top.unwrap_or_else(|| panic!("case {case}: no top ({f}, {h}, {w})"));
            let est = t.far_y_m - 0.5 * t.spacing_m;
            worst = worst.max((est - (f - w)).abs() / t.spacing_m);
            assert!(
                (est - (f - w)).abs() <= 0.5 * t.spacing_m + 0.03,
                "case {case}: far side {est:.3} vs {:.3} (spacing {:.3})",
                f - w,
                t.spacing_m
            );
        }
        println!("worst error {worst:.2} beam spacings");
    }

    #[test]
    fn a_break_lies_between_the_times_either_side_of_it() {
        use roadscan::sensors::odo::chainage::Step;
        let survey = Survey {
            calibration: Calibration::new(
                roadscan::monitor::cartesian::mounting_from_roll(0.3, 2.3, 98.0),
                50.0,
            ),
            sections: Vec::new(),
            lms400: Vec::new(),
            odometer: Vec::new(),
            odometer_breaks: vec![ChainageBreak {
                t_ns: 500,
                chainage_m: 12.0,
                step: Step::Reset { from: 900, to: 3 },
            }],
            yaw: Vec::new(),
            events: Vec::new(),
            lane_setting: LaneSetting::default(),
            duration_s: 1.0,
            input: InputSummary::default(),
        };
        assert!(survey.break_between(400, 500));
        assert!(survey.break_between(600, 499));
        assert!(!survey.break_between(500, 600), "(a, b] leaves out a");
        assert!(!survey.break_between(100, 499));
    }

    #[test]
    fn chainage_interpolates_between_odometer_lines() {
        let odo = [(1_000, 0.0), (2_000, 1.0), (3_000, 3.0)];
        assert_eq!(chainage_at(&odo, 500), None);
        assert_eq!(chainage_at(&odo, 1_500), Some(0.5));
        assert_eq!(chainage_at(&odo, 2_500), Some(2.0));
        assert_eq!(chainage_at(&odo, 9_000), Some(3.0));
    }
}
