//! Algorithm 2 of the thesis: the road surface of one cross-section by two-point RANSAC, and
//! the analysis of its discontinuous inlier runs (a median curb, holes, bumps).
//!
//! The thesis fits `y = kx + b` to the lower 271 of the 541 LMS111 beams [thesis §4.2]; here
//! the "lower half" is every beam pointing below the horizontal in the vehicle frame, which is
//! the same set for the thesis mount and stays right for any other mount. Lines are kept in
//! normal form so that distances are perpendicular and vertical lines (curb faces) exist.

use serde::{Deserialize, Serialize};

use super::cartesian::ScanPoint;

/// Ground-fit settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroundConfig {
    /// Inlier threshold `d` of Algorithm 2: point-to-line distance, m. 60 mm is five times the
    /// LMS111's 12 mm statistical error [datasheet] and under half a 150 mm kerb.
    pub inlier_distance_m: f64,
    /// Iteration cap of Algorithm 2. For ε = 0.5, p = 0.99 a line needs 16 samples
    /// [robust-estimation §1]; ×4 leaves room for scans that are mostly walls and ceiling.
    /// The sampling stops earlier once [`CONFIDENCE`] is reached for the inlier ratio found
    /// so far ([`samples_needed`]).
    pub iterations: u32,
    /// Beams at least this far below the horizontal are ground candidates, degrees.
    pub min_depression_deg: f64,
    /// Ground candidates no farther than this from the vehicle, m (LMS111 sees 18 m at 10 %
    /// remission [datasheet], far less on asphalt at grazing incidence; paint and asphalt
    /// farther out are sparse).
    pub max_lateral_m: f64,
    /// An outlier run between road runs narrower than this is a hole or bump of the road, m;
    /// wider ones (a median curb is 1.04 m [thesis Fig. 4.2]) split the carriageways.
    pub max_defect_width_m: f64,
    /// Fewer ground inliers than this: no ground in this scan.
    pub min_inliers: u32,
    /// Steepest road line accepted, degrees from the vehicle's horizontal: crossfall up to
    /// 8 % (Austroads superelevation limit ≈ 4.6°) plus body roll; walls are not roads.
    pub max_tilt_deg: f64,
    /// Seed of the sampler; each scan restarts from it, so results do not depend on history.
    pub seed: u64,
}

impl Default for GroundConfig {
    fn default() -> Self {
        Self {
            inlier_distance_m: 0.06,
            iterations: 64,
            min_depression_deg: 3.0,
            max_lateral_m: 14.0,
            max_defect_width_m: 0.6,
            min_inliers: 12,
            max_tilt_deg: 10.0,
            seed: 0x005E_ED0F_6A0D,
        }
    }
}

/// Probability that at least one sample was all road (Hartley & Zisserman, *Multiple View
/// Geometry* 2nd ed. §4.7.1, adaptive N): sampling stops once it is reached for the best
/// line's inlier ratio, itself a lower bound of the road's share. 0.999 rather than the
/// textbook 0.99: a scan's fit is cheap, a missed road is a wrong clearance.
pub const CONFIDENCE: f64 = 0.999;

/// Fewest samples drawn before the adaptive stop may end the sampling: a first lucky line on
/// a kerb top must not end the search on its own.
const MIN_ITERATIONS: u32 = 8;

/// Samples of two points needed so that one of them is all inliers with probability
/// [`CONFIDENCE`] when a share `w` of the candidates are inliers: ⌈ln(1 − p) / ln(1 − w²)⌉
/// (H&Z eq. 4.18, sample size 2); `u32::MAX` when no sample can be expected to be clean.
#[must_use]
pub fn samples_needed(w: f64) -> u32 {
    let clean = (w * w).clamp(0.0, 1.0);
    if clean >= 1.0 {
        return 1;
    }
    let n = (1.0 - CONFIDENCE).ln() / (1.0 - clean).ln();
    if n.is_finite() && n < f64::from(u32::MAX) {
        n.ceil().max(1.0) as u32
    } else {
        u32::MAX
    }
}

/// The SplitMix64 generator (Steele, Lea & Flood, OOPSLA 2014): tiny, fast, deterministic.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`), by Lemire's multiply-shift.
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// A line `ny·y + nz·z = c` with unit normal `(ny, nz)`, `nz ≥ 0` (normal points up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Line2 {
    pub ny: f64,
    pub nz: f64,
    pub c: f64,
}

impl Line2 {
    /// The line through two points, `None` when they coincide.
    pub fn through(a: (f64, f64), b: (f64, f64)) -> Option<Line2> {
        let (dy, dz) = (b.0 - a.0, b.1 - a.1);
        // Not `hypot`: no overflow to guard against at road scale, and this runs for every
        // RANSAC hypothesis.
        let len = (dy * dy + dz * dz).sqrt();
        if len < 1e-9 {
            return None;
        }
        Some(Line2::from_normal(-dz / len, dy / len, a))
    }

    fn from_normal(ny: f64, nz: f64, p: (f64, f64)) -> Line2 {
        let (ny, nz) = if nz < 0.0 || (nz == 0.0 && ny < 0.0) {
            (-ny, -nz)
        } else {
            (ny, nz)
        };
        Line2 {
            ny,
            nz,
            c: ny * p.0 + nz * p.1,
        }
    }

    /// Signed perpendicular distance, m; positive above the line (on the normal's side).
    pub fn signed_distance(&self, y_m: f64, z_m: f64) -> f64 {
        self.ny * y_m + self.nz * z_m - self.c
    }

    /// Height of the line at lateral `y_m`; `None` for a vertical line.
    pub fn height_at(&self, y_m: f64) -> Option<f64> {
        (self.nz > 1e-9).then(|| (self.c - self.ny * y_m) / self.nz)
    }

    /// Gradient `k` of `z = k·y + b` (thesis form); `None` for a vertical line.
    pub fn gradient(&self) -> Option<f64> {
        (self.nz > 1e-9).then(|| -self.ny / self.nz)
    }

    /// Angle between this line and `other`, degrees in [0, 90].
    pub fn angle_to_deg(&self, other: &Line2) -> f64 {
        let dot = (self.ny * other.ny + self.nz * other.nz).abs().min(1.0);
        dot.acos().to_degrees()
    }

    /// Where two lines cross, `None` when parallel.
    pub fn intersection(&self, other: &Line2) -> Option<(f64, f64)> {
        let det = self.ny * other.nz - self.nz * other.ny;
        if det.abs() < 1e-12 {
            return None;
        }
        Some((
            (self.c * other.nz - self.nz * other.c) / det,
            (self.ny * other.c - self.c * other.ny) / det,
        ))
    }

    /// Orthogonal (total) least squares through points, `None` for fewer than two.
    ///
    /// One pass (the points may be a filter that costs a distance per point): the sums are
    /// taken about the first point, so the scatter `Σd² − (Σd)²/n` loses nothing to
    /// cancellation for points metres from the origin and millimetres apart in height
    /// (Chan, Golub & LeVeque, "Algorithms for computing the sample variance", 1983, §3).
    pub fn fit<I: Iterator<Item = (f64, f64)>>(mut points: I) -> Option<Line2> {
        let (y0, z0) = points.next()?;
        let (mut n, mut sy, mut sz) = (1.0, 0.0, 0.0);
        let (mut syy, mut szz, mut syz) = (0.0, 0.0, 0.0);
        for (y, z) in points {
            let (dy, dz) = (y - y0, z - z0);
            n += 1.0;
            sy += dy;
            sz += dz;
            syy += dy * dy;
            szz += dz * dz;
            syz += dy * dz;
        }
        if n < 2.0 {
            return None;
        }
        let (my, mz) = (sy / n, sz / n);
        let (syy, szz, syz) = (syy - sy * my, szz - sz * mz, syz - sy * mz);
        let (my, mz) = (y0 + my, z0 + mz);
        // Direction (cos θ, sin θ) of the principal axis of the 2×2 scatter matrix, with
        // tan 2θ = 2·syz / (syy − szz), by the half-angle formulas (no trigonometry), each
        // branch the one without cancellation.
        let (a, b) = (syy - szz, 2.0 * syz);
        let r = (a * a + b * b).sqrt();
        let (c, s) = if r <= 0.0 {
            (1.0, 0.0)
        } else if a >= 0.0 {
            let c = ((r + a) / (2.0 * r)).sqrt();
            (c, b / (2.0 * r * c))
        } else {
            let s = ((r - a) / (2.0 * r)).sqrt().copysign(b);
            (b / (2.0 * r * s), s)
        };
        Some(Line2::from_normal(-s, c, (my, mz)))
    }
}

/// What a stretch of the lower half is, relative to the ground line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// Ground inliers.
    Road,
    /// A short stretch above the line between road stretches (debris, a speed bump).
    Bump,
    /// A short stretch below the line between road stretches (pothole, drain).
    Hole,
    /// A wide raised stretch between road stretches: a median curb or island.
    Raised,
    /// A wide sunken stretch between road stretches: a ditch.
    Sunken,
    /// Outliers outside the outermost road stretches: kerbs, verges, walls.
    Beyond,
}

/// A run of consecutive (in lateral order) points of one kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroundSegment {
    pub kind: SegmentKind,
    /// Lateral extent of the run's points, m (`from ≤ to`).
    pub from_y_m: f64,
    pub to_y_m: f64,
    /// Mean signed height of the run's points above the ground line, m.
    pub mean_height_m: f64,
    pub points: u32,
}

/// The road surface of one scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ground {
    /// Refitted on the carriageway's inliers.
    pub line: Line2,
    /// Inliers of the carriageway.
    pub inliers: u32,
    /// RMS perpendicular residual of those inliers, m.
    pub rms_m: f64,
    /// Lateral extent of the carriageway the vehicle is on (terminals of the inlier run
    /// bridged over holes and bumps), m: `right_y_m < left_y_m` (y is positive to the left).
    pub right_y_m: f64,
    pub left_y_m: f64,
}

/// Reusable buffers of the ground fit.
#[derive(Debug, Default, Clone)]
pub struct GroundScratch {
    /// Candidate point indices in lateral order.
    pub order: Vec<u32>,
    /// Signed distance per candidate (same order).
    pub dist: Vec<f64>,
    pub segments: Vec<GroundSegment>,
    /// Lateral position and height per candidate (same order), gathered once so that the
    /// sampler's inlier counts run over contiguous memory.
    pub y_m: Vec<f64>,
    pub z_m: Vec<f64>,
}

/// Points of `ys`/`zs` within `d` of `line` (as [`Line2::signed_distance`], same arithmetic),
/// if more than `to_beat`; `None` as soon as the points left could not make up the
/// difference (most sampled lines are not the road, and are given up early).
fn count_beating(
    ys: &[f64],
    zs: &[f64],
    line: &Line2,
    d: f64,
    to_beat: Option<u32>,
) -> Option<u32> {
    /// Points counted between checks: a block the compiler keeps branch-free.
    const BLOCK: usize = 32;
    let mut count = 0u32;
    let mut left = ys.len().min(zs.len());
    for (yb, zb) in ys.chunks(BLOCK).zip(zs.chunks(BLOCK)) {
        count += yb
            .iter()
            .zip(zb)
            .map(|(&y, &z)| u32::from(line.signed_distance(y, z).abs() < d))
            .sum::<u32>();
        left -= yb.len();
        if to_beat.is_some_and(|c| count as usize + left <= c as usize) {
            return None;
        }
    }
    Some(count)
}

/// Algorithm 2 on the ground candidates of `points`, then the inlier-run analysis; the
/// segments land in `scratch.segments`. `vehicle_y_m` picks the carriageway (the run under
/// or nearest to the vehicle).
pub fn fit_ground(
    points: &[ScanPoint],
    cfg: &GroundConfig,
    vehicle_y_m: f64,
    scratch: &mut GroundScratch,
) -> Option<Ground> {
    fit_ground_from(points, cfg, vehicle_y_m, scratch, None)
}

/// [`fit_ground`] for points moved a little since a fit gave `line` (the first-echo
/// correction moves road points by millimetres to centimetres): the sampling is skipped and
/// the local optimisation starts from `line`, the rest as [`fit_ground`].
pub fn refit_ground(
    points: &[ScanPoint],
    cfg: &GroundConfig,
    vehicle_y_m: f64,
    scratch: &mut GroundScratch,
    line: Line2,
) -> Option<Ground> {
    fit_ground_from(points, cfg, vehicle_y_m, scratch, Some(line))
}

fn fit_ground_from(
    points: &[ScanPoint],
    cfg: &GroundConfig,
    vehicle_y_m: f64,
    scratch: &mut GroundScratch,
    start: Option<Line2>,
) -> Option<Ground> {
    select_candidates(points, cfg, &mut scratch.order);
    let cand = &scratch.order;
    let n = cand.len();
    if n < cfg.min_inliers.max(2) as usize {
        scratch.segments.clear();
        return None;
    }
    scratch.y_m.clear();
    scratch.z_m.clear();
    for &k in cand {
        let p = &points[k as usize];
        scratch.y_m.push(p.y_m);
        scratch.z_m.push(p.z_m);
    }
    let (ys, zs) = (&scratch.y_m[..n], &scratch.z_m[..n]);
    let pt = |i: usize| (ys[i], zs[i]);
    // 1–3: sample two points, fit, count, keep the model with most inliers.
    let mut rng = SplitMix64::new(cfg.seed);
    let mut best: Option<(u32, Line2)> = start.map(|l| (0, l));
    let min_nz = cfg.max_tilt_deg.to_radians().cos();
    let iterations = if start.is_some() { 0 } else { cfg.iterations };
    let mut needed = u32::MAX;
    for k in 0..iterations {
        if k >= MIN_ITERATIONS.max(needed) {
            break;
        }
        let (a, b) = (rng.below(n), rng.below(n));
        let Some(line) = Line2::through(pt(a), pt(b)) else {
            continue;
        };
        if line.nz < min_nz {
            continue;
        }
        // The most inliers wins (a later line only with strictly more).
        if let Some(count) =
            count_beating(ys, zs, &line, cfg.inlier_distance_m, best.map(|(c, _)| c))
        {
            best = Some((count, line));
            needed = samples_needed(f64::from(count) / n as f64);
        }
    }
    let (_, mut line) = best?;
    // Local optimisation: least squares on the inliers, inliers again.
    for _ in 0..2 {
        let inl = (0..n)
            .map(pt)
            .filter(|&(y, z)| line.signed_distance(y, z).abs() < cfg.inlier_distance_m);
        line = Line2::fit(inl).unwrap_or(line);
    }
    scratch.dist.clear();
    scratch
        .dist
        .extend((0..n).map(pt).map(|(y, z)| line.signed_distance(y, z)));
    build_segments(points, cand, &scratch.dist, cfg, &mut scratch.segments);
    let (from, to) = carriageway(&scratch.segments, vehicle_y_m)?;
    // Refit on the carriageway alone (the far carriageway may lie at another level).
    let on_road = |i: &usize| {
        let (y, _) = pt(*i);
        (from..=to).contains(&y) && scratch.dist[*i].abs() < cfg.inlier_distance_m
    };
    let road = (0..n).filter(on_road).map(pt);
    line = Line2::fit(road.clone()).unwrap_or(line);
    let (mut count, mut ss) = (0u32, 0.0);
    for (y, z) in road {
        count += 1;
        ss += line.signed_distance(y, z).powi(2);
    }
    if count < cfg.min_inliers {
        return None;
    }
    Some(Ground {
        line,
        inliers: count,
        rms_m: (ss / f64::from(count)).sqrt(),
        right_y_m: from,
        left_y_m: to,
    })
}

/// Beams below the horizontal, within range, in lateral order.
fn select_candidates(points: &[ScanPoint], cfg: &GroundConfig, order: &mut Vec<u32>) {
    order.clear();
    let lo = 180.0 + cfg.min_depression_deg;
    let hi = 360.0 - cfg.min_depression_deg;
    for (i, p) in points.iter().enumerate() {
        let d = f64::from(p.direction_deg);
        if d > lo && d < hi && p.y_m.abs() <= cfg.max_lateral_m {
            order.push(i as u32);
        }
    }
    order.sort_unstable_by(|&a, &b| points[a as usize].y_m.total_cmp(&points[b as usize].y_m));
}

/// Runs of inliers and outliers in lateral order, classified.
fn build_segments(
    points: &[ScanPoint],
    cand: &[u32],
    dist: &[f64],
    cfg: &GroundConfig,
    out: &mut Vec<GroundSegment>,
) {
    out.clear();
    let mut i = 0;
    while i < cand.len() {
        let inlier = dist[i].abs() < cfg.inlier_distance_m;
        let start = i;
        let mut sum = 0.0;
        while i < cand.len() && (dist[i].abs() < cfg.inlier_distance_m) == inlier {
            sum += dist[i];
            i += 1;
        }
        let count = (i - start) as u32;
        out.push(GroundSegment {
            kind: if inlier {
                SegmentKind::Road
            } else {
                SegmentKind::Beyond
            },
            from_y_m: points[cand[start] as usize].y_m,
            to_y_m: points[cand[i - 1] as usize].y_m,
            mean_height_m: sum / f64::from(count),
            points: count,
        });
    }
    // Short inlier runs among outliers are not road (a kerb top parallel to the road).
    let min_road_points = 3;
    for s in out.iter_mut() {
        if s.kind == SegmentKind::Road && s.points < min_road_points {
            s.kind = SegmentKind::Beyond;
        }
    }
    let first = out.iter().position(|s| s.kind == SegmentKind::Road);
    let last = out.iter().rposition(|s| s.kind == SegmentKind::Road);
    let (Some(first), Some(last)) = (first, last) else {
        return;
    };
    for k in first + 1..last {
        if out[k].kind == SegmentKind::Road {
            continue;
        }
        // Width up to the neighbouring road points: the defect fills the gap between them.
        let width = out[k + 1].from_y_m - out[k - 1].to_y_m;
        let above = out[k].mean_height_m > 0.0;
        out[k].kind = match (width <= cfg.max_defect_width_m, above) {
            (true, true) => SegmentKind::Bump,
            (true, false) => SegmentKind::Hole,
            (false, true) => SegmentKind::Raised,
            (false, false) => SegmentKind::Sunken,
        };
    }
}

/// Road stretches bridged over holes and bumps; the one under (or nearest) the vehicle.
fn carriageway(segments: &[GroundSegment], vehicle_y_m: f64) -> Option<(f64, f64)> {
    let mut best: Option<(f64, (f64, f64))> = None;
    let mut cur: Option<(f64, f64)> = None;
    let mut consider = |span: (f64, f64)| {
        let d = if (span.0..=span.1).contains(&vehicle_y_m) {
            0.0
        } else {
            (span.0 - vehicle_y_m)
                .abs()
                .min((span.1 - vehicle_y_m).abs())
        };
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, span));
        }
    };
    for s in segments {
        match s.kind {
            SegmentKind::Road => {
                cur = Some(cur.map_or((s.from_y_m, s.to_y_m), |(a, _)| (a, s.to_y_m)));
            }
            SegmentKind::Bump | SegmentKind::Hole => {}
            _ => {
                if let Some(span) = cur.take() {
                    consider(span);
                }
            }
        }
    }
    if let Some(span) = cur {
        consider(span);
    }
    best.map(|(_, s)| s)
}

#[cfg(test)]
#[path = "ground_tests.rs"]
mod tests;
