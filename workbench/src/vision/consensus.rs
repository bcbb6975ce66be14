//! The one consensus loop of every robust estimator here: a [`Sampler`] proposes, the
//! minimal solver of the [`Model`] (7-point F, or 5-point E for a calibrated pair) or the
//! normalised 8-point least squares (non-minimal) fits, a [`Scorer`] verifies each hypothesis
//! on all correspondences (Sampson distance in pixels of F, for E of F = K2⁻ᵀ E K1⁻¹), the best
//! is kept, and a [`Refinement`] polishes it.
//! shared/reference/robust-estimation.md §1 (the loop), §3–4 (PURSAC's final refit).

use nalgebra::Matrix3;

use super::essential::{self, five_point};
use super::fundamental::{eight_point, sampson_sq, seven_point, Correspondence, Normalisation};
use super::rng::Rng;
use super::sampling::{Progress, Sampler, MINIMAL_SAMPLE};
use super::scoring::Scorer;

/// What the loop estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// The fundamental matrix of an uncalibrated pair: 7-point minimal solver.
    Fundamental,
    /// The essential matrix of a pair with known intrinsics: 5-point minimal solver on
    /// K⁻¹-normalised points (Nistér 2004), hypotheses scored and refined as the F they
    /// imply; least-squares fits are projected back onto the essential manifold
    /// (singular values (1, 1, 0), HZ Result 9.17) so every model keeps the known K.
    Essential {
        /// Inverse intrinsics of image 1 and image 2.
        k1_inv: Matrix3<f64>,
        k2_inv: Matrix3<f64>,
    },
}

impl Model {
    /// The calibrated model of two images with intrinsics `k1`, `k2`; `None` if one is
    /// singular.
    #[must_use]
    pub fn essential(k1: &Matrix3<f64>, k2: &Matrix3<f64>) -> Option<Self> {
        Some(Self::Essential {
            k1_inv: k1.try_inverse()?,
            k2_inv: k2.try_inverse()?,
        })
    }

    /// Size of the minimal sample.
    #[must_use]
    pub fn sample_size(&self) -> usize {
        match self {
            Model::Fundamental => MINIMAL_SAMPLE,
            Model::Essential { .. } => essential::SAMPLE,
        }
    }

    /// F in pixels of E in normalised coordinates: K2⁻ᵀ E K1⁻¹ (HZ eq. 9.12).
    fn f_of_e(&self, e: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            Model::Fundamental => *e,
            Model::Essential { k1_inv, k2_inv } => k2_inv.transpose() * e * k1_inv,
        }
    }

    /// A least-squares F (pixels) made consistent with the model: for E, K2ᵀ F K1 with its
    /// two non-zero singular values averaged and the third set to 0, mapped back.
    fn constrain(&self, f: Matrix3<f64>) -> Option<Matrix3<f64>> {
        match self {
            Model::Fundamental => Some(f),
            Model::Essential { k1_inv, k2_inv } => {
                let k1 = k1_inv.try_inverse()?;
                let k2 = k2_inv.try_inverse()?;
                let e = super::pose::essential_from_fundamental(&f, &k1, &k2)?;
                Some(self.f_of_e(&e))
            }
        }
    }

    /// Minimal-sample hypotheses, F in pixels.
    fn minimal(
        &self,
        npts: &[Correspondence],
        kpts: &[Correspondence],
        norm: &Normalisation,
        sample: &[usize],
    ) -> Vec<Matrix3<f64>> {
        match self {
            Model::Fundamental => match <&[usize; MINIMAL_SAMPLE]>::try_from(sample) {
                Ok(seven) => seven_point(npts, seven)
                    .into_iter()
                    .map(|f| norm.denormalise(&f))
                    .collect(),
                Err(_) => Vec::new(),
            },
            Model::Essential { .. } => {
                let mut five = [[0.0; 4]; essential::SAMPLE];
                for (slot, &i) in five.iter_mut().zip(sample) {
                    let Some(p) = kpts.get(i) else {
                        return Vec::new();
                    };
                    *slot = *p;
                }
                five_point(&five).iter().map(|e| self.f_of_e(e)).collect()
            }
        }
    }

    /// `pts` in the coordinates of the minimal solver: K⁻¹-normalised for E, unchanged for F.
    fn solver_points(&self, pts: &[Correspondence]) -> Vec<Correspondence> {
        match self {
            Model::Fundamental => Vec::new(),
            Model::Essential { k1_inv, k2_inv } => pts
                .iter()
                .map(|p| {
                    let a = k1_inv * nalgebra::Vector3::new(p[0], p[1], 1.0);
                    let b = k2_inv * nalgebra::Vector3::new(p[2], p[3], 1.0);
                    [a.x / a.z, a.y / a.z, b.x / b.z, b.y / b.z]
                })
                .collect(),
        }
    }
}

/// Weighted normalised 8-point fit on `idx`, in pixels, constrained to `model`.
fn least_squares(
    model: &Model,
    npts: &[Correspondence],
    norm: &Normalisation,
    idx: &[usize],
    w: Option<&[f64]>,
) -> Option<Matrix3<f64>> {
    model.constrain(norm.denormalise(&eight_point(npts, idx, w)?))
}

/// Loop settings.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Inlier threshold on the Sampson distance, px.
    pub threshold_px: f64,
    /// Probability p of eq. (2.1) that an all-inlier sample was drawn (TH's p1 = 99 %).
    pub confidence: f64,
    /// Hard cap on hypotheses (the OpenCV baseline's 10 000, robust-estimation.md §6).
    pub max_iterations: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            threshold_px: 1.0,
            confidence: 0.99,
            max_iterations: 10_000,
        }
    }
}

/// What is done with the best hypothesis once the loop stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refinement {
    /// One least-squares refit on its inliers, kept if it scores no worse [FB].
    Refit,
    /// Local optimisation of every new best hypothesis once the sampler asks for it, and
    /// iterative least squares on all inliers at the end [TH §5.2 rule 5, LO]: 8-point fits
    /// weighted by the Sampson denominators (so the algebraic error approximates the Sampson
    /// distance) and a bisquare of the residual, inliers re-selected each round, while the
    /// score rises.
    Iterative,
}

/// Rounds of iterative least squares; Lebeda et al. [LO] stop iterative LO after a handful,
/// the set here is usually stable after 3–4.
const REFINE_ROUNDS: usize = 10;

/// The result of an estimate.
#[derive(Debug, Clone)]
pub struct Estimate {
    /// F in pixels, x2ᵀ F x1 = 0, unit Frobenius norm.
    pub f: Matrix3<f64>,
    /// Indices of the correspondences within the threshold of `f`, ascending.
    pub inliers: Vec<usize>,
    /// Hypotheses drawn.
    pub iterations: usize,
}

/// Why no estimate came out.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ConsensusError {
    #[error("{found} correspondences; the model needs at least {needed}")]
    TooFew { found: usize, needed: usize },
    #[error(
        "no hypothesis from {iterations} samples of {points} correspondences (degenerate data)"
    )]
    NoModel { iterations: usize, points: usize },
}

/// Runs the loop on `pts` (pixels) for `model`.
pub fn estimate(
    pts: &[Correspondence],
    model: &Model,
    sampler: &mut dyn Sampler,
    scorer: &dyn Scorer,
    refinement: Refinement,
    cfg: &Config,
    rng: &mut Rng,
) -> Result<Estimate, ConsensusError> {
    let n = pts.len();
    let needed = model.sample_size();
    if n < needed {
        return Err(ConsensusError::TooFew { found: n, needed });
    }
    let norm = Normalisation::of(pts);
    let npts = norm.apply(pts);
    let kpts = model.solver_points(pts);
    let t_sq = cfg.threshold_px * cfg.threshold_px;
    let mut residuals = vec![0.0; n];
    let mut lo_residuals = vec![0.0; n];
    let mut best: Option<(f64, Matrix3<f64>)> = None;
    let mut best_inliers: Vec<usize> = Vec::new();
    let mut mask = vec![false; n];
    let mut sample = Vec::with_capacity(4 * MINIMAL_SAMPLE);
    let mut iterations = 0;
    while iterations < cfg.max_iterations {
        let progress = Progress {
            iteration: iterations,
            best_inliers: &best_inliers,
        };
        if best.is_some() && sampler.done(&progress, cfg.confidence) {
            break;
        }
        sampler.draw(&progress, rng, &mut sample);
        iterations += 1;
        let hypotheses = if sample.len() == model.sample_size() {
            model.minimal(&npts, &kpts, &norm, &sample)
        } else {
            least_squares(model, &npts, &norm, &sample, None)
                .into_iter()
                .collect()
        };
        for f in hypotheses {
            let to_beat = best.map_or(f64::NEG_INFINITY, |b| b.0);
            let Some(score) = scorer.score(&f, pts, t_sq, to_beat, &mut residuals) else {
                continue;
            };
            if score > to_beat {
                let (mut score, mut f) = (score, f);
                if refinement == Refinement::Iterative && sampler.local_optimisation(iterations) {
                    if let Some(lo) = shrinking_least_squares(model, pts, &npts, &norm, &f, t_sq) {
                        if let Some(s) = scorer.score(&lo, pts, t_sq, score, &mut lo_residuals) {
                            if s > score {
                                (score, f) = (s, lo);
                                residuals.copy_from_slice(&lo_residuals);
                            }
                        }
                    }
                }
                best = Some((score, f));
                for (m, &r) in mask.iter_mut().zip(&residuals) {
                    *m = r < t_sq;
                }
                best_inliers.clear();
                best_inliers.extend((0..n).filter(|&i| mask[i]));
                sampler.new_best(&mask);
            }
        }
    }
    let Some((score, f)) = best else {
        return Err(ConsensusError::NoModel {
            iterations,
            points: n,
        });
    };
    let f = refine(
        model,
        pts,
        &npts,
        &norm,
        scorer,
        refinement,
        t_sq,
        (score, f),
    );
    let inliers = (0..n).filter(|&i| sampson_sq(&f, &pts[i]) < t_sq).collect();
    let norm_f = f.norm();
    Ok(Estimate {
        f: if norm_f > 0.0 { f / norm_f } else { f },
        inliers,
        iterations,
    })
}

/// Least-squares polish of the best hypothesis; a step is kept only if the scorer rates it
/// higher (so the refinement optimises what the loop optimised, and runs that stopped near
/// different optima of the same geometry end at the same one).
#[allow(clippy::too_many_arguments)]
fn refine(
    model: &Model,
    pts: &[Correspondence],
    npts: &[Correspondence],
    norm: &Normalisation,
    scorer: &dyn Scorer,
    refinement: Refinement,
    t_sq: f64,
    start: (f64, Matrix3<f64>),
) -> Matrix3<f64> {
    let (best_score, start_f) = start;
    match refinement {
        Refinement::Refit => {
            let inliers: Vec<usize> = (0..pts.len())
                .filter(|&i| sampson_sq(&start_f, &pts[i]) < t_sq)
                .collect();
            let mut residuals = vec![0.0; pts.len()];
            least_squares(model, npts, norm, &inliers, None)
                .filter(|f| {
                    scorer
                        .score(f, pts, t_sq, f64::NEG_INFINITY, &mut residuals)
                        .is_some_and(|s| s >= best_score)
                })
                .unwrap_or(start_f)
        }
        Refinement::Iterative => {
            let mut scratch = vec![0.0; pts.len()];
            // Lower is better: the negated score, so the loop's own criterion decides.
            let mut cost = |f: &Matrix3<f64>| -> f64 {
                scorer
                    .score(f, pts, t_sq, f64::NEG_INFINITY, &mut scratch)
                    .map_or(f64::INFINITY, |s| -s)
            };
            let (mut best_cost, mut best_f) = (cost(&start_f), start_f);
            // Start from the LO step's widened basin, so runs that stopped near different
            // local optima of the same geometry end at the same one.
            let mut current =
                shrinking_least_squares(model, pts, npts, norm, &start_f, t_sq).unwrap_or(start_f);
            for _ in 0..REFINE_ROUNDS {
                let (mut idx, mut w) = (Vec::new(), Vec::new());
                for (i, p) in pts.iter().enumerate() {
                    let e = sampson_sq(&current, p);
                    if e < t_sq {
                        // Sampson reweighting × Tukey's bisquare on the residual, so points
                        // near the threshold pull less than the core of the inliers.
                        let b = 1.0 - e / t_sq;
                        idx.push(i);
                        w.push(sampson_weight(&current, p) * b);
                    }
                }
                let Some(f) = least_squares(model, npts, norm, &idx, Some(&w)) else {
                    break;
                };
                current = f;
                let c = cost(&current);
                if c < best_cost {
                    best_cost = c;
                    best_f = current;
                } else if c > best_cost {
                    break;
                }
            }
            best_f
        }
    }
}

/// Threshold multipliers of the iterative least squares run on every new best hypothesis
/// (LO-RANSAC's "iterative" step, Lebeda, Matas, Chum, BMVC 2012 §2: the threshold starts at
/// a multiple of θ and shrinks to θ, so a nearly right model can gather the inliers it is
/// close to before the threshold tightens).
const LO_THRESHOLD_STEPS: [f64; 4] = [3.0, 2.0, 1.5, 1.0];

/// The LO step: Sampson-weighted least squares on the points within a shrinking threshold.
fn shrinking_least_squares(
    model: &Model,
    pts: &[Correspondence],
    npts: &[Correspondence],
    norm: &Normalisation,
    start: &Matrix3<f64>,
    t_sq: f64,
) -> Option<Matrix3<f64>> {
    let mut current = *start;
    let (mut idx, mut w) = (Vec::new(), Vec::new());
    for m in LO_THRESHOLD_STEPS {
        let limit = m * m * t_sq;
        idx.clear();
        w.clear();
        for (i, p) in pts.iter().enumerate() {
            let e = sampson_sq(&current, p);
            if e < limit {
                idx.push(i);
                w.push(sampson_weight(&current, p));
            }
        }
        current = least_squares(model, npts, norm, &idx, Some(&w))?;
    }
    Some(current)
}

/// 1/√(‖(F x1)₁,₂‖² + ‖(Fᵀ x2)₁,₂‖²): the row weight that turns the algebraic residual into the
/// Sampson distance (HZ eq. 11.9), normalised so the weights stay O(1) for F of any scale.
fn sampson_weight(f: &Matrix3<f64>, p: &Correspondence) -> f64 {
    let x1 = nalgebra::Vector3::new(p[0], p[1], 1.0);
    let x2 = nalgebra::Vector3::new(p[2], p[3], 1.0);
    let fx1 = f * x1;
    let ftx2 = f.tr_mul(&x2);
    let den = fx1.x * fx1.x + fx1.y * fx1.y + ftx2.x * ftx2.x + ftx2.y * ftx2.y;
    if den > 0.0 {
        f.norm() / den.sqrt()
    } else {
        0.0
    }
}
