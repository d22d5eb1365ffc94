//! The variational M step: the Normal-Wishart factors `q(μ_k, Λ_k) = N(μ_k | m_k, (β_k
//! Λ_k)⁻¹) W(Λ_k | W_k, ν_k)` of dissertation Eq. 2.12 / Bishop Eqs. 10.58-10.63, and the
//! stick-breaking factors `q(v_k) = Beta(γ_k1, γ_k2)` of the Dirichlet-process prior
//! (Blei & Jordan 2006), from the sufficient statistics of the E step; then the lower bound
//! (Bishop Eqs. 10.70-10.77) in the reduced form that holds right after such an update.
//!
//! Conventions follow scikit-learn's `BayesianGaussianMixture` with full covariances so that
//! the two agree given the same responsibilities: `N_k` gets `10 ε` added, the scatter
//! `S_k` gets `reg_covar` on its diagonal, the `K`-th stick is a Beta variable like the
//! others (its leftover mass is renormalised away in [`expected_weights`]), and the stored
//! scale is the expected covariance `W_k⁻¹ / ν_k`.

use super::estep::{EStepModel, Stats};
use super::linalg::{self, tri_len};
use super::params::Prior;
use super::special::{digamma, ln_beta, ln_gamma};
use crate::error::{NarxError, Result};

/// `10 ε`, added to every `N_k` (keeps empty components finite; scikit-learn does the same).
const NK_FLOOR: f64 = 10.0 * f64::EPSILON;

/// `q(θ)`: the posterior factors of all K components.
#[derive(Debug, Clone)]
pub(crate) struct Posterior {
    pub k: usize,
    pub d: usize,
    /// `γ_k1 = 1 + N_k`.
    pub gamma1: Vec<f64>,
    /// `γ_k2 = α + Σ_{j>k} N_j`.
    pub gamma2: Vec<f64>,
    /// `β_k = β₀ + N_k` (Eq. 10.60).
    pub beta: Vec<f64>,
    /// `m_k` (Eq. 10.61), K x d.
    pub means: Vec<f64>,
    /// `ν_k = ν₀ + N_k` (Eq. 10.63).
    pub nu: Vec<f64>,
    /// `W_k⁻¹ / ν_k` (Eq. 10.62 scaled), K x d x d.
    pub cov: Vec<f64>,
    /// Inverse Cholesky factors of `cov`, column-packed, K x d(d+1)/2.
    pub linv: Vec<f64>,
    /// `ln |L_k⁻¹| = -Σ ln (L_k)_ii`, half the log-determinant of `ν_k W_k`.
    pub half_log_det_prec: Vec<f64>,
    /// Row-independent part of `ln ρ_nk` (Eq. 10.46), see [`Posterior::log_const_of`].
    pub log_const: Vec<f64>,
}

impl Posterior {
    /// The view the E step uses.
    pub fn e_model(&self) -> EStepModel<'_> {
        EStepModel {
            d: self.d,
            means: &self.means,
            linv: &self.linv,
            log_const: &self.log_const,
        }
    }

    /// `Σ_{i<d} ψ((ν - i) / 2)`.
    fn sum_digamma(nu: f64, d: usize) -> f64 {
        (0..d).map(|i| digamma(0.5 * (nu - i as f64))).sum()
    }

    /// Recomputes the Cholesky factors of `cov` and the E-step constants (after `cov`,
    /// `beta`, `nu`, `gamma1`, `gamma2` were set).
    pub fn factorise(&mut self) -> Result<()> {
        let (k, d, t) = (self.k, self.d, tri_len(self.d));
        self.linv = vec![0.0; k * t];
        self.half_log_det_prec = vec![0.0; k];
        for c in 0..k {
            let l =
                linalg::cholesky(&self.cov[c * d * d..(c + 1) * d * d], d).ok_or_else(|| {
                    NarxError::Numerical(format!(
                        "the posterior covariance of component {c} is not positive definite \
                     (degenerate data? raise reg_covar or pass a covariance_prior)"
                    ))
                })?;
            linalg::invert_lower_col_packed(&l, d, &mut self.linv[c * t..(c + 1) * t]);
            self.half_log_det_prec[c] = -linalg::half_log_det(&l, d);
        }
        let log_w = expected_log_weights(&self.gamma1, &self.gamma2);
        self.log_const = (0..k).map(|c| self.log_const_of(c, log_w[c])).collect();
        Ok(())
    }

    /// `E[ln π_k] + ½ E[ln |Λ_k|] - (d/2) ln 2π - d / (2 β_k)`, with `E[ln |Λ_k|] = Σ_i
    /// ψ((ν_k - i)/2) + d ln 2 + ln |W_k|` (Eq. 10.65) and `ln |W_k| = ln |ν_k W_k| - d ln
    /// ν_k`; the rest of Eq. 10.64 is the row's Mahalanobis term.
    fn log_const_of(&self, c: usize, log_weight: f64) -> f64 {
        let d = self.d as f64;
        let nu = self.nu[c];
        let ln2 = std::f64::consts::LN_2;
        let e_ln_lambda = Self::sum_digamma(nu, self.d) + d * ln2;
        log_weight - 0.5 * d * (2.0 * std::f64::consts::PI).ln() + self.half_log_det_prec[c]
            - 0.5 * d * nu.ln()
            + 0.5 * (e_ln_lambda - d / self.beta[c])
    }

    /// The lower bound without the concentration terms, up to constants (scikit-learn's
    /// `_compute_lower_bound`): `-Σ r ln r - Σ_k ln B(W_k, ν_k) + Σ_k ln B(γ_k1, γ_k2) -
    /// (d/2) Σ_k ln β_k`, where `ln B(W, ν)` is the Wishart normaliser (Bishop Eq. B.79)
    /// without its `π` term. It is the full bound (Eq. 10.70) minus constants once `q(θ)`
    /// is the update from the same responsibilities, as here.
    pub fn lower_bound_core(&self, r_ln_r: f64) -> f64 {
        let d = self.d;
        let half_ln2 = 0.5 * std::f64::consts::LN_2;
        let mut log_wishart = 0.0;
        let mut log_sticks = 0.0;
        let mut ln_beta_sum = 0.0;
        for c in 0..self.k {
            let nu = self.nu[c];
            // ½ ln |W_k|.
            let half_ln_det_w = self.half_log_det_prec[c] - 0.5 * d as f64 * nu.ln();
            let ln_gamma_d: f64 = (0..d).map(|i| ln_gamma(0.5 * (nu - i as f64))).sum();
            log_wishart += -(nu * half_ln_det_w + nu * d as f64 * half_ln2 + ln_gamma_d);
            log_sticks += ln_beta(self.gamma1[c], self.gamma2[c]);
            ln_beta_sum += self.beta[c].ln();
        }
        -r_ln_r - log_wishart + log_sticks - 0.5 * d as f64 * ln_beta_sum
    }

    /// `Σ_k E[ln(1 - v_k)]` over all K sticks.
    pub fn sum_e_ln_one_minus_v(&self) -> f64 {
        self.gamma1
            .iter()
            .zip(&self.gamma2)
            .map(|(&a, &b)| digamma(b) - digamma(a + b))
            .sum()
    }
}

/// `E[ln π_k] = E[ln v_k] + Σ_{j<k} E[ln(1 - v_j)]` with `E[ln v] = ψ(γ₁) - ψ(γ₁ + γ₂)`,
/// `E[ln(1 - v)] = ψ(γ₂) - ψ(γ₁ + γ₂)`.
pub(crate) fn expected_log_weights(gamma1: &[f64], gamma2: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(gamma1.len());
    let mut tail = 0.0;
    for (&a, &b) in gamma1.iter().zip(gamma2) {
        let ds = digamma(a + b);
        out.push(digamma(a) - ds + tail);
        tail += digamma(b) - ds;
    }
    out
}

/// `E[π_k] = E[v_k] Π_{j<k} E[1 - v_j]`, renormalised to sum 1 over the K components.
pub(crate) fn expected_weights(gamma1: &[f64], gamma2: &[f64]) -> Vec<f64> {
    let mut w = Vec::with_capacity(gamma1.len());
    let mut rest = 1.0;
    for (&a, &b) in gamma1.iter().zip(gamma2) {
        w.push(a / (a + b) * rest);
        rest *= b / (a + b);
    }
    let s: f64 = w.iter().sum();
    for v in &mut w {
        *v /= s;
    }
    w
}

/// `γ_k1 = 1 + N_k`, `γ_k2 = α + Σ_{j>k} N_j` (the tail summed from the last component).
pub(crate) fn stick_posteriors(nk: &[f64], alpha: f64) -> (Vec<f64>, Vec<f64>) {
    let k = nk.len();
    let gamma1 = nk.iter().map(|&v| 1.0 + v).collect();
    let mut gamma2 = vec![0.0; k];
    let mut tail = 0.0;
    for c in (0..k).rev() {
        gamma2[c] = alpha + tail;
        tail += nk[c];
    }
    (gamma1, gamma2)
}

/// The M step from the statistics of (centred) data: Bishop Eqs. 10.51-10.53 and
/// 10.58-10.63, the sticks with concentration `alpha`.
pub(crate) fn m_step(
    st: &Stats,
    prior: &Prior,
    alpha: f64,
    k: usize,
    d: usize,
) -> Result<Posterior> {
    let nk: Vec<f64> = (0..k).map(|c| st.r(c) + NK_FLOOR).collect();
    let mut beta = vec![0.0; k];
    let mut means = vec![0.0; k * d];
    let mut nu = vec![0.0; k];
    let mut cov = vec![0.0; k * d * d];
    let mut xbar = vec![0.0; d];
    let mut dm = vec![0.0; d];
    let mut s1 = vec![0.0; d];
    for c in 0..k {
        let (n_c, r_c) = (nk[c], st.r(c));
        for (j, s) in s1.iter_mut().enumerate() {
            *s = st.s1(c, j);
        }
        // x̄_k = Σ r x / N_k (Eq. 10.52).
        for j in 0..d {
            xbar[j] = s1[j] / n_c;
        }
        beta[c] = prior.beta0 + n_c;
        nu[c] = prior.nu0 + n_c;
        for j in 0..d {
            means[c * d + j] = (prior.beta0 * prior.m0[j] + n_c * xbar[j]) / beta[c];
            dm[j] = xbar[j] - prior.m0[j];
        }
        // W_k⁻¹ = W₀⁻¹ + N_k S_k + β₀ N_k / (β₀ + N_k) (x̄ - m₀)(x̄ - m₀)ᵀ (Eq. 10.62), with
        // N_k S_k = Σ r (x - x̄)(x - x̄)ᵀ + N_k reg I (Eq. 10.53).
        let shrink = n_c * prior.beta0 / beta[c];
        let cv = &mut cov[c * d * d..(c + 1) * d * d];
        for i in 0..d {
            for j in 0..=i {
                let mut scatter =
                    st.s2(c, i, j) - s1[i] * xbar[j] - xbar[i] * s1[j] + r_c * xbar[i] * xbar[j];
                if i == j {
                    scatter += n_c * prior.reg_covar;
                }
                let v = (prior.w0_inv[i * d + j] + scatter + shrink * dm[i] * dm[j]) / nu[c];
                cv[i * d + j] = v;
                cv[j * d + i] = v;
            }
        }
    }
    let (gamma1, gamma2) = stick_posteriors(&nk, alpha);
    let mut post = Posterior {
        k,
        d,
        gamma1,
        gamma2,
        beta,
        means,
        nu,
        cov,
        linv: Vec::new(),
        half_log_det_prec: Vec::new(),
        log_const: Vec::new(),
    };
    post.factorise()?;
    Ok(post)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_and_follow_the_sticks() {
        let (g1, g2) = stick_posteriors(&[5.0, 3.0, 2.0], 0.5);
        assert_eq!(g1, vec![6.0, 4.0, 3.0]);
        assert_eq!(g2, vec![5.5, 2.5, 0.5]);
        let w = expected_weights(&g1, &g2);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(w[0] > w[1] && w[1] > w[2]);
    }
}
