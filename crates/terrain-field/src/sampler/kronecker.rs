//! Kronecker-separable KL sampling on a regular grid: for a separable kernel the correlation
//! matrix of an `nx x ny` grid is `Cy (x) Cx`, so its eigenpairs (Eq. 2.2 / 3.6) are products
//! of the eigenpairs of two small 1-D matrices and a realization is `Uy S Ux^T`.
//!
//! Cost: two 1-D eigendecompositions (`O(nx^3 + ny^3)`, once) and two matrix products per
//! realization (`O(nx ny (kx + ky))`, with `kx`, `ky` the retained 1-D terms). Nothing of size
//! `(nx ny)^2` is ever formed.

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use crate::kl::kron::{
    Eigen1d, check_grid, check_pairs, eigen_1d, grid_cells, kron_bytes, select_pairs, synthesize,
};
use faer::Mat;
use rand::Rng;
use rand_distr::StandardNormal;

/// Exact (or energy-truncated) sampler for a separable kernel on a regular grid
/// (Eq. 2.2 / 3.6 with the Kronecker structure of the correlation matrix).
///
/// A realization is `Y = Uy diag(sqrt(ly)) Z diag(sqrt(lx)) Ux^T` with `Z` standard normal;
/// with truncation only the retained products `ly_i lx_j` get a nonzero `Z_ij`. The field is
/// returned row-major (`data[row * nx + col]`, row 0 south) with unit variance when
/// `energy = 1`.
#[derive(Debug, Clone)]
pub struct KroneckerSampler {
    nx: usize,
    ny: usize,
    ex: Eigen1d,
    ey: Eigen1d,
    /// `None`: every product of retained 1-D pairs; `Some`: the retained `(iy, jx)` terms.
    pairs: Option<Vec<(usize, usize)>>,
    /// Number of 1-D terms used along (x, y).
    used: (usize, usize),
    energy_fraction: f64,
}

impl KroneckerSampler {
    /// A sampler for `kernel` (must be separable, see [`Kernel::factors`]) on `nx x ny` cells
    /// of side `spacing`, keeping the largest products until `energy` of the trace
    /// `nx * ny` is retained (`energy = 1`: all numerically positive terms, an exact sampler).
    pub fn new(nx: usize, ny: usize, spacing: f64, kernel: &Kernel, energy: f64) -> Result<Self> {
        check_grid(nx, ny, spacing)?;
        kernel.check()?;
        if !(energy > 0.0 && energy <= 1.0) {
            return Err(FieldError::invalid(
                "energy",
                energy,
                "the retained energy fraction must lie in (0, 1]",
            ));
        }
        let Some((kx, ky)) = kernel.factors() else {
            return Err(FieldError::invalid(
                "kernel",
                kernel.name(),
                "the Kronecker sampler needs a separable kernel (SquaredExponential or Exponential); use the circulant sampler",
            ));
        };
        let cells = grid_cells(nx, ny)?;
        // The 1-D factors, then per realization the field and the intermediate `Ux S^T`.
        ormp_core::budget::check(
            format!(
                "a Kronecker sampler on a {nx} x {ny} grid (1-D correlation matrices of \
                 {nx} x {nx} and {ny} x {ny} with eigenvectors and workspace, and realizations \
                 of {cells} cells)"
            ),
            kron_bytes(nx, ny, 16),
        )?;
        let ex = eigen_1d(nx, spacing, &kx, "x")?;
        let ey = if ny == nx && ky == kx {
            ex.clone()
        } else {
            eigen_1d(ny, spacing, &ky, "y")?
        };
        let trace = cells as f64;
        if energy >= 1.0 {
            let sum: f64 = ey.values.iter().sum::<f64>() * ex.values.iter().sum::<f64>();
            let used = (ex.values.len(), ey.values.len());
            return Ok(KroneckerSampler {
                nx,
                ny,
                ex,
                ey,
                pairs: None,
                used,
                energy_fraction: sum / trace,
            });
        }
        check_pairs(ex.values.len(), ey.values.len(), 40, (nx, ny, 16))?;
        let (pairs, sum) = select_pairs(&ex.values, &ey.values, energy, trace, usize::MAX);
        let used = (
            pairs.iter().map(|p| p.1 + 1).max().unwrap_or(1),
            pairs.iter().map(|p| p.0 + 1).max().unwrap_or(1),
        );
        Ok(KroneckerSampler {
            nx,
            ny,
            ex,
            ey,
            pairs: Some(pairs),
            used,
            energy_fraction: sum / trace,
        })
    }

    /// Grid size `(nx, ny)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Number of KL terms (products of 1-D eigenpairs) in a realization.
    pub fn n_terms(&self) -> usize {
        match &self.pairs {
            None => self.ex.values.len() * self.ey.values.len(),
            Some(p) => p.len(),
        }
    }

    /// Retained energy over the trace `nx * ny` (1 up to rounding for an exact sampler).
    pub fn energy_fraction(&self) -> f64 {
        self.energy_fraction
    }

    /// The retained 1-D eigenvalues along x, descending.
    pub fn eigenvalues_x(&self) -> &[f64] {
        &self.ex.values
    }

    /// The retained 1-D eigenvalues along y, descending.
    pub fn eigenvalues_y(&self) -> &[f64] {
        &self.ey.values
    }

    /// Eigenvalues of the 2-D correlation matrix that the sampler uses (products of the 1-D
    /// ones), in descending order.
    pub fn eigenvalues(&self) -> Vec<f64> {
        let mut v: Vec<f64> = match &self.pairs {
            None => self
                .ey
                .values
                .iter()
                .flat_map(|a| self.ex.values.iter().map(move |b| a * b))
                .collect(),
            Some(p) => p
                .iter()
                .map(|&(i, j)| self.ey.values[i] * self.ex.values[j])
                .collect(),
        };
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// Covariance between cells `a = (col, row)` and `b` implied by the retained terms
    /// (equals the kernel for an exact sampler, up to the numerical-zero level).
    pub fn implied_covariance(&self, a: (usize, usize), b: (usize, usize)) -> f64 {
        let ux = &self.ex.vectors;
        let uy = &self.ey.vectors;
        let term = |iy: usize, jx: usize| {
            self.ey.values[iy]
                * self.ex.values[jx]
                * uy[(a.1, iy)]
                * uy[(b.1, iy)]
                * ux[(a.0, jx)]
                * ux[(b.0, jx)]
        };
        match &self.pairs {
            None => {
                let cy: f64 = (0..self.ey.values.len())
                    .map(|i| self.ey.values[i] * uy[(a.1, i)] * uy[(b.1, i)])
                    .sum();
                let cx: f64 = (0..self.ex.values.len())
                    .map(|j| self.ex.values[j] * ux[(a.0, j)] * ux[(b.0, j)])
                    .sum();
                cx * cy
            }
            Some(p) => p.iter().map(|&(i, j)| term(i, j)).sum(),
        }
    }

    /// One realization, row-major `ny x nx` (row 0 south). The `n_terms()` standard normals
    /// are drawn from `rng` in a fixed order, so equal seeds give equal bits whatever the
    /// number of threads.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let mut out = vec![0.0; self.nx * self.ny];
        self.fill(rng, &mut out);
        out
    }

    /// [`KroneckerSampler::sample`] into a caller buffer of length `nx * ny`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> Result<()> {
        if out.len() != self.nx * self.ny {
            return Err(FieldError::dims(
                "Kronecker sample buffer",
                self.nx * self.ny,
                out.len(),
            ));
        }
        self.fill(rng, out);
        Ok(())
    }

    fn fill<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        let (kx, ky) = self.used;
        let mut s = Mat::<f64>::zeros(ky, kx);
        match &self.pairs {
            None => {
                for j in 0..kx {
                    let sx = self.ex.values[j].sqrt();
                    for i in 0..ky {
                        let z: f64 = rng.sample(StandardNormal);
                        s[(i, j)] = self.ey.values[i].sqrt() * sx * z;
                    }
                }
            }
            Some(p) => {
                for &(i, j) in p {
                    let z: f64 = rng.sample(StandardNormal);
                    s[(i, j)] = (self.ey.values[i] * self.ex.values[j]).sqrt() * z;
                }
            }
        }
        synthesize(
            self.ex.vectors.subcols(0, kx),
            self.ey.vectors.subcols(0, ky),
            s.as_ref(),
            out,
        );
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use crate::kl::linalg::{corr_matrix, sym_eigen_desc};
    use ormp_core::CoreError;

    fn grid_points(nx: usize, ny: usize, h: f64) -> Vec<[f64; 2]> {
        (0..nx * ny)
            .map(|k| [(k % nx) as f64 * h, (k / nx) as f64 * h])
            .collect()
    }

    #[test]
    fn eigenvalues_match_dense_and_sum_to_trace() {
        let (nx, ny, h) = (9, 7, 0.8);
        for kernel in [
            Kernel::SquaredExponential { lx: 1.3, ly: 2.1 },
            Kernel::Exponential { lx: 2.0, ly: 0.9 },
        ] {
            let ks = KroneckerSampler::new(nx, ny, h, &kernel, 1.0).unwrap();
            let kron = ks.eigenvalues();
            let dense = sym_eigen_desc(
                corr_matrix(&grid_points(nx, ny, h), &kernel)
                    .unwrap()
                    .as_ref(),
            )
            .unwrap()
            .0;
            let n = nx * ny;
            assert!((dense.iter().sum::<f64>() - n as f64).abs() < 1e-9);
            assert!(
                (kron.iter().sum::<f64>() - n as f64).abs() < 1e-9,
                "{}",
                kron.iter().sum::<f64>()
            );
            for (i, &d) in dense.iter().enumerate() {
                let k = kron.get(i).copied().unwrap_or(0.0);
                assert!(
                    (k - d).abs() < 1e-9,
                    "{}: eigenvalue {i}: kron {k} dense {d}",
                    kernel.name()
                );
            }
        }
    }

    #[test]
    fn implied_covariance_is_the_kernel() {
        let (nx, ny, h) = (12, 10, 1.0);
        let kernel = Kernel::SquaredExponential { lx: 3.0, ly: 2.0 };
        let ks = KroneckerSampler::new(nx, ny, h, &kernel, 1.0).unwrap();
        for (a, b) in [
            ((0, 0), (0, 0)),
            ((3, 4), (5, 4)),
            ((2, 2), (2, 7)),
            ((1, 1), (4, 5)),
            ((11, 9), (0, 0)),
        ] {
            let want = kernel.corr((a.0 as f64 - b.0 as f64) * h, (a.1 as f64 - b.1 as f64) * h);
            let got = ks.implied_covariance(a, b);
            assert!((got - want).abs() < 1e-10, "{a:?} {b:?}: {got} vs {want}");
        }
    }

    #[test]
    fn truncation_keeps_requested_energy() {
        let kernel = Kernel::SquaredExponential { lx: 4.0, ly: 4.0 };
        for energy in [0.5, 0.8, 0.95, 0.99] {
            let ks = KroneckerSampler::new(20, 16, 1.0, &kernel, energy).unwrap();
            assert!(
                ks.energy_fraction() >= energy,
                "{energy}: {}",
                ks.energy_fraction()
            );
            // One term fewer would not suffice: the selection is minimal.
            let ev = ks.eigenvalues();
            let without_last: f64 = ev[..ev.len() - 1].iter().sum::<f64>() / 320.0;
            assert!(without_last < energy);
        }
    }

    #[test]
    fn rejects_bad_input() {
        let k = Kernel::SquaredExponential { lx: 1.0, ly: 1.0 };
        assert!(
            matches!(KroneckerSampler::new(0, 3, 1.0, &k, 1.0), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "nx")
        );
        assert!(
            matches!(KroneckerSampler::new(3, 3, -1.0, &k, 1.0), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "spacing")
        );
        assert!(
            matches!(KroneckerSampler::new(3, 3, 1.0, &k, 0.0), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "energy")
        );
        let m = Kernel::Matern32 { lx: 1.0, ly: 1.0 };
        assert!(
            matches!(KroneckerSampler::new(3, 3, 1.0, &m, 1.0), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "kernel")
        );
        let bad = Kernel::Exponential { lx: 1.0, ly: 0.0 };
        assert!(
            matches!(KroneckerSampler::new(3, 3, 1.0, &bad, 1.0), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "ly")
        );
    }
}
