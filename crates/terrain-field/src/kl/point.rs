//! A separable KL expansion over a rectangle that can be evaluated at any point, not only
//! at grid cells (Eqs. 5.5-5.6): the planners of Ch. 5 need every Monte Carlo sample's
//! height and soil fields at points a tree search invents, and the same sample must see the
//! same field on every branch of the tree.
//!
//! For a separable kernel the correlation matrix of a regular grid is `Cy (x) Cx`, so its
//! eigenvectors are products `vy_i (x) vx_j` of the 1-D ones with eigenvalues
//! `lambda_i^y lambda_j^x` ([`super::KlExpansion::on_grid`]). Term `k = (i, j)` of the
//! expansion at a grid node `(c, r)` is `sqrt(lambda_k) vx_j(c) vy_i(r)`. Between nodes each
//! 1-D eigenvector is interpolated linearly, so a term at `(x, y)` costs two 1-D
//! interpolations and a product, and a realization at a point costs one dot product with the
//! sample's coefficients `xi`. The 1-D eigenvectors of a smooth kernel on nodes much closer
//! than its length are smooth; at full energy the expansion between nodes is the bilinear
//! blend of the neighbouring nodes' values, so it loses variance: at the middle of an edge
//! `(1 - rho(h)) / 2 ~ (h / l)^2 / 2` (`1.4e-4` for 0.5 m nodes and a 30 m length, `5.6e-4`
//! for 1 m nodes). Choose the node spacing by that.

use super::kron::{eigen_1d, select_pairs};
use super::{KlOptions, check_grid};
use crate::error::{FieldError, Result};
use crate::kernel::Kernel;

/// A truncated separable KL expansion over an `nx x ny` node rectangle with origin
/// `origin` and node spacing `spacing`, evaluable at any point (module docs).
#[derive(Debug, Clone)]
pub struct PointKl {
    origin: [f64; 2],
    spacing: f64,
    nx: usize,
    ny: usize,
    /// `nx x kx`, node-major: `ux[c * kx + j]`.
    ux: Vec<f64>,
    kx: usize,
    /// `ny x ky`, node-major.
    uy: Vec<f64>,
    ky: usize,
    /// Retained terms `(iy, jx)` in descending eigenvalue order.
    pairs: Vec<(usize, usize)>,
    /// `sqrt(lambda_k)` of each retained term.
    scale: Vec<f64>,
    energy: f64,
}

impl PointKl {
    /// The expansion of `kernel` (which must be separable: squared exponential or separable
    /// exponential) on `nx x ny` nodes from `origin` at `spacing`, truncated at `opts.energy`
    /// of the trace (and `opts.max_terms`).
    pub fn new(
        origin: [f64; 2],
        nx: usize,
        ny: usize,
        spacing: f64,
        kernel: &Kernel,
        opts: &KlOptions,
    ) -> Result<Self> {
        check_grid(nx, ny, spacing)?;
        kernel.check()?;
        opts.check()?;
        if !origin.iter().all(|v| v.is_finite()) {
            return Err(FieldError::invalid(
                "origin",
                format!("({}, {})", origin[0], origin[1]),
                "must be finite",
            ));
        }
        let Some((kx1, ky1)) = kernel.factors() else {
            return Err(FieldError::invalid(
                "kernel",
                format!("{kernel:?}"),
                "a point-evaluable KL expansion needs a separable kernel (squared exponential \
                 or separable exponential)",
            ));
        };
        let ex = eigen_1d(nx, spacing, &kx1, "x")?;
        let ey = eigen_1d(ny, spacing, &ky1, "y")?;
        let trace = (nx * ny) as f64;
        let (pairs, kept) = select_pairs(
            &ex.values,
            &ey.values,
            opts.energy,
            trace,
            opts.max_terms.unwrap_or(usize::MAX),
        );
        let scale = pairs
            .iter()
            .map(|&(i, j)| (ey.values[i] * ex.values[j]).sqrt())
            .collect();
        let node_major = |m: &faer::Mat<f64>| -> Vec<f64> {
            let (n, k) = (m.nrows(), m.ncols());
            let mut v = vec![0.0; n * k];
            for c in 0..n {
                for j in 0..k {
                    v[c * k + j] = m[(c, j)];
                }
            }
            v
        };
        Ok(PointKl {
            origin,
            spacing,
            nx,
            ny,
            ux: node_major(&ex.vectors),
            kx: ex.values.len(),
            uy: node_major(&ey.vectors),
            ky: ey.values.len(),
            pairs,
            scale,
            energy: kept / trace,
        })
    }

    /// Number of retained terms (the length of a sample's coefficients).
    pub fn n_terms(&self) -> usize {
        self.pairs.len()
    }

    /// Retained fraction of the grid's trace.
    pub fn energy_fraction(&self) -> f64 {
        self.energy
    }

    /// `[xmin, ymin, xmax, ymax]` of the node rectangle.
    pub fn bounds(&self) -> [f64; 4] {
        [
            self.origin[0],
            self.origin[1],
            self.origin[0] + (self.nx - 1) as f64 * self.spacing,
            self.origin[1] + (self.ny - 1) as f64 * self.spacing,
        ]
    }

    /// Writes `sqrt(lambda_k) eta_k(p)` for every retained term `k` into `out` (length
    /// [`PointKl::n_terms`]); `scratch` holds the interpolated 1-D modes (resized as
    /// needed). A point outside the rectangle takes the value at the nearest edge.
    pub fn terms_at(&self, p: [f64; 2], out: &mut [f64], scratch: &mut Vec<f64>) {
        scratch.resize(self.kx + self.ky, 0.0);
        let (sx, sy) = scratch.split_at_mut(self.kx);
        interpolate(
            &self.ux,
            self.kx,
            self.nx,
            (p[0] - self.origin[0]) / self.spacing,
            sx,
        );
        interpolate(
            &self.uy,
            self.ky,
            self.ny,
            (p[1] - self.origin[1]) / self.spacing,
            sy,
        );
        for ((o, &(i, j)), &s) in out.iter_mut().zip(&self.pairs).zip(&self.scale) {
            *o = s * sx[j] * sy[i];
        }
    }
}

/// The `k` modes of a node-major table at fractional node index `t` (clamped to the nodes).
fn interpolate(table: &[f64], k: usize, n: usize, t: f64, out: &mut [f64]) {
    let t = if t.is_finite() {
        t.clamp(0.0, (n - 1) as f64)
    } else {
        0.0
    };
    let i0 = (t.floor() as usize).min(n.saturating_sub(2));
    let w = if n > 1 { t - i0 as f64 } else { 0.0 };
    let a = &table[i0 * k..(i0 + 1) * k];
    if n > 1 {
        let b = &table[(i0 + 1) * k..(i0 + 2) * k];
        for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
            *o = x + w * (y - x);
        }
    } else {
        out.copy_from_slice(a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cov(kl: &PointKl, a: [f64; 2], b: [f64; 2]) -> f64 {
        let m = kl.n_terms();
        let (mut ta, mut tb, mut s) = (vec![0.0; m], vec![0.0; m], Vec::new());
        kl.terms_at(a, &mut ta, &mut s);
        kl.terms_at(b, &mut tb, &mut s);
        ta.iter().zip(&tb).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn nodes_reproduce_the_kernel_and_midpoints_lose_little_variance() {
        let k = Kernel::SquaredExponential { lx: 30.0, ly: 20.0 };
        let opts = KlOptions::with_energy(1.0);
        let kl = PointKl::new([10.0, -5.0], 41, 31, 2.0, &k, &opts).expect("kl");
        assert!((kl.energy_fraction() - 1.0).abs() < 1e-9);
        // At nodes the full expansion is the correlation matrix.
        for (a, b) in [
            ([10.0, -5.0], [10.0, -5.0]),
            ([30.0, 15.0], [44.0, 1.0]),
            ([90.0, 55.0], [10.0, -5.0]),
        ] {
            let want = k.corr(a[0] - b[0], a[1] - b[1]);
            let got = cov(&kl, a, b);
            assert!((got - want).abs() < 1e-9, "{a:?} {b:?}: {got} vs {want}");
        }
        // Between nodes the expansion is the bilinear blend of the four corner nodes', so at
        // a cell centre its variance is exactly (1 + rho_x(h)) (1 + rho_y(h)) / 4 and its
        // covariance with a node the mean of the corners' correlations with it.
        let mid = [31.0, 16.0];
        let v = cov(&kl, mid, mid);
        let want = 0.25 * (1.0 + k.corr(2.0, 0.0)) * (1.0 + k.corr(0.0, 2.0));
        assert!((v - want).abs() < 1e-9, "midpoint variance {v} vs {want}");
        assert!(1.0 - v < 7.3e-3, "loss {}", 1.0 - v);
        let b = [46.0, 3.0];
        let corners = [[30.0, 15.0], [32.0, 15.0], [30.0, 17.0], [32.0, 17.0]];
        let want: f64 = corners
            .iter()
            .map(|c| 0.25 * k.corr(c[0] - b[0], c[1] - b[1]))
            .sum();
        let c = cov(&kl, mid, b);
        assert!((c - want).abs() < 1e-9, "midpoint covariance {c} vs {want}");
    }

    #[test]
    fn truncation_keeps_the_requested_energy_and_needs_a_separable_kernel() {
        let k = Kernel::SquaredExponential { lx: 30.0, ly: 30.0 };
        let kl =
            PointKl::new([0.0, 0.0], 101, 101, 2.0, &k, &KlOptions::with_energy(0.99)).expect("kl");
        assert!(kl.energy_fraction() >= 0.99);
        assert!(kl.n_terms() < 200, "{} terms", kl.n_terms());
        assert_eq!(kl.bounds(), [0.0, 0.0, 200.0, 200.0]);
        let m = Kernel::Matern32 { lx: 30.0, ly: 30.0 };
        let e = PointKl::new([0.0, 0.0], 11, 11, 1.0, &m, &KlOptions::default());
        assert!(e.is_err());
    }
}
