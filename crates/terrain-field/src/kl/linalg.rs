//! Dense linear-algebra helpers shared by the random-field modules: correlation matrices,
//! a sequential (hence thread-count independent) symmetric eigensolver, a row-chunked
//! parallel matrix product whose bits do not depend on the number of threads, and a
//! Cholesky factorisation with jitter escalation.

use crate::error::{FieldError, Result};
use crate::kernel::Kernel;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use ormp_core::budget;
use rayon::prelude::*;

/// Rows per task in [`matmul_rows`]; fixed so that the partition (and therefore every
/// floating-point summation order) is the same whatever the number of threads.
const ROW_CHUNK: usize = 128;

/// The faer SIMD-state guard (one copy, in `ormp-core`).
pub(crate) use ormp_core::simd::clear_upper_simd_state;

/// Bytes of a dense eigendecomposition of an `n x n` matrix with [`sym_eigen_desc`],
/// counting the matrix itself: the matrix, the eigenvectors and faer's workspace (about
/// `3 n^2` values), so about `5 n^2` values, plus a few vectors of length `n`. `None` on
/// overflow. This is also the peak of a block-Lanczos solve of the same matrix.
pub(crate) fn dense_evd_bytes(n: usize) -> Option<u64> {
    budget::bytes_for::<f64>(&[n, n, 5])?.checked_add(budget::bytes_for::<f64>(&[n, 8])?)
}

/// A `rows x cols` matrix with entries `f(i, j)`, allocated fallibly: an allocation failure
/// (the memory budget allowed more than the machine has) is an error naming `what`, not an
/// abort.
pub(crate) fn try_mat(
    rows: usize,
    cols: usize,
    what: &str,
    f: impl FnMut(usize, usize) -> f64,
) -> Result<Mat<f64>> {
    let mut m = Mat::<f64>::new();
    m.try_reserve(rows, cols)
        .map_err(|_| FieldError::Numerical {
            what: what.into(),
            message: format!(
                "cannot allocate a {rows} x {cols} matrix ({}): out of memory",
                budget::human_bytes(budget::bytes_for::<f64>(&[rows, cols]))
            ),
        })?;
    m.resize_with(rows, cols, f);
    Ok(m)
}

/// Correlation matrix `rho(d_i, d_j)` of `points` (Eqs. 2.3, 3.7, 3.16).
pub(crate) fn corr_matrix(points: &[[f64; 2]], kernel: &Kernel) -> Result<Mat<f64>> {
    let n = points.len();
    let mut m = try_mat(n, n, "correlation matrix", |_, _| 0.0)?;
    // Every entry is computed independently, so the parallel fill is deterministic.
    m.as_mut()
        .par_col_iter_mut()
        .enumerate()
        .for_each(|(j, mut col)| {
            let pj = points[j];
            for (i, p) in points.iter().enumerate() {
                col[i] = kernel.corr(p[0] - pj[0], p[1] - pj[1]);
            }
        });
    Ok(m)
}

/// Cross-correlation matrix `rho(a_i, b_j)`, of size `a.len() x b.len()`.
pub(crate) fn cross_corr(a: &[[f64; 2]], b: &[[f64; 2]], kernel: &Kernel) -> Result<Mat<f64>> {
    let mut m = try_mat(a.len(), b.len(), "cross-correlation matrix", |_, _| 0.0)?;
    m.as_mut()
        .par_col_iter_mut()
        .enumerate()
        .for_each(|(j, mut col)| {
            let pj = b[j];
            for (i, p) in a.iter().enumerate() {
                col[i] = kernel.corr(p[0] - pj[0], p[1] - pj[1]);
            }
        });
    Ok(m)
}

/// Full eigendecomposition of the symmetric matrix `a` (lower triangle read), eigenvalues in
/// **descending** order with matching eigenvector columns. Runs sequentially so that the
/// result does not depend on the rayon pool.
pub(crate) fn sym_eigen_desc(a: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = a.nrows();
    let what = "self-adjoint eigendecomposition";
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = try_mat(n, n, what, |_, _| 0.0)?;
    let par = Par::Seq;
    let req = faer::linalg::evd::self_adjoint_evd_scratch::<f64>(
        n,
        faer::linalg::evd::ComputeEigenvectors::Yes,
        par,
        Default::default(),
    );
    let mut buf = MemBuffer::try_new(req).map_err(|_| FieldError::Numerical {
        what: what.into(),
        message: format!(
            "cannot allocate {} of workspace for a matrix of size {n}: out of memory",
            budget::human_bytes(Some(req.size_bytes() as u64))
        ),
    })?;
    let res = faer::linalg::evd::self_adjoint_evd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    clear_upper_simd_state();
    drop(buf);
    res.map_err(|e| FieldError::Numerical {
        what: what.into(),
        message: format!("{e:?} (matrix of size {n})"),
    })?;
    // faer returns ascending eigenvalues; reverse both (the vectors in place: no copy).
    let values: Vec<f64> = (0..n).rev().map(|i| s[i]).collect();
    for j in 0..n / 2 {
        for i in 0..n {
            let t = u[(i, j)];
            u[(i, j)] = u[(i, n - 1 - j)];
            u[(i, n - 1 - j)] = t;
        }
    }
    Ok((values, u))
}

/// `dst = lhs * rhs`, parallel over fixed chunks of [`ROW_CHUNK`] rows of `dst`; each chunk
/// is a sequential faer product, so the bits do not depend on the number of threads.
pub(crate) fn matmul_rows(dst: MatMut<'_, f64>, lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) {
    debug_assert_eq!(dst.nrows(), lhs.nrows());
    dst.par_row_chunks_mut(ROW_CHUNK)
        .enumerate()
        .for_each(|(c, d)| {
            let r0 = c * ROW_CHUNK;
            let rows = d.nrows();
            matmul(d, Accum::Replace, lhs.subrows(r0, rows), rhs, 1.0, Par::Seq);
            clear_upper_simd_state();
        });
}

/// How the diagonal jitter of a Cholesky factorisation escalates (used by
/// [`crate::conditional`]): start at `start_rel * mean(diag)` and multiply by `factor` until
/// `max_rel * mean(diag)` has been tried.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jitter {
    /// First jitter tried, relative to the mean diagonal (default `1e-12`). A first attempt
    /// with no jitter at all is always made.
    pub start_rel: f64,
    /// Largest jitter tried, relative to the mean diagonal (default `1e-6`).
    pub max_rel: f64,
    /// Growth factor between attempts (default `10`).
    pub factor: f64,
}

impl Default for Jitter {
    fn default() -> Self {
        Jitter {
            start_rel: 1e-12,
            max_rel: 1e-6,
            factor: 10.0,
        }
    }
}

impl Jitter {
    /// Checks `0 < start_rel <= max_rel`, `factor > 1`, all finite; errors name the field.
    pub fn check(&self) -> Result<()> {
        if !(self.start_rel.is_finite() && self.start_rel > 0.0) {
            return Err(FieldError::invalid(
                "jitter.start_rel",
                self.start_rel,
                "must be positive and finite",
            ));
        }
        if !(self.max_rel.is_finite() && self.max_rel >= self.start_rel) {
            return Err(FieldError::invalid(
                "jitter.max_rel",
                self.max_rel,
                "must be finite and >= start_rel",
            ));
        }
        if !(self.factor.is_finite() && self.factor > 1.0) {
            return Err(FieldError::invalid(
                "jitter.factor",
                self.factor,
                "must be finite and > 1",
            ));
        }
        Ok(())
    }
}

/// Lower Cholesky factor of the symmetric matrix `a` (lower triangle read), retrying with
/// escalating diagonal jitter. `scale` sets the reference for the relative jitter (pass the
/// mean diagonal of `a`, or of a related prior matrix when `a`'s own diagonal may vanish).
/// Returns the factor and the absolute jitter that was added (0 when none was needed).
pub(crate) fn cholesky_jitter(
    a: MatRef<'_, f64>,
    scale: f64,
    jitter: &Jitter,
) -> Result<(Mat<f64>, f64)> {
    let n = a.nrows();
    if n == 0 {
        return Ok((Mat::zeros(0, 0), 0.0));
    }
    let scale = if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        1.0
    };
    let mut eps = 0.0;
    let mut next = jitter.start_rel * scale;
    let max = jitter.max_rel * scale;
    loop {
        if let Some(l) = try_cholesky(a, eps)? {
            return Ok((l, eps));
        }
        if eps >= max * (1.0 - 1e-12) {
            return Err(FieldError::NotPositiveDefinite {
                size: n,
                jitter: eps,
            });
        }
        eps = next.min(max);
        next *= jitter.factor;
    }
}

/// Sequential (thread-count independent) lower Cholesky factor of `a + eps I`, or `None`
/// when a pivot is not positive; an error when the memory cannot be allocated.
fn try_cholesky(a: MatRef<'_, f64>, eps: f64) -> Result<Option<Mat<f64>>> {
    let n = a.nrows();
    let mut l = try_mat(n, n, "Cholesky factorisation", |i, j| {
        if i >= j {
            a[(i, j)] + if i == j { eps } else { 0.0 }
        } else {
            0.0
        }
    })?;
    let par = Par::Seq;
    let req = faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
        n,
        par,
        Default::default(),
    );
    let mut buf = MemBuffer::try_new(req).map_err(|_| FieldError::Numerical {
        what: "Cholesky factorisation".into(),
        message: format!("cannot allocate the workspace for a matrix of size {n}: out of memory"),
    })?;
    let res = faer::linalg::cholesky::llt::factor::cholesky_in_place(
        l.as_mut(),
        Default::default(),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    clear_upper_simd_state();
    if res.is_err() {
        return Ok(None);
    }
    // Only the lower triangle is the factor; clear anything above it.
    for j in 1..n {
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    Ok((0..n)
        .all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0)
        .then_some(l))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;

    #[test]
    fn eigen_desc_reconstructs() {
        let pts: Vec<[f64; 2]> = (0..30)
            .map(|i| [(i % 6) as f64 * 0.7, (i / 6) as f64 * 1.1])
            .collect();
        let k = Kernel::Matern52 { lx: 1.5, ly: 2.0 };
        let a = corr_matrix(&pts, &k).unwrap();
        let (w, u) = sym_eigen_desc(a.as_ref()).unwrap();
        assert!(w.windows(2).all(|p| p[0] >= p[1]));
        let rec =
            &u * faer::Mat::from_fn(30, 30, |i, j| if i == j { w[i] } else { 0.0 }) * u.transpose();
        let err = (&rec - &a).norm_max();
        assert!(err < 1e-12, "{err}");
    }

    #[test]
    fn matmul_rows_matches_faer() {
        let a = Mat::from_fn(300, 40, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let b = Mat::from_fn(40, 9, |i, j| ((i + 2 * j) % 5) as f64 * 0.5);
        let mut c = Mat::zeros(300, 9);
        matmul_rows(c.as_mut(), a.as_ref(), b.as_ref());
        assert!((&c - &a * &b).norm_max() < 1e-12);
    }

    #[test]
    fn cholesky_jitter_escalates_then_fails() {
        // Exactly singular (rank one): needs jitter.
        let a = Mat::from_fn(3, 3, |_, _| 1.0);
        let (l, eps) = cholesky_jitter(a.as_ref(), 1.0, &Jitter::default()).unwrap();
        assert!(eps > 0.0 && eps <= 1e-6);
        assert!((&l * l.transpose() - &a).norm_max() <= 2.0 * eps);
        // Indefinite: no small jitter helps.
        let b = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 2.0 });
        match cholesky_jitter(b.as_ref(), 1.0, &Jitter::default()) {
            Err(FieldError::NotPositiveDefinite { size, jitter }) => {
                assert_eq!(size, 2);
                assert!((jitter - 1e-6).abs() < 1e-18);
            }
            other => panic!("{other:?}"),
        }
    }
}
