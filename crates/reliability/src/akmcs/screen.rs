//! Prediction passes of AK-MCS over the population: the full pass, the heuristic active set
//! and the bounded screen, which re-predicts after each added design point only the rows
//! whose `U` (Echard et al. 2011, Eq. 12; Eq. 4.12 here) could have fallen far enough to
//! matter.
//!
//! *The update.* At fixed hyperparameters, adding the observation `y*` at `x*` to a Kriging
//! model is a Bayesian update of the Gaussian process (the universal-Kriging mean and
//! variance are the posterior under a flat prior on the trend coefficients). With `c(x, x*)`
//! the posterior covariance before the update, `e* = y* - mu(x*)` the innovation and
//! `s*^2 = sigma^2(x*) + sigma_p^2 (lambda + jitter)` its variance (`sigma_p^2` the process
//! variance, `lambda` the noise ratio):
//!
//! `mu'(x) = mu(x) + c(x, x*) e* / s*^2`, `sigma'^2(x) = sigma^2(x) - c(x, x*)^2 / s*^2`.
//!
//! The model also re-profiles `sigma_p^2` when it grows by a row, which rescales every
//! variance by one factor and leaves the means alone, so everything is kept in units of the
//! unit-variance process: `w(x) = sigma(x) / sigma_p` (it never grows under updates) and
//! `V(x) = |mu(x)| / w(x) = U(x) sigma_p`.
//!
//! *The bound.* Eliminating `c` between the two update formulas gives, exactly,
//! `|mu'(x) - mu(x)| = t' sqrt(w^2(x) - w'^2(x))` with `t' = |e*| sigma_p / s*` (the
//! standardised innovation in output units). Over the updates `k` since row `x` was last
//! predicted, by Cauchy-Schwarz over `k` and since the `w^2` decrements add up to at most
//! `w_then^2`,
//!
//! `|mu_now(x) - mu_then(x)| <= sqrt(sum_k t'_k^2) w_then(x)`, so
//! `U_now(x) >= (V_then(x) - sqrt(S_now - S_then)) / sigma_p,now`,
//!
//! `S` the running sum of `t'^2`. (Summing the per-update bound `t'_k w_then` instead would
//! give `sum_k t'_k`, which grows like the number of updates where this grows like its
//! square root.) The screen stores `V_then` and `S_then` per row.
//!
//! *The rule.* After each added point the screen re-predicts, in a first round, the rows
//! whose bound is below `margin` (their sign may have changed), the design's own rows and the
//! 64 last active rows of smallest `U`; then, in a second round, every other row whose bound is below the best
//! fresh `U` plus the margin (capped at `u_stop + margin`). Every row left out keeps `U` at
//! least `margin` above the best fresh `U`, so the next point (the argmin) is among the
//! re-predicted ones, and keeps the sign of its mean, so `Pf` is exact. With batches
//! (`K > 1`) the kriging believer looks past the argmin, so the first round takes every row
//! whose bound is below `u_stop + margin` and every last active row, as does the second round of a single-point
//! iteration whose best fresh `U` reaches that level.
//!
//! Re-prediction is in two stages. The mean alone costs `O(n d)` per row against the
//! variance's `O(n^2)` (`O(n)` per added point through a [`surrogate_gp::VarianceCache`]),
//! and `w` never grows, so with the fresh mean `U_now >= |mu_now| / w_then / sigma_p,now`:
//! a row whose fresh mean clears the round's level that way gets its new mean and the bound
//! `V = |mu_now| / w_then`, `S_then = S_now`, and only the others get the variance (the
//! means are the same bits either way) and become the active set. When the best fresh `U` is
//! not below `u_stop + margin` the whole population is predicted at once, so a stop is only
//! ever decided on an up-to-date population. A refit changes the hyperparameters and breaks
//! the bound: the next pass is a full one, as it is after a population growth, at least
//! every `refresh_every` iterations, and when [`Gp::add_point`] had to refactorise.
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

/// Rows of the last active set (those of smallest `U`) that a single-point iteration
/// re-predicts first, for a good first estimate of the best fresh `U`.
const SEED_ROWS: usize = 64;

/// The bounded screen's bookkeeping (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct Bound {
    /// Per row, `V = |mu| / w` at its last prediction (`-inf` before one).
    pub(super) v: Vec<f64>,
    /// Per row, the running sum `S` then.
    pub(super) s_then: Vec<f64>,
    /// Per row, `w = sigma / sigma_p` at its last variance prediction (infinite before one).
    pub(super) unit_sd: Vec<f64>,
    /// Running sum `S` of `t'^2 = (|e*| sigma_p / s*)^2` over one-row updates.
    pub(super) s: f64,
    /// Whether every row's bound is valid for the current model.
    pub(super) valid: bool,
}

impl Bound {
    /// No valid bound for `n` rows.
    pub(super) fn new(n: usize) -> Bound {
        let mut b = Bound {
            v: Vec::new(),
            s_then: Vec::new(),
            unit_sd: Vec::new(),
            s: 0.0,
            valid: false,
        };
        b.resize(n);
        b
    }

    /// Grows (or shrinks) to `n` rows; new rows have no bound.
    pub(super) fn resize(&mut self, n: usize) {
        self.v.resize(n, f64::NEG_INFINITY);
        self.s_then.resize(n, 0.0);
        self.unit_sd.resize(n, f64::INFINITY);
    }

    /// Whether row `i` may now have `V < level` (i.e. `U < level / sigma_p,now`).
    fn may_be_below(&self, i: usize, level: f64) -> bool {
        let gap = self.v[i] - level;
        !(gap > 0.0 && gap * gap >= self.s - self.s_then[i])
    }

    /// Row `i` was just given `V = v` by the current model.
    fn set(&mut self, i: usize, v: f64) {
        self.v[i] = v;
        self.s_then[i] = self.s;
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
        for i in 0..pop.len() {
            st.bound.set(i, v_of(st.mean[i], st.sd[i], sp));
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

    /// The bounded screen (see the module docs): re-predicts the rows whose bound cannot
    /// rule them out as the next point (single-point iterations) or as below `u_stop +
    /// margin` (batches), and makes the rows given a fresh variance the active set. `None`
    /// (nothing predicted worth keeping) when the best fresh `U` is not below `u_stop +
    /// margin`, i.e. when a full pass is needed to decide on the stop.
    fn screened_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<Option<usize>> {
        let sp = model.process_variance().sqrt();
        let level = self.options().u_stop + SCREEN_MARGIN;
        let first = if self.options().batch == 1 {
            SCREEN_MARGIN
        } else {
            level
        };
        // Round one; the scan also keeps every row that may be below the level, for round
        // two.
        let mut fresh = vec![false; pop.len()];
        let mut rows = Vec::new();
        let mut maybe = Vec::new();
        for (i, f) in fresh.iter_mut().enumerate() {
            if st.in_design[i] || st.bound.may_be_below(i, first * sp) {
                rows.push(i);
                *f = true;
            } else if st.bound.may_be_below(i, level * sp) {
                maybe.push(i);
            }
        }
        // Of the last active rows, those of smallest `U` (all of them with batches).
        let mut seeds = std::mem::take(&mut st.active);
        if self.options().batch == 1 && seeds.len() > SEED_ROWS {
            let u = |i: usize| u_value(st.mean[i], st.sd[i]);
            seeds.select_nth_unstable_by(SEED_ROWS, |&a, &b| u(a).total_cmp(&u(b)));
            seeds.truncate(SEED_ROWS);
        }
        for &i in &seeds {
            if !fresh[i] {
                rows.push(i);
                fresh[i] = true;
            }
        }
        let mut active = Vec::new();
        let mut best = self.refresh(model, pop, st, &rows, level, &mut active)?;
        let mut predicted = rows.len();
        // Round two: the other rows that could still be the argmin.
        let second = (best + SCREEN_MARGIN).min(level);
        if second > first {
            rows.clear();
            rows.extend(
                maybe
                    .iter()
                    .copied()
                    .filter(|&i| !fresh[i] && st.bound.may_be_below(i, second * sp)),
            );
            best = best.min(self.refresh(model, pop, st, &rows, second, &mut active)?);
            predicted += rows.len();
        }
        st.active = active;
        Ok((best < level).then_some(predicted))
    }

    /// Fresh means for `rows`; the rows whose fresh mean clears `clear` (in units of `U`,
    /// with their last `w`) get the bound of the mean alone, the others a fresh variance and
    /// are appended to `active`. Returns the smallest fresh `U` (infinite when none).
    fn refresh(
        &self,
        model: &Gp,
        pop: &Population,
        st: &mut State,
        rows: &[usize],
        clear: f64,
        active: &mut Vec<usize>,
    ) -> Result<f64> {
        let sp = model.process_variance().sqrt();
        let xa = gather(pop, rows);
        let mut m = vec![0.0; rows.len()];
        model.predict_mean_into(&xa, &mut m)?;
        let from = active.len();
        for (k, &i) in rows.iter().enumerate() {
            st.mean[i] = m[k];
            if st.in_design[i] {
                continue;
            }
            let v = m[k].abs() / st.bound.unit_sd[i];
            if v >= clear * sp {
                st.bound.set(i, v);
            } else {
                active.push(i);
            }
        }
        predict_var_cached(model, pop, &active[from..], st)?;
        let mut best = f64::INFINITY;
        for &i in &active[from..] {
            st.bound.set(i, v_of(st.mean[i], st.sd[i], sp));
            st.bound.unit_sd[i] = st.sd[i] / sp;
            best = best.min(u_value(st.mean[i], st.sd[i]));
        }
        Ok(best)
    }

    /// Records that a point predicted `prior = (mu, sigma)` by `model` (the model before the
    /// update) and observed `gi` is about to be added by a one-row update: adds its `t'^2`
    /// to the running sum. Invalidates the bound when the innovation has no positive variance.
    pub(super) fn record_update(&self, model: &Gp, st: &mut State, prior: (f64, f64), gi: f64) {
        let (mu, sd) = prior;
        let sp2 = model.process_variance();
        let h = model.hyperparameters();
        let s2 = sd * sd + sp2 * (h.noise + model.jitter());
        let t = (gi - mu).abs() * sp2.sqrt() / s2.sqrt();
        if s2 > 0.0 && t.is_finite() {
            st.bound.s += t * t;
        } else {
            st.bound.valid = false;
        }
    }
}

/// `V = U sigma_p` of a row just predicted (infinite for a row with no variance left).
fn v_of(mean: f64, sd: f64, sp: f64) -> f64 {
    let u = u_value(mean, sd);
    if u.is_finite() { u * sp } else { u }
}

/// The population rows `rows`, row-major.
fn gather(pop: &Population, rows: &[usize]) -> Vec<f64> {
    let mut xa = Vec::with_capacity(rows.len() * pop.dim());
    for &i in rows {
        xa.extend_from_slice(pop.row(i));
    }
    xa
}

/// Predicts the variances of population rows `rows` into `st.sd` through the run's
/// [`surrogate_gp::VarianceCache`] (a row re-predicted at consecutive iterations costs
/// `O(n)` per added design point instead of `O(n^2)`; equal to a full prediction to
/// rounding).
fn predict_var_cached(model: &Gp, pop: &Population, rows: &[usize], st: &mut State) -> Result<()> {
    let xa = gather(pop, rows);
    let mut v = vec![0.0; rows.len()];
    model.predict_variance_cached(&xa, rows, &mut st.vcache, &mut v)?;
    for (k, &i) in rows.iter().enumerate() {
        st.sd[i] = v[k].max(0.0).sqrt();
    }
    Ok(())
}

/// Predicts the population rows `rows` into `st.mean` and `st.sd`.
fn predict_rows(model: &Gp, pop: &Population, rows: &[usize], st: &mut State) -> Result<()> {
    let xa = gather(pop, rows);
    let mut m = vec![0.0; rows.len()];
    let mut v = vec![0.0; rows.len()];
    model.predict_into(&xa, &mut m, &mut v)?;
    for (k, &i) in rows.iter().enumerate() {
        st.mean[i] = m[k];
        st.sd[i] = v[k].max(0.0).sqrt();
    }
    Ok(())
}
