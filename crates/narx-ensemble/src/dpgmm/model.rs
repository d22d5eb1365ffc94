//! The fitted mixture [`DpGmm`]: its posterior, the trace of the fit, and prediction of the
//! responsibilities of new inputs (scikit-learn's `predict_proba`: `E[ln π_k] + E[ln N(x |
//! μ_k, Λ_k⁻¹)]` under `q`, normalised with log-sum-exp).

use serde::{Deserialize, Serialize};

use super::estep::{self, EStepModel};
use super::mstep::Posterior;
use crate::error::NarxError;

/// The course of a fit, one entry per iteration (E step + M step).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct FitTrace {
    /// The lower bound after each iteration (see [`DpGmm::lower_bound`]).
    pub lower_bounds: Vec<f64>,
    /// Effective clusters (components with expected weight > 0.01) after each iteration:
    /// the "Dirichlet iterative process" of the dissertation's Fig. 2.11.
    pub effective_clusters: Vec<usize>,
    /// The concentration after each iteration: the fixed `α`, `E[α]` under `q(α)`, or the
    /// Escobar-West mean the next iteration uses.
    pub alpha: Vec<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// Whether the bound changed by less than `tol` before `max_iter`.
    pub converged: bool,
}

/// A Dirichlet-process Gaussian mixture fitted by variational inference (dissertation Eqs.
/// 2.10-2.14; Bishop PRML Sec. 10.2 with the stick-breaking prior of Blei & Jordan 2006):
/// for each of the K components of the truncation, `q(v_k) = Beta(γ_k1, γ_k2)` and the
/// Normal-Wishart `q(μ_k, Λ_k) = N(μ_k | m_k, (β_k Λ_k)⁻¹) W(Λ_k | W_k, ν_k)`.
///
/// Serialises (e.g. to RON, as part of a DENA model) with its posterior parameters and
/// trace; the Cholesky factors are recomputed, and checked, on deserialisation.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "DpGmmStored", into = "DpGmmStored")]
pub struct DpGmm {
    pub(crate) post: Posterior,
    pub(crate) weights: Vec<f64>,
    pub(crate) alpha: f64,
    pub(crate) lower_bound: f64,
    pub(crate) trace: FitTrace,
}

/// The serialised form of [`DpGmm`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct DpGmmStored {
    components: usize,
    dim: usize,
    gamma1: Vec<f64>,
    gamma2: Vec<f64>,
    mean_precision: Vec<f64>,
    means: Vec<f64>,
    degrees_of_freedom: Vec<f64>,
    /// `W_k⁻¹ / ν_k`, K x d x d.
    covariances: Vec<f64>,
    alpha: f64,
    lower_bound: f64,
    trace: FitTrace,
}

impl From<DpGmm> for DpGmmStored {
    fn from(m: DpGmm) -> Self {
        let p = m.post;
        DpGmmStored {
            components: p.k,
            dim: p.d,
            gamma1: p.gamma1,
            gamma2: p.gamma2,
            mean_precision: p.beta,
            means: p.means,
            degrees_of_freedom: p.nu,
            covariances: p.cov,
            alpha: m.alpha,
            lower_bound: m.lower_bound,
            trace: m.trace,
        }
    }
}

impl TryFrom<DpGmmStored> for DpGmm {
    type Error = NarxError;

    fn try_from(s: DpGmmStored) -> Result<Self, NarxError> {
        let (k, d) = (s.components, s.dim);
        let lens = [
            ("gamma1", s.gamma1.len(), k),
            ("gamma2", s.gamma2.len(), k),
            ("mean_precision", s.mean_precision.len(), k),
            ("degrees_of_freedom", s.degrees_of_freedom.len(), k),
            ("means", s.means.len(), k * d),
            ("covariances", s.covariances.len(), k * d * d),
        ];
        if k == 0 || d == 0 {
            return Err(NarxError::InvalidInput(
                "stored mixture has no components or no dimensions".into(),
            ));
        }
        for (name, got, want) in lens {
            if got != want {
                return Err(NarxError::InvalidInput(format!(
                    "stored mixture: `{name}` has {got} values, expected {want}"
                )));
            }
        }
        let positive = |v: &[f64]| v.iter().all(|&x| x > 0.0 && x.is_finite());
        if !positive(&s.gamma1) || !positive(&s.gamma2) || !positive(&s.mean_precision) {
            return Err(NarxError::InvalidInput(
                "stored mixture: gamma1, gamma2 and mean_precision must be positive".into(),
            ));
        }
        if s.degrees_of_freedom
            .iter()
            .any(|&v| !(v > d as f64 - 1.0) || !v.is_finite())
        {
            return Err(NarxError::InvalidInput(format!(
                "stored mixture: degrees_of_freedom must exceed d - 1 = {}",
                d as f64 - 1.0
            )));
        }
        if s.means.iter().any(|v| !v.is_finite()) {
            return Err(NarxError::InvalidInput(
                "stored mixture: non-finite mean".into(),
            ));
        }
        let mut post = Posterior {
            k,
            d,
            gamma1: s.gamma1,
            gamma2: s.gamma2,
            beta: s.mean_precision,
            means: s.means,
            nu: s.degrees_of_freedom,
            cov: s.covariances,
            linv: Vec::new(),
            half_log_det_prec: Vec::new(),
            log_const: Vec::new(),
        };
        post.factorise()?;
        let weights = super::mstep::expected_weights(&post.gamma1, &post.gamma2);
        Ok(DpGmm {
            post,
            weights,
            alpha: s.alpha,
            lower_bound: s.lower_bound,
            trace: s.trace,
        })
    }
}

/// Inputs up to this dimension use a stack buffer in [`DpGmm::predict_proba`].
const STACK_DIM: usize = 64;

thread_local! {
    static SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl DpGmm {
    fn e_model(&self) -> EStepModel<'_> {
        self.post.e_model()
    }

    /// Expected stick-breaking weights `E[π_k]` of all K components (Bishop's `E[π_k]`
    /// for the Dirichlet-process prior), renormalised to sum to 1.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Posterior means `m_k` (Eq. 10.61), K x d row-major.
    pub fn means(&self) -> &[f64] {
        &self.post.means
    }

    /// Expected covariances `(E[Λ_k])⁻¹ = W_k⁻¹ / ν_k`, K x d x d row-major.
    pub fn covariances(&self) -> Vec<f64> {
        self.post.cov.clone()
    }

    /// The Wishart scale inverses `W_k⁻¹` (Eq. 10.62), K x d x d row-major.
    pub fn wishart_scale_inverse(&self) -> Vec<f64> {
        let dd = self.post.d * self.post.d;
        let mut out = self.post.cov.clone();
        for (c, block) in out.chunks_exact_mut(dd).enumerate() {
            for v in block {
                *v *= self.post.nu[c];
            }
        }
        out
    }

    /// `β_k = β₀ + N_k` (Eq. 10.60).
    pub fn mean_precision(&self) -> &[f64] {
        &self.post.beta
    }

    /// `ν_k = ν₀ + N_k` (Eq. 10.63).
    pub fn degrees_of_freedom(&self) -> &[f64] {
        &self.post.nu
    }

    /// The Beta parameters `(γ_k1, γ_k2)` of the sticks `q(v_k)`.
    pub fn weight_concentration(&self) -> (&[f64], &[f64]) {
        (&self.post.gamma1, &self.post.gamma2)
    }

    /// The concentration after the last iteration (see [`FitTrace::alpha`]).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Components whose weight exceeds `threshold` (the CLI uses 0.01).
    pub fn effective_clusters(&self, threshold: f64) -> usize {
        self.weights.iter().filter(|&&w| w > threshold).count()
    }

    /// The variational lower bound after the last iteration, up to additive constants (the
    /// same value as scikit-learn's `lower_bound_` for a fixed concentration).
    pub fn lower_bound(&self) -> f64 {
        self.lower_bound
    }

    /// The course of the fit.
    pub fn trace(&self) -> &FitTrace {
        &self.trace
    }

    /// The truncation level K.
    pub fn components(&self) -> usize {
        self.post.k
    }

    /// The input dimension d.
    pub fn dim(&self) -> usize {
        self.post.d
    }

    /// Responsibilities of the input `row` (length d) over the K components into `out`
    /// (length K, sums to 1): `ln ρ_k = E[ln π_k] + E[ln N(row | μ_k, Λ_k⁻¹)]` (Bishop Eq.
    /// 10.46) normalised by log-sum-exp. Allocation-free, `O(K d²)`; responsibilities below
    /// `e⁻⁵⁰` of the largest are returned as 0. If `row` or `out` has the wrong length,
    /// `out` is filled with NaN.
    pub fn predict_proba(&self, row: &[f64], out: &mut [f64]) {
        let (k, d) = (self.post.k, self.post.d);
        if row.len() != d || out.len() != k {
            out.fill(f64::NAN);
            return;
        }
        let m = self.e_model();
        if d <= STACK_DIM {
            let mut y = [0.0; STACK_DIM];
            estep::row_proba(&m, row, &mut y[..d], out);
        } else {
            SCRATCH.with(|s| {
                let mut y = s.borrow_mut();
                if y.len() < d {
                    y.resize(d, 0.0);
                }
                estep::row_proba(&m, row, &mut y[..d], out);
            });
        }
    }

    /// [`DpGmm::predict_proba`] of the `n` rows of `x` (row-major n x d), as n x K, in
    /// parallel over fixed chunks (the same values whatever the thread count). If
    /// `x.len() != n d` the result is n x K NaN.
    pub fn predict_proba_batch(&self, x: &[f64], n: usize) -> Vec<f64> {
        let (k, d) = (self.post.k, self.post.d);
        if n.checked_mul(d) != Some(x.len()) {
            return vec![f64::NAN; n.saturating_mul(k)];
        }
        estep::responsibilities(x, &self.e_model())
    }

    /// The most responsible component of each of the `n` rows of `x` (ties and NaN rows go
    /// to the lowest index). Empty if `x.len() != n d`.
    pub fn labels(&self, x: &[f64], n: usize) -> Vec<usize> {
        let k = self.post.k;
        if n.checked_mul(self.post.d) != Some(x.len()) {
            return Vec::new();
        }
        self.predict_proba_batch(x, n)
            .chunks_exact(k)
            .map(|r| {
                let mut best = 0;
                for (j, &v) in r.iter().enumerate() {
                    if v > r[best] {
                        best = j;
                    }
                }
                best
            })
            .collect()
    }
}
