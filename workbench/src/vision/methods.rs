//! The four robust estimators of F, each a sampler/scorer pair in the one consensus loop
//! (robust-estimation.md §2, §4; TH Table 5.2's RO/MO and RP).

use super::consensus::{estimate, Config, ConsensusError, Estimate, Model, Refinement};
use super::fundamental::Correspondence;
use super::rng::Rng;
use super::sampling::{Prosac, Pursac, PursacParams, Uniform};
use super::scoring::{InlierCount, Mlesac};

/// A robust estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Purposive sampling (ranked, spread pool; inlier-subset LO; iterative least squares),
    /// inlier-count score (TH's RP).
    Pursac,
    /// Uniform minimal samples, inlier count, one refit [FB].
    Ransac,
    /// Uniform minimal samples, mixture likelihood with EM for γ, one refit [TZ].
    Mlesac,
    /// Progressive samples by match score, inlier count, one refit [PS].
    Prosac,
}

impl Method {
    pub const ALL: [Method; 4] = [
        Method::Pursac,
        Method::Ransac,
        Method::Mlesac,
        Method::Prosac,
    ];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::Pursac => "pursac",
            Method::Ransac => "ransac",
            Method::Mlesac => "mlesac",
            Method::Prosac => "prosac",
        }
    }
}

/// Correspondence indices by descending score. Equal scores — all of them when there are no
/// scores — are put in an order drawn from `rng`, so that the order of a file never poses as
/// a ranking.
#[must_use]
pub fn ranked(scores: Option<&[f64]>, n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        idx.swap(i, rng.below(i + 1));
    }
    if let Some(s) = scores {
        let key = |i: usize| s.get(i).copied().unwrap_or(f64::NEG_INFINITY);
        idx.sort_by(|&a, &b| key(b).total_cmp(&key(a)));
    }
    idx
}

/// Diagonal of the bounding box of the image-2 points, px: the outlier window of MLESAC and
/// the scale of PROSAC's β when the image size is not known.
fn extent_px(pts: &[Correspondence]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[2 + k]);
            hi[k] = hi[k].max(p[2 + k]);
        }
    }
    let d = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

/// Estimates F from `pts` (pixels) with `method`; `scores` (higher = better) rank the
/// correspondences for PROSAC and PURSAC. `seed` fixes every random choice.
pub fn estimate_fundamental(
    pts: &[Correspondence],
    scores: Option<&[f64]>,
    method: Method,
    cfg: &Config,
    seed: u64,
) -> Result<Estimate, ConsensusError> {
    estimate_model(pts, scores, &Model::Fundamental, method, cfg, seed)
}

/// Estimates `model` (F, or E of a calibrated pair, returned as the F in pixels it implies)
/// from `pts` (pixels) with `method`, as [`estimate_fundamental`].
pub fn estimate_model(
    pts: &[Correspondence],
    scores: Option<&[f64]>,
    model: &Model,
    method: Method,
    cfg: &Config,
    seed: u64,
) -> Result<Estimate, ConsensusError> {
    let m = model.sample_size();
    let mut rng = Rng::seeded(seed);
    let extent = extent_px(pts);
    // PS β: chance that a wrong F has a random correspondence within the threshold — the
    // width of the band around an epipolar line over the extent of the image.
    let beta = (2.0 * cfg.threshold_px / extent).clamp(1e-4, 0.5);
    match method {
        Method::Ransac => estimate(
            pts,
            model,
            &mut Uniform::new(pts.len(), m),
            &InlierCount,
            Refinement::Refit,
            cfg,
            &mut rng,
        ),
        Method::Mlesac => estimate(
            pts,
            model,
            &mut Uniform::new(pts.len(), m),
            &Mlesac { window_px: extent },
            Refinement::Refit,
            cfg,
            &mut rng,
        ),
        Method::Prosac => {
            let order = ranked(scores, pts.len(), &mut rng);
            estimate(
                pts,
                model,
                &mut Prosac::new(order, beta, m),
                &InlierCount,
                Refinement::Refit,
                cfg,
                &mut rng,
            )
        }
        Method::Pursac => {
            let order = ranked(scores, pts.len(), &mut rng);
            let params = PursacParams::for_threshold(cfg.threshold_px);
            estimate(
                pts,
                model,
                &mut Pursac::new(&order, pts, params, beta, m),
                &InlierCount,
                Refinement::Iterative,
                cfg,
                &mut rng,
            )
        }
    }
}
