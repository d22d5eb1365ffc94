//! SILK: single-loop adaptive Kriging for the MMR of a path (Hu and Mahadevan 2016; the
//! dissertation's Sec. 3.2.2, Eqs. 3.17-3.28).
//!
//! *Initial design* (Eqs. 3.17-3.18). `N_in` points from one Latin hypercube of `1 + d_g`
//! columns per property group (slope, soil): the first column picks the group's ID among
//! those the path crosses (its `N_ID` strata of equal width), the others are unit values
//! `u` mapped to the ID's training interval `theta_L + u (theta_U - theta_L)` with
//! `theta = mu -/+ k sigma` ([`SilkOptions::interval_sigmas`], 3 by default). The true
//! model is evaluated there and a Kriging model fitted (`surrogate-gp`, maximum likelihood).
//!
//! *Learning* (Eqs. 3.21-3.25). Over the realizations of the path's fields (the samples of
//! [`PathFields`]; sample `i` at point `j` is `y_ij`), `Q = |mu_V - e| / sigma_V` (Eq. 3.24).
//! A sample already predicted to fail with `Q >= 2` at some point is settled
//! (`Q_min = Q_e`, taken as `+inf`, Eq. 3.23); otherwise `Q_min(i) = min_j Q`. The next
//! training point is the realization `y_{i* j*}` with `i* = argmin Q_min` and
//! `j* = argmin_j Q(i*, j)` (Eqs. 3.22, 3.25); ties go to the lowest index.
//!
//! *Stopping* (Eqs. 3.26-3.27). With `N_2` the samples with `Q_min < 2`, and `N_f1`, `N_f2`
//! the samples predicted to fail with `Q_min >= 2` and `< 2`, the largest relative error of
//! the failure count if the uncertain samples were all misclassified is
//! `eps_r^max = max over N*_f2 in [0, N_2] of |N_f2 - N*_f2| / (N_f1 + N*_f2)`, attained at
//! an end of the interval; learning stops when it is below [`SilkOptions::eps_stop`]
//! (0.05) or after [`SilkOptions::max_calls`] model calls (then `converged` is false). A
//! ratio `0 / 0` (no failure either way) counts as 0.
//!
//! `Pf` is the fraction of samples whose predicted mean falls below `e` at some point
//! (the complement of Eq. 3.28). The learning pass runs in parallel over tiles of samples;
//! with the seed's streams fixed the result does not depend on the thread count.

use ormp_core::doe::LatinHypercube;
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use surrogate_gp::{Gp, GpParams, ValidGpParams};

use super::{PathFields, TILE};
use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;
use crate::smr::model::SpeedModel;

/// Options of [`silk`]; every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SilkOptions {
    /// Initial training points `N_in` (default 15, the dissertation's Ch. 3 case).
    pub initial: usize,
    /// Training intervals `mu -/+ k sigma` of Eq. 3.18 (default `k = 3`).
    pub interval_sigmas: f64,
    /// Stop when `eps_r^max` falls below this (default 0.05, Eq. 3.26).
    pub eps_stop: f64,
    /// Largest number of true-model calls, initial design included (default 200).
    pub max_calls: usize,
    /// The Kriging fit (default: `GpParams::default()` with 3 starts).
    pub gp: GpParams,
    /// Seed of the initial design (default 0).
    pub seed: u64,
}

impl Default for SilkOptions {
    fn default() -> Self {
        SilkOptions {
            initial: 15,
            interval_sigmas: 3.0,
            eps_stop: 0.05,
            max_calls: 200,
            gp: GpParams {
                restarts: 3,
                ..GpParams::default()
            },
            seed: 0,
        }
    }
}

/// One learning iteration: the state before the next point is added.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SilkIteration {
    /// True-model calls so far.
    pub calls: usize,
    /// Failure probability on the current surrogate.
    pub pf: f64,
    /// `eps_r^max` of Eq. 3.27.
    pub eps_max: f64,
    /// `N_2`: samples with `Q_min < 2`.
    pub uncertain: usize,
}

/// What [`silk`] found.
#[derive(Debug, Clone)]
pub struct SilkResult {
    /// Mission failure probability `1 - MMR` on the final surrogate, with COV and interval.
    pub failure: Estimate,
    /// True-model calls, initial design included.
    pub calls: usize,
    /// Whether the stopping rule held (else the call budget ran out).
    pub converged: bool,
    /// Every iteration, the last one being the final state.
    pub history: Vec<SilkIteration>,
    /// The final Kriging model.
    pub gp: Gp,
    /// Training inputs (row-major) and true speeds.
    pub train_x: Vec<f64>,
    /// True speeds at the training inputs.
    pub train_y: Vec<f64>,
}

impl SilkResult {
    /// The final surrogate as a speed model (mean and standard deviation of Eq. 3.20), e.g.
    /// for the likelihood of Eq. 3.32 in the during-mission filter.
    pub fn model(&self) -> KrigingModel {
        KrigingModel {
            gp: self.gp.clone(),
        }
    }
}

/// A Kriging model of the speed on raw inputs, as a [`SpeedModel`] (Eq. 3.20).
#[derive(Debug, Clone)]
pub struct KrigingModel {
    gp: Gp,
}

impl KrigingModel {
    /// The model of `gp`.
    pub fn new(gp: Gp) -> Self {
        KrigingModel { gp }
    }
}

impl SpeedModel for KrigingModel {
    fn dim(&self) -> usize {
        self.gp.dim()
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        match std {
            Some(s) => {
                self.gp.predict_into(x, mean, s)?;
                for v in s.iter_mut() {
                    *v = v.max(0.0).sqrt();
                }
            }
            None => self.gp.predict_mean_into(x, mean)?,
        }
        Ok(())
    }
}

/// Per-sample outcome of a learning pass.
struct SampleQ {
    q_min: f64,
    j_star: u32,
    failed: bool,
}

/// SILK on the realizations of `fields` (every point of the path) for failure below
/// `threshold` with the true `model` (module docs).
pub fn silk<M: SpeedModel + ?Sized>(
    fields: &PathFields,
    threshold: f64,
    model: &M,
    options: &SilkOptions,
) -> Result<SilkResult> {
    check(fields, threshold, model, options)?;
    let gp_params = options.gp.check()?;
    let d = fields.dim();
    let (mut train_x, mut train_y) = initial_design(fields, model, options)?;
    let mut history = Vec::new();
    loop {
        let gp = fit(&train_x, &train_y, d, &gp_params)?;
        let qs = learning_pass(fields, threshold, &gp)?;
        let it = summarise(&qs, train_y.len());
        history.push(it);
        let converged = it.eps_max < options.eps_stop;
        if converged || train_y.len() >= options.max_calls {
            let failures = qs.iter().filter(|q| q.failed).count() as u64;
            return Ok(SilkResult {
                failure: Estimate::from_counts(failures, qs.len() as u64),
                calls: train_y.len(),
                converged,
                history,
                gp,
                train_x,
                train_y,
            });
        }
        // Eqs. 3.21-3.25: the sample with the smallest Q_min, at its worst point.
        let (i_star, q) = qs
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.q_min.total_cmp(&b.1.q_min))
            .ok_or_else(|| ReliabilityError::invalid("samples", 0, "need at least one"))?;
        let row = fields.row(i_star, q.j_star as usize);
        let v = evaluate(model, &row)?;
        train_x.extend_from_slice(&row);
        train_y.push(v);
    }
}

fn check<M: SpeedModel + ?Sized>(
    fields: &PathFields,
    threshold: f64,
    model: &M,
    options: &SilkOptions,
) -> Result<()> {
    if fields.points().is_empty() {
        return Err(ReliabilityError::invalid(
            "path",
            "no points",
            "SILK needs at least one point",
        ));
    }
    if model.dim() != fields.dim() {
        return Err(ReliabilityError::DimensionMismatch {
            what: "speed model inputs against the table's parameters",
            expected: fields.dim(),
            got: model.dim(),
        });
    }
    if !threshold.is_finite() {
        return Err(ReliabilityError::invalid(
            "threshold",
            threshold,
            "must be finite",
        ));
    }
    if options.initial < 2 || options.initial > options.max_calls {
        return Err(ReliabilityError::invalid(
            "SILK initial points",
            options.initial,
            "need at least 2 and at most max_calls",
        ));
    }
    if !(options.interval_sigmas > 0.0 && options.interval_sigmas.is_finite()) {
        return Err(ReliabilityError::invalid(
            "SILK interval_sigmas",
            options.interval_sigmas,
            "must be positive and finite",
        ));
    }
    if !(options.eps_stop > 0.0 && options.eps_stop.is_finite()) {
        return Err(ReliabilityError::invalid(
            "SILK eps_stop",
            options.eps_stop,
            "must be positive and finite",
        ));
    }
    Ok(())
}

fn evaluate<M: SpeedModel + ?Sized>(model: &M, row: &[f64]) -> Result<f64> {
    let mut v = [0.0];
    model.predict(row, &mut v, None)?;
    if !v[0].is_finite() {
        return Err(ReliabilityError::NonFinite {
            what: "speed model".into(),
            value: v[0],
            point: row.to_vec(),
        });
    }
    Ok(v[0])
}

fn fit(x: &[f64], y: &[f64], d: usize, params: &ValidGpParams) -> Result<Gp> {
    Ok(Gp::fit(x, y.len(), d, y, params)?)
}

/// An ID and the `(mean, std)` of each of its parameters.
type IdMoments = (i32, Vec<(f64, f64)>);

/// Eqs. 3.17-3.18 (module docs): rows of the true model's inputs and its speeds.
fn initial_design<M: SpeedModel + ?Sized>(
    fields: &PathFields,
    model: &M,
    options: &SilkOptions,
) -> Result<(Vec<f64>, Vec<f64>)> {
    // Per group, the IDs on the path and, per ID, its fields in parameter order.
    let d = fields.dim();
    let mut groups: Vec<(u8, Vec<IdMoments>)> = Vec::new();
    let mut columns: Vec<u8> = Vec::new();
    for f in 0..fields.field_count() {
        let info = fields.field_info(f);
        let g = match groups.iter().position(|(g, _)| *g == info.group) {
            Some(g) => g,
            None => {
                groups.push((info.group, Vec::new()));
                groups.len() - 1
            }
        };
        let ids = &mut groups[g].1;
        let k = match ids.iter().position(|(id, _)| *id == info.id) {
            Some(k) => k,
            None => {
                ids.push((info.id, Vec::new()));
                ids.len() - 1
            }
        };
        let params = &mut ids[k].1;
        if params.len() <= info.parameter {
            params.resize(info.parameter + 1, (f64::NAN, f64::NAN));
        }
        params[info.parameter] = (info.mean, info.std);
    }
    groups.sort_by_key(|(g, _)| *g);
    for (g, ids) in &mut groups {
        ids.sort_by_key(|(id, _)| *id);
        columns.push(*g);
    }
    let width: usize = groups.iter().map(|(_, ids)| 1 + ids[0].1.len()).sum();
    let key: u64 = Streams::new(options.seed)
        .domain(domains::SILK)
        .stream(0)
        .random();
    let lhs = LatinHypercube::new(options.initial, width, key);
    let k = options.interval_sigmas;
    let mut x = Vec::with_capacity(options.initial * d);
    let mut u = vec![0.0; width];
    for i in 0..options.initial {
        lhs.row(i, &mut u);
        let mut c = 0;
        for (_, ids) in &groups {
            let pick = ((u[c] * ids.len() as f64) as usize).min(ids.len() - 1);
            c += 1;
            for &(mean, std) in &ids[pick].1 {
                x.push(mean - k * std + u[c] * 2.0 * k * std);
                c += 1;
            }
        }
    }
    debug_assert_eq!(x.len(), options.initial * d);
    let mut y = vec![0.0; options.initial];
    model.predict(&x, &mut y, None)?;
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(ReliabilityError::NonFinite {
            what: "speed model".into(),
            value: y[i],
            point: x[i * d..(i + 1) * d].to_vec(),
        });
    }
    Ok((x, y))
}

/// `Q_min`, `j*` and the predicted failure of every sample (Eqs. 3.23-3.25).
fn learning_pass(fields: &PathFields, threshold: f64, gp: &Gp) -> Result<Vec<SampleQ>> {
    let (n, d, points) = (fields.samples(), fields.dim(), fields.points().len());
    let tiles: Vec<Vec<SampleQ>> = (0..n.div_ceil(TILE))
        .into_par_iter()
        .map(|t| {
            let s0 = t * TILE;
            let len = TILE.min(n - s0);
            let rows = fields.tile_rows((0, points), (s0, len));
            let mut out: Vec<SampleQ> = (0..len)
                .map(|_| SampleQ {
                    q_min: f64::INFINITY,
                    j_star: 0,
                    failed: false,
                })
                .collect();
            let mut settled = vec![false; len];
            let (mut mean, mut var) = (vec![0.0; len], vec![0.0; len]);
            let mut scratch = surrogate_gp::PredictScratch::new();
            for (j, block) in rows.chunks(len * d).enumerate() {
                gp.predict_into_with(block, &mut mean, &mut var, &mut scratch)?;
                for s in 0..len {
                    let sd = var[s].max(0.0).sqrt();
                    let q = (mean[s] - threshold).abs() / sd;
                    let o = &mut out[s];
                    if mean[s] < threshold {
                        o.failed = true;
                        if q >= 2.0 {
                            settled[s] = true;
                        }
                    }
                    if q < o.q_min {
                        o.q_min = q;
                        o.j_star = j as u32;
                    }
                }
            }
            for (o, settled) in out.iter_mut().zip(settled) {
                if settled {
                    o.q_min = f64::INFINITY;
                }
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    Ok(tiles.into_iter().flatten().collect())
}

/// The iteration's `Pf`, `N_2` and `eps_r^max` (Eq. 3.27, module docs).
fn summarise(qs: &[SampleQ], calls: usize) -> SilkIteration {
    let (mut n2, mut nf1, mut nf2) = (0usize, 0usize, 0usize);
    for q in qs {
        let uncertain = q.q_min < 2.0;
        n2 += usize::from(uncertain);
        if q.failed {
            if uncertain {
                nf2 += 1;
            } else {
                nf1 += 1;
            }
        }
    }
    SilkIteration {
        calls,
        pf: (nf1 + nf2) as f64 / qs.len() as f64,
        eps_max: eps_max(nf1, nf2, n2),
        uncertain: n2,
    }
}

/// `max over x in [0, n2] of |nf2 - x| / (nf1 + x)`, at an end of the interval (the ratio
/// falls up to `x = nf2` and rises after it); `0 / 0` counts as 0.
pub fn eps_max(nf1: usize, nf2: usize, n2: usize) -> f64 {
    let ratio = |x: usize| {
        let num = nf2.abs_diff(x) as f64;
        let den = (nf1 + x) as f64;
        if num == 0.0 { 0.0 } else { num / den }
    };
    ratio(0).max(ratio(n2))
}
