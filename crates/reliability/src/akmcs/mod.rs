//! AK-MCS: active-learning Kriging over a Monte Carlo population (Echard et al. 2011; the
//! adaptive surrogate of Sec. 4.2.1, Eqs. 4.11-4.13).
//!
//! A Gaussian process of the limit state `g` is fitted to a small design (random population
//! rows and, by default, per input the rows with its smallest and largest value: see
//! [`AkMcsOptions::axial`]), then the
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
//! *Population sized to the target* (Echard et al. 2011, stages 7-8). Optionally the stop
//! also needs the coefficient of variation of `Pf` over the population,
//! `COV = sqrt((1 - Pf) / (N Pf))` (their Eq. 4), to be at most `cov_target` (5 % in Echard
//! et al.). A population drawn from marginals (start it modest, e.g.
//! [`START_POPULATION`] rows) is then enlarged to the size [`grown_size`] gives (enough for
//! the target at the current `Pf`, at most `max_population`), the learned design is kept,
//! and learning resumes on the enlarged population. The population is drawn in fixed chunks
//! of the seed's streams ([`Population`]), so a grown population starts with the rows of the
//! smaller one and the run does not depend on the thread count. A population of
//! `max_population` rows (or a given one) is fixed.
//!
//! *Batches* ([`AkMcsOptions::batch`] `= K > 1`, for limit states that evaluate in
//! parallel): each iteration takes the single-point pick and `K - 1` more by the kriging
//! believer (Ginsbourger et al. 2010; see [`batch`]), evaluates the `K` rows as one
//! [`LimitState::eval_batch`] and adds them in order (a refit if the schedule is due after
//! the batch, else `K` one-row updates, each recorded in the bounded screen's bound with its
//! own innovation). `K = 1` is the single-point algorithm.
//!
//! *Speed.* Predicting a large population at every iteration is the cost that matters
//! (`O(N n^2)`). With U learning and one-row updates between refits ([`Refit::Geometric`])
//! the *bounded screen* of [`screen`] re-predicts after each added point only the rows
//! that may now be the next point or have changed sign (a bound from the Kriging update:
//! over the points added since a row was predicted, its mean moves by at most the root sum
//! of squares of their standardised innovations times its last standard deviation, in
//! units of the process), variances through a [`VarianceCache`] at `O(n)` per added point,
//! with a full pass at each refit, at least every `refresh_every` iterations and whenever
//! no re-predicted row is below `u_stop + 0.1`, so the stop is decided on an up-to-date
//! population; next point, stop, `Pf` and history are those of a full prediction. Otherwise
//! a heuristic screen is used: points with `U` above `screen_u` at the last full prediction
//! are far from the limit state and between full predictions (every `full_pass_every`
//! iterations, and always before the stop is accepted) only the others (the *active* set)
//! are re-predicted; only the intermediate `Pf` of the history uses the far points' last
//! predicted signs. Hyperparameters are re-fitted by maximum likelihood every iteration
//! ([`Refit::Every`]) or when the design has grown by a factor ([`Refit::Geometric`]),
//! in between by [`Gp::add_point`] at fixed hyperparameters; the model at the stop is
//! always a fresh fit.

pub mod batch;
pub mod learning;
pub mod options;
pub mod screen;

pub use learning::{eff, u_value};
pub use options::{AkMcsOptions, Learning, Refit, ValidAkMcsOptions};

use ormp_core::streams::{Streams, domains};
use rand::seq::index::sample as sample_indices;
use serde::{Deserialize, Serialize};
use surrogate_gp::{AddOutcome, Gp, GpParams, VarianceCache};

use crate::error::{ReliabilityError, Result};
use crate::limit_state::LimitState;
use crate::mc::Estimate;
use crate::population::Population;

/// Stream of the seed's `akmcs` domain ([`domains::AKMCS`]) that draws the initial design
/// from the population when none is given; the domain's other streams are free for other
/// random choices of AK-MCS.
const INITIAL_DRAW_STREAM: u64 = 0;

/// A modest first population for a run with a COV target (`10^4` rows), to be enlarged by
/// the run as the target needs.
pub const START_POPULATION: usize = 10_000;

/// Headroom of the population enlargement: the population grows to 10 % more rows than the
/// current `Pf` estimate needs, so that a slightly smaller `Pf` on the larger population
/// does not cost another enlargement.
const GROWTH_HEADROOM: f64 = 1.1;

/// The population size the COV target asks for (Echard et al. 2011, stage 8): Eq. 4,
/// `COV = sqrt((1 - Pf) / (N Pf))`, solved for `N` at the current estimate `pf` and
/// `cov_target`, times 1.1, at least one row more than `len`; twice `len` when no failure
/// was seen; `len + growth` when a fixed increment is given; capped at `max_population`.
/// `None` when the population cannot grow (it has `max_population` rows, or the fixed
/// increment would pass it).
pub fn grown_size(
    len: usize,
    pf: f64,
    cov_target: f64,
    growth: Option<usize>,
    max_population: usize,
) -> Option<usize> {
    if len >= max_population {
        return None;
    }
    if let Some(g) = growth {
        return (len + g <= max_population).then_some(len + g);
    }
    let need = if pf > 0.0 && pf < 1.0 {
        ((1.0 - pf) / (cov_target * cov_target * pf) * GROWTH_HEADROOM).ceil()
    } else {
        2.0 * len as f64
    };
    let need = if need.is_finite() && need < max_population as f64 {
        need as usize
    } else {
        max_population
    };
    Some(need.max(len + 1).min(max_population))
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
    /// Points predicted at this iteration (under the bounded screen: rows given a fresh
    /// mean; the active ones among them also a fresh variance).
    pub predicted: usize,
    /// Population size at this iteration (it grows under a COV target).
    pub population: usize,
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
    /// The bounded screen's bookkeeping.
    bound: screen::Bound,
    /// Whitened correlation columns of the rows the bounded screen gives fresh variances.
    vcache: VarianceCache,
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
        self.options.check()?.run_from(ls, pop, None, observe)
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
        self.options
            .check()?
            .run_from(ls, pop, Some(initial_x), observe)
    }
}

/// A run, from checked options: the public entry points of [`AkMcs`] check its options once
/// and hand over to these.
impl ValidAkMcsOptions {
    fn run_from<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &mut Population,
        initial_x: Option<&[f64]>,
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<AkMcsResult> {
        let o = self.options();
        let d = ls.dim();
        if pop.dim() != d {
            return Err(ReliabilityError::DimensionMismatch {
                what: "population columns vs limit-state inputs",
                expected: d,
                got: pop.dim(),
            });
        }
        let gp_params = self.gp();
        let mut st = self.initial_design(ls, pop, initial_x)?;

        let mut model = Gp::fit(&st.x, st.g.len(), d, &st.g, gp_params)?;
        st.n_at_fit = st.g.len();
        let mut refit = true;
        let mut history = Vec::new();
        let mut since_full = usize::MAX; // forces a full pass first
        loop {
            // Predict: the whole population, the active set or the screened rows.
            let pass = self.predict_step(&model, pop, &mut st, since_full)?;
            let full = pass.full;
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
                predicted: pass.predicted,
                population: pop.len(),
            };
            history.push(it);
            observe(&it);

            let stop_holds = self.stop_holds(criterion, &st);
            if best.is_none() && !stop_holds {
                let stop = StopReason::PopulationExhausted;
                return Ok(self.finish(est, st, stop, history, model, pop));
            }
            if stop_holds || best.is_none() {
                // Accept only on a fresh fit and a full pass.
                if !refit {
                    model = Gp::fit(&st.x, st.g.len(), d, &st.g, gp_params)?;
                    st.n_at_fit = st.g.len();
                    st.bound.valid = false;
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
                        let next = pop.marginals().and(grown_size(
                            pop.len(),
                            est.pf,
                            target,
                            o.growth,
                            o.max_population,
                        ));
                        let Some(next) = next else {
                            let stop = StopReason::CovTargetUnmet;
                            return Ok(self.finish(est, st, stop, history, model, pop));
                        };
                        pop.grow(next - pop.len())?;
                        st.in_design.resize(pop.len(), false);
                        st.mean.resize(pop.len(), 0.0);
                        st.sd.resize(pop.len(), 0.0);
                        st.bound.resize(pop.len());
                        st.bound.valid = false;
                        since_full = usize::MAX;
                        continue;
                    }
                    _ => {
                        let stop = StopReason::Converged;
                        return Ok(self.finish(est, st, stop, history, model, pop));
                    }
                }
            }
            if st.g.len() >= o.max_calls {
                return Ok(self.finish(est, st, StopReason::MaxCalls, history, model, pop));
            }
            let Some(i) = best else {
                // Reached only when the accept branch above was skipped, which needs a
                // candidate; kept as a clean stop rather than a panic.
                let stop = StopReason::PopulationExhausted;
                return Ok(self.finish(est, st, stop, history, model, pop));
            };
            let k = o.batch.min(o.max_calls - st.g.len());
            let rows = self.select_batch(&model, pop, &st, i, k)?;
            refit = self.learn_points(ls, pop, &rows, &mut st, &mut model)?;
        }
    }

    /// The working state after the initial design (`initial_x`, or `options.initial`
    /// population rows drawn at random and, with `options.axial`, the [`axial_rows`]) has
    /// been evaluated.
    fn initial_design<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &Population,
        initial_x: Option<&[f64]>,
    ) -> Result<State> {
        let o = self.options();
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
            bound: screen::Bound::new(n_pop),
            vcache: VarianceCache::new(),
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
                let mut rng = Streams::new(o.seed)
                    .domain(domains::AKMCS)
                    .stream(INITIAL_DRAW_STREAM);
                let mut idx = sample_indices(&mut rng, n_pop, o.initial).into_vec();
                if o.axial {
                    idx.extend(axial_rows(pop));
                }
                idx.sort_unstable();
                idx.dedup();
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
        let o = self.options();
        let met = match o.learning {
            Learning::U => criterion >= o.u_stop,
            Learning::Eff => criterion <= o.eff_stop,
            Learning::Variance => o.variance_stop.is_some_and(|v| criterion <= v),
        };
        let both_signs = st.g.iter().any(|v| *v < 0.0) && st.g.iter().any(|v| *v >= 0.0);
        let evidence = both_signs || !o.require_both_signs;
        met && evidence
    }

    /// Evaluates population rows `rows` with the true model as one batch, adds them to the
    /// design and updates `model` (a fresh fit when the refit schedule says so, else one-row
    /// updates in order). Returns whether the hyperparameters were re-fitted.
    fn learn_points<L: LimitState + ?Sized>(
        &self,
        ls: &L,
        pop: &Population,
        rows: &[usize],
        st: &mut State,
        model: &mut Gp,
    ) -> Result<bool> {
        let mut xs = Vec::with_capacity(rows.len() * ls.dim());
        for &i in rows {
            xs.extend_from_slice(pop.row(i));
        }
        let gs = ls.eval_batch(&xs)?;
        st.x.extend_from_slice(&xs);
        st.g.extend_from_slice(&gs);
        // The first point's prediction is the model's own; later ones are predicted by the
        // model they are added to (it already holds the earlier ones of the batch).
        let first_prior = (st.mean[rows[0]], st.sd[rows[0]]);
        for &i in rows {
            st.in_design[i] = true;
            st.sd[i] = 0.0;
        }
        let due = match self.options().refit {
            Refit::Every => true,
            Refit::Geometric { ratio } => st.g.len() as f64 >= ratio * st.n_at_fit as f64,
        };
        if due {
            *model = Gp::fit(&st.x, st.g.len(), ls.dim(), &st.g, self.gp())?;
            st.n_at_fit = st.g.len();
            st.bound.valid = false;
            return Ok(true);
        }
        for (k, (xi, &gi)) in xs.chunks(ls.dim().max(1)).zip(&gs).enumerate() {
            let prior = if k == 0 {
                first_prior
            } else {
                let (m, v) = model.predict_one(xi)?;
                (m, v.max(0.0).sqrt())
            };
            self.record_update(model, st, prior, gi);
            if model.add_point(xi, gi)? != AddOutcome::Incremental {
                st.bound.valid = false;
            }
        }
        Ok(false)
    }

    /// The candidates of the next point: for U and EFF the active rows (far rows have `U >=
    /// screen_u > u_stop`, so they cannot win while any active row is left); with no active
    /// row, or for variance learning, every population row not in the design.
    fn candidates<'a>(&self, st: &'a State) -> std::borrow::Cow<'a, [usize]> {
        if st.active.is_empty() || self.options().learning == Learning::Variance {
            (0..st.in_design.len())
                .filter(|&i| !st.in_design[i])
                .collect::<Vec<_>>()
                .into()
        } else {
            st.active.as_slice().into()
        }
    }

    /// The learning function as a score to minimise: `U` (Eq. 4.12), `-EFF` or `-sigma`.
    fn score(&self, mean: f64, sd: f64) -> f64 {
        match self.options().learning {
            Learning::U => u_value(mean, sd),
            Learning::Eff => -eff(mean, sd),
            Learning::Variance => -sd,
        }
    }

    /// The next point and the criterion value over the [`Self::candidates`]. Ties go to the
    /// first row searched. `None` when every row is in the design.
    fn select(&self, st: &State) -> (Option<usize>, f64) {
        let mut best: Option<(usize, f64)> = None;
        for &i in self.candidates(st).iter() {
            let v = self.score(st.mean[i], st.sd[i]);
            if best.is_none_or(|(_, b)| v < b) {
                best = Some((i, v));
            }
        }
        match (best, self.options().learning) {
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

/// For every column of `pop`, the first row holding its smallest and the first row holding
/// its largest value (the axial extremes of [`AkMcsOptions::axial`]), in column order;
/// rows may repeat.
pub fn axial_rows(pop: &Population) -> Vec<usize> {
    let d = pop.dim();
    let mut lo = vec![(f64::INFINITY, 0usize); d];
    let mut hi = vec![(f64::NEG_INFINITY, 0usize); d];
    for i in 0..pop.len() {
        for (j, &v) in pop.row(i).iter().enumerate() {
            if v < lo[j].0 {
                lo[j] = (v, i);
            }
            if v > hi[j].0 {
                hi[j] = (v, i);
            }
        }
    }
    lo.iter().zip(&hi).flat_map(|(l, h)| [l.1, h.1]).collect()
}
