//! Prediction passes of AK-MCS over the population: the full pass, the heuristic active set
//! and the bounded screen, which re-predicts after each added design point only the rows
//! whose `U` (Echard et al. 2011, Eq. 12; Eq. 4.12 here) could have fallen to the stopping
//! level.
//!
//! *The bound.* At fixed hyperparameters, adding the observation `y*` at `x*` to a Kriging
//! model is a Bayesian update of the Gaussian process (the universal-Kriging mean and
//! variance are the posterior under a flat prior on the trend coefficients). With `c(x, x*)`
//! the posterior covariance before the update, `e* = y* - mu(x*)` the innovation and
//! `s*^2 = sigma^2(x*) + sigma_p^2 (lambda + jitter)` its variance (`sigma_p^2` the process
//! variance, `lambda` the noise ratio):
//!
//! `mu'(x) = mu(x) + c(x, x*) e* / s*^2`, `sigma'^2(x) = sigma^2(x) - c(x, x*)^2 / s*^2`.
//!
//! By Cauchy-Schwarz `|c(x, x*)| <= sigma(x) sigma(x*) <= sigma(x) s*`, so
//! `|mu'(x) - mu(x)| <= sigma(x) t` with `t = |e*| / s*`, the variance never grows, and
//! `U'(x) >= U(x) - t`. The model also re-profiles `sigma_p^2` when it grows by a row,
//! which rescales every variance by the same factor and leaves the means alone, so the
//! bound is kept in units of the unit-variance process: with `V = |mu| / sqrt(sigma^2 /
//! sigma_p^2) = U sigma_p`, each update lowers `V` by at most `t' = t sigma_p` (the `sigma_p`
//! before the update), and after any number of updates since row `x` was last predicted
//!
//! `U_now(x) >= (V_then(x) - sum t') / sigma_p,now`.
//!
//! The screen stores `a(x) = V_then(x) + T_then` per row (`T` the running sum of `t'`) and
//! re-predicts exactly the rows with `a(x) < T_now + (u_stop + margin) sigma_p,now`. Every
//! other row keeps `U >= u_stop + margin` (it cannot be the next point while a re-predicted
//! row is below that, and it cannot block the stop) and keeps the sign of its mean, since
//! `|mu' - mu| < |mu|` (so `Pf` is exact too).
//!
//! Re-prediction is in two stages. The mean alone costs `O(n d)` per row against the
//! variance's `O(n^2)`, and the unit-variance standard deviation `sigma / sigma_p` never
//! grows, so with the fresh mean `U_now >= |mu_now| / (sigma_then / sigma_p,then)
//! / sigma_p,now`: a row whose fresh mean clears the level that way gets its new mean and
//! the tighter bound `a = |mu_now| sigma_p,then / sigma_then + T_now`, and only the others
//! get the variance (the means are the same bits either way). When no re-predicted row is below
//! `u_stop + margin` the whole population is predicted at once, so a stop is only ever
//! decided on an up-to-date population. A refit changes the hyperparameters and breaks the
//! bound: the next pass is a full one, as it is after a population growth, at least every
//! `refresh_every` iterations, and when [`Gp::add_point`] had to refactorise.
//!
//! The bound holds for [`Learning::U`] with one-row updates between refits
//! ([`Refit::Geometric`]); with [`Refit::Every`] or [`Learning::Eff`] the heuristic active
//! set of `screen_u` is used, and [`Learning::Variance`] always predicts everything.

use surrogate_gp::Gp;

use super::{Learning, Refit, State, ValidAkMcsOptions, u_value};
use crate::error::Result;
use crate::population::Population;

/// Margin in units of `U` above `u_stop` that a row's bound must clear to skip its
/// re-prediction. The bound itself needs none; the margin absorbs the last-bit differences
/// between predicting a row alone and in a batch.
pub(super) const SCREEN_MARGIN: f64 = 0.1;

/// The bounded screen's bookkeeping (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct Bound {
    /// Per row, `V = U sigma_p` at its last prediction plus the running sum `T` then.
    pub(super) a: Vec<f64>,
    /// Per row, `sigma / sigma_p` at its last variance prediction (infinite before one).
    pub(super) unit_sd: Vec<f64>,
    /// Running sum `T` of `t' = |e*| sigma_p / s*` over one-row updates.
    pub(super) tc: f64,
    /// Whether every `a` is a valid bound for the current model.
    pub(super) valid: bool,
}

impl Bound {
    /// No valid bound for `n` rows.
    pub(super) fn new(n: usize) -> Bound {
        Bound {
            a: vec![f64::NEG_INFINITY; n],
            unit_sd: vec![f64::INFINITY; n],
            tc: 0.0,
            valid: false,
        }
    }
}

/// What one prediction step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Pass {
    /// Whether every population row was predicted.
    pub(super) full: bool,
    /// Rows predicted.
    pub(super) predicted: usize,
}

impl ValidAkMcsOptions {
    /// Whether the bounded screen applies (U learning, one-row updates between refits, no
    /// forced full prediction).
    pub(super) fn bounded(&self) -> bool {
        let o = self.options();
        o.learning == Learning::U
            && matches!(o.refit, Refit::Geometric { .. })
            && !o.full_prediction
    }

    /// Predicts the population for the current model: the whole of it, the heuristic active
    /// set, or the rows the bound cannot clear (see the module docs). `since_full` counts
    /// iterations since the last full pass.
    pub(super) fn predict_step(
        &self,
        model: &Gp,
        pop: &Population,
        st: &mut State,
        since_full: usize,
    ) -> Result<Pass> {
        let o = self.options();
        let full = if o.full_prediction || o.learning == Learning::Variance {
            true
        } else if self.bounded() {
            !st.bound.valid || since_full >= o.refresh_every
        } else {
            since_full >= o.full_pass_every
        };
        if !full {
            let predicted = if self.bounded() {
                self.screened_pass(model, pop, st)?
            } else {
                Some(self.active_pass(model, pop, st)?)
            };
            if let Some(predicted) = predicted {
                return Ok(Pass {
                    full: false,
                    predicted,
                });
            }
        }
        Ok(Pass {
            full: true,
            predicted: self.full_pass(model, pop, st)?,
        })
    }

    /// Predicts every population row; rebuilds the active set and the bound.
    fn full_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<usize> {
        let mut var = vec![0.0; pop.len()];
        model.predict_into(pop.as_slice(), &mut st.mean, &mut var)?;
        for (s, v) in st.sd.iter_mut().zip(&var) {
            *s = v.max(0.0).sqrt();
        }
        let screen_u = self.options().screen_u;
        st.active = (0..pop.len())
            .filter(|&i| !st.in_design[i] && u_value(st.mean[i], st.sd[i]) < screen_u)
            .collect();
        let sp = model.process_variance().sqrt();
        let tc = st.bound.tc;
        for (i, a) in st.bound.a.iter_mut().enumerate() {
            *a = bound_of(st.mean[i], st.sd[i], sp, tc);
            st.bound.unit_sd[i] = st.sd[i] / sp;
        }
        st.bound.valid = true;
        Ok(pop.len())
    }

    /// Predicts the heuristic active rows only.
    fn active_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<usize> {
        st.active.retain(|&i| !st.in_design[i]);
        let rows = std::mem::take(&mut st.active);
        predict_rows(model, pop, &rows, st)?;
        st.active = rows;
        Ok(st.active.len())
    }

    /// The bounded screen: predicts the means of the rows whose bound is below `u_stop +
    /// margin` (and of the population rows in the design), the variances of those whose
    /// fresh mean does not clear that level, and makes these the active set. `None`
    /// (nothing predicted worth keeping) when none of them is below that level, i.e. when a
    /// full pass is needed to decide on the stop.
    fn screened_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<Option<usize>> {
        let sp = model.process_variance().sqrt();
        let tc = st.bound.tc;
        let level = self.options().u_stop + SCREEN_MARGIN;
        let limit = tc + level * sp;
        // The design's own rows too: their means count in `Pf` and moved most.
        let rows: Vec<usize> = (0..pop.len())
            .filter(|&i| st.in_design[i] || st.bound.a[i] < limit)
            .collect();
        let d = pop.dim();
        let mut xa = Vec::with_capacity(rows.len() * d);
        for &i in &rows {
            xa.extend_from_slice(pop.row(i));
        }
        let mut m = vec![0.0; rows.len()];
        model.predict_mean_into(&xa, &mut m)?;
        // Stage two: the variance where the fresh mean does not clear the level.
        let mut var_rows = Vec::new();
        for (k, &i) in rows.iter().enumerate() {
            st.mean[i] = m[k];
            if st.in_design[i] {
                continue;
            }
            let v = m[k].abs() / st.bound.unit_sd[i];
            if v >= level * sp {
                st.bound.a[i] = v + tc;
            } else {
                var_rows.push(i);
            }
        }
        predict_rows(model, pop, &var_rows, st)?;
        let mut below = false;
        for &i in &var_rows {
            st.bound.a[i] = bound_of(st.mean[i], st.sd[i], sp, tc);
            st.bound.unit_sd[i] = st.sd[i] / sp;
            below |= u_value(st.mean[i], st.sd[i]) < level;
        }
        st.active = var_rows;
        Ok(below.then_some(rows.len()))
    }

    /// Records that a point predicted `prior = (mu, sigma)` by `model` (the model before the
    /// update) and observed `gi` is about to be added by a one-row update: adds its `t'` to
    /// the running sum. Invalidates the bound when the innovation has no positive variance.
    pub(super) fn record_update(&self, model: &Gp, st: &mut State, prior: (f64, f64), gi: f64) {
        let (mu, sd) = prior;
        let sp2 = model.process_variance();
        let h = model.hyperparameters();
        let s2 = sd * sd + sp2 * (h.noise + model.jitter());
        let t = (gi - mu).abs() * sp2.sqrt() / s2.sqrt();
        if s2 > 0.0 && t.is_finite() {
            st.bound.tc += t;
        } else {
            st.bound.valid = false;
        }
    }
}

/// `a = U sigma_p + T` of a row just predicted (infinite for a row with no variance left).
fn bound_of(mean: f64, sd: f64, sp: f64, tc: f64) -> f64 {
    let u = u_value(mean, sd);
    if u.is_finite() { u * sp + tc } else { u }
}

/// Predicts the population rows `rows` into `st.mean` and `st.sd`.
fn predict_rows(model: &Gp, pop: &Population, rows: &[usize], st: &mut State) -> Result<()> {
    let d = pop.dim();
    let mut xa = Vec::with_capacity(rows.len() * d);
    for &i in rows {
        xa.extend_from_slice(pop.row(i));
    }
    let mut m = vec![0.0; rows.len()];
    let mut v = vec![0.0; rows.len()];
    model.predict_into(&xa, &mut m, &mut v)?;
    for (k, &i) in rows.iter().enumerate() {
        st.mean[i] = m[k];
        st.sd[i] = v[k].max(0.0).sqrt();
    }
    Ok(())
}
