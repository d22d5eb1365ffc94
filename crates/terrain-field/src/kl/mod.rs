//! Karhunen-Loeve expansion of a Gaussian random field on arbitrary points (Eqs. 2.2, 3.6,
//! 5.6): eigenpairs of the correlation matrix (Eqs. 2.3, 3.7, 3.16), truncated at a retained
//! energy fraction (95% by default, Sec. 3.1.2), and realizations
//! `Y(d) = mu + sigma * sum_j sqrt(lambda_j) xi_j eta_j(d)`.
//!
//! Three ways to get the eigenpairs:
//! - [`KlMethod::Full`]: faer's dense self-adjoint eigensolver (the whole spectrum);
//! - [`KlMethod::Krylov`]: block Lanczos for only the retained pairs (large point sets);
//! - [`KlExpansion::on_grid`]: the Kronecker shortcut for a separable kernel on a regular grid.
//!
//! ```
//! use rand::SeedableRng;
//! use terrain_field::kernel::Kernel;
//! use terrain_field::kl::{KlExpansion, KlOptions};
//! let pts: Vec<[f64; 2]> = (0..50).map(|i| [i as f64, 0.5 * i as f64]).collect();
//! let kl = KlExpansion::new(&pts, &Kernel::SquaredExponential { lx: 8.0, ly: 8.0 }, &KlOptions::default()).unwrap();
//! assert!(kl.energy_fraction() >= 0.95);
//! assert!((kl.trace() - 50.0).abs() < 1e-12);
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let y = kl.sample_scaled(&mut rng, 10.0, 2.0); // mu + sigma * field
//! assert_eq!(y.len(), 50);
//! ```

pub(crate) mod kron;
pub(crate) mod krylov;
pub(crate) mod linalg;
mod point;

pub use point::PointKl;

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use faer::Mat;
use kron::{
    Eigen1d, check_grid, check_pairs, eigen_1d, grid_cells, kron_bytes, select_pairs, synthesize,
};
use ormp_core::budget;
use rand::Rng;
use rand_distr::StandardNormal;

/// Point count up to which [`KlMethod::Auto`] uses the full eigendecomposition.
pub const AUTO_FULL_MAX_POINTS: usize = 600;

/// How [`KlExpansion::new`] computes eigenpairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum KlMethod {
    /// [`KlMethod::Full`] up to [`AUTO_FULL_MAX_POINTS`] points or when all energy is
    /// requested, otherwise [`KlMethod::Krylov`].
    #[default]
    Auto,
    /// Full dense eigendecomposition (faer `self_adjoint_evd`), `O(n^3)`; the spectrum is kept.
    Full,
    /// Block Lanczos for the retained eigenpairs only; falls back to `Full` when it would
    /// need a subspace of more than `n / 2` vectors.
    Krylov,
}

/// Options of a KL expansion. Defaults: energy 0.95 (Sec. 3.1.2), `Auto`, no term cap.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KlOptions {
    /// Retained energy fraction in `(0, 1]`: the smallest number of leading eigenpairs whose
    /// eigenvalues sum to at least `energy * trace` (`N_KL` of Eq. 3.6). `1` keeps every
    /// positive eigenvalue.
    pub energy: f64,
    /// Eigen-solver.
    pub method: KlMethod,
    /// Optional cap on the number of terms (applied after the energy rule).
    pub max_terms: Option<usize>,
}

impl Default for KlOptions {
    fn default() -> Self {
        KlOptions {
            energy: 0.95,
            method: KlMethod::Auto,
            max_terms: None,
        }
    }
}

impl KlOptions {
    /// Options with the given energy fraction and defaults otherwise.
    pub fn with_energy(energy: f64) -> Self {
        KlOptions {
            energy,
            ..KlOptions::default()
        }
    }

    /// Checks `energy` in `(0, 1]` and `max_terms >= 1`; errors name the field.
    pub fn check(&self) -> Result<()> {
        if !(self.energy > 0.0 && self.energy <= 1.0) {
            return Err(FieldError::invalid(
                "energy",
                self.energy,
                "the retained energy fraction must lie in (0, 1]",
            ));
        }
        if self.max_terms == Some(0) {
            return Err(FieldError::invalid(
                "max_terms",
                0,
                "at least one KL term is needed",
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
enum Basis {
    /// Eigenvectors as columns, `n x n_terms`.
    Dense(Mat<f64>),
    /// Kronecker factors on a regular grid; term `k` is `uy[:, pairs[k].0] (x) ux[:, pairs[k].1]`.
    Kron {
        nx: usize,
        ny: usize,
        ex: Eigen1d,
        ey: Eigen1d,
        pairs: Vec<(usize, usize)>,
    },
}

/// A truncated KL expansion (Eqs. 2.2, 3.6, 5.6): retained eigenvalues `lambda_j` and
/// eigenvectors `eta_j` of the correlation matrix of a point set.
#[derive(Debug, Clone)]
pub struct KlExpansion {
    n_points: usize,
    trace: f64,
    eigenvalues: Vec<f64>,
    spectrum: Option<Vec<f64>>,
    basis: Basis,
}

/// Estimated peak memory (bytes) of a dense KL expansion of `n_points` points
/// ([`KlExpansion::new`]): the `n x n` correlation matrix, its eigenvectors and the
/// eigensolver's workspace, about `5 n^2` values of 8 bytes. `None` when it overflows 64 bits.
pub fn dense_memory(n_points: usize) -> Option<u64> {
    linalg::dense_evd_bytes(n_points)
}

/// Refuses, before anything is allocated, a dense KL expansion of `n_points` points whose
/// [`dense_memory`] exceeds the memory budget ([`ormp_core::budget`]); the error
/// ([`ormp_core::CoreError::TooLarge`]) names the size and the estimate.
pub fn check_dense_memory(n_points: usize) -> Result<()> {
    budget::check(
        format!(
            "a dense KL expansion of {n_points} points (a {n_points} x {n_points} correlation \
             matrix, its eigenvectors and the eigensolver's workspace)"
        ),
        dense_memory(n_points),
    )?;
    Ok(())
}

fn select_count(values: &[f64], energy: f64, trace: f64, max_terms: usize) -> usize {
    let positive = values.iter().take_while(|&&v| v > 0.0).count();
    let mut sum = 0.0;
    let mut p = positive;
    if energy < 1.0 {
        for (i, &v) in values[..positive].iter().enumerate() {
            sum += v;
            if sum >= energy * trace {
                p = i + 1;
                break;
            }
        }
    }
    p.min(max_terms).max(1)
}

impl KlExpansion {
    /// The KL expansion of the unit-variance field with correlation `kernel` at `points`
    /// (coordinates in the kernel's length unit). Errors: empty or non-finite points
    /// (`points[i]`), invalid kernel or options.
    pub fn new(points: &[[f64; 2]], kernel: &Kernel, opts: &KlOptions) -> Result<Self> {
        kernel.check()?;
        opts.check()?;
        check_points(points)?;
        let n = points.len();
        check_dense_memory(n)?;
        let a = linalg::corr_matrix(points, kernel)?;
        let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
        let max_terms = opts.max_terms.unwrap_or(usize::MAX);
        let use_full = match opts.method {
            KlMethod::Full => true,
            KlMethod::Krylov => false,
            KlMethod::Auto => n <= AUTO_FULL_MAX_POINTS || opts.energy >= 1.0,
        };
        if !use_full {
            let params = krylov::KrylovParams::for_size(n);
            if let Some((values, vectors)) =
                krylov::leading_eigenpairs(a.as_ref(), opts.energy * trace, max_terms, params)?
            {
                let p = select_count(&values, opts.energy, trace, max_terms).min(values.len());
                return Ok(KlExpansion {
                    n_points: n,
                    trace,
                    eigenvalues: values[..p].to_vec(),
                    spectrum: None,
                    basis: Basis::Dense(vectors.subcols(0, p).to_owned()),
                });
            }
        }
        let (values, vectors) = linalg::sym_eigen_desc(a.as_ref())?;
        let p = select_count(&values, opts.energy, trace, max_terms);
        Ok(KlExpansion {
            n_points: n,
            trace,
            eigenvalues: values[..p].to_vec(),
            basis: Basis::Dense(vectors.subcols(0, p).to_owned()),
            spectrum: Some(values),
        })
    }

    /// The KL expansion on the `nx x ny` cells of a regular grid with side `spacing`, points
    /// ordered row-major (`row * nx + col`, row 0 south). Separable kernels use the Kronecker
    /// shortcut (exact eigenpairs as products of 1-D ones, the full spectrum kept); others
    /// fall back to [`KlExpansion::new`] on the cell coordinates.
    pub fn on_grid(
        nx: usize,
        ny: usize,
        spacing: f64,
        kernel: &Kernel,
        opts: &KlOptions,
    ) -> Result<Self> {
        check_grid(nx, ny, spacing)?;
        kernel.check()?;
        opts.check()?;
        let cells = grid_cells(nx, ny)?;
        let Some((kx, ky)) = kernel.factors() else {
            check_dense_memory(cells)?;
            let pts: Vec<[f64; 2]> = (0..cells)
                .map(|k| [(k % nx) as f64 * spacing, (k / nx) as f64 * spacing])
                .collect();
            return Self::new(&pts, kernel, opts);
        };
        // The 1-D factors, then the spectrum of every cell.
        budget::check(
            format!(
                "a KL expansion on a {nx} x {ny} grid (1-D correlation matrices of {nx} x {nx} \
                 and {ny} x {ny} with eigenvectors and workspace, and a spectrum of {cells} \
                 values)"
            ),
            kron_bytes(nx, ny, 8),
        )?;
        let ex = eigen_1d(nx, spacing, &kx, "x")?;
        let ey = eigen_1d(ny, spacing, &ky, "y")?;
        // Both selections of products (sort keys and terms) and the spectrum.
        check_pairs(ex.values.len(), ey.values.len(), 64, (nx, ny, 8))?;
        let trace = cells as f64;
        let (pairs, _) = select_pairs(
            &ex.values,
            &ey.values,
            opts.energy,
            trace,
            opts.max_terms.unwrap_or(usize::MAX),
        );
        let eigenvalues: Vec<f64> = pairs
            .iter()
            .map(|&(i, j)| ey.values[i] * ex.values[j])
            .collect();
        let (all, _) = select_pairs(&ex.values, &ey.values, 1.0, trace, usize::MAX);
        let mut spectrum: Vec<f64> = all
            .iter()
            .map(|&(i, j)| ey.values[i] * ex.values[j])
            .collect();
        // Products of numerically-zero 1-D eigenvalues were dropped; they are zero.
        spectrum.resize(cells, 0.0);
        Ok(KlExpansion {
            n_points: cells,
            trace,
            eigenvalues,
            spectrum: Some(spectrum),
            basis: Basis::Kron {
                nx,
                ny,
                ex,
                ey,
                pairs,
            },
        })
    }

    /// Number of points `N_d`.
    pub fn n_points(&self) -> usize {
        self.n_points
    }

    /// Number of retained terms `N_KL`.
    pub fn n_terms(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Retained eigenvalues `lambda_1 >= ... >= lambda_{N_KL} > 0`.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Trace of the correlation matrix (the total energy, `= N_d` for a correlation matrix).
    pub fn trace(&self) -> f64 {
        self.trace
    }

    /// Retained energy `sum(lambda_j) / trace`.
    pub fn energy_fraction(&self) -> f64 {
        self.eigenvalues.iter().sum::<f64>() / self.trace
    }

    /// All eigenvalues (descending), when the method computed the whole spectrum
    /// (`Full` and the Kronecker grid); `None` after a Krylov solve.
    pub fn full_spectrum(&self) -> Option<&[f64]> {
        self.spectrum.as_deref()
    }

    /// Eigenvector `eta_j` over the points (unit norm).
    pub fn eigenvector(&self, j: usize) -> Option<Vec<f64>> {
        if j >= self.n_terms() {
            return None;
        }
        Some(match &self.basis {
            Basis::Dense(v) => v.col_as_slice(j).to_vec(),
            Basis::Kron {
                nx,
                ny,
                ex,
                ey,
                pairs,
            } => {
                let (iy, jx) = pairs[j];
                (0..nx * ny)
                    .map(|k| ey.vectors[(k / nx, iy)] * ex.vectors[(k % nx, jx)])
                    .collect()
            }
        })
    }

    /// Covariance between points `a` and `b` implied by the retained terms,
    /// `sum_j lambda_j eta_j(a) eta_j(b)` (the kernel when nothing is truncated).
    pub fn truncated_covariance(&self, a: usize, b: usize) -> f64 {
        match &self.basis {
            Basis::Dense(v) => (0..self.n_terms())
                .map(|j| self.eigenvalues[j] * v[(a, j)] * v[(b, j)])
                .sum(),
            Basis::Kron {
                nx, ex, ey, pairs, ..
            } => pairs
                .iter()
                .zip(&self.eigenvalues)
                .map(|(&(iy, jx), &l)| {
                    l * ey.vectors[(a / nx, iy)]
                        * ey.vectors[(b / nx, iy)]
                        * ex.vectors[(a % nx, jx)]
                        * ex.vectors[(b % nx, jx)]
                })
                .sum(),
        }
    }

    /// The zero-mean, (at most) unit-variance field `sum_j sqrt(lambda_j) xi_j eta_j` for
    /// given standard-normal `xi` (length [`KlExpansion::n_terms`]). The variance at a point
    /// is `truncated_covariance(i, i) <= 1`.
    pub fn realize(&self, xi: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.n_points];
        self.realize_into(xi, &mut out)?;
        Ok(out)
    }

    /// [`KlExpansion::realize`] into a caller buffer of length [`KlExpansion::n_points`].
    pub fn realize_into(&self, xi: &[f64], out: &mut [f64]) -> Result<()> {
        if xi.len() != self.n_terms() {
            return Err(FieldError::dims(
                "KL standard normals xi",
                self.n_terms(),
                xi.len(),
            ));
        }
        if out.len() != self.n_points {
            return Err(FieldError::dims(
                "KL output buffer",
                self.n_points,
                out.len(),
            ));
        }
        match &self.basis {
            Basis::Dense(v) => {
                out.fill(0.0);
                for (j, (&l, &x)) in self.eigenvalues.iter().zip(xi).enumerate() {
                    let c = l.sqrt() * x;
                    for (o, e) in out.iter_mut().zip(v.col_as_slice(j)) {
                        *o += c * e;
                    }
                }
            }
            Basis::Kron { ex, ey, pairs, .. } => {
                let kx = pairs.iter().map(|p| p.1 + 1).max().unwrap_or(1);
                let ky = pairs.iter().map(|p| p.0 + 1).max().unwrap_or(1);
                let mut s = Mat::<f64>::zeros(ky, kx);
                for ((&(i, j), &l), &x) in pairs.iter().zip(&self.eigenvalues).zip(xi) {
                    s[(i, j)] = l.sqrt() * x;
                }
                synthesize(
                    ex.vectors.subcols(0, kx),
                    ey.vectors.subcols(0, ky),
                    s.as_ref(),
                    out,
                );
            }
        }
        Ok(())
    }

    /// `mu + sigma * realize(xi)` (Eq. 2.2 / 3.6 / 3.15 with constant mean and std).
    pub fn realize_scaled(&self, xi: &[f64], mean: f64, std: f64) -> Result<Vec<f64>> {
        let mut z = self.realize(xi)?;
        scale(&mut z, mean, std);
        Ok(z)
    }

    /// A realization with `xi` drawn from `rng` (in term order).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let mut out = vec![0.0; self.n_points];
        self.fill(rng, &mut out);
        out
    }

    /// [`KlExpansion::sample`] into a caller buffer of length [`KlExpansion::n_points`].
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> Result<()> {
        if out.len() != self.n_points {
            return Err(FieldError::dims(
                "KL output buffer",
                self.n_points,
                out.len(),
            ));
        }
        self.fill(rng, out);
        Ok(())
    }

    /// `mu + sigma * sample(rng)`.
    pub fn sample_scaled<R: Rng + ?Sized>(&self, rng: &mut R, mean: f64, std: f64) -> Vec<f64> {
        let mut z = self.sample(rng);
        scale(&mut z, mean, std);
        z
    }

    fn fill<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        let xi: Vec<f64> = (0..self.n_terms())
            .map(|_| rng.sample(StandardNormal))
            .collect();
        self.realize_into(&xi, out)
            .expect("xi and out have the expansion's sizes by construction");
    }
}

/// `z <- mu + sigma * z` in place (constant mean and standard deviation).
pub fn scale(z: &mut [f64], mean: f64, std: f64) {
    for v in z {
        *v = mean + std * *v;
    }
}

/// `z_i <- mu_i + sigma_i * z_i` in place, the point-wise `mu(d)`, `sigma(d)` of Eq. 3.6.
pub fn scale_pointwise(z: &mut [f64], mean: &[f64], std: &[f64]) -> Result<()> {
    for (what, len) in [("mean", mean.len()), ("std", std.len())] {
        if len != z.len() {
            return Err(FieldError::dims(format!("point-wise {what}"), z.len(), len));
        }
    }
    for ((v, m), s) in z.iter_mut().zip(mean).zip(std) {
        *v = m + s * *v;
    }
    Ok(())
}

pub(crate) fn check_points(points: &[[f64; 2]]) -> Result<()> {
    if points.is_empty() {
        return Err(FieldError::invalid(
            "points",
            "[]",
            "at least one point is needed",
        ));
    }
    if let Some(i) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(FieldError::invalid(
            format!("points[{i}]"),
            format!("{:?}", points[i]),
            "coordinates must be finite",
        ));
    }
    Ok(())
}
