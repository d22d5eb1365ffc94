//! Maximum-likelihood hyperparameters (Eq. 5.7's `epsilon(S)` correlation and nugget): the
//! concentrated likelihood and its gradient ([`likelihood`]), a projected L-BFGS
//! ([`lbfgs`]) and the seeded multi-start driver.

pub(crate) mod lbfgs;
pub(crate) mod likelihood;

use crate::error::Result;
use crate::params::{Noise, ValidGpParams};
use lbfgs::{LbfgsOptions, Objective, minimize};
use likelihood::{Layout, LikWorkspace, TrainSet, log_lik_gradient, log_lik_value};
use ormp_core::doe::lhs;
use ormp_core::streams::{Streams, domains};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Length scales of the start box, in scaled input units (intersected with the bounds).
const START_LENGTHS: (f64, f64) = (0.05, 2.0);
/// Largest noise ratio of the start box (intersected with the bounds).
const START_NOISE_MAX: f64 = 1e-2;
/// L-BFGS memory.
const MEMORY: usize = 8;
/// Largest change of any log hyperparameter in one iteration.
const MAX_STEP: f64 = 2.0;

/// What one optimiser start did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestartReport {
    /// Starting log hyperparameters `[ln l_1, ..., ln l_d, (ln lambda)]` (scaled units).
    pub start: Vec<f64>,
    /// Final log hyperparameters (empty when the start could not be evaluated).
    pub theta: Vec<f64>,
    /// Concentrated log-likelihood of the standardised targets at `theta`
    /// (`None` when the start could not be evaluated).
    pub log_likelihood: Option<f64>,
    /// L-BFGS iterations.
    pub iterations: usize,
    /// Likelihood evaluations (each one Cholesky factorisation; the gradient, one inverse
    /// more, is formed only at the start and at accepted points).
    pub evaluations: usize,
    /// Whether a tolerance, not the iteration cap, ended the run.
    pub converged: bool,
}

/// The multi-start optimisation behind a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// One entry per start, in start order.
    pub restarts: Vec<RestartReport>,
    /// Index of the start whose result the model uses (highest likelihood, lowest index on
    /// ties).
    pub best: usize,
}

/// Optimises the log hyperparameters of `ts`; returns `(lengths, lambda, report)`.
pub(crate) fn optimise(
    ts: &TrainSet,
    params: &ValidGpParams,
) -> Result<(Vec<f64>, f64, FitReport)> {
    let p = params.params();
    let d = ts.d;
    let layout = Layout {
        d,
        fixed_noise: match p.noise {
            Noise::Fixed(v) => Some(v),
            Noise::Estimate { .. } => None,
        },
    };
    let dim = layout.dim();
    let (llo, lhi) = (p.length_bounds.0.ln(), p.length_bounds.1.ln());
    let mut lo = vec![llo; d];
    let mut hi = vec![lhi; d];
    let (mut slo, mut shi) = intersect(p.length_bounds, START_LENGTHS);
    let mut start_lo = vec![slo.ln(); d];
    let mut start_hi = vec![shi.ln(); d];
    if let Noise::Estimate { lower, upper } = p.noise {
        lo.push(lower.ln());
        hi.push(upper.ln());
        (slo, shi) = intersect((lower, upper), (lower, START_NOISE_MAX));
        start_lo.push(slo.ln());
        start_hi.push(shi.ln());
    }
    let starts = start_points(p.restarts, &start_lo, &start_hi, p.seed);
    let opts = LbfgsOptions {
        max_iter: p.max_iter,
        memory: MEMORY,
        ftol: p.ftol,
        gtol: p.gtol,
        max_step: MAX_STEP,
    };
    let nf = ts.n as f64;
    // One task per start; each run is sequential, so the bits do not depend on the pool.
    let runs: Vec<Result<lbfgs::LbfgsResult>> = starts
        .par_iter()
        .with_max_len(1)
        .map(|x0| {
            let mut obj = NegLogLik {
                ts,
                layout,
                ws: LikWorkspace::new(),
            };
            minimize(x0, &lo, &hi, opts, &mut obj)
        })
        .collect();
    let mut best: Option<(usize, f64)> = None;
    let mut first_err = None;
    let mut restarts = Vec::with_capacity(runs.len());
    for (k, (run, start)) in runs.into_iter().zip(&starts).enumerate() {
        match run {
            Ok(r) => {
                if best.is_none_or(|(_, f)| r.f < f) {
                    best = Some((k, r.f));
                }
                restarts.push(RestartReport {
                    start: start.clone(),
                    theta: r.x,
                    log_likelihood: Some(-r.f * nf),
                    iterations: r.iterations,
                    evaluations: r.evaluations,
                    converged: r.converged,
                });
            }
            Err(e) => {
                if first_err.is_none() {
                    first_err = Some(e);
                }
                restarts.push(RestartReport {
                    start: start.clone(),
                    theta: Vec::new(),
                    log_likelihood: None,
                    iterations: 0,
                    evaluations: 1,
                    converged: false,
                });
            }
        }
    }
    let Some((best, _)) = best else {
        // Every start failed; report the first failure.
        return Err(first_err.unwrap_or(crate::GpError::NotPositiveDefinite {
            n: ts.n,
            jitter: 0.0,
        }));
    };
    let theta = &restarts[best].theta;
    // A degenerate box fixes the value; use it exactly rather than exp(ln(value)).
    let lengths: Vec<f64> = if p.length_bounds.0 == p.length_bounds.1 {
        vec![p.length_bounds.0; d]
    } else {
        theta[..d].iter().map(|t| t.exp()).collect()
    };
    let lambda = match p.noise {
        Noise::Estimate { lower, upper } if lower == upper => lower,
        _ => layout.noise(theta),
    };
    debug_assert_eq!(theta.len(), dim);
    Ok((lengths, lambda, FitReport { restarts, best }))
}

/// The minimised objective: the per-point negative concentrated log-likelihood
/// `-ln L / n` (scale-free tolerances), gradients only where the optimiser asks.
struct NegLogLik<'a> {
    ts: &'a TrainSet,
    layout: Layout,
    ws: LikWorkspace,
}

impl Objective for NegLogLik<'_> {
    type Error = crate::GpError;

    fn value(&mut self, theta: &[f64]) -> Result<f64> {
        let ll = log_lik_value(self.ts, self.layout, theta, &mut self.ws)?;
        Ok(-ll / self.ts.n as f64)
    }

    fn gradient(&mut self, grad: &mut [f64]) {
        log_lik_gradient(self.ts, self.layout, &mut self.ws, grad);
        let nf = self.ts.n as f64;
        for g in grad.iter_mut() {
            *g = -*g / nf;
        }
    }
}

/// `[max(a.0, b.0), min(a.1, b.1)]`, or `a` when that is empty.
fn intersect(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let lo = a.0.max(b.0);
    let hi = a.1.min(b.1);
    if lo <= hi { (lo, hi) } else { a }
}

/// Start 0 at the centre of the (log) start box, starts `1..k` an LHS of it drawn from
/// the seed's `gp-starts` stream (`ormp_core::streams`).
fn start_points(k: usize, lo: &[f64], hi: &[f64], seed: u64) -> Vec<Vec<f64>> {
    let dim = lo.len();
    let mut starts = vec![
        (0..dim)
            .map(|i| 0.5 * (lo[i] + hi[i]))
            .collect::<Vec<f64>>(),
    ];
    if k > 1 {
        let mut rng = Streams::new(seed).domain(domains::GP_STARTS).stream(0);
        let design = lhs(k - 1, dim, &mut rng);
        for row in design.chunks_exact(dim.max(1)).take(k - 1) {
            starts.push((0..dim).map(|i| lo[i] + row[i] * (hi[i] - lo[i])).collect());
        }
    }
    starts
}
