//! Small dense linear algebra for the mixture: `d` is at most a few tens, so plain Cholesky
//! on packed triangles is all that is needed.
//!
//! Two packings of a `d x d` triangle are used:
//! - *row-packed lower*: entry `(i, j)`, `j <= i`, at `i (i + 1) / 2 + j` (sufficient
//!   statistics and Cholesky factors);
//! - *column-packed lower*: column `j` holds rows `j..d` contiguously, starting at
//!   [`col_start`]`(d, j)` — the inverse Cholesky factor in this layout turns the quadratic
//!   form of the E step into contiguous `axpy` updates.

/// Length of a packed `d x d` triangle.
pub(crate) fn tri_len(d: usize) -> usize {
    d * (d + 1) / 2
}

/// Start of row `i` in the row-packed lower triangle.
#[inline]
pub(crate) fn row_start(i: usize) -> usize {
    i * (i + 1) / 2
}

/// Start of column `j` in the column-packed lower triangle of a `d x d` matrix.
#[inline]
pub(crate) fn col_start(d: usize, j: usize) -> usize {
    j * d - j * j.saturating_sub(1) / 2
}

/// The Cholesky factor `L` (row-packed lower, `A = L Lᵀ`) of the symmetric `d x d`
/// row-major `a` (only its lower triangle is read), or `None` when `a` is not positive
/// definite (a pivot that is not a positive finite number).
pub(crate) fn cholesky(a: &[f64], d: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; tri_len(d)];
    for i in 0..d {
        let ri = row_start(i);
        for j in 0..=i {
            let rj = row_start(j);
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[ri + p] * l[rj + p];
            }
            if i == j {
                if !(s > 0.0) || !s.is_finite() {
                    return None;
                }
                l[ri + i] = s.sqrt();
            } else {
                l[ri + j] = s / l[rj + j];
            }
        }
    }
    Some(l)
}

/// `L⁻¹` of the row-packed lower factor `l`, written column-packed into `out` (length
/// [`tri_len`]`(d)`).
pub(crate) fn invert_lower_col_packed(l: &[f64], d: usize, out: &mut [f64]) {
    // Column j of L⁻¹ solves L x = e_j; x_i = 0 for i < j.
    let mut x = vec![0.0; d];
    for j in 0..d {
        x.fill(0.0);
        for i in j..d {
            let ri = row_start(i);
            let mut s = if i == j { 1.0 } else { 0.0 };
            for p in j..i {
                s -= l[ri + p] * x[p];
            }
            x[i] = s / l[ri + i];
        }
        let c = col_start(d, j);
        out[c..c + d - j].copy_from_slice(&x[j..d]);
    }
}

/// `Σ ln L_ii` of a row-packed lower factor (half the log-determinant of `L Lᵀ`).
pub(crate) fn half_log_det(l: &[f64], d: usize) -> f64 {
    (0..d).map(|i| l[row_start(i) + i].ln()).sum()
}

/// `‖L⁻¹ v‖²` where `linv` is column-packed and `v_j = x_j - m_j`, accumulating
/// `y = L⁻¹ v` in `y` (length at least `d`). Cost `d (d + 1) / 2` multiply-adds.
#[inline]
pub(crate) fn mahalanobis_sq(linv: &[f64], x: &[f64], m: &[f64], y: &mut [f64]) -> f64 {
    let d = x.len();
    let y = &mut y[..d];
    y.fill(0.0);
    let mut off = 0;
    for j in 0..d {
        let vj = x[j] - m[j];
        let len = d - j;
        let col = &linv[off..off + len];
        for (yi, &c) in y[j..].iter_mut().zip(col) {
            *yi += vj * c;
        }
        off += len;
    }
    sum_sq(y)
}

/// `Σ v_i²` with four independent partial sums.
#[inline]
fn sum_sq(v: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        acc[0] += c[0] * c[0];
        acc[1] += c[1] * c[1];
        acc[2] += c[2] * c[2];
        acc[3] += c[3] * c[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for &r in chunks.remainder() {
        s += r * r;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(d: usize) -> Vec<f64> {
        let mut a = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                a[i * d + j] =
                    1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { d as f64 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_reconstructs_and_inverse_solves() {
        for d in [1, 2, 5, 9] {
            let a = spd(d);
            let l = cholesky(&a, d).expect("spd");
            for i in 0..d {
                for j in 0..=i {
                    let s: f64 = (0..=j)
                        .map(|p| l[row_start(i) + p] * l[row_start(j) + p])
                        .sum();
                    assert!((s - a[i * d + j]).abs() < 1e-12);
                }
            }
            let mut linv = vec![0.0; tri_len(d)];
            invert_lower_col_packed(&l, d, &mut linv);
            // (L⁻¹ L)_ij = δ_ij.
            for i in 0..d {
                for j in 0..=i {
                    let s: f64 = (j..=i)
                        .map(|p| linv[col_start(d, p) + (i - p)] * l[row_start(p) + j])
                        .sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((s - want).abs() < 1e-12, "d {d} ({i}, {j}) {s}");
                }
            }
            // x' A⁻¹ x through the factor.
            let x: Vec<f64> = (0..d).map(|i| (i as f64 * 0.7).sin()).collect();
            let zero = vec![0.0; d];
            let mut y = vec![0.0; d];
            let q = mahalanobis_sq(&linv, &x, &zero, &mut y);
            // A (A⁻¹ x) = x: solve with L then Lᵀ.
            let mut z = y.clone();
            for i in (0..d).rev() {
                let mut s = z[i];
                for p in i + 1..d {
                    s -= l[row_start(p) + i] * z[p];
                }
                z[i] = s / l[row_start(i) + i];
            }
            let q2: f64 = x.iter().zip(&z).map(|(a, b)| a * b).sum();
            assert!((q - q2).abs() < 1e-12 * q.max(1.0));
        }
    }

    #[test]
    fn not_positive_definite_is_none() {
        assert!(cholesky(&[1.0, 2.0, 2.0, 1.0], 2).is_none());
        assert!(cholesky(&[f64::NAN], 1).is_none());
        assert!(cholesky(&[0.0], 1).is_none());
    }
}
