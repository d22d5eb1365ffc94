//! Adding one training point at fixed hyperparameters without refactorising (the active
//! learning step of AK-MCS, Eqs. 4.12 and 5.8): the Cholesky factor grows by one row,
//! `l = L^-1 r`, `d = sqrt(1 + lambda + jitter - l^T l)`, and the whitened trend and targets by
//! one entry each; `beta`, `sigma^2` and `alpha` are then recomputed in `O(n^2)`.

use super::Gp;
use crate::error::{GpError, Result};
use crate::linalg::{self, Gls, Scratch};
use crate::simd;

/// Relative size of the new Cholesky pivot `d^2 / (1 + lambda + jitter)` below which
/// [`Gp::add_point`] refactorises from scratch instead (the new point is then numerically a
/// duplicate of the span of the old ones, and the one-row update would lose accuracy).
const MIN_PIVOT_REL: f64 = 1e-10;

/// How [`Gp::add_point`] incorporated the point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AddOutcome {
    /// By the one-row extension of the Cholesky factor (`O(n^2)`).
    Incremental,
    /// By a full refactorisation (`O(n^3)`), because the new pivot was too small; `jitter`
    /// is the model's jitter afterwards.
    Refactorised {
        /// Diagonal jitter of the refactorised model.
        jitter: f64,
    },
}

impl Gp {
    /// Adds the raw training point `(x, y)` (`x` of length `d`) keeping the hyperparameters
    /// and the input/output scalings fixed; the result equals
    /// [`Gp::from_hyperparameters`] on the enlarged data to rounding.
    pub fn add_point(&mut self, x: &[f64], y: f64) -> Result<AddOutcome> {
        let (n, d) = (self.n, self.d);
        super::validate::check_points(x, 1, d)?;
        if !y.is_finite() {
            return Err(GpError::NonFinite {
                what: "y",
                row: n,
                col: 0,
                value: y,
            });
        }
        let hyp = &self.hyper;
        let p = hyp.trend.n_coeffs(d);
        let mut u = vec![0.0; d];
        hyp.input_scaler.apply(x, &mut u);
        let q: Vec<f64> = u.iter().zip(&hyp.lengths).map(|(u, l)| u / l).collect();
        let mut lvec = vec![0.0; n];
        simd::corr_col(hyp.kernel, &self.zt, n, &q, 0, &mut lvec);
        linalg::solve_lower_vec(self.l.as_ref(), &mut lvec);
        let diag = 1.0 + hyp.noise + self.jitter;
        let d2 = diag - simd::dot(&lvec, &lvec);
        let ys = (y - hyp.output_scaler.mean) / hyp.output_scaler.std;
        let mut f_new = vec![0.0; p];
        hyp.trend.basis(&u, &mut f_new);

        // Everything fallible happens before the model is touched, so an error leaves it
        // as it was.
        let m = n + 1;
        let relayout = |old: &[f64], extra: &[f64]| -> Vec<f64> {
            let mut v = vec![0.0; m * d];
            for k in 0..d {
                v[k * m..k * m + n].copy_from_slice(&old[k * n..(k + 1) * n]);
                v[k * m + n] = extra[k];
            }
            v
        };
        let u_all = relayout(&self.ts.u, &u);
        let zt_all = relayout(&self.zt, &q);
        let mut f_all = self.ts.f.clone();
        f_all.resize_with(m, p, |_, a| f_new[a]);
        let mut ys_all = self.ts.ys.clone();
        ys_all.push(ys);

        let outcome = if d2 > MIN_PIVOT_REL * diag {
            // One more row of Ft = L^-1 F and entry of yt = L^-1 y, by forward substitution;
            // G = Ft^T Ft and c = Ft^T yt gain one rank-one term each.
            let gls = &self.gls;
            let dnew = d2.sqrt();
            let ft_row: Vec<f64> = (0..p)
                .map(|a| (f_new[a] - simd::dot(&lvec, linalg::col(&gls.ft, a))) / dnew)
                .collect();
            let yt_new = (ys - simd::dot(&lvec, &gls.yt)) / dnew;
            let mut g = vec![0.0; p * p];
            let mut c = vec![0.0; p];
            for a in 0..p {
                let fa = linalg::col(&gls.ft, a);
                for b in 0..=a {
                    g[a * p + b] = simd::dot(fa, linalg::col(&gls.ft, b)) + ft_row[a] * ft_row[b];
                }
                c[a] = simd::dot(fa, &gls.yt) + ft_row[a] * yt_new;
            }
            let lg = linalg::small_cholesky(&g, p).ok_or(GpError::SingularTrend { p })?;
            let cap = m.next_power_of_two();
            self.l.reserve(cap, cap);
            self.l.resize_with(m, m, |i, j| {
                if i == n && j < n {
                    lvec[j]
                } else if i == n && j == n {
                    dnew
                } else {
                    0.0
                }
            });
            let gls = &mut self.gls;
            gls.ft.resize_with(m, p, |_, a| ft_row[a]);
            gls.yt.push(yt_new);
            gls.lg = lg;
            gls.c = c;
            gls.finish(self.l.as_ref());
            AddOutcome::Incremental
        } else {
            let mut l = faer::Mat::zeros(m, m);
            let jitter = linalg::factor_with_jitter(
                hyp.kernel,
                &zt_all,
                m,
                d,
                hyp.noise,
                self.jitter,
                &mut l,
                &mut Scratch::new(),
            )?;
            self.gls = Gls::compute(l.as_ref(), f_all.as_ref(), &ys_all)?;
            self.l = l;
            self.lineage = super::whitened::Lineage::fresh();
            self.jitter = jitter;
            AddOutcome::Refactorised { jitter }
        };
        self.x.extend_from_slice(x);
        self.y.push(y);
        self.ts.u = u_all;
        self.zt = zt_all;
        self.ts.f = f_all;
        self.ts.ys = ys_all;
        self.ts.n = m;
        self.n = m;
        Ok(outcome)
    }
}
