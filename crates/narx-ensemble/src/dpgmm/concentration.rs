//! The concentration `α` of the Dirichlet process: fixed, variational (`q(α)` Gamma), or
//! Escobar & West's Gibbs update (dissertation Eq. 2.14); and the Chinese restaurant
//! process of Eq. 2.13, corrected.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Beta, Distribution, Gamma};

use super::mstep::{Posterior, expected_weights};
use super::params::Concentration;
use super::special::{digamma, ln_gamma};
use crate::error::{NarxError, Result};

/// Weight above which a component counts as an effective cluster in the Escobar-West
/// update (and in [`super::FitTrace::effective_clusters`]).
pub(crate) const EFFECTIVE_WEIGHT: f64 = 0.01;

/// The stream of the Escobar-West chain in the fit's ChaCha8 generator (k-means uses the
/// default stream 0).
const GIBBS_STREAM: u64 = 0xE5C0_3E57;

/// The current state of `α` during a fit.
#[derive(Debug, Clone)]
pub(crate) enum AlphaState {
    Fixed(f64),
    Variational {
        a: f64,
        b: f64,
        /// Shape of `q(α)`.
        shape: f64,
        /// Rate of `q(α)`.
        rate: f64,
    },
    EscobarWest {
        a: f64,
        b: f64,
        sweeps: usize,
        alpha: f64,
        seed: u64,
    },
}

impl AlphaState {
    /// The starting state: `α` itself, or the prior mean `a / b` (`q(α)` = the prior).
    pub fn new(c: &Concentration, seed: u64) -> AlphaState {
        match *c {
            Concentration::Fixed(a) => AlphaState::Fixed(a),
            Concentration::Variational { shape, rate } => AlphaState::Variational {
                a: shape,
                b: rate,
                shape,
                rate,
            },
            Concentration::EscobarWest {
                shape,
                rate,
                sweeps,
            } => AlphaState::EscobarWest {
                a: shape,
                b: rate,
                sweeps,
                alpha: shape / rate,
                seed,
            },
        }
    }

    /// The value the stick posteriors use: `α`, or `E[α] = shape / rate` under `q(α)`.
    pub fn value(&self) -> f64 {
        match *self {
            AlphaState::Fixed(a) => a,
            AlphaState::Variational { shape, rate, .. } => shape / rate,
            AlphaState::EscobarWest { alpha, .. } => alpha,
        }
    }

    /// Updates `α` after an M step whose sticks used `self.value()`, and returns the
    /// concentration terms of the lower bound of that M step's `q`:
    /// - `Fixed`: 0 (the constant `K ln α` is left out, as scikit-learn does);
    /// - `Variational`: `E[ln p(v | α)] - E_q(v)[…]`'s `α` part, `E[ln p(α)]` and the entropy
    ///   of `q(α)` after its update;
    /// - `EscobarWest`: `K ln α` of the `α` used (then `α` moves by Gibbs steps).
    pub fn update(&mut self, post: &Posterior, n: usize) -> Result<f64> {
        let used = self.value();
        match self {
            AlphaState::Fixed(_) => Ok(0.0),
            AlphaState::Variational { a, b, shape, rate } => {
                let s = post.sum_e_ln_one_minus_v();
                let k = post.k as f64;
                *shape = *a + k;
                *rate = *b - s;
                Ok(variational_terms(*a, *b, *shape, *rate, used, s, k))
            }
            AlphaState::EscobarWest {
                a,
                b,
                sweeps,
                alpha,
                seed,
            } => {
                let terms = post.k as f64 * used.ln();
                let w = expected_weights(&post.gamma1, &post.gamma2);
                let k_eff = w.iter().filter(|&&v| v > EFFECTIVE_WEIGHT).count().max(1);
                *alpha = escobar_west(*a, *b, k_eff, n, used, *sweeps, *seed)?;
                Ok(terms)
            }
        }
    }
}

/// The `α` terms of the bound with `q(α) = Gamma(shape, rate)` (Blei & Jordan 2006): the
/// sticks' prior `Σ_k [E ln α + (E α - 1) E ln(1 - v_k)]` less the part already in the
/// Beta normalisers of `q(v)` (computed with `used` in place of `E α`), so `(E α - used)
/// Σ E ln(1 - v) + K E ln α`; plus `E[ln Gamma(α | a, b)]` and the entropy of `q(α)`.
fn variational_terms(a: f64, b: f64, shape: f64, rate: f64, used: f64, s: f64, k: f64) -> f64 {
    let e_alpha = shape / rate;
    let e_ln_alpha = digamma(shape) - rate.ln();
    let sticks = (e_alpha - used) * s + k * e_ln_alpha;
    let prior = a * b.ln() - ln_gamma(a) + (a - 1.0) * e_ln_alpha - b * e_alpha;
    let entropy = shape - rate.ln() + ln_gamma(shape) + (1.0 - shape) * digamma(shape);
    sticks + prior + entropy
}

/// Escobar & West (1995) / dissertation Eq. 2.14, with the prior shape `a` where the
/// equation prints `α`: `sweeps` Gibbs steps from `alpha`, each `η ~ Beta(α + 1, N)`, then
/// `α ~ π_η Gamma(a + k, b - ln η) + (1 - π_η) Gamma(a + k - 1, b - ln η)` with `π_η / (1
/// - π_η) = (a + k - 1) / (N (b - ln η))`. Returns the mean of the `α` draws. The chain's
/// random stream is the same at every call (common random numbers), so the result is a
/// deterministic function of `(k, N, alpha)`.
pub(crate) fn escobar_west(
    a: f64,
    b: f64,
    k: usize,
    n: usize,
    alpha: f64,
    sweeps: usize,
    seed: u64,
) -> Result<f64> {
    let fail = |what: &str, e: String| NarxError::Numerical(format!("Escobar-West {what}: {e}"));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(GIBBS_STREAM);
    let (k, nf) = (k as f64, n as f64);
    let mut cur = alpha;
    let mut sum = 0.0;
    for _ in 0..sweeps {
        let eta_d = Beta::new(cur + 1.0, nf).map_err(|e| fail("eta", e.to_string()))?;
        let eta: f64 = eta_d.sample(&mut rng).max(f64::MIN_POSITIVE);
        let rate = b - eta.ln();
        let odds = (a + k - 1.0) / (nf * rate);
        let pi = odds / (1.0 + odds);
        let shape = if rng.random::<f64>() < pi {
            a + k
        } else {
            a + k - 1.0
        };
        let g = Gamma::new(shape, 1.0 / rate).map_err(|e| fail("alpha", e.to_string()))?;
        cur = g.sample(&mut rng);
        if !(cur > 0.0) || !cur.is_finite() {
            return Err(fail(
                "alpha",
                format!("draw {cur} from Gamma({shape}, {rate})"),
            ));
        }
        sum += cur;
    }
    Ok(sum / sweeps as f64)
}

/// The Chinese restaurant process, dissertation Eq. 2.13 as corrected: with `N = Σ counts`
/// samples already seated, the next one joins existing cluster `i` with probability `N_i /
/// (N + α)` and opens a new one with `α / (N + α)` (the printed `(N_ci + α) / (N_T + α -
/// 1)` for the first case is a slip: those would not sum to 1; `N_T - 1 = N` counts the
/// samples before the new one). Returns `counts.len() + 1` probabilities summing to 1, the
/// new cluster last.
///
/// `alpha` should be positive; a negative or non-finite `alpha` is taken as 0 (no new
/// cluster). With no seated sample and `α = 0` the new cluster gets probability 1.
pub fn crp_probabilities(counts: &[usize], alpha: f64) -> Vec<f64> {
    let alpha = if alpha.is_finite() && alpha > 0.0 {
        alpha
    } else {
        0.0
    };
    let seated: f64 = counts.iter().map(|&c| c as f64).sum();
    let total = seated + alpha;
    let mut p: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
    if total > 0.0 {
        for v in &mut p {
            *v /= total;
        }
        p.push(alpha / total);
    } else {
        p.push(1.0);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escobar_west_tracks_the_number_of_clusters() {
        // More clusters => larger α; same inputs => same value.
        let a3 = escobar_west(1.0, 1.0, 3, 1000, 1.0, 400, 7).expect("ew");
        let a12 = escobar_west(1.0, 1.0, 12, 1000, 1.0, 400, 7).expect("ew");
        assert!(a12 > a3, "{a3} {a12}");
        assert_eq!(
            a3,
            escobar_west(1.0, 1.0, 3, 1000, 1.0, 400, 7).expect("ew")
        );
        // E[k | α, N] ≈ α ln(1 + N / α): for k = 3, N = 1000 the posterior mean is near 0.3-0.5.
        assert!(a3 > 0.1 && a3 < 1.0, "{a3}");
    }
}
