//! The fitted Kriging model [`Gp`] (Eqs. 3.19-3.20, 4.11, 5.7): construction by maximum
//! likelihood or at given hyperparameters, accessors, and (in the submodules) batched
//! prediction, incremental update and RON serialisation.

mod io;
mod predict;
mod update;
pub(crate) mod validate;
mod whitened;

pub use predict::{PredictScratch, Prediction};
pub use update::AddOutcome;
pub use whitened::VarianceCache;

use crate::error::{GpError, Result};
use crate::fit::likelihood::TrainSet;
use crate::fit::{self, FitReport};
use crate::kernel::KernelKind;
use crate::linalg::{self, Gls, Scratch};
use crate::params::ValidGpParams;
use crate::scaling::{OutputScaler, Scaler};
use crate::trend::Trend;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Everything that defines a Kriging model besides its training data: kernel, trend,
/// length scales and noise ratio (the ML estimates of a fit), and the fitted input and output
/// scalings. The process variance `sigma^2` and the trend coefficients `beta` are not here:
/// they are profiled, i.e. recomputed in closed form from the data (GLS, Eq. 5.7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyperparameters {
    /// Correlation kernel.
    pub kernel: KernelKind,
    /// Trend of Eq. 5.7.
    pub trend: Trend,
    /// Length scales `l_k` in scaled input units (multiply by `input_scaler.scale[k]` for
    /// raw units, see [`Gp::length_scales`]).
    pub lengths: Vec<f64>,
    /// Noise ratio `lambda` (noise variance over process variance).
    pub noise: f64,
    /// Input map `u = (x - shift) / scale`.
    pub input_scaler: Scaler,
    /// Output map `y_s = (y - mean) / std`.
    pub output_scaler: OutputScaler,
}

impl Hyperparameters {
    /// Checks internal consistency for `d` inputs (lengths positive and finite, scalings
    /// well formed); errors are [`GpError::InvalidModel`].
    pub fn check(&self, d: usize) -> Result<()> {
        let bad = |reason: String| Err(GpError::InvalidModel { reason });
        if self.lengths.len() != d
            || self.input_scaler.shift.len() != d
            || self.input_scaler.scale.len() != d
        {
            return bad(format!(
                "{} length scales, {} shifts and {} scales for {d} inputs",
                self.lengths.len(),
                self.input_scaler.shift.len(),
                self.input_scaler.scale.len()
            ));
        }
        if let Some((k, l)) = self
            .lengths
            .iter()
            .enumerate()
            .find(|(_, l)| !(l.is_finite() && **l > 0.0))
        {
            return bad(format!("length scale {k} is {l}"));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad(format!("noise ratio {}", self.noise));
        }
        let s = &self.input_scaler;
        if s.shift.iter().any(|v| !v.is_finite())
            || s.scale.iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return bad("input scaler has a non-finite shift or a non-positive scale".into());
        }
        let o = &self.output_scaler;
        if !(o.mean.is_finite() && o.std.is_finite() && o.std > 0.0) {
            return bad(format!("output scaler mean {} std {}", o.mean, o.std));
        }
        Ok(())
    }
}

/// A fitted Gaussian-process (Kriging) surrogate `V = G^(x) ~ N(mu(x), sigma^2(x))`
/// (Eqs. 3.19-3.20, 4.11) with trend `f(x)^T beta` (Eq. 5.7).
///
/// *Model.* `y(x) = f(x)^T beta + Z(x) + e`, `Z` a zero-mean process with covariance
/// `sigma^2 k(x, x')`, `e` white noise of variance `sigma^2 lambda`. Given the length scales
/// and `lambda`, `beta` is the GLS estimate and `sigma^2` the maximum-likelihood (profiled)
/// estimate `(y - F beta)^T R^-1 (y - F beta) / n`, `R = K + lambda I`.
///
/// *Prediction* (latent `f^T beta + Z`, without the noise `e`): mean
/// `f(x)^T beta + r^T R^-1 (y - F beta)`, variance
/// `sigma^2 [1 - r^T R^-1 r + u^T (F^T R^-1 F)^-1 u]` with `u = F^T R^-1 r - f(x)` (the
/// universal Kriging variance, which includes the uncertainty of `beta`); `r_i = k(x, x_i)`.
/// Add [`Gp::noise_variance`] for the variance of a new observation.
///
/// *Jitter.* When `R` is numerically not positive definite (a Cholesky pivot `L_ii^2` below
/// `4 n eps` times the diagonal, the rounding error of its own computation, e.g. duplicate
/// training points with `Noise::Fixed(0.0)`), `jitter` is added to the diagonal, starting at
/// `1e-10` times the mean diagonal and growing tenfold up to `1e-4`; the jitter that worked
/// becomes part of the model's nugget ([`Gp::jitter`]) and is used consistently by
/// prediction, updates and reloading. Beyond `1e-4` the fit fails with
/// [`GpError::NotPositiveDefinite`]. During the likelihood optimisation each evaluation
/// applies the same rule.
///
/// *Constant targets* are rejected with [`GpError::ConstantTarget`]: the process variance
/// would be zero and the length scales undefined, and a model that claimed zero uncertainty
/// everywhere would mislead an active-learning loop.
#[derive(Debug, Clone)]
pub struct Gp {
    pub(crate) hyper: Hyperparameters,
    pub(crate) n: usize,
    pub(crate) d: usize,
    /// Raw inputs, row-major `n x d`.
    pub(crate) x: Vec<f64>,
    /// Raw targets.
    pub(crate) y: Vec<f64>,
    /// Scaled data, standardised targets, trend basis.
    pub(crate) ts: TrainSet,
    /// `u / l`, column-major `n x d`.
    pub(crate) zt: Vec<f64>,
    /// Lower Cholesky factor of `R + jitter I`.
    pub(crate) l: Mat<f64>,
    /// Diagonal jitter added on top of `lambda`.
    pub(crate) jitter: f64,
    /// GLS quantities.
    pub(crate) gls: Gls,
    /// Optimisation report (only for models from [`Gp::fit`]).
    pub(crate) report: Option<FitReport>,
    /// Identity of the factorisation, for [`VarianceCache`].
    pub(crate) lineage: whitened::Lineage,
}

impl Gp {
    /// Fits a model to `n` training points: `x` row-major `n x d`, targets `y`, with maximum
    /// likelihood hyperparameters (multi-start L-BFGS on the concentrated likelihood, see
    /// [`crate::GpParams`]). Errors name the row, column or parameter at fault.
    pub fn fit(x: &[f64], n: usize, d: usize, y: &[f64], params: &ValidGpParams) -> Result<Gp> {
        let p = params.params();
        validate::check_training(x, n, d, y, p.trend)?;
        check_fit_memory(n, p.restarts)?;
        let input_scaler = Scaler::fit(p.input_scaling, x, n, d);
        let output_scaler = OutputScaler::fit(p.standardize_output, y);
        let ts = train_set(x, n, d, y, p.kernel, p.trend, &input_scaler, &output_scaler);
        let (lengths, noise, report) = fit::optimise(&ts, params)?;
        let hyper = Hyperparameters {
            kernel: p.kernel,
            trend: p.trend,
            lengths,
            noise,
            input_scaler,
            output_scaler,
        };
        let mut gp = Gp::build(hyper, x.to_vec(), y.to_vec(), ts, 0.0)?;
        gp.report = Some(report);
        Ok(gp)
    }

    /// Builds the model at given hyperparameters (no optimisation): the scalings in `hyper`
    /// are used as they are, not refitted, so this reproduces [`Gp::fit`]'s model from its
    /// [`Gp::hyperparameters`], or builds one at hand-picked values.
    pub fn from_hyperparameters(
        x: &[f64],
        n: usize,
        d: usize,
        y: &[f64],
        hyper: &Hyperparameters,
    ) -> Result<Gp> {
        Gp::from_hyperparameters_with_jitter(x, n, d, y, hyper, 0.0)
    }

    /// [`Gp::from_hyperparameters`] with the first jitter to try (reloading a model).
    pub(crate) fn from_hyperparameters_with_jitter(
        x: &[f64],
        n: usize,
        d: usize,
        y: &[f64],
        hyper: &Hyperparameters,
        jitter: f64,
    ) -> Result<Gp> {
        validate::check_training(x, n, d, y, hyper.trend)?;
        hyper.check(d)?;
        let ts = train_set(
            x,
            n,
            d,
            y,
            hyper.kernel,
            hyper.trend,
            &hyper.input_scaler,
            &hyper.output_scaler,
        );
        Gp::build(hyper.clone(), x.to_vec(), y.to_vec(), ts, jitter)
    }

    /// Factorises and solves for the GLS quantities.
    fn build(
        hyper: Hyperparameters,
        x: Vec<f64>,
        y: Vec<f64>,
        ts: TrainSet,
        start_jitter: f64,
    ) -> Result<Gp> {
        let (n, d) = (ts.n, ts.d);
        let mut zt = Vec::new();
        ts.scaled_by(&hyper.lengths, &mut zt);
        let mut l = Mat::zeros(n, n);
        let jitter = linalg::factor_with_jitter(
            hyper.kernel,
            &zt,
            n,
            d,
            hyper.noise,
            start_jitter,
            &mut l,
            &mut Scratch::new(),
        )?;
        let gls = Gls::compute(l.as_ref(), ts.f.as_ref(), &ts.ys)?;
        Ok(Gp {
            hyper,
            n,
            d,
            x,
            y,
            ts,
            zt,
            l,
            jitter,
            gls,
            report: None,
            lineage: whitened::Lineage::fresh(),
        })
    }

    /// Kernel, trend, length scales, noise ratio and scalings.
    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// Length scales in raw input units (`l_k` times the input scale of column `k`).
    pub fn length_scales(&self) -> Vec<f64> {
        self.hyper
            .lengths
            .iter()
            .zip(&self.hyper.input_scaler.scale)
            .map(|(l, s)| l * s)
            .collect()
    }

    /// Process variance `sigma^2` in raw output units (profiled, Eq. 5.7's `epsilon`).
    pub fn process_variance(&self) -> f64 {
        let s = self.hyper.output_scaler.std;
        self.gls.sigma2 * s * s
    }

    /// Variance of the white noise in raw output units, `sigma^2 lambda`.
    pub fn noise_variance(&self) -> f64 {
        self.process_variance() * self.hyper.noise
    }

    /// Trend coefficients `beta` of Eq. 5.7 in raw output units, for the basis evaluated on
    /// scaled inputs (`[1]` or `[1, u_1, ..., u_d]`).
    pub fn trend_coefficients(&self) -> Vec<f64> {
        let o = self.hyper.output_scaler;
        self.gls
            .beta
            .iter()
            .enumerate()
            .map(|(a, b)| b * o.std + if a == 0 { o.mean } else { 0.0 })
            .collect()
    }

    /// The jitter added to the diagonal on top of the noise ratio (0 when none was needed).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Concentrated log-likelihood of the raw targets at the model's hyperparameters
    /// (module `fit::likelihood`; the output standardisation's Jacobian `-n ln std` included).
    pub fn log_likelihood(&self) -> f64 {
        let nf = self.n as f64;
        -0.5 * nf * self.gls.sigma2.ln()
            - 0.5 * linalg::log_det(self.l.as_ref())
            - 0.5 * nf * ((2.0 * std::f64::consts::PI).ln() + 1.0)
            - nf * self.hyper.output_scaler.std.ln()
    }

    /// Number of training points.
    pub fn n_train(&self) -> usize {
        self.n
    }

    /// Number of inputs.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// Raw training inputs, row-major `n x d`.
    pub fn train_x(&self) -> &[f64] {
        &self.x
    }

    /// Raw training targets.
    pub fn train_y(&self) -> &[f64] {
        &self.y
    }

    /// What the multi-start optimisation did (`None` for models built at given
    /// hyperparameters or loaded from RON).
    pub fn fit_report(&self) -> Option<&FitReport> {
        self.report.as_ref()
    }
}

/// Scaled, column-major training data with the trend basis.
#[allow(clippy::too_many_arguments)]
pub(crate) fn train_set(
    x: &[f64],
    n: usize,
    d: usize,
    y: &[f64],
    kernel: KernelKind,
    trend: Trend,
    input: &Scaler,
    output: &OutputScaler,
) -> TrainSet {
    let p = trend.n_coeffs(d);
    let mut u = vec![0.0; n * d];
    let mut f = Mat::zeros(n, p);
    let mut row = vec![0.0; d];
    let mut basis = vec![0.0; p];
    for i in 0..n {
        input.apply(&x[i * d..(i + 1) * d], &mut row);
        for (k, &v) in row.iter().enumerate() {
            u[k * n + i] = v;
        }
        trend.basis(&row, &mut basis);
        for (a, &v) in basis.iter().enumerate() {
            f[(i, a)] = v;
        }
    }
    let ys = y.iter().map(|v| (v - output.mean) / output.std).collect();
    TrainSet {
        n,
        d,
        u,
        ys,
        f,
        kernel,
    }
}

/// Refuses a fit whose dense matrices would exceed the memory budget (`ormp_core::budget`):
/// each concurrent optimiser start holds an `n x n` Cholesky factor and an `n x n` inverse,
/// and the final model two more.
fn check_fit_memory(n: usize, restarts: usize) -> Result<()> {
    let parallel = restarts.max(1).min(rayon::current_num_threads());
    ormp_core::budget::check(
        format!("a GP fit on {n} training points ({parallel} concurrent optimiser starts)"),
        ormp_core::budget::bytes_for::<f64>(&[n, n, 2 + 2 * parallel]),
    )?;
    Ok(())
}
