//! Circulant-embedding sampling (Dietrich & Newsam) of any stationary kernel on a regular
//! grid with 2-D FFTs (rustfft): the `nx x ny` block-Toeplitz correlation matrix is embedded
//! in an `mx x my` block-circulant one whose eigenvalues are one FFT of its first row.
//!
//! When the embedding has eigenvalues below `-neg_tol * lambda_max` the embedding is grown
//! (padding growth); negative eigenvalues above that level are rounding noise and are
//! clamped to zero. The change this makes to any covariance entry is at most
//! [`CirculantSampler::clamped_mass`]. Cost per realization: `O(mx my log(mx my))`.

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use crate::kl::kron::check_grid;
use ormp_core::budget;
use rand::Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Rows (or columns) per parallel FFT task; fixed, so bits do not depend on thread count.
const FFT_CHUNK: usize = 16;

/// Settings of the circulant embedding.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CirculantOptions {
    /// Relative tolerance for negative embedding eigenvalues (default `1e-9`): values in
    /// `[-neg_tol * lambda_max, 0)` are clamped to 0; anything lower grows the embedding.
    pub neg_tol: f64,
    /// How many times the embedding may grow before giving up (default 8).
    pub max_growth_steps: usize,
    /// Factor by which each embedding side grows per step (default 1.5).
    pub growth: f64,
}

impl Default for CirculantOptions {
    fn default() -> Self {
        CirculantOptions {
            neg_tol: 1e-9,
            max_growth_steps: 8,
            growth: 1.5,
        }
    }
}

impl CirculantOptions {
    /// Checks the settings; errors name the field.
    pub fn check(&self) -> Result<()> {
        if !(self.neg_tol.is_finite() && self.neg_tol >= 0.0) {
            return Err(FieldError::invalid(
                "neg_tol",
                self.neg_tol,
                "must be finite and >= 0",
            ));
        }
        if !(self.growth.is_finite() && self.growth > 1.0) {
            return Err(FieldError::invalid(
                "growth",
                self.growth,
                "must be finite and > 1",
            ));
        }
        Ok(())
    }
}

/// Smallest 2,3,5,7-smooth integer `>= n` (FFT-friendly sizes).
fn smooth_at_least(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5, 7] {
            while r % p == 0 {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// Minimal embedding length for `n` points before smoothing: `2 (n - 1)` (saturating).
fn minimal_raw(n: usize) -> usize {
    if n <= 1 { 1 } else { (n - 1).saturating_mul(2) }
}

/// Bytes per embedding cell while building and sampling: the complex first row and its two
/// transposes in the 2-D FFT, or the complex noise, the kept columns and the square roots.
const BYTES_PER_EMBEDDING_CELL: usize = 56;

/// Smooth embedding sides at least `(ax, ay)` for an `nx x ny` grid, refused (before the
/// smooth sizes are searched or anything is allocated) when over the memory budget.
fn embedding_sizes(ax: usize, ay: usize, nx: usize, ny: usize) -> Result<(usize, usize)> {
    let check = |mx: usize, my: usize| {
        budget::check(
            format!(
                "a circulant embedding of {mx} x {my} cells for a {nx} x {ny} grid (FFT buffers)"
            ),
            budget::bytes_for::<[u8; BYTES_PER_EMBEDDING_CELL]>(&[mx, my]),
        )
    };
    check(ax, ay)?;
    let (mx, my) = (smooth_at_least(ax), smooth_at_least(ay));
    check(mx, my)?;
    Ok((mx, my))
}

/// Signed lag of index `j` on a circle of length `m`.
#[inline]
fn signed_lag(j: usize, m: usize) -> f64 {
    if 2 * j <= m {
        j as f64
    } else {
        j as f64 - m as f64
    }
}

/// 2-D forward FFT of a row-major `rows x cols` buffer, in place.
fn fft2(
    buf: &mut [Complex<f64>],
    cols: usize,
    rows: usize,
    fx: &Arc<dyn Fft<f64>>,
    fy: &Arc<dyn Fft<f64>>,
) {
    buf.par_chunks_mut(cols * FFT_CHUNK)
        .for_each(|c| fx.process(c));
    let mut t = transpose(buf, cols, rows);
    t.par_chunks_mut(rows * FFT_CHUNK)
        .for_each(|c| fy.process(c));
    let back = transpose(&t, rows, cols);
    buf.copy_from_slice(&back);
}

fn transpose(buf: &[Complex<f64>], cols: usize, rows: usize) -> Vec<Complex<f64>> {
    let mut t = vec![Complex::new(0.0, 0.0); buf.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = buf[r * cols + c];
        }
    }
    t
}

/// Exact sampler of a stationary Gaussian field with correlation `kernel` on `nx x ny` cells,
/// by circulant embedding. Each FFT yields two independent realizations (real and imaginary
/// parts); [`CirculantSampler::sample_pair`] returns both.
#[derive(Clone)]
pub struct CirculantSampler {
    nx: usize,
    ny: usize,
    mx: usize,
    my: usize,
    /// `sqrt(max(Lambda, 0) / (mx my))`, row-major `my x mx`.
    sqrt_lambda: Vec<f64>,
    fft_x: Arc<dyn Fft<f64>>,
    fft_y: Arc<dyn Fft<f64>>,
    clamped_mass: f64,
    min_rel: f64,
}

impl std::fmt::Debug for CirculantSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CirculantSampler")
            .field("nx", &self.nx)
            .field("ny", &self.ny)
            .field("mx", &self.mx)
            .field("my", &self.my)
            .field("clamped_mass", &self.clamped_mass)
            .field("min_rel", &self.min_rel)
            .finish_non_exhaustive()
    }
}

impl CirculantSampler {
    /// Builds the embedding for `kernel` on `nx x ny` cells of side `spacing`, starting from
    /// the minimal size `2 (n - 1)` per axis (rounded up to a 2,3,5,7-smooth length) and
    /// growing it until no eigenvalue is below `-neg_tol * lambda_max`. Fails with
    /// [`FieldError::Numerical`] when `max_growth_steps` are not enough.
    pub fn new(
        nx: usize,
        ny: usize,
        spacing: f64,
        kernel: &Kernel,
        opts: &CirculantOptions,
    ) -> Result<Self> {
        check_grid(nx, ny, spacing)?;
        kernel.check()?;
        opts.check()?;
        let (mut mx, mut my) = embedding_sizes(minimal_raw(nx), minimal_raw(ny), nx, ny)?;
        let mut planner = FftPlanner::<f64>::new();
        let mut last_min = 0.0;
        for _step in 0..=opts.max_growth_steps {
            let fft_x = planner.plan_fft_forward(mx);
            let fft_y = planner.plan_fft_forward(my);
            let mut c: Vec<Complex<f64>> = (0..mx * my)
                .map(|k| {
                    let (jx, jy) = (k % mx, k / mx);
                    let v = kernel.corr(signed_lag(jx, mx) * spacing, signed_lag(jy, my) * spacing);
                    Complex::new(v, 0.0)
                })
                .collect();
            fft2(&mut c, mx, my, &fft_x, &fft_y);
            let lmax = c.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
            let lmin = c.iter().map(|z| z.re).fold(f64::INFINITY, f64::min);
            last_min = lmin / lmax;
            if lmin >= -opts.neg_tol * lmax {
                let scale = 1.0 / (mx * my) as f64;
                let clamped: f64 =
                    c.iter().filter(|z| z.re < 0.0).map(|z| -z.re).sum::<f64>() * scale;
                let sqrt_lambda = c.iter().map(|z| (z.re.max(0.0) * scale).sqrt()).collect();
                return Ok(CirculantSampler {
                    nx,
                    ny,
                    mx,
                    my,
                    sqrt_lambda,
                    fft_x,
                    fft_y,
                    clamped_mass: clamped,
                    min_rel: last_min,
                });
            }
            // The float-to-integer cast saturates; the budget check refuses what overflows.
            let grow = |m: usize, n: usize| {
                if n <= 1 {
                    1
                } else {
                    ((m as f64) * opts.growth).ceil() as usize
                }
            };
            (mx, my) = embedding_sizes(grow(mx, nx), grow(my, ny), nx, ny)?;
        }
        Err(FieldError::Numerical {
            what: format!(
                "circulant embedding of {} on {nx} x {ny} cells",
                kernel.name()
            ),
            message: format!(
                "embedding eigenvalues still negative (min/max = {last_min:e}) after {} growth steps; \
                 increase max_growth_steps or use a smaller correlation length",
                opts.max_growth_steps
            ),
        })
    }

    /// Grid size `(nx, ny)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Embedding size `(mx, my)`.
    pub fn embedding_size(&self) -> (usize, usize) {
        (self.mx, self.my)
    }

    /// Bound on the change of any covariance entry caused by clamping negative eigenvalues:
    /// `sum(|Lambda_neg|) / (mx my)`.
    pub fn clamped_mass(&self) -> f64 {
        self.clamped_mass
    }

    /// Smallest embedding eigenvalue over the largest, before clamping.
    pub fn min_eigenvalue_ratio(&self) -> f64 {
        self.min_rel
    }

    /// The covariance at lag `(dcol, drow)` implied by the (clamped) embedding, for
    /// `0 <= dcol < mx`, `0 <= drow < my`, row-major `my x mx`: equals the kernel at the lags
    /// inside the grid up to [`CirculantSampler::clamped_mass`] and rounding.
    pub fn implied_covariance(&self) -> Vec<f64> {
        let (mx, my) = (self.mx, self.my);
        let mut c: Vec<Complex<f64>> = self
            .sqrt_lambda
            .iter()
            .map(|s| Complex::new(s * s, 0.0))
            .collect();
        // Lambda is real and even, so a forward FFT equals the inverse up to the 1/(mx my)
        // already folded into sqrt_lambda.
        fft2(&mut c, mx, my, &self.fft_x, &self.fft_y);
        c.iter().map(|z| z.re).collect()
    }

    /// Two independent realizations (real and imaginary part of one complex FFT), each
    /// row-major `ny x nx`, row 0 south, unit variance.
    pub fn sample_pair<R: Rng + ?Sized>(&self, rng: &mut R) -> (Vec<f64>, Vec<f64>) {
        let n = self.nx * self.ny;
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        self.fill(rng, &mut a, Some(&mut b));
        (a, b)
    }

    /// One realization, row-major `ny x nx`, row 0 south, unit variance. It costs as much
    /// as [`CirculantSampler::sample_pair`] (the second field is discarded).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let mut a = vec![0.0; self.nx * self.ny];
        self.fill(rng, &mut a, None);
        a
    }

    /// [`CirculantSampler::sample`] into a caller buffer of length `nx * ny`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> Result<()> {
        if out.len() != self.nx * self.ny {
            return Err(FieldError::dims(
                "circulant sample buffer",
                self.nx * self.ny,
                out.len(),
            ));
        }
        self.fill(rng, out, None);
        Ok(())
    }

    fn fill<R: Rng + ?Sized>(&self, rng: &mut R, re: &mut [f64], im: Option<&mut [f64]>) {
        let (mx, my, nx, ny) = (self.mx, self.my, self.nx, self.ny);
        // The normals are drawn sequentially in a fixed order: the only source of randomness.
        let mut w: Vec<Complex<f64>> = self
            .sqrt_lambda
            .iter()
            .map(|&s| {
                let a: f64 = rng.sample(StandardNormal);
                let b: f64 = rng.sample(StandardNormal);
                Complex::new(s * a, s * b)
            })
            .collect();
        // FFT along x over every embedding row.
        w.par_chunks_mut(mx * FFT_CHUNK)
            .for_each(|c| self.fft_x.process(c));
        // FFT along y, only for the nx columns that are kept.
        let cols: Vec<Vec<Complex<f64>>> = (0..nx.div_ceil(FFT_CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let c0 = chunk * FFT_CHUNK;
                let width = FFT_CHUNK.min(nx - c0);
                let mut t = vec![Complex::new(0.0, 0.0); width * my];
                for r in 0..my {
                    let row = &w[r * mx + c0..r * mx + c0 + width];
                    for (k, z) in row.iter().enumerate() {
                        t[k * my + r] = *z;
                    }
                }
                self.fft_y.process(&mut t);
                t
            })
            .collect();
        for (chunk, t) in cols.iter().enumerate() {
            let c0 = chunk * FFT_CHUNK;
            for (k, col) in t.chunks(my).enumerate() {
                for r in 0..ny {
                    re[r * nx + c0 + k] = col[r].re;
                }
            }
        }
        if let Some(im) = im {
            for (chunk, t) in cols.iter().enumerate() {
                let c0 = chunk * FFT_CHUNK;
                for (k, col) in t.chunks(my).enumerate() {
                    for r in 0..ny {
                        im[r * nx + c0 + k] = col[r].im;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use ormp_core::CoreError;

    fn minimal_size(n: usize) -> usize {
        smooth_at_least(minimal_raw(n))
    }

    #[test]
    fn huge_embeddings_are_refused_before_allocating() {
        let k = Kernel::Matern32 { lx: 2.0, ly: 2.0 };
        for (nx, ny) in [(100_000, 100_000), (usize::MAX / 2, 3), (1 << 40, 1 << 40)] {
            match CirculantSampler::new(nx, ny, 1.0, &k, &CirculantOptions::default()) {
                Err(FieldError::Core(e @ CoreError::TooLarge { .. })) => {
                    let msg = e.to_string();
                    assert!(msg.contains("circulant embedding") && msg.contains("would need"));
                }
                other => panic!("{nx} x {ny}: {other:?}"),
            }
        }
        // A huge growth factor is refused the same way, not searched for a smooth size.
        let wild = CirculantOptions {
            growth: 1e300,
            ..CirculantOptions::default()
        };
        let long = Kernel::Matern52 { lx: 20.0, ly: 20.0 };
        assert!(matches!(
            CirculantSampler::new(16, 16, 1.0, &long, &wild),
            Err(FieldError::Core(CoreError::TooLarge { .. }))
        ));
    }

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_at_least(1998), 2000);
        assert_eq!(smooth_at_least(11), 12);
        assert_eq!(smooth_at_least(49), 49);
        assert_eq!(minimal_size(1), 1);
        assert_eq!(minimal_size(2), 2);
        assert_eq!(minimal_size(7), 12);
    }

    #[test]
    fn implied_covariance_equals_kernel_at_grid_lags() {
        let (nx, ny, h) = (23, 17, 0.5);
        for kernel in [
            Kernel::SquaredExponential { lx: 1.5, ly: 1.0 },
            Kernel::Exponential { lx: 2.0, ly: 1.0 },
            Kernel::ExponentialRadial { lx: 1.0, ly: 2.0 },
            Kernel::Matern32 { lx: 1.2, ly: 1.2 },
            Kernel::Matern52 { lx: 1.0, ly: 1.5 },
        ] {
            let cs =
                CirculantSampler::new(nx, ny, h, &kernel, &CirculantOptions::default()).unwrap();
            let (mx, _) = cs.embedding_size();
            let cov = cs.implied_covariance();
            let tol = 1e-10 + cs.clamped_mass();
            for dy in 0..ny {
                for dx in 0..nx {
                    let want = kernel.corr(dx as f64 * h, dy as f64 * h);
                    let got = cov[dy * mx + dx];
                    assert!(
                        (got - want).abs() < tol,
                        "{} lag ({dx},{dy}): {got} vs {want}",
                        kernel.name()
                    );
                }
            }
            assert!(
                cs.clamped_mass() < 1e-9,
                "{}: {}",
                kernel.name(),
                cs.clamped_mass()
            );
        }
    }

    #[test]
    fn long_correlation_needs_padding_growth() {
        // A Matérn 5/2 field with a length comparable to the grid needs a larger embedding.
        let kernel = Kernel::Matern52 { lx: 20.0, ly: 20.0 };
        let cs = CirculantSampler::new(16, 16, 1.0, &kernel, &CirculantOptions::default()).unwrap();
        assert!(
            cs.embedding_size().0 > minimal_size(16),
            "{:?}",
            cs.embedding_size()
        );
        // With no growth allowed the same request is a clear numerical error.
        let strict = CirculantOptions {
            max_growth_steps: 0,
            ..CirculantOptions::default()
        };
        match CirculantSampler::new(16, 16, 1.0, &kernel, &strict) {
            Err(FieldError::Numerical { what, .. }) => assert!(what.contains("Matern52")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rejects_bad_options() {
        let k = Kernel::Matern32 { lx: 1.0, ly: 1.0 };
        let bad = CirculantOptions {
            growth: 1.0,
            ..CirculantOptions::default()
        };
        assert!(
            matches!(CirculantSampler::new(4, 4, 1.0, &k, &bad), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "growth")
        );
        let bad = CirculantOptions {
            neg_tol: -1.0,
            ..CirculantOptions::default()
        };
        assert!(
            matches!(CirculantSampler::new(4, 4, 1.0, &k, &bad), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "neg_tol")
        );
        assert!(
            matches!(CirculantSampler::new(4, 0, 1.0, &k, &CirculantOptions::default()), Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "ny")
        );
    }
}
