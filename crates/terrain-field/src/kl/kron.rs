//! Regular-grid pieces shared by [`super::KlExpansion::on_grid`] and the grid samplers of
//! [`crate::sampler`]: the grid-shape check and, for a separable kernel, the 1-D eigenpairs
//! whose products are the eigenpairs of the grid's correlation matrix `Cy (x) Cx`
//! (Eq. 2.2 / 3.6), the selection of the retained products and the synthesis `Uy S Ux^T`.
//! They live here, below both users, so that `sampler` depends on `kl` and not the reverse.

use super::linalg::{dense_evd_bytes, matmul_rows, sym_eigen_desc, try_mat};
use crate::error::{FieldError, Result};
use crate::kernel::Kernel1d;
use faer::{Mat, MatMut, MatRef};
use ormp_core::budget;

/// `nx * ny`, or [`ormp_core::CoreError::TooLarge`] when it overflows.
pub(crate) fn grid_cells(nx: usize, ny: usize) -> Result<usize> {
    match nx.checked_mul(ny) {
        Some(n) => Ok(n),
        None => Err(ormp_core::CoreError::TooLarge {
            what: format!("a grid of {nx} x {ny} cells"),
            bytes: None,
            limit: budget::limit()?,
        }
        .into()),
    }
}

/// Peak bytes of the two 1-D eigendecompositions of a Kronecker grid (the `x` factor is kept
/// while the `y` one is computed) plus `per_cell` bytes for each of the `nx * ny` cells
/// (the spectrum, a realization, ...). `None` on overflow.
pub(crate) fn kron_bytes(nx: usize, ny: usize, per_cell: usize) -> Option<u64> {
    let first = dense_evd_bytes(nx)?;
    let second = budget::bytes_for::<f64>(&[nx, nx])?.checked_add(dense_evd_bytes(ny)?)?;
    first
        .max(second)
        .checked_add(budget::bytes_for::<u8>(&[nx, ny, per_cell])?)
}

/// Refuses (with the estimate) the selection of Kronecker terms among `kx * ky` products of
/// retained 1-D pairs when `per_pair` bytes for each, plus `per_cell` bytes for each of the
/// `nx * ny` cells, exceed the memory budget.
pub(crate) fn check_pairs(
    kx: usize,
    ky: usize,
    per_pair: usize,
    (nx, ny, per_cell): (usize, usize, usize),
) -> Result<()> {
    let bytes = budget::bytes_for::<u8>(&[kx, ky, per_pair])
        .and_then(|p| p.checked_add(budget::bytes_for::<u8>(&[nx, ny, per_cell])?));
    budget::check(
        format!(
            "selecting the KL terms on a {nx} x {ny} grid among {kx} x {ky} products of 1-D \
             eigenpairs"
        ),
        bytes,
    )?;
    Ok(())
}

pub(crate) fn check_grid(nx: usize, ny: usize, spacing: f64) -> Result<()> {
    if nx == 0 {
        return Err(FieldError::invalid(
            "nx",
            nx,
            "the grid needs at least one column",
        ));
    }
    if ny == 0 {
        return Err(FieldError::invalid(
            "ny",
            ny,
            "the grid needs at least one row",
        ));
    }
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(FieldError::invalid(
            "spacing",
            spacing,
            "the cell size must be positive and finite",
        ));
    }
    Ok(())
}

/// Numerical-zero level of a 1-D eigenvalue, relative to the largest one, per matrix row:
/// eigenvalues below `ZERO_REL * n * lambda_max` are rounding noise of the eigensolver (they
/// may come out slightly negative) and are dropped. Dropping them changes every implied
/// covariance entry by at most that level (about `3.6e-12 lambda_max` for `n = 1000`).
pub(crate) const ZERO_REL: f64 = 16.0 * f64::EPSILON;

/// An eigenvalue this negative (relative to the largest) means the kernel is not positive
/// semi-definite on the grid; that is an error rather than noise.
const NEG_REL: f64 = 1e-6;

/// Positive eigenpairs of a 1-D correlation matrix, in descending order.
#[derive(Debug, Clone)]
pub(crate) struct Eigen1d {
    /// Eigenvalues above the numerical-zero level, descending.
    pub values: Vec<f64>,
    /// Matching eigenvectors as columns, `n x values.len()`.
    pub vectors: Mat<f64>,
}

/// Eigenpairs of the `n x n` matrix `k(|i - j| h)`; `axis` names the axis in messages.
pub(crate) fn eigen_1d(n: usize, spacing: f64, k: &Kernel1d, axis: &str) -> Result<Eigen1d> {
    let c = try_mat(n, n, "1-D correlation matrix", |i, j| {
        k.corr((i as f64 - j as f64) * spacing)
    })?;
    let (values, vectors) = sym_eigen_desc(c.as_ref())?;
    let lmax = values[0];
    let lmin = values[n - 1];
    if lmin < -NEG_REL * lmax {
        return Err(FieldError::Numerical {
            what: format!("1-D correlation matrix along {axis}"),
            message: format!(
                "eigenvalue {lmin:e} < 0 (largest {lmax:e}): kernel not positive semi-definite"
            ),
        });
    }
    let zero = ZERO_REL * n as f64 * lmax;
    let keep = values.iter().take_while(|&&v| v > zero).count().max(1);
    Ok(Eigen1d {
        values: values[..keep].to_vec(),
        vectors: vectors.subcols(0, keep).to_owned(),
    })
}

/// The retained Kronecker terms `(iy, jx)` with eigenvalue `ey[iy] * ex[jx]`, sorted by
/// descending eigenvalue, for an energy fraction of `trace = nx * ny` (and at most
/// `max_terms` terms). Returns the terms and the retained energy (absolute).
pub(crate) fn select_pairs(
    ex: &[f64],
    ey: &[f64],
    energy: f64,
    trace: f64,
    max_terms: usize,
) -> (Vec<(usize, usize)>, f64) {
    let mut all: Vec<(f64, usize, usize)> = Vec::with_capacity(ex.len() * ey.len());
    for (iy, &a) in ey.iter().enumerate() {
        for (jx, &b) in ex.iter().enumerate() {
            all.push((a * b, iy, jx));
        }
    }
    // Ties broken by index so the order is fully deterministic.
    all.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)).then(p.2.cmp(&q.2)));
    let target = energy * trace;
    let mut sum = 0.0;
    let mut pairs = Vec::new();
    for &(v, iy, jx) in &all {
        if pairs.len() >= max_terms || (energy < 1.0 && sum >= target) {
            break;
        }
        sum += v;
        pairs.push((iy, jx));
    }
    (pairs, sum)
}

/// `out` (row-major `ny x nx`, row = y) `= Uy S Ux^T`, computed as the column-major
/// `nx x ny` matrix `Ux S^T Uy^T`. `s` is `ky x kx`; `ux` is `nx x kx`, `uy` is `ny x ky`.
pub(crate) fn synthesize(
    ux: MatRef<'_, f64>,
    uy: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    out: &mut [f64],
) {
    let (nx, ny) = (ux.nrows(), uy.nrows());
    let mut g = Mat::<f64>::zeros(nx, s.nrows());
    matmul_rows(g.as_mut(), ux, s.transpose());
    let dst = MatMut::from_column_major_slice_mut(out, nx, ny);
    matmul_rows(dst, g.as_ref(), uy.transpose());
}
