//! Column-wise z-score standardisation, fitted on training rows and stored in the models.

use serde::{Deserialize, Serialize};

/// Per-column `z = (x - mean) / scale`, `scale` the population standard deviation of the
/// column, or 1 for a (numerically) constant column so that it maps to 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Column means.
    pub mean: Vec<f64>,
    /// Column scales (positive and finite).
    pub scale: Vec<f64>,
}

impl Standardizer {
    /// Fit on the rows `rows` of the row-major matrix `x` with `d` columns (two passes, in
    /// row order). With no rows, means 0 and scales 1.
    pub fn fit(x: &[f64], d: usize, rows: &[usize]) -> Standardizer {
        let mut mean = vec![0.0; d];
        let mut scale = vec![1.0; d];
        if rows.is_empty() {
            return Standardizer { mean, scale };
        }
        let n = rows.len() as f64;
        for &r in rows {
            for (m, &v) in mean.iter_mut().zip(&x[r * d..(r + 1) * d]) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; d];
        for &r in rows {
            for ((s, &v), &m) in var.iter_mut().zip(&x[r * d..(r + 1) * d]).zip(&mean) {
                *s += (v - m) * (v - m);
            }
        }
        for ((s, v), m) in scale.iter_mut().zip(&var).zip(&mean) {
            let sd = (v / n).sqrt();
            // A constant column has sd of a few ulps of its mean (rounding of the mean).
            if sd > 1e-12 * m.abs() && sd > 1e-300 && sd.is_finite() {
                *s = sd;
            }
        }
        Standardizer { mean, scale }
    }

    /// Columns.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// `out[j] = (row[j] - mean[j]) / scale[j]` for `j < min(len)`.
    #[inline]
    pub fn apply(&self, row: &[f64], out: &mut [f64]) {
        for (((o, &v), &m), &s) in out.iter_mut().zip(row).zip(&self.mean).zip(&self.scale) {
            *o = (v - m) / s;
        }
    }

    /// Standardise column 0 of a value.
    #[inline]
    pub fn apply1(&self, v: f64) -> f64 {
        (v - self.mean[0]) / self.scale[0]
    }

    /// Back to original units, column 0: `z * scale + mean`.
    #[inline]
    pub fn invert1(&self, z: f64) -> f64 {
        z * self.scale[0] + self.mean[0]
    }

    /// Every row of the row-major `x` (`d` columns) standardised, as a new matrix.
    pub fn apply_all(&self, x: &[f64]) -> Vec<f64> {
        let d = self.dim().max(1);
        let mut out = vec![0.0; x.len()];
        for (o, r) in out.chunks_exact_mut(d).zip(x.chunks_exact(d)) {
            self.apply(r, o);
        }
        out
    }

    /// `Err` text when the standardiser is malformed (for models read from files).
    pub(crate) fn validate(&self, what: &str, d: usize) -> Result<(), String> {
        if self.mean.len() != d || self.scale.len() != d {
            return Err(format!(
                "{what}: {} means and {} scales for {d} columns",
                self.mean.len(),
                self.scale.len()
            ));
        }
        if self.mean.iter().any(|m| !m.is_finite())
            || self.scale.iter().any(|s| !(*s > 0.0 && s.is_finite()))
        {
            return Err(format!(
                "{what}: means must be finite and scales finite and > 0"
            ));
        }
        Ok(())
    }
}
