//! Exact sampling of stationary Gaussian fields on large regular grids without forming the
//! `(nx ny)^2` correlation matrix: Kronecker-separable KL ([`KroneckerSampler`]) and
//! circulant embedding with FFTs ([`CirculantSampler`]), behind one front, [`GridSampler`].
//!
//! Fields are unit-variance, zero-mean, row-major `data[row * nx + col]` with row 0 at the
//! south edge (the [`crate::Grid`] layout); scale with `mu + sigma * z` (Eq. 2.2 / 3.6).
//!
//! ```
//! use rand::SeedableRng;
//! use terrain_field::kernel::Kernel;
//! use terrain_field::sampler::{GridMethod, GridSampler};
//! let k = Kernel::SquaredExponential { lx: 5.0, ly: 5.0 };
//! let s = GridSampler::new(40, 30, 1.0, k, GridMethod::Auto).unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//! let z = s.sample(&mut rng);
//! assert_eq!(z.len(), 40 * 30);
//! ```

pub mod circulant;
pub mod kronecker;

pub use circulant::{CirculantOptions, CirculantSampler};
pub use kronecker::KroneckerSampler;

use crate::error::{FieldError, Result};
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::kl::kron::{check_grid, grid_cells};
use crate::kl::{KlExpansion, KlMethod, KlOptions, check_dense_memory};
use rand::Rng;

/// Largest grid side for which [`GridMethod::Auto`] picks the Kronecker sampler (its setup
/// is `O(n^3)` per axis); longer sides use circulant embedding.
pub const AUTO_KRONECKER_MAX_SIDE: usize = 2048;

/// Largest number of cells for which [`GridMethod::Auto`] falls back to a dense KL when the
/// circulant embedding fails.
pub const AUTO_DENSE_MAX_CELLS: usize = 2500;

/// Which exact sampler a [`GridSampler`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum GridMethod {
    /// Kronecker for separable kernels with sides up to [`AUTO_KRONECKER_MAX_SIDE`],
    /// otherwise circulant embedding; if that fails on a grid of at most
    /// [`AUTO_DENSE_MAX_CELLS`] cells, a dense KL with all terms.
    #[default]
    Auto,
    /// [`KroneckerSampler`] with all numerically positive terms (separable kernels only).
    Kronecker,
    /// [`CirculantSampler`] (any stationary kernel).
    Circulant,
    /// A dense [`KlExpansion`] of the whole grid keeping all terms (small grids only).
    DenseKl,
}

#[derive(Debug, Clone)]
enum Inner {
    Kron(KroneckerSampler),
    Circ(CirculantSampler),
    Dense(KlExpansion),
}

/// Exact sampler of a unit-variance stationary Gaussian field on `nx x ny` cells of side
/// `spacing` (Eq. 2.2 / 3.6 with every term kept).
#[derive(Debug, Clone)]
pub struct GridSampler {
    nx: usize,
    ny: usize,
    spacing: f64,
    kernel: Kernel,
    inner: Inner,
}

impl GridSampler {
    /// A sampler for `kernel` with the default [`CirculantOptions`].
    pub fn new(
        nx: usize,
        ny: usize,
        spacing: f64,
        kernel: Kernel,
        method: GridMethod,
    ) -> Result<Self> {
        Self::with_options(
            nx,
            ny,
            spacing,
            kernel,
            method,
            &CirculantOptions::default(),
        )
    }

    /// A sampler for the cells of `grid` (its `ncols x nrows` and cell size).
    pub fn for_grid<T>(grid: &Grid<T>, kernel: Kernel, method: GridMethod) -> Result<Self> {
        Self::new(grid.ncols(), grid.nrows(), grid.cellsize(), kernel, method)
    }

    /// A sampler with explicit circulant-embedding settings.
    pub fn with_options(
        nx: usize,
        ny: usize,
        spacing: f64,
        kernel: Kernel,
        method: GridMethod,
        circ: &CirculantOptions,
    ) -> Result<Self> {
        check_grid(nx, ny, spacing)?;
        kernel.check()?;
        let inner = match method {
            GridMethod::Kronecker => {
                Inner::Kron(KroneckerSampler::new(nx, ny, spacing, &kernel, 1.0)?)
            }
            GridMethod::Circulant => {
                Inner::Circ(CirculantSampler::new(nx, ny, spacing, &kernel, circ)?)
            }
            GridMethod::DenseKl => Inner::Dense(dense(nx, ny, spacing, &kernel)?),
            GridMethod::Auto => {
                if kernel.is_separable() && nx.max(ny) <= AUTO_KRONECKER_MAX_SIDE {
                    Inner::Kron(KroneckerSampler::new(nx, ny, spacing, &kernel, 1.0)?)
                } else {
                    match CirculantSampler::new(nx, ny, spacing, &kernel, circ) {
                        Ok(c) => Inner::Circ(c),
                        Err(FieldError::Numerical { .. })
                            if nx.saturating_mul(ny) <= AUTO_DENSE_MAX_CELLS =>
                        {
                            Inner::Dense(dense(nx, ny, spacing, &kernel)?)
                        }
                        Err(e) => return Err(e),
                    }
                }
            }
        };
        Ok(GridSampler {
            nx,
            ny,
            spacing,
            kernel,
            inner,
        })
    }

    /// The method actually in use (never `Auto`).
    pub fn method(&self) -> GridMethod {
        match self.inner {
            Inner::Kron(_) => GridMethod::Kronecker,
            Inner::Circ(_) => GridMethod::Circulant,
            Inner::Dense(_) => GridMethod::DenseKl,
        }
    }

    /// Grid size `(nx, ny)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Cell size.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// The kernel.
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// One realization, row-major `ny x nx`, row 0 south, zero mean, unit variance.
    /// Deterministic given the state of `rng`, whatever the number of threads.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        match &self.inner {
            Inner::Kron(k) => k.sample(rng),
            Inner::Circ(c) => c.sample(rng),
            Inner::Dense(d) => d.sample(rng),
        }
    }

    /// [`GridSampler::sample`] into a caller buffer of length `nx * ny`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> Result<()> {
        match &self.inner {
            Inner::Kron(k) => k.sample_into(rng, out),
            Inner::Circ(c) => c.sample_into(rng, out),
            Inner::Dense(d) => d.sample_into(rng, out),
        }
    }
}

fn dense(nx: usize, ny: usize, spacing: f64, kernel: &Kernel) -> Result<KlExpansion> {
    let cells = grid_cells(nx, ny)?;
    check_dense_memory(cells)?;
    let points: Vec<[f64; 2]> = (0..cells)
        .map(|k| [(k % nx) as f64 * spacing, (k / nx) as f64 * spacing])
        .collect();
    KlExpansion::new(
        &points,
        kernel,
        &KlOptions {
            energy: 1.0,
            method: KlMethod::Full,
            max_terms: None,
        },
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use ormp_core::CoreError;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn auto_picks_by_kernel() {
        let se = Kernel::SquaredExponential { lx: 2.0, ly: 2.0 };
        let m = Kernel::Matern32 { lx: 2.0, ly: 2.0 };
        assert_eq!(
            GridSampler::new(10, 8, 1.0, se, GridMethod::Auto)
                .unwrap()
                .method(),
            GridMethod::Kronecker
        );
        assert_eq!(
            GridSampler::new(10, 8, 1.0, m, GridMethod::Auto)
                .unwrap()
                .method(),
            GridMethod::Circulant
        );
        assert_eq!(
            GridSampler::new(10, 8, 1.0, m, GridMethod::DenseKl)
                .unwrap()
                .method(),
            GridMethod::DenseKl
        );
    }

    #[test]
    fn auto_falls_back_to_dense_when_embedding_fails() {
        let m = Kernel::Matern52 { lx: 30.0, ly: 30.0 };
        let strict = CirculantOptions {
            max_growth_steps: 0,
            ..CirculantOptions::default()
        };
        let s = GridSampler::with_options(12, 12, 1.0, m, GridMethod::Auto, &strict).unwrap();
        assert_eq!(s.method(), GridMethod::DenseKl);
        assert!(GridSampler::with_options(12, 12, 1.0, m, GridMethod::Circulant, &strict).is_err());
    }

    #[test]
    fn same_seed_same_bits_and_buffer_checks() {
        for method in [
            GridMethod::Kronecker,
            GridMethod::Circulant,
            GridMethod::DenseKl,
        ] {
            let s = GridSampler::new(13, 9, 0.5, Kernel::Exponential { lx: 2.0, ly: 1.0 }, method)
                .unwrap();
            let a = s.sample(&mut ChaCha8Rng::seed_from_u64(11));
            let b = s.sample(&mut ChaCha8Rng::seed_from_u64(11));
            let c = s.sample(&mut ChaCha8Rng::seed_from_u64(12));
            assert_eq!(a, b);
            assert_ne!(a, c);
            let mut buf = vec![0.0; 13 * 9];
            s.sample_into(&mut ChaCha8Rng::seed_from_u64(11), &mut buf)
                .unwrap();
            assert_eq!(buf, a);
            assert!(matches!(
                s.sample_into(&mut ChaCha8Rng::seed_from_u64(11), &mut [0.0; 5]),
                Err(FieldError::Core(CoreError::DimensionMismatch {
                    expected: 117,
                    got: 5,
                    ..
                }))
            ));
        }
    }

    #[test]
    fn degenerate_shapes_work() {
        let k = Kernel::Matern32 { lx: 2.0, ly: 2.0 };
        let se = Kernel::SquaredExponential { lx: 2.0, ly: 2.0 };
        for (nx, ny) in [(1, 1), (1, 7), (9, 1)] {
            for (kernel, method) in [
                (se, GridMethod::Kronecker),
                (k, GridMethod::Circulant),
                (k, GridMethod::DenseKl),
            ] {
                let s = GridSampler::new(nx, ny, 1.0, kernel, method).unwrap();
                let z = s.sample(&mut ChaCha8Rng::seed_from_u64(1));
                assert_eq!(z.len(), nx * ny);
                assert!(z.iter().all(|v| v.is_finite()), "{nx}x{ny} {method:?}");
            }
        }
    }

    #[test]
    fn rejects_bad_grid_and_kernel() {
        let k = Kernel::SquaredExponential { lx: 1.0, ly: 1.0 };
        assert!(
            matches!(GridSampler::new(0, 5, 1.0, k, GridMethod::Auto), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "nx")
        );
        assert!(
            matches!(GridSampler::new(5, 5, 0.0, k, GridMethod::Auto), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "spacing")
        );
        let bad = Kernel::Matern32 {
            lx: f64::NAN,
            ly: 1.0,
        };
        assert!(
            matches!(GridSampler::new(5, 5, 1.0, bad, GridMethod::Auto), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "lx")
        );
    }
}
