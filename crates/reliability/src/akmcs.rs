//! AK-MCS: active-learning Kriging over a Monte Carlo population (Echard et al. 2011; the
//! adaptive surrogate of Sec. 4.2.1, Eqs. 4.11-4.13).
//!
//! A Gaussian process of the limit state `g` is fitted to a small design, then the
//! population point that the learning function ranks first is evaluated with the true
//! model and added, until the stopping rule holds. `Pf` is the fraction of the population
//! whose predicted mean is negative.
//!
//! Learning functions ([`Learning`]):
//! - **U** (Eq. 4.12): `U(x) = |mu(x)| / sigma(x)`; next point `argmin U` (Eq. 4.13); stop
//!   when `min U >= u_stop` (2 by default: every sign is right with probability
//!   `Phi(2) = 0.977` or more).
//! - **EFF** (Bichon et al. 2008, expected feasibility with `eps = 2 sigma`); next point
//!   `argmax EFF`; stop when `max EFF <= eff_stop` (0.001 by default, as in Echard et al.).
//! - **Variance**: next point `argmax sigma` (the variance-minimisation comparator of Fig.
//!   4.16b); stops at `max sigma <= variance_stop`, or at the call budget.
//!
//! Optionally the stop also needs the coefficient of variation of `Pf` over the population
//! to be at most `cov_target` (5 % in Echard et al.); a population drawn from marginals is
//! then enlarged and learning goes on.
//!
//! *Speed.* Predicting a large population at every iteration is the cost that matters
//! (`O(N n^2)`). Points with `U` above `screen_u` at the last full prediction are far from
//! the limit state; between full predictions only the others (the *active* set) are
//! re-predicted. A full prediction is made every `full_pass_every` iterations and always
//! before the stop is accepted, so the stopping rule and the final `Pf` hold for the whole
//! population; only the intermediate `Pf` of the history uses the far points' last
//! predicted signs. Hyperparameters are re-fitted by maximum likelihood every iteration
//! ([`Refit::Every`]) or when the design has grown by a factor ([`Refit::Geometric`]),
//! in between by [`Gp::add_point`] at fixed hyperparameters; the model at the stop is
//! always a fresh fit.

use rand::seq::index::sample as sample_indices;
use serde::{Deserialize, Serialize};
use statrs::function::erf::erfc;
use surrogate_gp::{Gp, GpParams, ValidGpParams};

use crate::error::{ReliabilityError, Result};
use crate::limit_state::LimitState;
use crate::mc::Estimate;
use crate::population::Population;

/// Learning function of AK-MCS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Learning {
    /// `U = |mu| / sigma`, minimised (Eq. 4.12).
    U,
    /// Expected feasibility function with `eps = 2 sigma`, maximised.
    Eff,
    /// Kriging standard deviation, maximised (variance minimisation).
    Variance,
}

/// When the GP hyperparameters are re-estimated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Refit {
    /// At every iteration.
    Every,
    /// When the design has grown by the factor `ratio > 1` since the last fit (and always
    /// before a stop is accepted); otherwise one-row updates at fixed hyperparameters.
    Geometric {
        /// Growth factor, e.g. 1.1.
        ratio: f64,
    },
}

/// Options of [`AkMcs`]; every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AkMcsOptions {
    /// Learning function (default [`Learning::U`]).
    pub learning: Learning,
    /// Size of the initial design drawn at random from the population when no design is
    /// given (default 12, as in Echard et al.).
    pub initial: usize,
    /// Stop when `min U >= u_stop` (default 2).
    pub u_stop: f64,
    /// Stop when `max EFF <= eff_stop` (default 0.001).
    pub eff_stop: f64,
    /// For [`Learning::Variance`]: stop when `max sigma <= variance_stop`; `None` (default)
    /// runs to `max_calls`.
    pub variance_stop: Option<f64>,
    /// Also require `COV(Pf) <= cov_target` to stop (default `None`; Echard et al. use
    /// 0.05).
    pub cov_target: Option<f64>,
    /// Rows added to a drawn population each time the COV target is missed (default
    /// `None`: as many as it has).
    pub growth: Option<usize>,
    /// Largest population the COV target may grow to (default 10^7 rows); beyond it the
    /// run stops with [`StopReason::CovTargetUnmet`].
    pub max_population: usize,
    /// Accept a stop only when the design holds at least one failed and one safe point
    /// (default `true`). With a small initial design that happens to be all safe, the GP
    /// has no evidence of a failure region, and `min U >= 2` then only restates the prior
    /// (its mean far from the data is the mean of the data); learning goes on, at most to
    /// `max_calls`. Turn it off for a system that may be safe everywhere.
    pub require_both_signs: bool,
    /// Most calls of the true model, initial design included (default 1000).
    pub max_calls: usize,
    /// Gaussian-process options (default: [`GpParams::default`], ordinary Kriging with an
    /// anisotropic squared exponential kernel and an estimated nugget, 5 starts).
    pub gp: GpParams,
    /// Hyperparameter schedule (default [`Refit::Every`]).
    pub refit: Refit,
    /// Active-set threshold in units of `U` (default 8: a far point's predicted sign is
    /// wrong with probability `Phi(-8) = 6e-16` under the model of the last full pass).
    /// `f64::INFINITY` re-predicts the whole population every iteration.
    pub screen_u: f64,
    /// Full prediction every this many iterations (default 10).
    pub full_pass_every: usize,
    /// Seed of the initial draw (the GP's own restarts use `gp.seed`). Default 0.
    pub seed: u64,
}

impl Default for AkMcsOptions {
    fn default() -> Self {
        AkMcsOptions {
            learning: Learning::U,
            initial: 12,
            u_stop: 2.0,
            eff_stop: 1e-3,
            variance_stop: None,
            cov_target: None,
            growth: None,
            max_population: 10_000_000,
            require_both_signs: true,
            max_calls: 1000,
            gp: GpParams::default(),
            refit: Refit::Every,
            screen_u: 8.0,
            full_pass_every: 10,
            seed: 0,
        }
    }
}

/// One iteration of the history (after the model of that iteration was built and the
/// population predicted, before the next point is evaluated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// Calls of the true model so far (design size).
    pub calls: usize,
    /// The learning criterion over the population: `min U`, `max EFF` or `max sigma`.
    pub criterion: f64,
    /// `Pf` estimate of this model.
    pub pf: f64,
    /// Its coefficient of variation over the population.
    pub cov: f64,
    /// Whether the hyperparameters were re-fitted at this iteration.
    pub refit: bool,
    /// Whether the whole population was predicted (else the active set only).
    pub full_pass: bool,
    /// Points predicted at this iteration.
    pub predicted: usize,
}

/// Why AK-MCS stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The learning criterion (and COV target, if any) holds over the whole population.
    Converged,
    /// The call budget ran out first.
    MaxCalls,
    /// The criterion holds but the COV target does not, and the population is a given one
    /// that cannot grow, or would exceed `max_population`.
    CovTargetUnmet,
    /// Every population row is in the design: nothing is left to learn from.
    PopulationExhausted,
}

/// The outcome of [`AkMcs::run`].
#[derive(Debug, Clone)]
pub struct AkMcsResult {
    /// `Pf` over the final population, from the final model's predicted signs.
    pub estimate: Estimate,
    /// Calls of the true model (initial design included).
    pub calls: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// One entry per iteration.
    pub history: Vec<Iteration>,
    /// The final surrogate of `g`.
    pub model: Gp,
    /// Population size at the end (it may have grown).
    pub population: usize,
}

/// The AK-MCS driver.
#[derive(Debug, Clone, Default)]
pub struct AkMcs {
    /// Its options.
    pub options: AkMcsOptions,
}

/// Standard normal CDF.
fn phi_cdf(x: f64) -> f64 {
    0.5 * erfc(-x * std::f64::consts::FRAC_1_SQRT_2)
}

/// Standard normal density.
fn phi_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// The expected feasibility function at threshold 0 with `eps = 2 sigma` (Bichon et al.
/// 2008, Eq. 9).
pub fn eff(mu: f64, sigma: f64) -> f64 {
    if !(sigma > 0.0) {
        return 0.0;
    }
    let eps = 2.0 * sigma;
    let t0 = -mu / sigma;
    let tm = (-eps - mu) / sigma;
    let tp = (eps - mu) / sigma;
    mu * (2.0 * phi_cdf(t0) - phi_cdf(tm) - phi_cdf(tp))
        - sigma * (2.0 * phi_pdf(t0) - phi_pdf(tm) - phi_pdf(tp))
        + eps * (phi_cdf(tp) - phi_cdf(tm))
}

/// `U = |mu| / sigma`, infinite where `sigma = 0`.
pub fn u_value(mu: f64, sigma: f64) -> f64 {
    if sigma > 0.0 {
        mu.abs() / sigma
    } else {
        f64::INFINITY
    }
}

impl AkMcsOptions {
    /// Checks the options (the GP's through [`GpParams::check`]).
    pub fn check(&self) -> Result<()> {
        if !(self.u_stop > 0.0 && self.u_stop.is_finite()) {
            return Err(ReliabilityError::invalid(
                "u_stop",
                self.u_stop,
                "must be positive and finite",
            ));
        }
        if !(self.eff_stop > 0.0 && self.eff_stop.is_finite()) {
            return Err(ReliabilityError::invalid(
                "eff_stop",
                self.eff_stop,
                "must be positive and finite",
            ));
        }
        if let Some(v) = self.variance_stop {
            if !(v > 0.0) {
                return Err(ReliabilityError::invalid(
                    "variance_stop",
                    v,
                    "must be positive",
                ));
            }
        }
        if let Some(c) = self.cov_target {
            if !(c > 0.0 && c.is_finite()) {
                return Err(ReliabilityError::invalid(
                    "cov_target",
                    c,
                    "must be positive and finite",
                ));
            }
        }
        if self.growth == Some(0) {
            return Err(ReliabilityError::invalid("growth", 0, "must be at least 1"));
        }
        if let Refit::Geometric { ratio } = self.refit {
            if !(ratio > 1.0 && ratio.is_finite()) {
                return Err(ReliabilityError::invalid(
                    "refit.ratio",
                    ratio,
                    "must be finite and > 1",
                ));
            }
        }
        if !(self.screen_u > self.u_stop) {
            return Err(ReliabilityError::invalid(
                "screen_u",
                self.screen_u,
                "must exceed u_stop (points near the stop level must stay active)",
            ));
        }
        if self.full_pass_every == 0 {
            return Err(ReliabilityError::invalid(
                "full_pass_every",
                0,
                "must be at least 1",
            ));
        }
        self.gp.check()?;
        Ok(())
    }
}

/// Working state of one run.
struct State {
    /// Design inputs (row-major) and limit-state values.
    x: Vec<f64>,
    g: Vec<f64>,
    /// Population rows already in the design.
    in_design: Vec<bool>,
    /// Latest predicted mean and standard deviation of every population row.
    mean: Vec<f64>,
    sd: Vec<f64>,
    /// Rows re-predicted between full passes.
    active: Vec<usize>,
    /// Design size at the last maximum-likelihood fit.
    n_at_fit: usize,
}

impl AkMcs {
    /// AK-MCS with these options.
    pub fn new(options: AkMcsOptions) -> Self {
        AkMcs { options }
    }

    /// Runs AK-MCS on `pop` with an initial design of `options.initial` population rows
    /// drawn at random. `observe` sees every iteration as it is recorded (for progress
    /// output).
    pub fn run<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &mut Population,
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<AkMcsResult> {
        self.run_from(ls, pop, None, observe)
    }

    /// Runs AK-MCS starting from the given design `initial_x` (row-major, any points, e.g. a
    /// Latin hypercube over the input bounds as in Sec. 4.3.2) instead of population rows.
    pub fn run_with_design<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &mut Population,
        initial_x: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<AkMcsResult> {
        self.run_from(ls, pop, Some(initial_x), observe)
    }

    fn run_from<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &mut Population,
        initial_x: Option<&[f64]>,
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<AkMcsResult> {
        let o = &self.options;
        o.check()?;
        let d = ls.dim();
        if pop.dim() != d {
            return Err(ReliabilityError::DimensionMismatch {
                what: "population columns vs limit-state inputs",
                expected: d,
                got: pop.dim(),
            });
        }
        let gp_params = o.gp.check()?;
        let mut st = self.initial_design(ls, pop, initial_x)?;

        let mut model = Gp::fit(&st.x, st.g.len(), d, &st.g, &gp_params)?;
        st.n_at_fit = st.g.len();
        let mut refit = true;
        let mut history = Vec::new();
        let mut since_full = usize::MAX; // forces a full pass first
        loop {
            // Predict: the whole population, or the active set.
            let full = since_full >= o.full_pass_every || o.learning == Learning::Variance;
            let predicted = if full {
                self.full_pass(&model, pop, &mut st)?
            } else {
                self.active_pass(&model, pop, &mut st)?
            };
            since_full = if full { 1 } else { since_full + 1 };
            let (best, criterion) = self.select(&st);
            let est = Estimate::from_counts(
                st.mean.iter().filter(|m| **m < 0.0).count() as u64,
                pop.len() as u64,
            );
            let it = Iteration {
                calls: st.g.len(),
                criterion,
                pf: est.pf,
                cov: est.cov,
                refit,
                full_pass: full,
                predicted,
            };
            history.push(it);
            observe(&it);

            let stop_holds = self.stop_holds(criterion, &st);
            if best.is_none() && !stop_holds {
                return Ok(self.finish(
                    est,
                    st,
                    StopReason::PopulationExhausted,
                    history,
                    model,
                    pop,
                ));
            }
            if stop_holds || best.is_none() {
                // Accept only on a fresh fit and a full pass.
                if !refit {
                    model = Gp::fit(&st.x, st.g.len(), d, &st.g, &gp_params)?;
                    st.n_at_fit = st.g.len();
                    refit = true;
                    since_full = usize::MAX;
                    continue;
                }
                if !full {
                    since_full = usize::MAX;
                    continue;
                }
                match o.cov_target {
                    Some(target) if !(est.cov <= target) => {
                        let extra = o.growth.unwrap_or(pop.len());
                        if pop.marginals().is_none() || pop.len() + extra > o.max_population {
                            return Ok(self.finish(
                                est,
                                st,
                                StopReason::CovTargetUnmet,
                                history,
                                model,
                                pop,
                            ));
                        }
                        pop.grow(extra)?;
                        st.in_design.resize(pop.len(), false);
                        st.mean.resize(pop.len(), 0.0);
                        st.sd.resize(pop.len(), 0.0);
                        since_full = usize::MAX;
                        continue;
                    }
                    _ => {
                        return Ok(self.finish(
                            est,
                            st,
                            StopReason::Converged,
                            history,
                            model,
                            pop,
                        ));
                    }
                }
            }
            if st.g.len() >= o.max_calls {
                return Ok(self.finish(est, st, StopReason::MaxCalls, history, model, pop));
            }
            let Some(i) = best else {
                // Reached only when the accept branch above was skipped, which needs a
                // candidate; kept as a clean stop rather than a panic.
                return Ok(self.finish(
                    est,
                    st,
                    StopReason::PopulationExhausted,
                    history,
                    model,
                    pop,
                ));
            };
            refit = self.learn_point(ls, pop, i, &mut st, &mut model, &gp_params)?;
        }
    }

    /// The working state after the initial design (`initial_x`, or `options.initial`
    /// population rows drawn at random) has been evaluated.
    fn initial_design<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &Population,
        initial_x: Option<&[f64]>,
    ) -> Result<State> {
        let o = &self.options;
        let d = ls.dim();
        let n_pop = pop.len();
        let mut st = State {
            x: Vec::new(),
            g: Vec::new(),
            in_design: vec![false; n_pop],
            mean: vec![0.0; n_pop],
            sd: vec![0.0; n_pop],
            active: Vec::new(),
            n_at_fit: 0,
        };
        match initial_x {
            Some(x0) => {
                if x0.is_empty() || x0.len() % d != 0 {
                    return Err(ReliabilityError::invalid(
                        "initial design",
                        format!("{} values", x0.len()),
                        "must be a non-empty row-major matrix with dim columns",
                    ));
                }
                st.g = ls.eval_batch(x0)?;
                st.x = x0.to_vec();
            }
            None => {
                if o.initial < 2 || o.initial > n_pop {
                    return Err(ReliabilityError::invalid(
                        "initial",
                        o.initial,
                        "need 2 <= initial <= population size",
                    ));
                }
                let mut rng = terrain_field::spec::stream_rng(o.seed, u64::MAX);
                let mut idx = sample_indices(&mut rng, n_pop, o.initial).into_vec();
                idx.sort_unstable();
                for &i in &idx {
                    st.x.extend_from_slice(pop.row(i));
                    st.in_design[i] = true;
                }
                st.g = ls.eval_batch(&st.x)?;
            }
        }
        if st.g.len() > o.max_calls {
            return Err(ReliabilityError::invalid(
                "max_calls",
                o.max_calls,
                "is smaller than the initial design",
            ));
        }
        Ok(st)
    }

    /// Whether the stopping rule holds: the learning criterion is met and, when
    /// `require_both_signs` is set, the design holds a failed and a safe point.
    fn stop_holds(&self, criterion: f64, st: &State) -> bool {
        let o = &self.options;
        let met = match o.learning {
            Learning::U => criterion >= o.u_stop,
            Learning::Eff => criterion <= o.eff_stop,
            Learning::Variance => o.variance_stop.is_some_and(|v| criterion <= v),
        };
        let both_signs = st.g.iter().any(|v| *v < 0.0) && st.g.iter().any(|v| *v >= 0.0);
        let evidence = both_signs || !o.require_both_signs;
        met && evidence
    }

    /// Evaluates population row `i` with the true model, adds it to the design and updates
    /// `model` (a fresh fit when the refit schedule says so, else a one-row update). Returns
    /// whether the hyperparameters were re-fitted.
    fn learn_point<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &Population,
        i: usize,
        st: &mut State,
        model: &mut Gp,
        gp_params: &ValidGpParams,
    ) -> Result<bool> {
        let xi = pop.row(i).to_vec();
        let gi = ls.eval_batch(&xi)?[0];
        st.x.extend_from_slice(&xi);
        st.g.push(gi);
        st.in_design[i] = true;
        st.sd[i] = 0.0;
        let due = match self.options.refit {
            Refit::Every => true,
            Refit::Geometric { ratio } => st.g.len() as f64 >= ratio * st.n_at_fit as f64,
        };
        if due {
            *model = Gp::fit(&st.x, st.g.len(), ls.dim(), &st.g, gp_params)?;
            st.n_at_fit = st.g.len();
            Ok(true)
        } else {
            model.add_point(&xi, gi)?;
            Ok(false)
        }
    }

    /// Predicts every population row; rebuilds the active set.
    fn full_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<usize> {
        let mut var = vec![0.0; pop.len()];
        model.predict_into(pop.as_slice(), &mut st.mean, &mut var)?;
        for (s, v) in st.sd.iter_mut().zip(&var) {
            *s = v.max(0.0).sqrt();
        }
        st.active = (0..pop.len())
            .filter(|&i| !st.in_design[i] && u_value(st.mean[i], st.sd[i]) < self.options.screen_u)
            .collect();
        Ok(pop.len())
    }

    /// Predicts the active rows only.
    fn active_pass(&self, model: &Gp, pop: &Population, st: &mut State) -> Result<usize> {
        st.active.retain(|&i| !st.in_design[i]);
        let d = pop.dim();
        let mut xa = Vec::with_capacity(st.active.len() * d);
        for &i in &st.active {
            xa.extend_from_slice(pop.row(i));
        }
        let mut m = vec![0.0; st.active.len()];
        let mut v = vec![0.0; st.active.len()];
        model.predict_into(&xa, &mut m, &mut v)?;
        for (k, &i) in st.active.iter().enumerate() {
            st.mean[i] = m[k];
            st.sd[i] = v[k].max(0.0).sqrt();
        }
        Ok(st.active.len())
    }

    /// The next point and the criterion value over the candidates (population rows not in
    /// the design). For U and EFF the active rows are searched (far rows have `U >=
    /// screen_u > u_stop`, so they cannot win while any active row is left); with no active
    /// row, every candidate is. Ties go to the first row searched. `None` when every row is
    /// in the design.
    fn select(&self, st: &State) -> (Option<usize>, f64) {
        let all: Vec<usize>;
        let cand: &[usize] = if st.active.is_empty() || self.options.learning == Learning::Variance
        {
            all = (0..st.in_design.len())
                .filter(|&i| !st.in_design[i])
                .collect();
            &all
        } else {
            &st.active
        };
        let score = |i: usize| -> f64 {
            match self.options.learning {
                // Smaller is better: negate the quantities that are maximised.
                Learning::U => u_value(st.mean[i], st.sd[i]),
                Learning::Eff => -eff(st.mean[i], st.sd[i]),
                Learning::Variance => -st.sd[i],
            }
        };
        let mut best: Option<(usize, f64)> = None;
        for &i in cand {
            let v = score(i);
            if best.is_none_or(|(_, b)| v < b) {
                best = Some((i, v));
            }
        }
        match (best, self.options.learning) {
            (None, Learning::U) => (None, f64::INFINITY),
            (None, _) => (None, 0.0),
            (Some((i, v)), Learning::U) => (Some(i), v),
            (Some((i, v)), _) => (Some(i), (-v).max(0.0)),
        }
    }

    fn finish(
        &self,
        estimate: Estimate,
        st: State,
        stop: StopReason,
        history: Vec<Iteration>,
        model: Gp,
        pop: &Population,
    ) -> AkMcsResult {
        AkMcsResult {
            estimate,
            calls: st.g.len(),
            stop,
            history,
            model,
            population: pop.len(),
        }
    }
}

/// The outcome of [`global_surrogate`].
#[derive(Debug, Clone)]
pub struct GlobalResult {
    /// `Pf` over the population from the surrogate's predicted signs.
    pub estimate: Estimate,
    /// Calls of the true model (the design size).
    pub calls: usize,
    /// The surrogate.
    pub model: Gp,
}

/// The global-surrogate comparator (Fig. 4.16b): fit one GP to the limit state at the
/// design `x` (row-major, e.g. a space-filling design over the input bounds) and classify
/// the population by the sign of its mean.
pub fn global_surrogate<L: LimitState + ?Sized>(
    ls: &L,
    pop: &Population,
    x: &[f64],
    gp: &GpParams,
) -> Result<GlobalResult> {
    let d = ls.dim();
    if pop.dim() != d || x.is_empty() || x.len() % d != 0 {
        return Err(ReliabilityError::DimensionMismatch {
            what: "design and population columns vs limit-state inputs",
            expected: d,
            got: if pop.dim() != d {
                pop.dim()
            } else {
                x.len() % d.max(1)
            },
        });
    }
    let g = ls.eval_batch(x)?;
    let model = Gp::fit(x, g.len(), d, &g, &gp.check()?)?;
    let mut mean = vec![0.0; pop.len()];
    model.predict_mean_into(pop.as_slice(), &mut mean)?;
    let failures = mean.iter().filter(|m| **m < 0.0).count() as u64;
    Ok(GlobalResult {
        estimate: Estimate::from_counts(failures, pop.len() as u64),
        calls: g.len(),
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eff_against_numerical_integration() {
        // EFF = E[eps - min(|G|, eps)] restricted to |G| < eps, G ~ N(mu, sigma^2):
        // integrate (eps - |g|) phi((g - mu)/sigma)/sigma over |g| < eps by Simpson.
        for &(mu, s) in &[(0.0, 1.0), (0.7, 0.5), (-1.3, 2.0), (3.0, 0.4)] {
            let eps: f64 = 2.0 * s;
            let m = 20_000;
            let h = 2.0 * eps / m as f64;
            let f = |g: f64| (eps - g.abs()) * phi_pdf((g - mu) / s) / s;
            let mut acc = f(-eps) + f(eps);
            for k in 1..m {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                acc += w * f(-eps + k as f64 * h);
            }
            let num = acc * h / 3.0;
            assert!(
                (eff(mu, s) - num).abs() < 1e-8,
                "mu {mu} s {s}: {} vs {num}",
                eff(mu, s)
            );
        }
    }

    #[test]
    fn u_value_is_infinite_at_zero_sigma() {
        assert_eq!(u_value(1.0, 0.0), f64::INFINITY);
        assert!((u_value(-3.0, 1.5) - 2.0).abs() < 1e-15);
    }
}
