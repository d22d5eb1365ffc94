//! Dirichlet-process Gaussian mixture by variational inference: the partition of the NARX
//! input space of dissertation Sec. 2.2.1 (Eqs. 2.10-2.14).
//!
//! The model is the Gaussian mixture of Eqs. 2.10-2.11 with K components (a truncation of
//! the Dirichlet process), stick-breaking weights `π_k = v_k Π_{j<k} (1 - v_j)`, `v_k ~
//! Beta(1, α)`, and a Normal-Wishart prior on each `(μ_k, Λ_k)`. The variational posterior
//! factorises as `q(Z) Π_k q(v_k) q(μ_k, Λ_k)` with `q(μ_k, Λ_k)` the Normal-Wishart of
//! Eq. 2.12 (Bishop PRML Sec. 10.2, Eqs. 10.46-10.63). The math of the E and M steps and of
//! the bound follows scikit-learn's `BayesianGaussianMixture(weight_concentration_prior_type=
//! "dirichlet_process", covariance_type="full")`, so the two give the same weights from the
//! same initial responsibilities (`cargo xtask bench dpgmm` checks it).
//!
//! Components whose expected weight stays above a threshold are the clusters: the DP prior
//! empties the others, which is how the number of clusters is chosen. The concentration `α`
//! can be fixed, have a Gamma prior with a variational factor, or follow Escobar & West's
//! Gibbs update (Eq. 2.14, see [`Concentration`]). [`crp_probabilities`] is the Chinese
//! restaurant process of Eq. 2.13 (corrected).
//!
//! Conventions shared with scikit-learn: all K sticks are Beta variables (the K-th is not
//! clamped to 1; the expected weights are renormalised), `N_k` carries `10 ε`, `reg_covar`
//! is added to each scatter `S_k`, the bound drops constants, and the fit stops when the
//! bound changes by less than `tol` (the whole bound, not per sample). Differences: a
//! responsibility below `e⁻⁵⁰` of its row's largest is taken as 0, and the E step keeps
//! per-thread buffers (thread-local, `O(256 K d)` values) across fits.
//!
//! ```
//! use narx_ensemble::dpgmm::{DpGmm, DpGmmParams};
//! // Two groups on a line, 40 points each.
//! let mut x = Vec::new();
//! for i in 0..80 {
//!     let centre = if i < 40 { 0.0 } else { 20.0 };
//!     x.push(centre + ((i * 37 % 11) as f64 - 5.0) * 0.2);
//! }
//! let params = DpGmmParams { components: 5, ..DpGmmParams::default() };
//! let m = DpGmm::fit(&x, 80, 1, &params, 1).expect("fit");
//! assert_eq!(m.effective_clusters(0.01), 2);
//! ```

mod concentration;
mod estep;
mod fit;
mod kmeans;
mod lanes;
mod linalg;
mod model;
mod mstep;
mod params;
mod special;

pub use concentration::crp_probabilities;
pub use kmeans::kmeans;
pub(crate) use lanes::KeptWeights;
pub use model::{DpGmm, FitTrace};
pub use params::{Concentration, DpGmmParams, Init};
