//! Leading eigenpairs of a dense symmetric positive semi-definite matrix by block Lanczos
//! with full reorthogonalisation and Rayleigh-Ritz, stopped as soon as the converged Ritz
//! values hold a requested amount of energy. Used by [`super::KlExpansion`] for large point
//! sets, where a full dense eigendecomposition would be too slow.
//!
//! Blocks (rather than single vectors) make the matrix products cache-friendly and find
//! repeated eigenvalues (common on symmetric layouts) up to the block size. The start block
//! comes from a fixed seed, so results are deterministic; all products use
//! [`super::linalg::matmul_rows`], so they do not depend on the number of threads.

use super::linalg::{clear_upper_simd_state, matmul_rows, sym_eigen_desc, try_mat};
use crate::error::Result;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Seed of the start block (fixed: the eigenbasis must not depend on any user seed).
const START_SEED: u64 = 0x4b4c_2d6b_7279_6c76;

/// Settings of the block Lanczos solver.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KrylovParams {
    /// Block size.
    pub block: usize,
    /// Residual tolerance relative to the largest Ritz value.
    pub tol: f64,
    /// Largest subspace dimension before giving up (the caller falls back to a full EVD).
    pub max_dim: usize,
}

impl KrylovParams {
    /// Defaults for an `n x n` matrix: blocks of 32 and a subspace of at most `n / 2`.
    pub fn for_size(n: usize) -> Self {
        KrylovParams {
            block: 32.min(n),
            tol: 1e-11,
            max_dim: n / 2,
        }
    }
}

/// The `p` leading eigenpairs (descending) of the symmetric PSD matrix `a`, with `p` the
/// smallest count whose eigenvalues sum to at least `target` (capped at `max_terms`).
/// Returns `None` when that needs a subspace larger than `params.max_dim`; the caller then
/// uses a full eigendecomposition.
pub(crate) fn leading_eigenpairs(
    a: MatRef<'_, f64>,
    target: f64,
    max_terms: usize,
    params: KrylovParams,
) -> Result<Option<(Vec<f64>, Mat<f64>)>> {
    let n = a.nrows();
    let b = params.block;
    if b == 0 || params.max_dim < 2 * b {
        return Ok(None);
    }
    let cap = params.max_dim - params.max_dim % b;
    let mut q = try_mat(n, cap + b, "block Lanczos basis", |_, _| 0.0)?;
    let mut w = try_mat(n, cap, "block Lanczos products", |_, _| 0.0)?;
    let mut t = Mat::<f64>::zeros(cap, cap);
    let mut rng = ChaCha8Rng::seed_from_u64(START_SEED);
    for j in 0..b {
        for i in 0..n {
            q[(i, j)] = StandardNormal.sample(&mut rng);
        }
    }
    orthonormalize_block(&mut q, 0, b, &mut rng);
    let mut m = 0;
    let mut next_check = 2 * b;
    loop {
        // W_j = A Q_j.
        let (qm, _) = q.as_ref().split_at_col(m + b);
        matmul_rows(w.as_mut().subcols_mut(m, b), a, qm.subcols(m, b));
        // T[0..m+b, m..m+b] = Q^T W_j, mirrored below the diagonal (A is symmetric).
        let mut h = Mat::<f64>::zeros(m + b, b);
        matmul_rows(h.as_mut(), qm.transpose(), w.as_ref().subcols(m, b));
        for j in 0..b {
            for i in 0..m {
                t[(i, m + j)] = h[(i, j)];
                t[(m + j, i)] = h[(i, j)];
            }
            for i in 0..b {
                t[(m + i, m + j)] = 0.5 * (h[(m + i, j)] + h[(m + j, i)]);
            }
        }
        // Next block: Z = W_j - Q H, then a second classical Gram-Schmidt pass.
        let mut z = w.as_ref().subcols(m, b).to_owned();
        matmul_rows_acc(z.as_mut(), qm, h.as_ref());
        let mut h2 = Mat::<f64>::zeros(m + b, b);
        matmul_rows(h2.as_mut(), qm.transpose(), z.as_ref());
        matmul_rows_acc(z.as_mut(), qm, h2.as_ref());
        q.as_mut().subcols_mut(m + b, b).copy_from(&z);
        let r1 = orthonormalize_block(&mut q, m + b, b, &mut rng);
        // Clean-up pass: after heavy cancellation the normalised block can have lost
        // orthogonality to the earlier ones; project once more and re-orthonormalise.
        let (qprev, qnew) = q.as_ref().subcols(0, m + 2 * b).split_at_col(m + b);
        let mut h3 = Mat::<f64>::zeros(m + b, b);
        matmul_rows(h3.as_mut(), qprev.transpose(), qnew);
        let mut znew = qnew.to_owned();
        matmul_rows_acc(znew.as_mut(), qprev, h3.as_ref());
        q.as_mut().subcols_mut(m + b, b).copy_from(&znew);
        let r2 = orthonormalize_block(&mut q, m + b, b, &mut rng);
        let r = &r2 * &r1;
        m += b;

        if m >= next_check || m + b > cap {
            next_check = (m + b).max(m + m / 4);
            let tm = t.as_ref().submatrix(0, 0, m, m);
            let (theta, y) = sym_eigen_desc(tm)?;
            if let Some(p) = count_for_energy(&theta, target, max_terms)
                && p + b <= m
            {
                let scale = theta[0].abs().max(f64::MIN_POSITIVE);
                let converged = (0..p).all(|i| {
                    // Residual of Ritz pair i: || R y_last ||.
                    let mut s = 0.0;
                    for row in 0..b {
                        let mut v = 0.0;
                        for col in 0..b {
                            v += r[(row, col)] * y[(m - b + col, i)];
                        }
                        s += v * v;
                    }
                    s.sqrt() <= params.tol * scale
                });
                if converged {
                    let mut vectors = Mat::<f64>::zeros(n, p);
                    matmul_rows(
                        vectors.as_mut(),
                        q.as_ref().subcols(0, m),
                        y.as_ref().subcols(0, p),
                    );
                    return Ok(Some((theta[..p].to_vec(), vectors)));
                }
            }
            if m + b > cap {
                return Ok(None);
            }
        }
    }
}

/// Smallest `p` with `sum(theta[..p]) >= target` over positive values, capped at `max_terms`.
fn count_for_energy(theta: &[f64], target: f64, max_terms: usize) -> Option<usize> {
    let mut sum = 0.0;
    for (i, &v) in theta.iter().enumerate() {
        if i >= max_terms {
            return Some(max_terms);
        }
        if v <= 0.0 {
            return None;
        }
        sum += v;
        if sum >= target {
            return Some(i + 1);
        }
    }
    None
}

/// `dst -= lhs * rhs` with the deterministic row-chunked product.
fn matmul_rows_acc(dst: MatMut<'_, f64>, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) {
    let mut tmp = Mat::<f64>::zeros(dst.nrows(), dst.ncols());
    matmul_rows(tmp.as_mut(), lhs, rhs);
    let mut dst = dst;
    for j in 0..dst.ncols() {
        for i in 0..dst.nrows() {
            dst[(i, j)] -= tmp[(i, j)];
        }
    }
}

/// Orthonormalises columns `c0..c0+b` of `q` in place (modified Gram-Schmidt, twice, within
/// the block; the caller has already projected out columns `0..c0`). A column that vanishes
/// (the Krylov space is exhausted) is replaced by a random vector orthogonal to everything
/// before it. Returns the `b x b` upper-triangular `R` with `Z = Q_new R`.
fn orthonormalize_block(q: &mut Mat<f64>, c0: usize, b: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let n = q.nrows();
    let mut r = Mat::<f64>::zeros(b, b);
    for j in 0..b {
        let col = c0 + j;
        let orig = norm(q.col_as_slice(col));
        for _pass in 0..2 {
            for k in 0..j {
                let d = dot(q.col_as_slice(c0 + k), q.col_as_slice(col));
                r[(k, j)] += d;
                axpy_cols(q, col, c0 + k, -d);
            }
        }
        let mut nrm = norm(q.col_as_slice(col));
        if !(nrm > 1e-14 * orig) || nrm == 0.0 {
            // Breakdown: continue with a fresh random direction (R keeps the tiny norm).
            r[(j, j)] = nrm;
            for i in 0..n {
                q[(i, col)] = StandardNormal.sample(rng);
            }
            for _pass in 0..2 {
                project_out(q, col, c0 + j);
                for k in 0..j {
                    let d = dot(q.col_as_slice(c0 + k), q.col_as_slice(col));
                    axpy_cols(q, col, c0 + k, -d);
                }
            }
            nrm = norm(q.col_as_slice(col));
        } else {
            r[(j, j)] = nrm;
        }
        let inv = 1.0 / nrm;
        for x in q.col_as_slice_mut(col) {
            *x *= inv;
        }
    }
    r
}

/// Removes from column `col` its components along columns `0..upto` (one CGS pass).
fn project_out(q: &mut Mat<f64>, col: usize, upto: usize) {
    if upto == 0 {
        return;
    }
    let v = q.col(col).to_owned();
    let basis = q.as_ref().subcols(0, upto);
    let mut h = Mat::<f64>::zeros(upto, 1);
    matmul(
        h.as_mut(),
        Accum::Replace,
        basis.transpose(),
        v.as_mat(),
        1.0,
        Par::Seq,
    );
    let mut corr = Mat::<f64>::zeros(q.nrows(), 1);
    matmul(
        corr.as_mut(),
        Accum::Replace,
        basis,
        h.as_ref(),
        1.0,
        Par::Seq,
    );
    clear_upper_simd_state();
    for i in 0..q.nrows() {
        q[(i, col)] -= corr[(i, 0)];
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `q[:, dst] += alpha * q[:, src]`.
fn axpy_cols(q: &mut Mat<f64>, dst: usize, src: usize, alpha: f64) {
    let s = q.col_as_slice(src).to_vec();
    for (d, x) in q.col_as_slice_mut(dst).iter_mut().zip(&s) {
        *d += alpha * x;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::kl::linalg::corr_matrix;

    #[test]
    fn matches_full_eigendecomposition_with_repeated_eigenvalues() {
        // A square grid with an isotropic separable kernel: many eigenvalues are exactly
        // repeated (lambda_i lambda_j = lambda_j lambda_i).
        let pts: Vec<[f64; 2]> = (0..400)
            .map(|k| [(k % 20) as f64, (k / 20) as f64])
            .collect();
        let a = corr_matrix(&pts, &Kernel::SquaredExponential { lx: 4.0, ly: 4.0 }).unwrap();
        let (full, _) = sym_eigen_desc(a.as_ref()).unwrap();
        let target = 0.97 * 400.0;
        let params = KrylovParams {
            block: 16,
            tol: 1e-11,
            max_dim: 200,
        };
        let (vals, vecs) = leading_eigenpairs(a.as_ref(), target, usize::MAX, params)
            .unwrap()
            .unwrap();
        let p = vals.len();
        assert_eq!(Some(p), count_for_energy(&full, target, usize::MAX));
        for i in 0..p {
            assert!(
                (vals[i] - full[i]).abs() <= 1e-9 * full[0],
                "{i}: {} vs {}",
                vals[i],
                full[i]
            );
        }
        // Eigenvectors: orthonormal with small residuals.
        let gram = vecs.transpose() * &vecs;
        assert!((&gram - Mat::<f64>::identity(p, p)).norm_max() < 1e-10);
        let av = &a * &vecs;
        for i in 0..p {
            let res: f64 = (0..400)
                .map(|r| (av[(r, i)] - vals[i] * vecs[(r, i)]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(res < 1e-8 * vals[0], "{i}: residual {res}");
        }
    }

    #[test]
    fn gives_up_when_the_subspace_cap_is_too_small() {
        let pts: Vec<[f64; 2]> = (0..100)
            .map(|k| [(k % 10) as f64, (k / 10) as f64])
            .collect();
        let a = corr_matrix(&pts, &Kernel::Exponential { lx: 0.5, ly: 0.5 }).unwrap();
        let params = KrylovParams {
            block: 8,
            tol: 1e-11,
            max_dim: 24,
        };
        assert!(
            leading_eigenpairs(a.as_ref(), 99.0, usize::MAX, params)
                .unwrap()
                .is_none()
        );
    }
}
