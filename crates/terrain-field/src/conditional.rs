//! Conditional Gaussian fields given observed values (Eqs. 3.36-3.38): the mean
//! `mu_u + S_uf S_ff^-1 (y_f - mu_f)` and covariance `S_uu - S_uf S_ff^-1 S_fu` of the
//! unobserved points `u` given values `y_f` at the observed points `f`, and samples from it.
//!
//! Both `S_ff` and the conditional covariance are factorised by Cholesky with jitter
//! escalation ([`Jitter`]): first without jitter, then `1e-12`, `1e-11`, ... up to `1e-6`
//! times the mean prior variance. Duplicated observation points make `S_ff` singular; the
//! jitter then recovers a factorisation and the conditional mean at the duplicated point is
//! (close to) the average of the conflicting values. A matrix that is not positive
//! semi-definite at all gives [`crate::FieldError::NotPositiveDefinite`].
//!
//! ```
//! use terrain_field::conditional::{ConditionOptions, ConditionalField};
//! use terrain_field::kernel::Kernel;
//! let k = Kernel::SquaredExponential { lx: 5.0, ly: 5.0 };
//! let c = ConditionalField::from_kernel(&k, 1.0, 0.5, &[[0.0, 0.0]], &[1.4], &[[0.0, 0.0], [5.0, 0.0]],
//!     &ConditionOptions::default()).unwrap();
//! assert!((c.mean()[0] - 1.4).abs() < 1e-9);
//! assert!(c.variance()[0] < 1e-9);
//! ```

pub use crate::kl::linalg::Jitter;

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use crate::kl::check_points;
use crate::kl::linalg::{
    cholesky_jitter, clear_upper_simd_state, corr_matrix, cross_corr, matmul_rows,
};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par};
use rand::Rng;
use rand_distr::StandardNormal;

/// Options of the conditioning. Default: exact observations, default [`Jitter`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConditionOptions {
    /// Observation-noise variance added to the diagonal of `S_ff` (default 0: the field is
    /// observed exactly, so the conditional mean reproduces the observations).
    pub noise_var: f64,
    /// Jitter escalation for both Cholesky factorisations.
    pub jitter: Jitter,
}

impl ConditionOptions {
    /// Checks `noise_var >= 0` finite and the jitter settings; errors name the field.
    pub fn check(&self) -> Result<()> {
        if !(self.noise_var.is_finite() && self.noise_var >= 0.0) {
            return Err(FieldError::invalid(
                "noise_var",
                self.noise_var,
                "must be finite and >= 0",
            ));
        }
        self.jitter.check()
    }
}

/// Refuses, before allocating, a conditioning of `nu` points on `nf` observations whose dense
/// matrices exceed the memory budget: the factor of `S_ff` and its jittered copy (`2 nf^2`),
/// `L^-1 S_fu` (`nf nu`) and `V^T V`, the conditional covariance and its factor (`3 nu^2`),
/// plus the prior blocks (`nf^2 + nf nu + nu^2`) when `with_prior` they are built here too.
fn check_memory(nf: usize, nu: usize, with_prior: bool) -> Result<()> {
    let sq = |a: usize, b: usize, k: usize| ormp_core::budget::bytes_for::<f64>(&[a, b, k]);
    let (pf, pu, pc) = if with_prior { (3, 4, 2) } else { (2, 3, 1) };
    let bytes =
        sq(nf, nf, pf).and_then(|a| a.checked_add(sq(nu, nu, pu)?)?.checked_add(sq(nf, nu, pc)?));
    ormp_core::budget::check(
        format!("conditioning {nu} points on {nf} observations (dense covariance matrices)"),
        bytes,
    )?;
    Ok(())
}

/// The Gaussian distribution of `Y_u | y_f` (Eqs. 3.36-3.37), ready to sample (Eq. 3.38).
#[derive(Debug, Clone)]
pub struct ConditionalField {
    mean: Vec<f64>,
    cov: Mat<f64>,
    chol: Mat<f64>,
    jitter_obs: f64,
    jitter_cond: f64,
}

impl ConditionalField {
    /// Conditioning of a stationary field `mean + std * Z` with correlation `kernel` (one
    /// slope or soil region of Eq. 3.15) on `obs_values` at `obs_points`, predicted at
    /// `pred_points`.
    pub fn from_kernel(
        kernel: &Kernel,
        mean: f64,
        std: f64,
        obs_points: &[[f64; 2]],
        obs_values: &[f64],
        pred_points: &[[f64; 2]],
        opts: &ConditionOptions,
    ) -> Result<Self> {
        kernel.check()?;
        if !mean.is_finite() {
            return Err(FieldError::invalid("mean", mean, "must be finite"));
        }
        if !(std.is_finite() && std > 0.0) {
            return Err(FieldError::invalid(
                "std",
                std,
                "must be positive and finite",
            ));
        }
        check_points(obs_points)?;
        check_points(pred_points)?;
        check_memory(obs_points.len(), pred_points.len(), true)?;
        let var = std * std;
        let scaled = |m: Result<Mat<f64>>| -> Result<Mat<f64>> {
            let mut m = m?;
            for j in 0..m.ncols() {
                for x in m.col_as_slice_mut(j) {
                    *x *= var;
                }
            }
            Ok(m)
        };
        let s_ff = scaled(corr_matrix(obs_points, kernel))?;
        let s_uf = scaled(cross_corr(pred_points, obs_points, kernel))?;
        let s_uu = scaled(corr_matrix(pred_points, kernel))?;
        let mu_f = vec![mean; obs_points.len()];
        let mu_u = vec![mean; pred_points.len()];
        Self::from_moments(
            &mu_f,
            &mu_u,
            s_ff.as_ref(),
            s_uf.as_ref(),
            s_uu.as_ref(),
            obs_values,
            opts,
        )
    }

    /// Conditioning from explicit prior moments: means `mu_f`, `mu_u`, covariance blocks
    /// `S_ff` (`nf x nf`), `S_uf` (`nu x nf`), `S_uu` (`nu x nu`), observations `y_f`.
    pub fn from_moments(
        mu_f: &[f64],
        mu_u: &[f64],
        s_ff: MatRef<'_, f64>,
        s_uf: MatRef<'_, f64>,
        s_uu: MatRef<'_, f64>,
        y_f: &[f64],
        opts: &ConditionOptions,
    ) -> Result<Self> {
        opts.check()?;
        let (nf, nu) = (mu_f.len(), mu_u.len());
        let dims = [
            ("y_f", nf, y_f.len()),
            ("S_ff rows", nf, s_ff.nrows()),
            ("S_ff columns", nf, s_ff.ncols()),
            ("S_uf rows", nu, s_uf.nrows()),
            ("S_uf columns", nf, s_uf.ncols()),
            ("S_uu rows", nu, s_uu.nrows()),
            ("S_uu columns", nu, s_uu.ncols()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(FieldError::dims(what, expected, got));
            }
        }
        check_memory(nf, nu, false)?;
        if let Some(i) = y_f.iter().position(|v| !v.is_finite()) {
            return Err(FieldError::invalid(
                format!("y_f[{i}]"),
                y_f[i],
                "observations must be finite",
            ));
        }
        let mut a = s_ff.to_owned();
        for i in 0..nf {
            a[(i, i)] += opts.noise_var;
        }
        let mean_diag = |m: MatRef<'_, f64>| {
            let n = m.nrows().max(1) as f64;
            (0..m.nrows()).map(|i| m[(i, i)]).sum::<f64>() / n
        };
        let (l, jitter_obs) = cholesky_jitter(a.as_ref(), mean_diag(s_ff), &opts.jitter)?;
        // alpha = S_ff^-1 (y_f - mu_f); V = L^-1 S_fu.
        let mut alpha = Mat::from_fn(nf, 1, |i, _| y_f[i] - mu_f[i]);
        solve_lower_triangular_in_place(l.as_ref(), alpha.as_mut(), Par::Seq);
        solve_upper_triangular_in_place(l.transpose(), alpha.as_mut(), Par::Seq);
        let mut v = s_uf.transpose().to_owned();
        solve_lower_triangular_in_place(l.as_ref(), v.as_mut(), Par::Seq);
        clear_upper_simd_state();
        let mut shift = Mat::<f64>::zeros(nu, 1);
        matmul_rows(shift.as_mut(), s_uf, alpha.as_ref());
        let mean: Vec<f64> = (0..nu).map(|i| mu_u[i] + shift[(i, 0)]).collect();
        // Eq. 3.37, symmetrised against rounding.
        let mut vtv = Mat::<f64>::zeros(nu, nu);
        matmul_rows(vtv.as_mut(), v.transpose(), v.as_ref());
        let cov = Mat::from_fn(nu, nu, |i, j| {
            0.5 * (s_uu[(i, j)] + s_uu[(j, i)]) - 0.5 * (vtv[(i, j)] + vtv[(j, i)])
        });
        // The conditional covariance is often singular (points at or near observations), so
        // its jitter is relative to the prior variance, not to its own vanishing diagonal.
        let (chol, jitter_cond) = cholesky_jitter(cov.as_ref(), mean_diag(s_uu), &opts.jitter)?;
        Ok(ConditionalField {
            mean,
            cov,
            chol,
            jitter_obs,
            jitter_cond,
        })
    }

    /// Number of predicted points.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// True when there are no predicted points.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Conditional mean (Eq. 3.36).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Conditional covariance (Eq. 3.37).
    pub fn covariance(&self) -> MatRef<'_, f64> {
        self.cov.as_ref()
    }

    /// Conditional variances (the diagonal of Eq. 3.37).
    pub fn variance(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.cov[(i, i)]).collect()
    }

    /// Absolute jitter added to `S_ff` (+ noise) and to the conditional covariance.
    pub fn jitter(&self) -> (f64, f64) {
        (self.jitter_obs, self.jitter_cond)
    }

    /// One sample of `Y_u | y_f` (Eq. 3.38): `mean + L z` with `L L^T` the (jittered)
    /// conditional covariance and `z` standard normal drawn from `rng`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let n = self.len();
        let z: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
        let mut out = self.mean.clone();
        for (j, &zj) in z.iter().enumerate() {
            for (o, l) in out[j..].iter_mut().zip(&self.chol.col_as_slice(j)[j..]) {
                *o += l * zj;
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use ormp_core::CoreError;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn two_point_closed_form() {
        let k = Kernel::Exponential { lx: 3.0, ly: 3.0 };
        let (mu, s) = (2.0, 0.7);
        let p1 = [0.0, 0.0];
        let p2 = [2.0, 1.0];
        let rho = k.corr_points(p1, p2);
        let y1 = 3.1;
        let c = ConditionalField::from_kernel(
            &k,
            mu,
            s,
            &[p1],
            &[y1],
            &[p2],
            &ConditionOptions::default(),
        )
        .unwrap();
        let want_mean = mu + rho * s / s * (y1 - mu);
        let want_var = s * s * (1.0 - rho * rho);
        assert!((c.mean()[0] - want_mean).abs() < 1e-12);
        assert!((c.variance()[0] - want_var).abs() < 1e-12);
    }

    #[test]
    fn two_point_closed_form_with_different_moments() {
        // mu2|y1 = mu2 + rho s2/s1 (y1 - mu1), var = s2^2 (1 - rho^2).
        let (mu1, mu2, s1, s2, rho, y1) = (1.0, -0.5, 2.0, 0.3, 0.6, 2.5);
        let s_ff = Mat::from_fn(1, 1, |_, _| s1 * s1);
        let s_uf = Mat::from_fn(1, 1, |_, _| rho * s1 * s2);
        let s_uu = Mat::from_fn(1, 1, |_, _| s2 * s2);
        let c = ConditionalField::from_moments(
            &[mu1],
            &[mu2],
            s_ff.as_ref(),
            s_uf.as_ref(),
            s_uu.as_ref(),
            &[y1],
            &ConditionOptions::default(),
        )
        .unwrap();
        assert!((c.mean()[0] - (mu2 + rho * s2 / s1 * (y1 - mu1))).abs() < 1e-14);
        assert!((c.variance()[0] - s2 * s2 * (1.0 - rho * rho)).abs() < 1e-14);
    }

    #[test]
    fn noise_shrinks_towards_prior() {
        let k = Kernel::SquaredExponential { lx: 2.0, ly: 2.0 };
        let opts = ConditionOptions {
            noise_var: 1.0,
            ..ConditionOptions::default()
        };
        let c = ConditionalField::from_kernel(
            &k,
            0.0,
            1.0,
            &[[0.0, 0.0]],
            &[2.0],
            &[[0.0, 0.0]],
            &opts,
        )
        .unwrap();
        // Scalar case: mean = y s^2 / (s^2 + n) = 1, var = s^2 n / (s^2 + n) = 0.5.
        assert!((c.mean()[0] - 1.0).abs() < 1e-12);
        assert!((c.variance()[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn sample_is_deterministic() {
        let k = Kernel::Matern32 { lx: 2.0, ly: 2.0 };
        let pred: Vec<[f64; 2]> = (0..20).map(|i| [i as f64 * 0.5, 0.0]).collect();
        let c = ConditionalField::from_kernel(
            &k,
            0.0,
            1.0,
            &[[1.0, 0.0], [6.0, 0.0]],
            &[0.5, -0.5],
            &pred,
            &ConditionOptions::default(),
        )
        .unwrap();
        let a = c.sample(&mut ChaCha8Rng::seed_from_u64(3));
        let b = c.sample(&mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_bad_input() {
        let k = Kernel::SquaredExponential { lx: 1.0, ly: 1.0 };
        let o = ConditionOptions::default();
        let p = [[0.0, 0.0]];
        assert!(
            matches!(ConditionalField::from_kernel(&k, 0.0, 0.0, &p, &[1.0], &p, &o), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "std")
        );
        assert!(matches!(
            ConditionalField::from_kernel(&k, 0.0, 1.0, &p, &[1.0, 2.0], &p, &o),
            Err(FieldError::Core(CoreError::DimensionMismatch { .. }))
        ));
        assert!(
            matches!(ConditionalField::from_kernel(&k, 0.0, 1.0, &p, &[f64::NAN], &p, &o), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "y_f[0]")
        );
        let bad = ConditionOptions {
            noise_var: -1.0,
            ..o
        };
        assert!(
            matches!(ConditionalField::from_kernel(&k, 0.0, 1.0, &p, &[1.0], &p, &bad), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "noise_var")
        );
        let bad = ConditionOptions {
            jitter: Jitter {
                factor: 1.0,
                ..Jitter::default()
            },
            ..o
        };
        assert!(
            matches!(ConditionalField::from_kernel(&k, 0.0, 1.0, &p, &[1.0], &p, &bad), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "jitter.factor")
        );
        let badk = Kernel::SquaredExponential { lx: 1.0, ly: -2.0 };
        assert!(
            matches!(ConditionalField::from_kernel(&badk, 0.0, 1.0, &p, &[1.0], &p, &o), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "ly")
        );
    }
}
