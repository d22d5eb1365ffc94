//! # bayes-update
//!
//! During-mission Bayesian updating for ORMP (dissertation Sec. 3.2.3, Eqs. 3.30-3.33): a
//! particle filter over the uncertain parameters at the vehicle's current location, weighted
//! by the likelihood of the observed mobility.
//!
//! - [`ParticleSet`]: weighted particles (log weights), their effective sample size, weighted
//!   mean and covariance.
//! - [`ParticleSet::reweight`]: Eq. 3.33, `w_j` proportional to `w_j f(v_c | x_j)`, in logs.
//! - [`gaussian_log_likelihood`]: Eq. 3.32, observations `v_cj` against a prediction of mean
//!   `mu_V` and standard deviation `sigma_V` (a surrogate's), with observation noise
//!   `sigma_eps`: `sum_j log phi((v_cj - mu_V) / s) - log s` with `s^2 = sigma_eps^2 + sigma_V^2`.
//! - [`ParticleSet::resample`]: systematic resampling (one uniform, `N` evenly spaced
//!   pointers; Kitagawa 1996), when the effective sample size falls below a fraction of `N`
//!   ([`ParticleSet::step`]).
//! - Degeneracy remedy: after each resampling the particles are rejuvenated by the
//!   kernel shrinkage of Liu and West (2001): `x <- a x + (1 - a) m + h e`, `e ~ N(0, C)`,
//!   `h^2 = 1 - a^2`, with `m`, `C` the weighted mean and covariance before resampling. It
//!   keeps the cloud's mean and covariance and breaks up the copies resampling makes, so a
//!   static parameter (Ch. 3's soil, constant along the path) does not collapse onto a few
//!   values after repeated updates.
//!
//! Random numbers come from the `(seed, domain, stream)` namespace of `ormp_core::streams`
//! (resampling step `k` on stream `2k`, its jitter on `2k + 1`), and the likelihood is
//! evaluated in parallel: the same seed gives the same posterior whatever the thread count.

pub mod path;

pub use path::{Forecast, PathFilter, PathFilterOptions, PointObservation, PointPosterior};

use ormp_core::streams::{DomainStreams, Streams, domains};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// What can go wrong in an update.
#[derive(Debug, thiserror::Error)]
pub enum UpdateError {
    /// An input out of its domain.
    #[error("invalid {name} = {value}: {reason}")]
    Invalid {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// Every particle has zero likelihood (or a non-finite one): the observation is
    /// impossible under the prior, and the update would divide by zero.
    #[error("every particle has zero or non-finite likelihood (log-likelihoods {first} ...)")]
    Degenerate {
        /// The first particle's log-likelihood.
        first: f64,
    },
    /// From the common base (e.g. the memory budget).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
    /// A model evaluation (the speed model or the path's fields) failed.
    #[error("model: {message}")]
    Model {
        /// The model's message.
        message: String,
    },
}

/// Result with [`UpdateError`].
pub type Result<T> = std::result::Result<T, UpdateError>;

fn invalid(name: &'static str, value: impl std::fmt::Display, reason: &'static str) -> UpdateError {
    UpdateError::Invalid {
        name,
        value: value.to_string(),
        reason,
    }
}

/// Eq. 3.32 in logs (see the crate docs); `sigma_eps` and `sigma_v` must be finite and not
/// both zero.
pub fn gaussian_log_likelihood(obs: &[f64], mu_v: f64, sigma_v: f64, sigma_eps: f64) -> f64 {
    let s = (sigma_eps * sigma_eps + sigma_v * sigma_v).sqrt();
    log_likelihood_at(obs, mu_v, s, s.ln())
}

/// [`gaussian_log_likelihood`] at total standard deviation `s` with `ln_s = ln s` given
/// (a filter whose model has no variance computes it once for all particles).
pub(crate) fn log_likelihood_at(obs: &[f64], mu_v: f64, s: f64, ln_s: f64) -> f64 {
    const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;
    obs.iter()
        .map(|v| {
            let z = (v - mu_v) / s;
            -0.5 * z * z - LN_SQRT_2PI - ln_s
        })
        .sum()
}

/// What one [`ParticleSet::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Effective sample size after reweighting, before any resampling.
    pub ess: f64,
    /// Whether the particles were resampled (and rejuvenated).
    pub resampled: bool,
}

/// Weighted particles of dimension `dim` (row-major) with log weights.
#[derive(Debug, Clone)]
pub struct ParticleSet {
    dim: usize,
    x: Vec<f64>,
    log_w: Vec<f64>,
    streams: DomainStreams,
    resamplings: u64,
}

impl ParticleSet {
    /// Equally weighted particles from `x` (row-major, `dim` per particle); `seed` drives the
    /// resampling and rejuvenation.
    pub fn new(dim: usize, x: Vec<f64>, seed: u64) -> Result<Self> {
        if dim == 0 || x.is_empty() || x.len() % dim != 0 {
            return Err(invalid(
                "particles",
                format!("{} values of dimension {dim}", x.len()),
                "need a positive dimension and a whole, non-empty number of particles",
            ));
        }
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(invalid("particle value", v, "must be finite"));
        }
        let n = x.len() / dim;
        Ok(ParticleSet {
            dim,
            x,
            log_w: vec![0.0; n],
            streams: Streams::new(seed).domain(domains::PARTICLE_FILTER),
            resamplings: 0,
        })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.log_w.len()
    }

    /// Always false (a set has at least one particle).
    pub fn is_empty(&self) -> bool {
        self.log_w.is_empty()
    }

    /// Dimension of a particle.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Particle `j`.
    pub fn particle(&self, j: usize) -> &[f64] {
        &self.x[j * self.dim..(j + 1) * self.dim]
    }

    /// Normalised weights.
    pub fn weights(&self) -> Vec<f64> {
        let m = self.log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self.log_w.iter().map(|l| (l - m).exp()).collect();
        let s: f64 = w.iter().sum();
        w.into_iter().map(|v| v / s).collect()
    }

    /// Effective sample size `1 / sum w_j^2` of the normalised weights.
    pub fn ess(&self) -> f64 {
        1.0 / self.weights().iter().map(|w| w * w).sum::<f64>()
    }

    /// Weighted mean.
    pub fn mean(&self) -> Vec<f64> {
        let w = self.weights();
        let mut m = vec![0.0; self.dim];
        for (j, wj) in w.iter().enumerate() {
            for (mk, xk) in m.iter_mut().zip(self.particle(j)) {
                *mk += wj * xk;
            }
        }
        m
    }

    /// Weighted covariance (row-major `dim x dim`, normalised by the weights' sum).
    pub fn covariance(&self) -> Vec<f64> {
        let (w, m, d) = (self.weights(), self.mean(), self.dim);
        let mut c = vec![0.0; d * d];
        for (j, wj) in w.iter().enumerate() {
            let x = self.particle(j);
            for a in 0..d {
                for b in 0..d {
                    c[a * d + b] += wj * (x[a] - m[a]) * (x[b] - m[b]);
                }
            }
        }
        c
    }

    /// Eq. 3.33: multiplies each weight by the likelihood `exp(log_lik(x_j))` (evaluated in
    /// parallel). An error, leaving the weights unchanged, when no particle has a finite
    /// positive likelihood.
    pub fn reweight(&mut self, log_lik: impl Fn(&[f64]) -> f64 + Sync) -> Result<()> {
        let d = self.dim;
        let ll: Vec<f64> = self.x.par_chunks(d).map(&log_lik).collect();
        let new: Vec<f64> = self
            .log_w
            .iter()
            .zip(&ll)
            .map(|(w, l)| if l.is_nan() { f64::NEG_INFINITY } else { w + l })
            .collect();
        if !new.iter().any(|v| v.is_finite()) {
            return Err(UpdateError::Degenerate { first: ll[0] });
        }
        self.log_w = new;
        Ok(())
    }

    /// Systematic resampling to equal weights, then the Liu-West rejuvenation with
    /// shrinkage `a` in `(0, 1]` (`a = 1`: none; crate docs).
    pub fn resample(&mut self, a: f64) -> Result<()> {
        if !(a > 0.0 && a <= 1.0) {
            return Err(invalid("shrinkage a", a, "must lie in (0, 1]"));
        }
        let (n, d) = (self.len(), self.dim);
        let (m, c) = (self.mean(), self.covariance());
        let w = self.weights();
        let k = self.resamplings;
        self.resamplings += 1;
        let u0: f64 = self.streams.stream(2 * k).random::<f64>();
        let mut out = Vec::with_capacity(n * d);
        for j in systematic_indices(&w, u0) {
            out.extend_from_slice(self.particle(j));
        }
        if a < 1.0 {
            let mut rng = self.streams.stream(2 * k + 1);
            liu_west(&mut out, d, &m, &c, a, &mut rng);
        }
        self.x = out;
        self.log_w = vec![0.0; n];
        Ok(())
    }

    /// One update: [`ParticleSet::reweight`], then [`ParticleSet::resample`] with shrinkage
    /// `a` when the effective sample size falls below `threshold * N`.
    pub fn step(
        &mut self,
        log_lik: impl Fn(&[f64]) -> f64 + Sync,
        threshold: f64,
        a: f64,
    ) -> Result<StepReport> {
        if !(0.0..=1.0).contains(&threshold) {
            return Err(invalid("ESS threshold", threshold, "must lie in [0, 1]"));
        }
        self.reweight(log_lik)?;
        let ess = self.ess();
        let resampled = ess < threshold * self.len() as f64;
        if resampled {
            self.resample(a)?;
        }
        Ok(StepReport { ess, resampled })
    }
}

/// Systematic resampling (Kitagawa 1996): the ancestors of `N = w.len()` equally weighted
/// particles from normalised weights `w`, pointer `i` at `(u0 + i) / N` with `u0` in
/// `[0, 1)`; ancestor `j` is copied within one of `N w_j` times.
pub fn systematic_indices(w: &[f64], u0: f64) -> Vec<usize> {
    let n = w.len();
    let mut out = Vec::with_capacity(n);
    let (mut j, mut cum) = (0usize, w.first().copied().unwrap_or(0.0));
    for i in 0..n {
        let u = (u0 + i as f64) / n as f64;
        while u > cum && j + 1 < n {
            j += 1;
            cum += w[j];
        }
        out.push(j);
    }
    out
}

/// The Liu-West move of resampled particles `x` (row-major, `d` per particle):
/// `x <- a x + (1 - a) m + h L e` with `h^2 = 1 - a^2`, `L L^T = c` (`d x d`, row-major) and
/// `e` standard normals from `rng`; keeps a cloud of mean `m` and covariance `c` at them.
pub fn liu_west<R: Rng + ?Sized>(
    x: &mut [f64],
    d: usize,
    m: &[f64],
    c: &[f64],
    a: f64,
    rng: &mut R,
) {
    let l = cholesky_psd(c, d);
    let h = (1.0 - a * a).sqrt();
    let mut e = vec![0.0; d];
    for x in x.chunks_mut(d) {
        for ek in e.iter_mut() {
            *ek = StandardNormal.sample(rng);
        }
        for r in 0..d {
            let jitter: f64 = (0..=r).map(|s| l[r * d + s] * e[s]).sum();
            x[r] = a * x[r] + (1.0 - a) * m[r] + h * jitter;
        }
    }
}

/// Lower Cholesky factor of a symmetric positive semi-definite `d x d` matrix; pivots below
/// `1e-300` are set to zero (a degenerate direction gets no jitter).
fn cholesky_psd(c: &[f64], d: usize) -> Vec<f64> {
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum();
            if i == j {
                let v = c[i * d + i] - s;
                l[i * d + i] = if v > 1e-300 { v.sqrt() } else { 0.0 };
            } else if l[j * d + j] > 0.0 {
                l[i * d + j] = (c[i * d + j] - s) / l[j * d + j];
            }
        }
    }
    l
}

#[cfg(test)]
mod tests;
