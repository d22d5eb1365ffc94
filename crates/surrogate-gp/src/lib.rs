//! # surrogate-gp
//!
//! Gaussian-process (Kriging) surrogates for ORMP: the model `V = G^(X, Y(d))` of Eq. 3.19
//! that stands in for the vehicle simulator, with the normal predictive distribution
//! `V ~ N(mu, sigma^2)` of Eqs. 3.20 and 4.11 and the trend `f(S)^T beta + epsilon(S)` of
//! Eq. 5.7. The crate knows nothing of maps: inputs are plain `f64` rows.
//!
//! - **Kernels** ([`KernelKind`]): anisotropic squared exponential and Matérn 5/2, each with
//!   a white-noise (nugget) term ([`Noise`]).
//! - **Trends** ([`Trend`]): constant (ordinary Kriging) or linear (universal Kriging); the
//!   prediction variance includes the trend-uncertainty term.
//! - **Scalings**: inputs to the unit cube or z-scores ([`InputScaling`]), outputs
//!   standardised; stored in the model, so [`Gp::predict`] takes raw inputs.
//! - **Fitting** ([`Gp::fit`]): maximum likelihood with `sigma^2` and `beta` profiled out
//!   (the concentrated likelihood; ML, not REML, so `sigma^2` divides by `n`), analytic
//!   gradients in log length scales and log noise ratio, projected L-BFGS (memory 8,
//!   Armijo backtracking, at most [`GpParams::max_iter`] = 60 iterations) from a seeded
//!   multi-start run in parallel (deterministic: same seed, same bits, any thread count);
//!   faer Cholesky with jitter escalation ([`GpError::NotPositiveDefinite`] when even that
//!   fails).
//! - **Prediction**: batched mean and variance in parallel chunks, each chunk one blocked
//!   triangular solve ([`Gp::predict_into`]); a no-allocation tier with caller buffers
//!   ([`Gp::predict_into_with`], [`PredictScratch`]). The variance is the universal Kriging
//!   variance of the latent response (trend uncertainty included, observation noise not).
//! - **Active learning**: [`Gp::add_point`] grows the Cholesky factor by one row (`O(n^2)`).
//! - **Persistence**: [`Gp::to_ron`] / [`Gp::from_ron`], [`Gp::save`] / [`Gp::load`].
//! - **Designs** ([`doe`]): Latin hypercubes ([`lhs`], [`lhs_maximin`]) and transforms to
//!   uniform, log-uniform and normal marginals ([`transform`]); they live in `ormp-core`
//!   (the workspace's one LHS) and are re-exported here.
//! - **Model files** ([`surrogate`]): a GP with the names, units, scales and training
//!   bounds of its inputs and the name and unit of its target.
//!
//! ```
//! use surrogate_gp::{Gp, GpParams, KernelKind, Trend, lhs};
//! use rand::SeedableRng;
//!
//! // 30 LHS points in [0, 1]^2 and a smooth response.
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let x = lhs(30, 2, &mut rng);
//! let y: Vec<f64> = x.chunks(2).map(|p| (3.0 * p[0]).sin() + p[1] * p[1]).collect();
//! let params = GpParams {
//!     kernel: KernelKind::Matern52Ard,
//!     trend: Trend::Linear,
//!     ..GpParams::default()
//! };
//! let gp = Gp::fit(&x, 30, 2, &y, &params.check()?)?;
//! let pred = gp.predict(&[0.5, 0.5, 0.1, 0.9])?;
//! assert!((pred.mean[0] - ((1.5f64).sin() + 0.25)).abs() < 0.05);
//! assert!(pred.variance.iter().all(|v| *v >= 0.0));
//! # Ok::<(), surrogate_gp::GpError>(())
//! ```

pub use ormp_core::doe;
mod error;
mod fit;
mod kernel;
mod linalg;
mod model;
mod params;
mod scaling;
mod simd;
pub mod surrogate;
mod trend;

pub use doe::{Marginal, lhs, lhs_maximin, min_distance, transform};
pub use error::{GpError, Result};
pub use fit::{FitReport, RestartReport};
pub use kernel::KernelKind;
pub use model::{AddOutcome, Gp, Hyperparameters, PredictScratch, Prediction, VarianceCache};
pub use params::{GpParams, Noise, ValidGpParams};
pub use scaling::{InputScaling, OutputScaler, Scaler};
pub use surrogate::{SURROGATE_FORMAT, SURROGATE_VERSION, Surrogate, SurrogateInput, Target};
pub use trend::Trend;
