//! Options of the Dirichlet-process mixture ([`DpGmmParams`]) and their checks against the
//! data, producing the resolved Normal-Wishart prior of Bishop Eqs. 10.39-10.40.

use serde::{Deserialize, Serialize};

use super::linalg;
use crate::error::{NarxError, Result, bad_param};

/// How the concentration `α` of the stick-breaking prior `v_k ~ Beta(1, α)` is chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Concentration {
    /// A fixed `α` (scikit-learn's `weight_concentration_prior`; its default is `1 / K`,
    /// which is the default here too: `0.1` for the default `K = 10`).
    Fixed(f64),
    /// `α ~ Gamma(shape, rate)` with the variational factor
    /// `q(α) = Gamma(shape + K, rate - Σ_k E[ln(1 - v_k)])` updated after the sticks in
    /// every M step (Blei & Jordan 2006, Sec. 5; the sum runs over all `K` sticks because,
    /// as in scikit-learn, the `K`-th stick is not clamped to 1). The sticks use `E[α]` and
    /// the lower bound carries the `α` terms, so it stays monotone.
    Variational {
        /// Prior shape `a > 0`.
        shape: f64,
        /// Prior rate `b > 0`.
        rate: f64,
    },
    /// Escobar & West (1995), dissertation Eq. 2.14: after every M step, `sweeps` Gibbs
    /// steps `η ~ Beta(α + 1, N)`, `α ~ π_η Gamma(a + k, b - ln η) + (1 - π_η)
    /// Gamma(a + k - 1, b - ln η)` with `π_η / (1 - π_η) = (a + k - 1) / (N (b - ln η))`,
    /// `k` the effective clusters (weight > 0.01) and `N` the sample size; `α` becomes the
    /// mean of the draws. Each iteration's chain reuses the same seeded random stream, so
    /// once `k` settles `α` settles too. The lower bound (which includes `K ln α`) is
    /// monotone only between changes of `α`.
    EscobarWest {
        /// Prior shape `a > 0`.
        shape: f64,
        /// Prior rate `b > 0`.
        rate: f64,
        /// Gibbs steps per iteration, at least 1.
        sweeps: usize,
    },
}

/// The initial responsibilities (the first M step is computed from them, as scikit-learn's
/// `_initialize`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Init {
    /// Hard assignments from k-means: k-means++ seeding from the fit's seed, then Lloyd
    /// iterations; the best of `restarts` runs (least within-cluster sum of squares).
    KMeans {
        /// Independent k-means runs, at least 1.
        restarts: usize,
    },
    /// Hard assignments from given labels, one per row, each below `components`.
    Labels(Vec<usize>),
}

/// Options of [`super::DpGmm::fit`]. The defaults are scikit-learn's
/// `BayesianGaussianMixture(weight_concentration_prior_type="dirichlet_process",
/// covariance_type="full")` ones, except `components` (10) and `init`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DpGmmParams {
    /// Truncation level `K` of the stick-breaking representation; default 10.
    pub components: usize,
    /// Most variational iterations (E step + M step); default 500.
    pub max_iter: usize,
    /// Convergence: stop when the lower bound changes by less than `tol` between two
    /// iterations; default `1e-3`. As in scikit-learn's `BayesianGaussianMixture`, this is
    /// the change of the whole bound (not per sample).
    pub tol: f64,
    /// The stick-breaking concentration; default `Fixed(0.1)` (`1 / K`).
    pub concentration: Concentration,
    /// `β₀`, the prior precision scale of the means; default 1.
    pub mean_precision_prior: f64,
    /// `ν₀ > d - 1`; default `d`.
    pub degrees_of_freedom_prior: Option<f64>,
    /// `W₀⁻¹` (d x d, row-major, symmetric positive definite); default the empirical
    /// covariance of the data (divisor `n - 1`).
    pub covariance_prior: Option<Vec<f64>>,
    /// `m₀` (length d); default the data mean.
    pub mean_prior: Option<Vec<f64>>,
    /// Added to the diagonal of each component's scatter matrix `S_k`; default `1e-6`.
    pub reg_covar: f64,
    /// Initial responsibilities; default k-means with one run (scikit-learn's `n_init=1`).
    pub init: Init,
}

impl Default for DpGmmParams {
    fn default() -> Self {
        DpGmmParams {
            components: 10,
            max_iter: 500,
            tol: 1e-3,
            concentration: Concentration::Fixed(0.1),
            mean_precision_prior: 1.0,
            degrees_of_freedom_prior: None,
            covariance_prior: None,
            mean_prior: None,
            reg_covar: 1e-6,
            init: Init::KMeans { restarts: 1 },
        }
    }
}

/// The Normal-Wishart prior resolved against the data.
#[derive(Debug, Clone)]
pub(crate) struct Prior {
    pub beta0: f64,
    pub nu0: f64,
    /// `m₀`, length d.
    pub m0: Vec<f64>,
    /// `W₀⁻¹`, d x d row-major.
    pub w0_inv: Vec<f64>,
    pub reg_covar: f64,
}

fn positive(field: &str, v: f64) -> Result<()> {
    if !(v > 0.0) || !v.is_finite() {
        return Err(bad_param(
            field,
            format!("must be a positive finite number, got {v}"),
        ));
    }
    Ok(())
}

/// Checks the data: `n >= 2`, `d >= 1`, `x.len() == n d`, every value finite.
pub(crate) fn check_data(x: &[f64], n: usize, d: usize) -> Result<()> {
    if d == 0 {
        return Err(NarxError::InvalidInput("x has 0 columns (d = 0)".into()));
    }
    if n < 2 {
        return Err(NarxError::InvalidInput(format!(
            "x has {n} row(s); the mixture needs at least 2"
        )));
    }
    if n.checked_mul(d) != Some(x.len()) {
        return Err(NarxError::InvalidInput(format!(
            "x has {} values, expected n x d = {n} x {d}",
            x.len()
        )));
    }
    if let Some(pos) = x.iter().position(|v| !v.is_finite()) {
        return Err(NarxError::InvalidInput(format!(
            "x has a non-finite value ({}) at row {}, column {}",
            x[pos],
            pos / d,
            pos % d
        )));
    }
    Ok(())
}

/// Checks the options that do not depend on the data.
pub(crate) fn check_params(p: &DpGmmParams, n: usize) -> Result<()> {
    if p.components == 0 {
        return Err(bad_param("components", "must be at least 1"));
    }
    if p.max_iter == 0 {
        return Err(bad_param("max_iter", "must be at least 1"));
    }
    if !(p.tol >= 0.0) || !p.tol.is_finite() {
        return Err(bad_param(
            "tol",
            format!("must be a finite number >= 0, got {}", p.tol),
        ));
    }
    if !(p.reg_covar >= 0.0) || !p.reg_covar.is_finite() {
        return Err(bad_param(
            "reg_covar",
            format!("must be a finite number >= 0, got {}", p.reg_covar),
        ));
    }
    positive("mean_precision_prior", p.mean_precision_prior)?;
    match &p.concentration {
        Concentration::Fixed(a) => positive("concentration", *a)?,
        Concentration::Variational { shape, rate } => {
            positive("concentration.shape", *shape)?;
            positive("concentration.rate", *rate)?;
        }
        Concentration::EscobarWest {
            shape,
            rate,
            sweeps,
        } => {
            positive("concentration.shape", *shape)?;
            positive("concentration.rate", *rate)?;
            if *sweeps == 0 {
                return Err(bad_param("concentration.sweeps", "must be at least 1"));
            }
        }
    }
    match &p.init {
        Init::KMeans { restarts } if *restarts == 0 => {
            return Err(bad_param("init.restarts", "must be at least 1"));
        }
        Init::KMeans { .. } => {}
        Init::Labels(labels) => {
            if labels.len() != n {
                return Err(bad_param(
                    "init",
                    format!("{} labels for {n} rows", labels.len()),
                ));
            }
            if let Some(i) = labels.iter().position(|&l| l >= p.components) {
                return Err(bad_param(
                    "init",
                    format!(
                        "label {} of row {i} is not below components = {}",
                        labels[i], p.components
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Column means of `x`.
pub(crate) fn column_means(x: &[f64], n: usize, d: usize) -> Vec<f64> {
    let mut m = vec![0.0; d];
    for row in x.chunks_exact(d) {
        for (a, &v) in m.iter_mut().zip(row) {
            *a += v;
        }
    }
    for a in &mut m {
        *a /= n as f64;
    }
    m
}

/// The empirical covariance of `x` (divisor `n - 1`), d x d row-major.
fn empirical_covariance(x: &[f64], n: usize, d: usize, mean: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; d * d];
    let mut diff = vec![0.0; d];
    for row in x.chunks_exact(d) {
        for ((o, &v), &m) in diff.iter_mut().zip(row).zip(mean) {
            *o = v - m;
        }
        for i in 0..d {
            let di = diff[i];
            for j in 0..=i {
                c[i * d + j] += di * diff[j];
            }
        }
    }
    let denom = (n - 1) as f64;
    for i in 0..d {
        for j in 0..=i {
            let v = c[i * d + j] / denom;
            c[i * d + j] = v;
            c[j * d + i] = v;
        }
    }
    c
}

/// The prior of the fit: the given options, or the data defaults.
pub(crate) fn resolve_prior(p: &DpGmmParams, x: &[f64], n: usize, d: usize) -> Result<Prior> {
    let data_mean = column_means(x, n, d);
    let m0 = match &p.mean_prior {
        None => data_mean.clone(),
        Some(m) => {
            if m.len() != d {
                return Err(bad_param(
                    "mean_prior",
                    format!("has {} values, the data has d = {d} columns", m.len()),
                ));
            }
            if let Some(i) = m.iter().position(|v| !v.is_finite()) {
                return Err(bad_param("mean_prior", format!("value {i} is not finite")));
            }
            m.clone()
        }
    };
    let nu0 = match p.degrees_of_freedom_prior {
        None => d as f64,
        Some(nu) => {
            if !(nu > d as f64 - 1.0) || !nu.is_finite() {
                return Err(bad_param(
                    "degrees_of_freedom_prior",
                    format!(
                        "must be a finite number > d - 1 = {}, got {nu}",
                        d as f64 - 1.0
                    ),
                ));
            }
            nu
        }
    };
    let w0_inv = match &p.covariance_prior {
        None => {
            let c = empirical_covariance(x, n, d, &data_mean);
            if linalg::cholesky(&c, d).is_none() {
                return Err(NarxError::InvalidInput(
                    "the empirical covariance of x (the default covariance_prior) is not \
                     positive definite: a constant or collinear column? Pass covariance_prior"
                        .into(),
                ));
            }
            c
        }
        Some(c) => {
            check_spd("covariance_prior", c, d)?;
            c.clone()
        }
    };
    Ok(Prior {
        beta0: p.mean_precision_prior,
        nu0,
        m0,
        w0_inv,
        reg_covar: p.reg_covar,
    })
}

/// `c` is a finite symmetric positive-definite d x d matrix.
fn check_spd(field: &str, c: &[f64], d: usize) -> Result<()> {
    if c.len() != d * d {
        return Err(bad_param(
            field,
            format!("has {} values, expected d x d = {}", c.len(), d * d),
        ));
    }
    if let Some(i) = c.iter().position(|v| !v.is_finite()) {
        return Err(bad_param(
            field,
            format!("entry ({}, {}) is not finite", i / d, i % d),
        ));
    }
    for i in 0..d {
        for j in 0..i {
            let (a, b) = (c[i * d + j], c[j * d + i]);
            if (a - b).abs() > 1e-10 * a.abs().max(b.abs()).max(f64::MIN_POSITIVE) {
                return Err(bad_param(
                    field,
                    format!("is not symmetric: ({i}, {j}) = {a} but ({j}, {i}) = {b}"),
                ));
            }
        }
    }
    if linalg::cholesky(c, d).is_none() {
        return Err(bad_param(field, "is not positive definite"));
    }
    Ok(())
}
