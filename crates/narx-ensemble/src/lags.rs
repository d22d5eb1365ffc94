//! NARX data: lag structures, series, and the training matrices of Eqs. 2.9 and 5.12-5.13.
//!
//! A series is one path: the exogenous input `u` (terrain height along the path, m) and the
//! output `a` (vertical acceleration of the CoM, m/s^2), sampled at the same points. The
//! NARX row for step `k` (Eqs. 2.7, 2.20, 5.11) is
//!
//! ```text
//! x_k = [u_{k+L-p+1}, ..., u_{k+L},  a_{k-q}, ..., a_{k-1}]    ->    a_k
//! ```
//!
//! oldest first, with `p` exogenous and `q` output lags and a *lead* `L >= 0`. `L = 0` is the
//! dissertation's row (the exogenous window ends at the current step, Eq. 2.20). A lead lets
//! the window reach the ground under the front axle when `u` is sampled under the CoM: the
//! heights ahead along a planned path are known from the map, so the model stays usable for
//! prediction on new paths. Past the end of a series `u` repeats its last value.

use serde::{Deserialize, Serialize};

use crate::error::{NarxError, Result, bad_param};

/// The lag structure of a NARX model: `p` exogenous lags, `q` output lags and the lead `L`
/// of the exogenous window (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Lags {
    /// Exogenous (terrain-height) lags `p >= 1`.
    pub p: usize,
    /// Output (acceleration) lags `q >= 1`.
    pub q: usize,
    /// Steps of the exogenous window ahead of the current step (0: Eq. 2.20's window).
    #[serde(default)]
    pub lead: usize,
}

impl Lags {
    /// `p` and `q` lags with no lead.
    pub fn new(p: usize, q: usize) -> Lags {
        Lags { p, q, lead: 0 }
    }

    /// The same lead with `r` more lags of each kind (Eq. 2.29).
    pub fn plus(self, r: usize) -> Lags {
        Lags {
            p: self.p + r,
            q: self.q + r,
            lead: self.lead,
        }
    }

    /// Length of a row, `p + q`.
    pub fn dim(&self) -> usize {
        self.p + self.q
    }

    /// The first step that has a full row: `max(q, p - 1 - L)`.
    pub fn first_step(&self) -> usize {
        self.q.max((self.p - 1).saturating_sub(self.lead))
    }

    /// Checks `p >= 1` and `q >= 1`.
    pub fn check(&self) -> Result<()> {
        if self.p == 0 {
            return Err(bad_param("lags.p", "needs at least one exogenous lag"));
        }
        if self.q == 0 {
            return Err(bad_param("lags.q", "needs at least one output lag"));
        }
        Ok(())
    }

    /// Writes the row of step `k` into `out` (length `p + q`) from the heights `u` and the
    /// accelerations `a` known before `k` (`a.len() >= k`). Requires `k >= first_step()`.
    #[inline]
    pub fn row_into(&self, u: &[f64], a: &[f64], k: usize, out: &mut [f64]) {
        let last = u.len() - 1;
        let top = k + self.lead;
        let (xu, xa) = out.split_at_mut(self.p);
        for (j, x) in xu.iter_mut().enumerate() {
            // j = 0 is the oldest, u_{top - p + 1}.
            let idx = top + 1 + j - self.p;
            *x = u[idx.min(last)];
        }
        xa.copy_from_slice(&a[k - self.q..k]);
    }
}

/// One path's series: heights `u` and accelerations `a` at the same points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Terrain height along the path (m), the exogenous input.
    pub u: Vec<f64>,
    /// Vertical acceleration of the CoM (m/s^2), the output.
    pub a: Vec<f64>,
}

impl Series {
    /// Checks equal, non-zero lengths and finite values; `name` goes into the message.
    pub fn check(&self, name: &str) -> Result<()> {
        if self.u.len() != self.a.len() {
            return Err(NarxError::InvalidInput(format!(
                "{name}: {} heights but {} accelerations",
                self.u.len(),
                self.a.len()
            )));
        }
        if self.u.is_empty() {
            return Err(NarxError::InvalidInput(format!("{name}: no samples")));
        }
        for (k, (u, a)) in self.u.iter().zip(&self.a).enumerate() {
            if !u.is_finite() || !a.is_finite() {
                return Err(NarxError::InvalidInput(format!(
                    "{name}: sample {k} is not finite (u = {u}, a = {a})"
                )));
            }
        }
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }
}

/// A NARX training matrix (Eq. 2.9 / Eqs. 5.12-5.13): rows `x` (row-major `n x d`),
/// targets `y`, and for each row the series and step it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct NarxData {
    /// Inputs, row-major `n x d`.
    pub x: Vec<f64>,
    /// Targets `a_k`.
    pub y: Vec<f64>,
    /// Rows.
    pub n: usize,
    /// Row length `p + q`.
    pub d: usize,
    /// `(series, step)` of each row.
    pub origin: Vec<(usize, usize)>,
}

impl NarxData {
    /// The matrix of `lags` over `series`, one row per step `k >= start` of each series
    /// (`start` is raised to `lags.first_step()`; a common `start` makes matrices of
    /// different lags share their rows, as DENA-DIFF needs).
    pub fn build(series: &[Series], lags: Lags, start: usize) -> Result<NarxData> {
        lags.check()?;
        for (i, s) in series.iter().enumerate() {
            s.check(&format!("series {i}"))?;
        }
        let start = start.max(lags.first_step());
        let origin: Vec<(usize, usize)> = series
            .iter()
            .enumerate()
            .flat_map(|(i, s)| (start..s.len()).map(move |k| (i, k)))
            .collect();
        if origin.is_empty() {
            return Err(NarxError::InvalidInput(format!(
                "no series is longer than the {start} steps the lags need"
            )));
        }
        Ok(NarxData::rows(series, lags, origin))
    }

    /// The rows of `lags` at the given `(series, step)` origins (each step at least
    /// `lags.first_step()`; callers check).
    pub fn rows(series: &[Series], lags: Lags, origin: Vec<(usize, usize)>) -> NarxData {
        let d = lags.dim();
        let n = origin.len();
        let mut x = vec![0.0; n * d];
        let mut y = Vec::with_capacity(n);
        for (row, &(i, k)) in x.chunks_exact_mut(d).zip(&origin) {
            let s = &series[i];
            lags.row_into(&s.u, &s.a, k, row);
            y.push(s.a[k]);
        }
        NarxData { x, y, n, d, origin }
    }

    /// The rows with the given indices, in that order.
    pub fn subset(&self, idx: &[usize]) -> NarxData {
        let d = self.d;
        let mut x = Vec::with_capacity(idx.len() * d);
        for &i in idx {
            x.extend_from_slice(&self.x[i * d..(i + 1) * d]);
        }
        NarxData {
            x,
            y: idx.iter().map(|&i| self.y[i]).collect(),
            n: idx.len(),
            d,
            origin: idx.iter().map(|&i| self.origin[i]).collect(),
        }
    }
}

/// Root mean square of `a - b`.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n).sqrt()
}

/// Mean absolute value of `a - b`.
pub fn mae(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_follow_eq_2_20_with_and_without_lead() {
        let u: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let a: Vec<f64> = (0..10).map(|k| 100.0 + k as f64).collect();
        let mut row = [0.0; 5];
        Lags::new(3, 2).row_into(&u, &a, 4, &mut row);
        assert_eq!(row, [2.0, 3.0, 4.0, 102.0, 103.0]);
        let lead = Lags {
            p: 3,
            q: 2,
            lead: 2,
        };
        lead.row_into(&u, &a, 4, &mut row);
        assert_eq!(row, [4.0, 5.0, 6.0, 102.0, 103.0]);
        // Past the end the last height repeats.
        lead.row_into(&u, &a, 9, &mut row);
        assert_eq!(row, [9.0, 9.0, 9.0, 107.0, 108.0]);
        assert_eq!(Lags::new(3, 2).first_step(), 2);
        assert_eq!(Lags::new(5, 2).first_step(), 4);
        assert_eq!(lead.first_step(), 2);
    }

    #[test]
    fn the_matrix_has_one_row_per_step_after_the_start() {
        let s = Series {
            u: vec![0.0; 12],
            a: (0..12).map(f64::from).collect(),
        };
        let d = NarxData::build(&[s.clone(), s], Lags::new(2, 3), 5).expect("data");
        assert_eq!((d.n, d.d), (14, 5));
        assert_eq!(d.origin[0], (0, 5));
        assert_eq!(&d.x[2..5], &[2.0, 3.0, 4.0]);
        assert_eq!(d.y[0], 5.0);
    }
}
