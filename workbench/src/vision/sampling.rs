//! Samplers of the consensus loop: which correspondences form the next hypothesis, and when
//! enough have been drawn. Uniform (RANSAC, MLESAC) [FB], progressive by rank (PROSAC) [PS],
//! purposive (PURSAC) [TH §5.2–5.4]; shared/reference/robust-estimation.md §1–4.

use super::fundamental::Correspondence;
use super::rng::Rng;

/// The minimal sample of the fundamental matrix (7-point solver).
pub const MINIMAL_SAMPLE: usize = 7;

/// The smallest non-minimal sample: the normalised 8-point least squares needs 8
/// correspondences whatever the model (HZ §11.1).
pub const LEAST_SQUARES_SAMPLE: usize = 8;

/// PROSAC's T_N: the number of samples after which it has drawn as many from the whole set as
/// RANSAC would (Chum & Matas 2005 §2.2; OpenCV `USAC_PROSAC` uses 200 000, [CV]).
pub const PROSAC_T_N: f64 = 200_000.0;

/// One-sided 99 % quantile of the standard normal, for PROSAC's non-randomness test (ψ = 1 %;
/// PS §2.2 use ψ = 5 %, the stricter bound suits 1-px thresholds on real matches).
const NON_RANDOM_Z: f64 = 2.326;

/// What the loop tells a sampler about its progress.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Hypotheses drawn so far.
    pub iteration: usize,
    /// Indices of the inliers of the best hypothesis so far (ascending; empty before one).
    pub best_inliers: &'a [usize],
}

/// A sampler: draws the correspondences of the next hypothesis and says when to stop.
pub trait Sampler {
    /// Fills `sample` with distinct indices: the minimal sample of the model's solver (7 for F,
    /// 5 for E), at least [`LEAST_SQUARES_SAMPLE`] for a least-squares fit.
    fn draw(&mut self, progress: &Progress<'_>, rng: &mut Rng, sample: &mut Vec<usize>);
    /// True once another sample is unlikely to find a better hypothesis, with `confidence`.
    fn done(&self, progress: &Progress<'_>, confidence: f64) -> bool;
    /// A new best hypothesis with these inliers (`mask[i]` for every correspondence).
    fn new_best(&mut self, _mask: &[bool]) {}
    /// Whether a new best found at `iteration` gets the loop's local optimisation.
    fn local_optimisation(&self, _iteration: usize) -> bool {
        false
    }
}

/// Eq. (2.1) of TH (§2.2; FB): samples needed so that one of them is all-inlier with
/// probability `confidence`, for inlier ratio `w` and sample size `s`.
#[must_use]
pub fn iterations_needed(w: f64, s: usize, confidence: f64) -> f64 {
    let all_inlier = w.clamp(0.0, 1.0).powi(s as i32);
    if all_inlier >= 1.0 {
        return 1.0;
    }
    if all_inlier <= 0.0 {
        return f64::INFINITY;
    }
    (1.0 - confidence).ln() / (1.0 - all_inlier).ln()
}

/// `k` distinct indices from `0..n` (`k ≤ n`), appended to `out` as `base[index]`.
fn distinct_from(base: &[usize], k: usize, rng: &mut Rng, out: &mut Vec<usize>) {
    let start = out.len();
    while out.len() - start < k.min(base.len()) {
        let c = base[rng.below(base.len())];
        if !out[start..].contains(&c) {
            out.push(c);
        }
    }
}

/// RANSAC's sampler: minimal samples uniformly from all correspondences; stops by eq. (2.1)
/// with the inlier ratio of the best hypothesis [FB].
#[derive(Debug, Clone)]
pub struct Uniform {
    all: Vec<usize>,
    /// Minimal sample size.
    m: usize,
}

impl Uniform {
    /// Samples of `m` from `n` correspondences.
    #[must_use]
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            all: (0..n).collect(),
            m,
        }
    }
}

impl Sampler for Uniform {
    fn draw(&mut self, _: &Progress<'_>, rng: &mut Rng, sample: &mut Vec<usize>) {
        sample.clear();
        distinct_from(&self.all, self.m, rng, sample);
    }

    fn done(&self, progress: &Progress<'_>, confidence: f64) -> bool {
        let w = progress.best_inliers.len() as f64 / self.all.len().max(1) as f64;
        progress.iteration as f64 >= iterations_needed(w, self.m, confidence)
    }
}

/// PROSAC's progressive growth of the hypothesis set over a ranked list [PS Algorithm 1],
/// with its termination: the samples so far all came from the top `n`, so eq. (2.1) with the
/// inlier ratio within the top `n` applies once that many inliers are not random (PS §2.2),
/// or eq. (2.1) over the whole list as RANSAC's bound.
#[derive(Debug, Clone)]
pub struct Progressive {
    /// Indices, best rank first.
    ranked: Vec<usize>,
    /// Size of the current hypothesis set U_n.
    n: usize,
    /// Samples drawn.
    t: usize,
    /// T_n of PS eq. (3) (real-valued) and T'_n (integer).
    t_n: f64,
    t_n_prime: usize,
    /// Inliers of the best hypothesis among the top k, for k = 0..=len (prefix counts).
    prefix_inliers: Vec<usize>,
    /// Probability that an outlier supports a wrong model (PS β).
    beta: f64,
    /// Minimal sample size.
    m: usize,
}

impl Progressive {
    /// `ranked`: indices best first; `beta`: chance that a wrong model is supported by a
    /// random correspondence; `m`: minimal sample size.
    #[must_use]
    pub fn new(ranked: Vec<usize>, beta: f64, m: usize) -> Self {
        let big_n = ranked.len();
        let mut t_n = PROSAC_T_N;
        for i in 0..m {
            t_n *= (m - i) as f64 / (big_n.saturating_sub(i)).max(1) as f64;
        }
        Self {
            prefix_inliers: vec![0; big_n + 1],
            ranked,
            n: m,
            t: 0,
            t_n,
            t_n_prime: 1,
            beta,
            m,
        }
    }

    /// Advances the growth function one sample and draws it, optionally spreading it
    /// (`spread`: positions by which the points after the first are weighted, PURSAC).
    fn draw_grown(
        &mut self,
        rng: &mut Rng,
        sample: &mut Vec<usize>,
        spread: Option<(&[[f64; 2]], f64)>,
    ) {
        let m = self.m;
        let big_n = self.ranked.len();
        self.t += 1;
        if self.t == self.t_n_prime && self.n < big_n {
            let t_next = self.t_n * (self.n + 1) as f64 / (self.n + 1 - m) as f64;
            self.t_n_prime += (t_next - self.t_n).ceil().max(1.0) as usize;
            self.t_n = t_next;
            self.n += 1;
        }
        sample.clear();
        let n = self.n.min(big_n);
        let (base, first) = if self.t_n_prime < self.t || n <= m {
            (&self.ranked[..n], None)
        } else {
            // The newest point u_n, and m − 1 from U_{n−1}.
            (&self.ranked[..n - 1], Some(self.ranked[n - 1]))
        };
        if let Some(u) = first {
            sample.push(u);
        }
        match spread {
            Some((xy, d_max)) => dispersed_from(base, m, xy, d_max, rng, sample),
            None => distinct_from(base, m - sample.len(), rng, sample),
        }
    }

    /// PS §2.2: stop once eq. (2.1) holds for the top n (inliers there being non-random) or
    /// for the whole list.
    fn done_after(&self, draws: usize, confidence: f64) -> bool {
        let m = self.m;
        let big_n = self.ranked.len().max(1);
        let all = self.prefix_inliers[self.ranked.len()];
        if draws as f64 >= iterations_needed(all as f64 / big_n as f64, m, confidence) {
            return true;
        }
        let n = self.n.min(self.ranked.len());
        let inl_n = self.prefix_inliers[n];
        let free = n.saturating_sub(m) as f64;
        let min_inliers = m as f64
            + self.beta * free
            + NON_RANDOM_Z * (self.beta * (1.0 - self.beta) * free).sqrt();
        (inl_n as f64) >= min_inliers
            && draws as f64 >= iterations_needed(inl_n as f64 / n.max(1) as f64, m, confidence)
    }

    fn set_best(&mut self, mask: &[bool]) {
        let mut c = 0;
        self.prefix_inliers[0] = 0;
        for (k, &i) in self.ranked.iter().enumerate() {
            c += usize::from(mask.get(i).copied().unwrap_or(false));
            self.prefix_inliers[k + 1] = c;
        }
    }
}

/// Picks points from `base` until `out` holds `k` distinct ones: the first uniformly if `out` is
/// empty, each further one with probability ∝ its distance to the nearest point already
/// picked (image 1), so far points are favoured as the winning pairs of TH §5.2 are (rule 2).
/// Drawn by rejection — a uniform candidate is accepted with probability d/`d_max` — so a
/// sample costs O(k²) distances, not O(k·n).
fn dispersed_from(
    base: &[usize],
    k: usize,
    xy: &[[f64; 2]],
    d_max: f64,
    rng: &mut Rng,
    out: &mut Vec<usize>,
) {
    let k = k.min(base.len());
    if out.is_empty() && k > 0 {
        out.push(base[rng.below(base.len())]);
    }
    let pos = |i: usize| xy.get(i).copied().unwrap_or([0.0, 0.0]);
    let mut tries = 0;
    while out.len() < k {
        let c = base[rng.below(base.len())];
        if out.contains(&c) {
            continue;
        }
        let pc = pos(c);
        let nearest_sq = out
            .iter()
            .map(|&o| {
                let q = pos(o);
                (q[0] - pc[0]).powi(2) + (q[1] - pc[1]).powi(2)
            })
            .fold(f64::INFINITY, f64::min);
        tries += 1;
        // After many rejections (points nearly coincide) accept as uniform sampling would.
        if tries > MAX_REJECTIONS || rng.uniform() * d_max < nearest_sq.sqrt() {
            out.push(c);
        }
    }
}

/// Rejections before a dispersed pick falls back to a uniform one.
const MAX_REJECTIONS: usize = 64;

/// PROSAC [PS]: progressive samples over the correspondences ranked by match score.
#[derive(Debug, Clone)]
pub struct Prosac {
    growth: Progressive,
}

impl Prosac {
    #[must_use]
    pub fn new(ranked: Vec<usize>, beta: f64, m: usize) -> Self {
        Self {
            growth: Progressive::new(ranked, beta, m),
        }
    }
}

impl Sampler for Prosac {
    fn draw(&mut self, _: &Progress<'_>, rng: &mut Rng, sample: &mut Vec<usize>) {
        self.growth.draw_grown(rng, sample, None);
    }

    fn done(&self, progress: &Progress<'_>, confidence: f64) -> bool {
        self.growth.done_after(progress.iteration, confidence)
    }

    fn new_best(&mut self, mask: &[bool]) {
        self.growth.set_best(mask);
    }
}

/// PURSAC's parameters [TH §5.4].
#[derive(Debug, Clone, Copy)]
pub struct PursacParams {
    /// Exclusion radius of the spatially thinned pool, px: ρ = 10 × threshold (TH §5.4).
    pub rho_px: f64,
    /// Purposive iterations from the ranked pool before local optimisation starts (k = 20,
    /// TH §5.4).
    pub k: usize,
}

impl PursacParams {
    /// TH §5.4's values for an inlier threshold of `threshold_px`.
    #[must_use]
    pub fn for_threshold(threshold_px: f64) -> Self {
        Self {
            rho_px: 10.0 * threshold_px,
            k: 20,
        }
    }
}

/// PURSAC [TH §5.3–5.4], as read in robust-estimation.md §4:
/// a. the correspondences ranked by match score are thinned: the best remaining one is kept and
///    every one within ρ of it (image 1) excluded, until none is left — a ranked, spread pool;
/// b. samples come from the pool by rank (PROSAC's growing top n over the pool; the points
///    after the newest one picked with probability ∝ distance to those already picked, TH §5.2
///    rule 2), each verified on all correspondences;
/// c. after k of them, and again whenever a better hypothesis appears, a burst of non-minimal
///    samples is drawn from the inliers of the best hypothesis (local optimisation, TH §5.2
///    rule 3; size twice the minimal sample capped at half the inliers, as LO-RANSAC's inner samples [LO]);
///    between bursts (b) goes on, so a wrong early best can still be left behind;
/// d. stop by eq. (2.1) on the pool samples with the inlier ratio of the pool's top n (as
///    PROSAC's termination), never before k samples.
#[derive(Debug, Clone)]
pub struct Pursac {
    pool: Progressive,
    xy1: Vec<[f64; 2]>,
    /// Diagonal of the image-1 extent, px (the largest possible pick distance).
    d_max: f64,
    params: PursacParams,
    pool_draws: usize,
    /// Local-optimisation samples still to draw in the current burst.
    lo_pending: usize,
    /// A better hypothesis appeared since the last burst was scheduled.
    improved: bool,
}

/// Samples in one local-optimisation burst (LO-RANSAC's inner RANSAC draws 10–20 [LO]).
const LO_BURST: usize = 10;

impl Pursac {
    /// `ranked`: indices best first; `pts`: all correspondences (pixel positions for the
    /// thinning and the spread).
    #[must_use]
    pub fn new(
        ranked: &[usize],
        pts: &[Correspondence],
        params: PursacParams,
        beta: f64,
        m: usize,
    ) -> Self {
        let xy1: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], p[1]]).collect();
        let mut pool = thin(ranked, &xy1, params.rho_px);
        if pool.len() < m {
            pool = ranked.to_vec();
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &xy1 {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let d_max = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
        Self {
            pool: Progressive::new(pool, beta, m),
            xy1,
            d_max: if d_max.is_finite() && d_max > 0.0 {
                d_max
            } else {
                1.0
            },
            params,
            pool_draws: 0,
            lo_pending: 0,
            improved: false,
        }
    }

    /// Size of the thinned pool.
    #[must_use]
    pub fn pool_len(&self) -> usize {
        self.pool.ranked.len()
    }
}

impl Sampler for Pursac {
    fn draw(&mut self, progress: &Progress<'_>, rng: &mut Rng, sample: &mut Vec<usize>) {
        let inl = progress.best_inliers;
        if progress.iteration >= self.params.k && self.improved {
            self.improved = false;
            self.lo_pending = LO_BURST;
        }
        // Non-minimal samples from the best inliers: twice the minimal sample [LO §3], at
        // least what least squares needs.
        let least = LEAST_SQUARES_SAMPLE.max(self.pool.m + 1);
        if self.lo_pending > 0 && inl.len() >= 2 * least {
            self.lo_pending -= 1;
            sample.clear();
            let size = (2 * self.pool.m).min(inl.len() / 2).max(least);
            distinct_from(inl, size, rng, sample);
        } else {
            self.pool_draws += 1;
            self.pool
                .draw_grown(rng, sample, Some((&self.xy1, self.d_max)));
        }
    }

    fn done(&self, progress: &Progress<'_>, confidence: f64) -> bool {
        progress.iteration >= self.params.k
            && !self.improved
            && self.lo_pending == 0
            && self.pool.done_after(self.pool_draws, confidence)
    }

    fn new_best(&mut self, mask: &[bool]) {
        self.pool.set_best(mask);
        self.improved = true;
    }

    /// Rule (c): local optimisation after the k purposive samples.
    fn local_optimisation(&self, iteration: usize) -> bool {
        iteration >= self.params.k
    }
}

/// Rule (a): the ranked pool, spatially thinned with radius `rho` (image-1 positions), via a
/// grid of ρ-sized cells so it stays linear in the number of correspondences.
#[must_use]
pub fn thin(ranked: &[usize], xy: &[[f64; 2]], rho: f64) -> Vec<usize> {
    if rho <= 0.0 {
        return ranked.to_vec();
    }
    let cell = |p: [f64; 2]| ((p[0] / rho).floor() as i64, (p[1] / rho).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<[f64; 2]>> =
        std::collections::HashMap::new();
    let mut kept = Vec::new();
    for &i in ranked {
        let Some(&p) = xy.get(i) else { continue };
        let (cx, cy) = cell(p);
        let near = (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                grid.get(&(cx + dx, cy + dy))
                    .is_some_and(|v| v.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < rho))
            })
        });
        if !near {
            grid.entry((cx, cy)).or_default().push(p);
            kept.push(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq_2_1_matches_the_reference_table() {
        // robust-estimation.md §1, p = 0.99: ε = 0.5 → 16.01 / 145.05 / 587.16 for s = 2/5/7.
        for (s, n) in [(2, 16.01), (5, 145.05), (7, 587.16)] {
            assert!((iterations_needed(0.5, s, 0.99) - n).abs() < 0.01, "s={s}");
        }
        assert!((iterations_needed(0.8, 7, 0.99) - 19.57).abs() < 0.01);
    }

    #[test]
    fn thinning_keeps_the_best_and_spaces_the_rest() {
        let xy = vec![[0.0, 0.0], [5.0, 0.0], [20.0, 0.0], [9.0, 9.0], [0.0, 10.5]];
        // Rank: 1 first, then 0 (within 10 of 1: excluded), 2, 3 (within 10 of 1), 4.
        let pool = thin(&[1, 0, 2, 3, 4], &xy, 10.0);
        assert_eq!(pool, vec![1, 2, 4]);
    }

    #[test]
    fn prosac_grows_from_the_top_ranks() {
        let ranked: Vec<usize> = (0..100).rev().collect();
        let mut p = Prosac::new(ranked, 0.01, MINIMAL_SAMPLE);
        let mut rng = Rng::seeded(3);
        let mut s = Vec::new();
        let progress = Progress {
            iteration: 0,
            best_inliers: &[],
        };
        for t in 0..10 {
            p.draw(&progress, &mut rng, &mut s);
            assert_eq!(s.len(), MINIMAL_SAMPLE);
            // Early samples only from the top 7 + t + 1 ranks (indices 99, 98, …).
            assert!(
                s.iter().all(|&i| i >= 100 - (MINIMAL_SAMPLE + t + 1)),
                "{t}: {s:?}"
            );
            let mut d = s.clone();
            d.sort_unstable();
            d.dedup();
            assert_eq!(d.len(), s.len());
        }
    }
}
