//! DENA and DENA-DIFF (Secs. 2.2.2-2.2.3, Sec. 5.2.3): one NARX model per cluster of the
//! training rows, weighted per step by the cluster probabilities of the current input.
//!
//! Training (Fig. 2.3): the rows of Eq. 2.9 at the base lags are clustered by the
//! Dirichlet-process mixture ([`DpGmm`]); the components above the effective weight are the
//! `Q` clusters; the rows are partitioned by Eqs. 2.15 and 2.18 ([`crate::partition`]); a
//! base model is trained per cluster (Eq. 2.19). DENA-DIFF (Fig. 2.5) trains, per cluster,
//! one model for each number `r` of added lags (Eqs. 2.28-2.31) on the cluster's rows from
//! the training series and keeps the `r` of least one-step error on its rows from held-out
//! validation series (Eqs. 2.32-2.34). The split is by series, not by row: neighbouring rows
//! of one path are nearly copies of each other, and a row split would score interpolation.
//!
//! Prediction (Fig. 2.4): at step `k` the input at the base lags gives the cluster
//! probabilities (Eq. 2.21), cut and renormalised into weights (Eqs. 2.22-2.23); the mean
//! is the weighted mean of the models' means (Eqs. 2.24, 2.35, 5.26) and the variance the
//! weighted sum `sum w_i^2 sigma_i^2` (Eqs. 2.25, 5.27); the mean is fed back (Eq. 2.26).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::base::{BaseModel, Learner, Scratch};
use crate::dpgmm::{DpGmm, DpGmmParams, KeptWeights};
use crate::error::{NarxError, Result};
use crate::lags::{Lags, NarxData, Series};
use crate::partition::{PartitionRule, effective_components, partition, restrict};

/// How DENA-DIFF scores a cluster's lag counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LagCriterion {
    /// Eq. 2.32 as printed: the one-step error of the cluster's model on the cluster's
    /// validation rows (true lags as inputs).
    OneStep,
    /// The error of the whole ensemble run recursively (Eq. 2.26) along the held-out
    /// validation series, choosing each cluster's `r` in turn with the others fixed
    /// (starting from the one-step choices). One-step errors fall as lags are added, while
    /// a model with many output lags can be unstable in closed loop; this scores what the
    /// model is used for. The default.
    #[default]
    Recursive,
}

/// What DENA-DIFF tried for one cluster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LagChoice {
    /// Added lags `r` tried (Eq. 2.28).
    pub added: Vec<usize>,
    /// One-step validation RMSE of each (Eq. 2.32 over `sqrt(n)`).
    pub errors: Vec<f64>,
    /// Recursive validation RMSE of the ensemble with each (empty for
    /// [`LagCriterion::OneStep`]).
    #[serde(default)]
    pub recursive_errors: Vec<f64>,
    /// The chosen `r_i*` (Eq. 2.34).
    pub chosen: usize,
    /// Validation rows.
    pub validation_rows: usize,
}

/// How a DENA model was trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DenaReport {
    /// Training rows `N_T`.
    pub rows: usize,
    /// Rows the mixture was fitted on (a seeded subset when `N_T` is large).
    pub gmm_rows: usize,
    /// Mixture components `K` and effective clusters `Q`.
    pub components: usize,
    /// Effective clusters `Q`.
    pub clusters: usize,
    /// Expected weights of all components.
    pub weights: Vec<f64>,
    /// Effective clusters after each variational iteration (Fig. 2.11).
    pub cluster_history: Vec<usize>,
    /// Lower bound after each iteration.
    pub lower_bound: Vec<f64>,
    /// Rows of each cluster (Eq. 2.16) and how many Eq. 2.18 added.
    pub cluster_sizes: Vec<usize>,
    /// Rows added by the minimum-size rule.
    pub topped_up: Vec<usize>,
    /// The lags of each cluster's model (`p`, `q`).
    pub lags: Vec<Lags>,
    /// DENA-DIFF's lag search per cluster (empty for DENA).
    pub lag_search: Vec<LagChoice>,
}

/// A dynamic ensemble of NARX models (DENA, or DENA-DIFF when the models' lags differ).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Dena {
    /// The mixture over rows at `gmm_lags`.
    pub gmm: DpGmm,
    /// Mixture components that are clusters.
    pub kept: Vec<usize>,
    /// Lags of the rows the mixture sees.
    pub gmm_lags: Lags,
    /// One model per cluster, in the order of `kept`.
    pub models: Vec<BaseModel>,
    /// The overlap and minimum-size rules (the cut-off of Eq. 2.23 is its threshold).
    pub rule: PartitionRule,
    /// How it was trained.
    pub report: DenaReport,
}

/// Options of [`Dena::train`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DenaOptions {
    /// Base lags (DENA: every model's; DENA-DIFF: the mixture's and the smallest tried).
    pub lags: Lags,
    /// The mixture.
    pub gmm: DpGmmParams,
    /// Most rows the mixture is fitted on (default 5000; a seeded subset beyond).
    pub gmm_max_rows: usize,
    /// Partition rules.
    pub rule: PartitionRule,
    /// DENA-DIFF's added lags `r` (empty: DENA). The dissertation tries `r = 1..V`; `0`
    /// may be included to let a cluster keep the base lags.
    pub added_lags: Vec<usize>,
    /// Fraction of the training series held out for DENA-DIFF's choice (default 0.2).
    pub validation_fraction: f64,
    /// How DENA-DIFF scores the lag counts (default [`LagCriterion::Recursive`]).
    #[serde(default)]
    pub criterion: LagCriterion,
}

impl Default for DenaOptions {
    fn default() -> Self {
        DenaOptions {
            lags: Lags::new(10, 10),
            gmm: DpGmmParams::default(),
            gmm_max_rows: 5000,
            rule: PartitionRule::default(),
            added_lags: Vec::new(),
            validation_fraction: 0.2,
            criterion: LagCriterion::default(),
        }
    }
}

impl Dena {
    /// Trains DENA (or DENA-DIFF when `opts.added_lags` is not empty) with `learner` as the
    /// base model of every cluster.
    pub fn train(
        series: &[Series],
        learner: &Learner,
        opts: &DenaOptions,
        seed: u64,
    ) -> Result<Dena> {
        learner.check()?;
        let max_r = opts.added_lags.iter().copied().max().unwrap_or(0);
        let start = opts.lags.plus(max_r).first_step();
        let data = NarxData::build(series, opts.lags, start)?;
        let (gmm, gmm_rows) = fit_mixture(&data, opts, seed)?;
        let k = gmm.components();
        let kept = effective_components(gmm.weights(), opts.rule.effective_weight);
        let q = kept.len();
        let resp = restrict(&gmm.predict_proba_batch(&data.x, data.n), k, &kept);
        let part = partition(&resp, q, &opts.rule);
        let holdout = holdout_series(series.len(), opts.validation_fraction, seed);
        let mut models = Vec::with_capacity(q);
        let mut lag_search = Vec::new();
        let mut candidates = Vec::new();
        for (i, members) in part.members.iter().enumerate() {
            let cluster_seed = seed.wrapping_add(1 + i as u64);
            if opts.added_lags.is_empty() {
                let rows = data.subset(members);
                models.push(BaseModel::fit(learner, &rows, opts.lags, cluster_seed)?);
            } else {
                let origin: Vec<(usize, usize)> = members.iter().map(|&j| data.origin[j]).collect();
                let (cands, choice) =
                    train_candidates(series, &origin, &holdout, learner, opts, cluster_seed)?;
                candidates.push(cands);
                lag_search.push(choice);
            }
        }
        if !candidates.is_empty() {
            let mut pick: Vec<usize> = lag_search
                .iter()
                .map(|c| c.added.iter().position(|r| *r == c.chosen).unwrap_or(0))
                .collect();
            if opts.criterion == LagCriterion::Recursive && holdout.iter().any(|h| *h) {
                let ctx: ValidationContext<'_> = (&gmm, &kept, opts, series, &holdout, start);
                for i in 0..q {
                    let mut errs = Vec::with_capacity(candidates[i].len());
                    for r in 0..candidates[i].len() {
                        pick[i] = r;
                        errs.push(ensemble_validation(&ctx, &candidates, &pick)?);
                    }
                    pick[i] = argmin(&errs);
                    lag_search[i].chosen = lag_search[i].added[pick[i]];
                    lag_search[i].recursive_errors = errs;
                }
            }
            for (c, p) in candidates.into_iter().zip(&pick) {
                models.push(
                    c.into_iter().nth(*p).ok_or_else(|| {
                        NarxError::Numerical("a lag candidate went missing".into())
                    })?,
                );
            }
        }
        let trace = gmm.trace();
        let report = DenaReport {
            rows: data.n,
            gmm_rows,
            components: k,
            clusters: q,
            weights: gmm.weights().to_vec(),
            cluster_history: trace.effective_clusters.clone(),
            lower_bound: trace.lower_bounds.clone(),
            cluster_sizes: part.members.iter().map(Vec::len).collect(),
            topped_up: part.topped_up.clone(),
            lags: models.iter().map(BaseModel::lags).collect(),
            lag_search,
        };
        Ok(Dena {
            gmm,
            kept,
            gmm_lags: opts.lags,
            models,
            rule: opts.rule,
            report,
        })
    }

    /// A DENA from given parts (e.g. to test the ensemble algebra): the mixture, the
    /// components that are clusters and one model per cluster.
    pub fn from_parts(
        gmm: DpGmm,
        kept: Vec<usize>,
        gmm_lags: Lags,
        models: Vec<BaseModel>,
        rule: PartitionRule,
    ) -> Result<Dena> {
        if kept.len() != models.len() || kept.is_empty() {
            return Err(NarxError::InvalidInput(format!(
                "{} clusters but {} models",
                kept.len(),
                models.len()
            )));
        }
        if let Some(&c) = kept.iter().find(|&&c| c >= gmm.components()) {
            return Err(NarxError::InvalidInput(format!(
                "cluster {c} is not a component of a {}-component mixture",
                gmm.components()
            )));
        }
        if gmm.dim() != gmm_lags.dim() {
            return Err(NarxError::InvalidInput(format!(
                "the mixture has {} inputs but its lags make rows of {}",
                gmm.dim(),
                gmm_lags.dim()
            )));
        }
        let report = DenaReport {
            rows: 0,
            gmm_rows: 0,
            components: gmm.components(),
            clusters: kept.len(),
            weights: gmm.weights().to_vec(),
            cluster_history: Vec::new(),
            lower_bound: Vec::new(),
            cluster_sizes: Vec::new(),
            topped_up: Vec::new(),
            lags: models.iter().map(BaseModel::lags).collect(),
            lag_search: Vec::new(),
        };
        Ok(Dena {
            gmm,
            kept,
            gmm_lags,
            models,
            rule,
            report,
        })
    }

    /// The first step with a full row for the mixture and every model.
    pub fn first_step(&self) -> usize {
        self.models
            .iter()
            .map(|m| m.lags().first_step())
            .chain([self.gmm_lags.first_step()])
            .max()
            .unwrap_or(0)
    }

    /// Number of clusters `Q`.
    pub fn clusters(&self) -> usize {
        self.kept.len()
    }

    /// The ensemble weights of Eqs. 2.21-2.23 for the input at step `k` (into `w`, length
    /// `Q`), using `buf` (from [`Dena::scratch`]) as scratch: the responsibilities of the
    /// clusters (the kept components, renormalised over them), cut at the threshold of
    /// Eq. 2.23 and renormalised. [`crate::NarxModel::step_batch`] computes the same bits
    /// for many samples at once.
    pub fn weights_into(
        &self,
        u: &[f64],
        a: &[f64],
        k: usize,
        w: &mut [f64],
        buf: &mut DenaScratch,
    ) {
        let kw = self.kept_weights();
        let row = &mut buf.row[..kw.dim()];
        self.gmm_lags.row_into(u, a, k, row);
        buf.lane.resize(kw.scratch_len(), 0.0);
        kw.weights::<_, 1>(faer::traits::pulp::Scalar, row, &mut buf.lane, w);
    }

    /// The mixture's view for the weights of [`Dena::weights_into`].
    pub(crate) fn kept_weights(&self) -> KeptWeights<'_> {
        let threshold = self.rule.threshold(self.kept.len());
        self.gmm
            .kept_weights(&self.kept, threshold, self.gmm_lags.dim())
    }

    /// Scratch buffers sized for this model.
    pub fn scratch(&self) -> DenaScratch {
        let d = self
            .models
            .iter()
            .map(|m| m.lags().dim())
            .chain([self.gmm_lags.dim()])
            .max()
            .unwrap_or(0);
        DenaScratch {
            row: vec![0.0; d],
            proba: vec![0.0; self.gmm.components()],
            base: Scratch::default(),
            lane: vec![0.0; self.gmm.dim()],
        }
    }
}

/// Reusable buffers of a DENA prediction step.
#[derive(Debug)]
pub struct DenaScratch {
    /// A row of the largest lags.
    pub row: Vec<f64>,
    /// Probabilities of all `K` components (not used by [`Dena::weights_into`] any more;
    /// kept for callers that compute them with [`DpGmm::predict_proba`]).
    pub proba: Vec<f64>,
    /// Base-model buffers.
    pub base: Scratch,
    /// Scratch of the weights (a row less a component mean).
    lane: Vec<f64>,
}

/// The mixture on at most `gmm_max_rows` rows (a seeded subset, in row order).
fn fit_mixture(data: &NarxData, opts: &DenaOptions, seed: u64) -> Result<(DpGmm, usize)> {
    if data.n > opts.gmm_max_rows {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x676d_6d72_6f77);
        let mut idx = rand::seq::index::sample(&mut rng, data.n, opts.gmm_max_rows).into_vec();
        idx.sort_unstable();
        let sub = data.subset(&idx);
        Ok((DpGmm::fit(&sub.x, sub.n, sub.d, &opts.gmm, seed)?, sub.n))
    } else {
        Ok((
            DpGmm::fit(&data.x, data.n, data.d, &opts.gmm, seed)?,
            data.n,
        ))
    }
}

/// Which training series are held out for validation: `ceil(fraction n)` of them, at least
/// one and at most `n - 1`, drawn from `seed` (none when there is one series).
pub(crate) fn holdout_series(n: usize, fraction: f64, seed: u64) -> Vec<bool> {
    let mut out = vec![false; n];
    if n < 2 {
        return out;
    }
    let m = ((fraction * n as f64).ceil() as usize).clamp(1, n - 1);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x686f_6c64));
    for &i in &idx[..m] {
        out[i] = true;
    }
    out
}

/// DENA-DIFF for one cluster (Eqs. 2.28-2.33): a model per added lag count on the rows from
/// training series, with its one-step error on the rows from held-out series, and the
/// one-step choice (Eq. 2.34). With no held-out rows (one series, or a cluster that lives
/// in the training series only) the cluster's last fifth of rows in series order is the
/// validation set.
fn train_candidates(
    series: &[Series],
    origin: &[(usize, usize)],
    holdout: &[bool],
    learner: &Learner,
    opts: &DenaOptions,
    seed: u64,
) -> Result<(Vec<BaseModel>, LagChoice)> {
    let (mut train, mut valid): (Vec<_>, Vec<_>) =
        origin.iter().copied().partition(|&(s, _)| !holdout[s]);
    if valid.is_empty() || train.len() < 2 {
        let mut all = origin.to_vec();
        all.sort_unstable();
        let cut = (all.len() * 4 / 5).max(1);
        valid = all.split_off(cut);
        train = all;
    }
    if opts.added_lags.is_empty() {
        return Err(NarxError::InvalidParam {
            field: "added_lags".into(),
            message: "DENA-DIFF needs at least one lag count to try".into(),
        });
    }
    let mut models = Vec::with_capacity(opts.added_lags.len());
    let mut errors = Vec::with_capacity(opts.added_lags.len());
    for &r in &opts.added_lags {
        let lags = opts.lags.plus(r);
        let tr = NarxData::rows(series, lags, train.clone());
        let va = NarxData::rows(series, lags, valid.clone());
        let model = BaseModel::fit(learner, &tr, lags, seed)?;
        errors.push(if va.n > 0 {
            model.one_step_rmse(&va)?
        } else {
            0.0
        });
        models.push(model);
    }
    let chosen = opts.added_lags[argmin(&errors)];
    Ok((
        models,
        LagChoice {
            added: opts.added_lags.clone(),
            errors,
            recursive_errors: Vec::new(),
            chosen,
            validation_rows: valid.len(),
        },
    ))
}

/// Index of the smallest value (the first of equals; NaN counts as largest).
fn argmin(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if x.total_cmp(&v[best]).is_lt() {
            best = i;
        }
    }
    best
}

/// What the recursive criterion needs: the mixture, its clusters, the options, the series,
/// which are held out, and the first step every candidate can predict.
type ValidationContext<'a> = (
    &'a DpGmm,
    &'a [usize],
    &'a DenaOptions,
    &'a [Series],
    &'a [bool],
    usize,
);

/// RMSE over the held-out series of the ensemble with cluster `i`'s candidate `pick[i]`,
/// run recursively from the true first `start` accelerations.
fn ensemble_validation(
    ctx: &ValidationContext<'_>,
    candidates: &[Vec<BaseModel>],
    pick: &[usize],
) -> Result<f64> {
    let (gmm, kept, opts, series, holdout, start) = *ctx;
    let models: Vec<BaseModel> = candidates
        .iter()
        .zip(pick)
        .map(|(c, &p)| c[p].clone())
        .collect();
    let d = Dena::from_parts(gmm.clone(), kept.to_vec(), opts.lags, models, opts.rule)?;
    holdout_rmse(series, holdout, start, |u, a0| d.predict_mean(u, a0))
}

/// RMSE, pooled over the held-out series' steps from `start` on, of a recursive mean
/// `predict(u, a_init)` started from the true first `start` accelerations (a non-finite
/// prediction counts as an infinite error).
pub(crate) fn holdout_rmse(
    series: &[Series],
    holdout: &[bool],
    start: usize,
    predict: impl Fn(&[f64], &[f64]) -> Result<Vec<f64>>,
) -> Result<f64> {
    let (mut sq, mut n) = (0.0, 0usize);
    for (s, _) in series.iter().zip(holdout).filter(|(_, h)| **h) {
        if s.len() <= start {
            continue;
        }
        let m = predict(&s.u, &s.a[..start])?;
        for (x, y) in m[start..].iter().zip(&s.a[start..]) {
            let e = x - y;
            sq += if e.is_finite() { e * e } else { f64::INFINITY };
        }
        n += s.len() - start;
    }
    Ok((sq / n.max(1) as f64).sqrt())
}
