//! The linear ARX model of Eq. 2.6, `a_k = c_0 + sum_j b_j u_j + sum_j c_j a_j` over a row's
//! lags, fitted by least squares with Householder QR (no normal equations: lagged columns of
//! a smooth input are nearly collinear, and `X^T X` would square their condition number).

use serde::{Deserialize, Serialize};

use crate::error::{NarxError, Result};

/// A fitted linear ARX model: intercept and one coefficient per row entry (Eq. 2.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// Intercept `c_0`.
    pub intercept: f64,
    /// Coefficients in row order (`p` exogenous, then `q` output lags).
    pub coefficients: Vec<f64>,
}

impl Linear {
    /// Least squares on `n` rows of `x` (row-major `n x d`) against `y`.
    pub fn fit(x: &[f64], n: usize, d: usize, y: &[f64]) -> Result<Linear> {
        let m = d + 1;
        if n < m {
            return Err(NarxError::InvalidInput(format!(
                "a linear ARX model of {d} inputs needs at least {m} rows, {n} given"
            )));
        }
        // Column-major design matrix with the intercept column first.
        let mut a = vec![0.0; n * m];
        a[..n].fill(1.0);
        for (i, row) in x.chunks_exact(d).enumerate() {
            for (j, v) in row.iter().enumerate() {
                a[(j + 1) * n + i] = *v;
            }
        }
        let mut b = y.to_vec();
        householder_solve(&mut a, n, m, &mut b)?;
        Ok(Linear {
            intercept: b[0],
            coefficients: b[1..m].to_vec(),
        })
    }

    /// The prediction at one row.
    #[inline]
    pub fn predict(&self, row: &[f64]) -> f64 {
        self.intercept
            + self
                .coefficients
                .iter()
                .zip(row)
                .map(|(c, x)| c * x)
                .sum::<f64>()
    }
}

/// Solves `min ||A z - b||` in place: `a` is column-major `n x m` (destroyed), `b` holds the
/// solution in its first `m` entries.
fn householder_solve(a: &mut [f64], n: usize, m: usize, b: &mut [f64]) -> Result<()> {
    let mut diag = vec![0.0; m];
    let original: Vec<f64> = (0..m)
        .map(|j| {
            a[j * n..(j + 1) * n]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    for j in 0..m {
        let (left, right) = a.split_at_mut((j + 1) * n);
        let col = &mut left[j * n..];
        let norm = col[j..].iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 1e-10 * original[j]) {
            return Err(NarxError::Numerical(format!(
                "the design matrix is rank deficient at column {j} (a constant or repeated input?)"
            )));
        }
        let alpha = if col[j] > 0.0 { -norm } else { norm };
        col[j] -= alpha;
        let vnorm2 = col[j..].iter().map(|v| v * v).sum::<f64>();
        diag[j] = alpha;
        // Apply H = I - 2 v v^T / (v^T v) to the remaining columns and to b.
        for k in 0..(m - j - 1) {
            let other = &mut right[k * n..(k + 1) * n];
            let dot: f64 = col[j..].iter().zip(&other[j..]).map(|(v, o)| v * o).sum();
            let f = 2.0 * dot / vnorm2;
            for (o, v) in other[j..].iter_mut().zip(&col[j..]) {
                *o -= f * v;
            }
        }
        let dot: f64 = col[j..].iter().zip(&b[j..]).map(|(v, o)| v * o).sum();
        let f = 2.0 * dot / vnorm2;
        for (o, v) in b[j..].iter_mut().zip(&col[j..]) {
            *o -= f * v;
        }
    }
    // Back substitution with R (diagonal in `diag`, above it in `a`).
    for j in (0..m).rev() {
        let mut s = b[j];
        for k in j + 1..m {
            s -= a[k * n + j] * b[k];
        }
        b[j] = s / diag[j];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_linear_relation_is_recovered() {
        let n = 50;
        let x: Vec<f64> = (0..n * 2).map(|k| ((k * 37 % 11) as f64).sin()).collect();
        let y: Vec<f64> = x.chunks(2).map(|r| 0.5 - 2.0 * r[0] + 3.0 * r[1]).collect();
        let m = Linear::fit(&x, n, 2, &y).expect("fit");
        assert!((m.intercept - 0.5).abs() < 1e-12);
        assert!((m.coefficients[0] + 2.0).abs() < 1e-12 && (m.coefficients[1] - 3.0).abs() < 1e-12);
        // A repeated column is rank deficient.
        let x2: Vec<f64> = (0..n).flat_map(|k| [k as f64, k as f64]).collect();
        assert!(Linear::fit(&x2, n, 2, &y).is_err());
    }
}
