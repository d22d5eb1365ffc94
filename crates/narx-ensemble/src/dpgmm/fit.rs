//! The fit: checks, initial responsibilities, then variational E and M steps until the
//! lower bound settles (scikit-learn's loop: the first M step comes from the initial
//! responsibilities; each iteration is an E step with the current `q(θ)`, an M step from
//! its responsibilities, and the bound of the pair).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::concentration::{AlphaState, EFFECTIVE_WEIGHT};
use super::estep::{EStep, chunked_transpose, hard_stats};
use super::kmeans::kmeans_labels;
use super::model::{DpGmm, FitTrace};
use super::mstep::{Posterior, expected_weights, m_step};
use super::params::{self, DpGmmParams, Init, Prior};
use crate::error::{NarxError, Result};

/// One M step with the concentration update after it: the new `q(θ)` and the concentration
/// terms of its bound.
fn m_step_with_alpha(
    st: &super::estep::Stats,
    prior: &Prior,
    alpha: &mut AlphaState,
    k: usize,
    d: usize,
    n: usize,
) -> Result<(Posterior, f64)> {
    let post = m_step(st, prior, alpha.value(), k, d)?;
    let terms = alpha.update(&post, n)?;
    Ok((post, terms))
}

/// Initial hard labels.
fn initial_labels(x: &[f64], n: usize, d: usize, p: &DpGmmParams, seed: u64) -> Vec<usize> {
    match &p.init {
        Init::Labels(l) => l.clone(),
        Init::KMeans { restarts } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            kmeans_labels(x, n, d, p.components, *restarts, &mut rng)
        }
    }
}

impl DpGmm {
    /// Fits the mixture to the `n` rows of `x` (row-major `n x d`) with the options `params`;
    /// `seed` drives the k-means++ seeding and the Escobar-West chain (the fit is otherwise
    /// deterministic, and on a given machine gives the same bits whatever the number of
    /// rayon threads; faer picks its SIMD kernels by CPU, so another CPU may differ in the
    /// last bits).
    ///
    /// Each iteration costs `O(n K d²)`: the E step (Bishop Eqs. 10.46-10.49) with the
    /// Mahalanobis terms through the Cholesky factors of `ν_k W_k`, fused with the sums of
    /// Eqs. 10.51-10.53; then the M step (Eqs. 10.58-10.63 and the sticks) and the bound.
    ///
    /// Errors: `InvalidInput` for fewer than 2 rows, `d = 0`, a wrong length, a non-finite
    /// value (with its row and column) or a singular default covariance prior;
    /// `InvalidParam` for an option out of range; `Numerical` if a posterior covariance stops
    /// being positive definite or the bound is not finite.
    pub fn fit(x: &[f64], n: usize, d: usize, params: &DpGmmParams, seed: u64) -> Result<DpGmm> {
        params::check_data(x, n, d)?;
        params::check_params(params, n)?;
        let prior = params::resolve_prior(params, x, n, d)?;
        let k = params.components;
        let mut alpha = AlphaState::new(&params.concentration, seed);

        let labels = initial_labels(x, n, d, params, seed);
        // Fit on centred data (the model is translation-equivariant); means shift back below.
        let centre = params::column_means(x, n, d);
        let xc: Vec<f64> = x
            .chunks_exact(d)
            .flat_map(|row| row.iter().zip(&centre).map(|(v, c)| v - c))
            .collect();
        let xt = chunked_transpose(&xc, d);
        drop(xc);
        let mut prior = prior;
        for (m, c) in prior.m0.iter_mut().zip(&centre) {
            *m -= c;
        }
        let st0 = hard_stats(&xt, d, &labels, k);
        let (mut post, _) = m_step_with_alpha(&st0, &prior, &mut alpha, k, d, n)?;

        let mut estep = EStep::new(n, k, d);
        let mut trace = FitTrace::default();
        let mut lower_bound = f64::NEG_INFINITY;
        for it in 1..=params.max_iter {
            let st = estep.run(&xt, &post.e_model());
            let (next, terms) =
                m_step_with_alpha(st, &prior, &mut alpha, k, d, n).map_err(|e| match e {
                    NarxError::Numerical(m) => NarxError::Numerical(format!("iteration {it}: {m}")),
                    other => other,
                })?;
            post = next;
            let prev = lower_bound;
            lower_bound = post.lower_bound_core(st.r_ln_r) + terms;
            if !lower_bound.is_finite() {
                return Err(NarxError::Numerical(format!(
                    "iteration {it}: the lower bound is {lower_bound}"
                )));
            }
            let w = expected_weights(&post.gamma1, &post.gamma2);
            trace.lower_bounds.push(lower_bound);
            trace
                .effective_clusters
                .push(w.iter().filter(|&&v| v > EFFECTIVE_WEIGHT).count());
            trace.alpha.push(alpha.value());
            trace.iterations = it;
            if (lower_bound - prev).abs() < params.tol {
                trace.converged = true;
                break;
            }
        }
        for row in post.means.chunks_exact_mut(d) {
            for (m, c) in row.iter_mut().zip(&centre) {
                *m += c;
            }
        }
        let weights = expected_weights(&post.gamma1, &post.gamma2);
        Ok(DpGmm {
            post,
            weights,
            alpha: alpha.value(),
            lower_bound,
            trace,
        })
    }
}
