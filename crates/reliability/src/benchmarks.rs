//! Classic structural-reliability benchmarks with published AK-MCS results, for testing the
//! engines here and for comparing with other codes.
//!
//! Reference values are those of Echard, Gayton and Lemaire (2011), "AK-MCS: an active
//! learning reliability method combining Kriging and Monte Carlo Simulation", Structural
//! Safety 33(2), 145-154 (Sec. 4), quoted as published.

use surrogate_gp::Marginal;

use crate::error::Result;
use crate::limit_state::{LimitState, checked};

/// The series system with four branches (Waarts 2000; Echard et al. 2011, Example 1), two
/// standard normal inputs:
///
/// `g = min{ 3 + (x1-x2)^2/10 - (x1+x2)/sqrt 2, 3 + (x1-x2)^2/10 + (x1+x2)/sqrt 2,
///           (x1-x2) + k/sqrt 2, (x2-x1) + k/sqrt 2 }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourBranch {
    /// The parameter `k` (6 or 7 in the paper).
    pub k: f64,
}

impl FourBranch {
    /// `k = 6`: Echard et al. report Monte Carlo `Pf = 4.416e-3` on `10^6` samples and
    /// AK-MCS+U with 126 calls (12 initial + 114 added) for the same `Pf`.
    pub const K6: FourBranch = FourBranch { k: 6.0 };
    /// Published Monte Carlo `Pf` for `k = 6` (`N = 10^6`).
    pub const K6_PF: f64 = 4.416e-3;
    /// Published AK-MCS+U calls for `k = 6`.
    pub const K6_CALLS: usize = 126;
    /// `k = 7`: published Monte Carlo `Pf = 2.233e-3` (`N = 10^6`), AK-MCS+U with 96 calls.
    pub const K7: FourBranch = FourBranch { k: 7.0 };

    /// The input distribution: two independent standard normals.
    pub fn marginals() -> Vec<Marginal> {
        vec![Marginal::STANDARD_NORMAL; 2]
    }
}

impl LimitState for FourBranch {
    fn dim(&self) -> usize {
        2
    }
    fn name(&self) -> String {
        format!("four-branch series system (k = {})", self.k)
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let (a, b) = (x[0], x[1]);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let q = 3.0 + 0.1 * (a - b) * (a - b);
        let g = (q - (a + b) * s)
            .min(q + (a + b) * s)
            .min((a - b) + self.k * s)
            .min((b - a) + self.k * s);
        checked("four-branch", g, x)
    }
}

/// The dynamic response of a non-linear (elastic-perfectly-plastic-like) single-degree-of-
/// freedom oscillator under a rectangular pulse (Echard et al. 2011, Example 3, after
/// Bucher and Bourgund 1990 and Rajashekhar and Ellingwood 1993), six normal inputs
/// `x = [m, c1, c2, r, F1, t1]`:
///
/// `g = 3 r - |2 F1 / (m w0^2) sin(w0 t1 / 2)|`, `w0 = sqrt((c1 + c2) / m)`.
///
/// Echard et al. report Monte Carlo `Pf = 2.834e-2` (`N = 7 x 10^4`) and AK-MCS+U with 58
/// calls (12 initial + 46 added).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Oscillator;

impl Oscillator {
    /// Published Monte Carlo `Pf` (`N = 7 x 10^4`).
    pub const PF: f64 = 2.834e-2;
    /// Published AK-MCS+U calls.
    pub const CALLS: usize = 58;

    /// The input distribution of the paper's Table 5: `m ~ N(1, 0.05)`, `c1 ~ N(1, 0.1)`,
    /// `c2 ~ N(0.1, 0.01)`, `r ~ N(0.5, 0.05)`, `F1 ~ N(1, 0.2)`, `t1 ~ N(1, 0.2)`.
    pub fn marginals() -> Vec<Marginal> {
        [
            (1.0, 0.05),
            (1.0, 0.1),
            (0.1, 0.01),
            (0.5, 0.05),
            (1.0, 0.2),
            (1.0, 0.2),
        ]
        .iter()
        .map(|&(mean, std)| Marginal::Normal { mean, std })
        .collect()
    }
}

impl LimitState for Oscillator {
    fn dim(&self) -> usize {
        6
    }
    fn name(&self) -> String {
        "non-linear oscillator".to_string()
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let (m, c1, c2, r, f1, t1) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let w0 = ((c1 + c2) / m).sqrt();
        let g = 3.0 * r - (2.0 * f1 / (m * w0 * w0) * (0.5 * w0 * t1).sin()).abs();
        checked("oscillator", g, x)
    }
}

/// A series system of `dim` orthogonal linear branches in standard normal space (a family
/// of this crate, for the population-growth and screening tests, `dim` from 2 to 5 in the
/// benchmark set):
///
/// `g = min_i { beta - x_i }`, `Pf = 1 - Phi(beta)^dim` exactly.
///
/// The failure domain is the union of `dim` half-spaces, with kinks of the limit state
/// where two branches meet. [`Series::THREE`] (`beta = 3.15`) has `Pf = 2.45e-3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Series {
    /// Number of inputs and branches (at least 1).
    pub dim: usize,
    /// Reliability index `beta` of each branch.
    pub beta: f64,
}

impl Series {
    /// Three branches, `beta = 3.15`, `Pf = 2.45e-3`.
    pub const THREE: Series = Series { dim: 3, beta: 3.15 };

    /// The benchmark set's series systems: 2 to 5 branches with `beta` chosen so that
    /// `Pf` stays between `1.5e-3` and `3e-3` (`beta = 3.0, 3.15, 3.2, 3.25`).
    pub const SET: [Series; 4] = [
        Series { dim: 2, beta: 3.0 },
        Series::THREE,
        Series { dim: 4, beta: 3.2 },
        Series { dim: 5, beta: 3.25 },
    ];

    /// The exact `Pf = 1 - Phi(beta)^dim`, without the cancellation of the difference:
    /// `1 - (1 - q)^n = q sum_{k<n} (1 - q)^k` with `q = Phi(-beta)`.
    pub fn exact_pf(&self) -> f64 {
        let q = ormp_core::normal::cdf(-self.beta);
        let mut acc = 0.0;
        let mut pow = 1.0;
        for _ in 0..self.dim {
            acc += pow;
            pow *= 1.0 - q;
        }
        q * acc
    }

    /// `dim` independent standard normals.
    pub fn marginals(&self) -> Vec<Marginal> {
        vec![Marginal::STANDARD_NORMAL; self.dim]
    }
}

impl LimitState for Series {
    fn dim(&self) -> usize {
        self.dim
    }
    fn name(&self) -> String {
        format!("{}-branch series system (beta = {})", self.dim, self.beta)
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let g = x
            .iter()
            .take(self.dim)
            .fold(f64::INFINITY, |g, &xi| g.min(self.beta - xi));
        checked("series system", g, x)
    }
}

/// A smooth two-input problem with a small `Pf` (a problem of this crate): a parabolic
/// limit state in standard normal space,
///
/// `g = beta + k x1^2 - x2`, `Pf = E[Phi(-(beta + k X1^2))]`, a one-dimensional integral
/// ([`Parabolic::exact_pf`]). With `beta = 3.6`, `k = 0.15` ([`Parabolic::STANDARD`])
/// `Pf = 1.08e-4`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parabolic {
    /// Distance of the vertex from the origin.
    pub beta: f64,
    /// Curvature `k` of the parabola (`k >= 0` bends it away from the origin).
    pub k: f64,
}

impl Parabolic {
    /// `beta = 3.6`, `k = 0.15`.
    pub const STANDARD: Parabolic = Parabolic { beta: 3.6, k: 0.15 };

    /// `Pf` by composite Simpson quadrature of `phi(x) Phi(-(beta + k x^2))` over
    /// `[-12, 12]` (smooth integrand; error below `1e-14`).
    pub fn exact_pf(&self) -> f64 {
        simpson(
            |x| ormp_core::normal::pdf(x) * ormp_core::normal::cdf(-(self.beta + self.k * x * x)),
            -12.0,
            12.0,
        )
    }

    /// Two independent standard normals.
    pub fn marginals() -> Vec<Marginal> {
        vec![Marginal::STANDARD_NORMAL; 2]
    }
}

impl LimitState for Parabolic {
    fn dim(&self) -> usize {
        2
    }
    fn name(&self) -> String {
        format!("parabolic problem (beta = {}, k = {})", self.beta, self.k)
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let g = self.beta + self.k * x[0] * x[0] - x[1];
        checked("parabolic", g, x)
    }
}

/// Composite Simpson rule with 20 000 panels on `[a, b]`.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let m = 20_000;
    let h = (b - a) / m as f64;
    let mut acc = f(a) + f(b);
    for k in 1..m {
        acc += if k % 2 == 1 { 4.0 } else { 2.0 } * f(a + k as f64 * h);
    }
    acc * h / 3.0
}

/// A two-input problem with `Pf` about one half and a long limit state with two kinks (a
/// problem of this crate), in standard normal space:
///
/// `g = x2 + |x1 - 1| + |x1 + 1| - c`, failure below the broken line
/// `x2 = c - |x1 - 1| - |x1 + 1|` (flat at `c - 2` for `|x1| < 1`, slopes `-+2` outside), so
/// `Pf = E[Phi(c - |X1 - 1| - |X1 + 1|)]`, a one-dimensional integral
/// ([`Kinked::exact_pf`]). With `c = 2.1` ([`Kinked::STANDARD`]) `Pf = 0.446`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinked {
    /// The offset `c`.
    pub c: f64,
}

impl Kinked {
    /// `c = 2.1`.
    pub const STANDARD: Kinked = Kinked { c: 2.1 };

    /// `Pf` by composite Simpson quadrature of `phi(x) Phi(c - |x - 1| - |x + 1|)` over
    /// `[-12, 12]`, split at the kinks `-1, 1` (error below `1e-12`).
    pub fn exact_pf(&self) -> f64 {
        let f = |x: f64| {
            ormp_core::normal::pdf(x)
                * ormp_core::normal::cdf(self.c - (x - 1.0).abs() - (x + 1.0).abs())
        };
        simpson(f, -12.0, -1.0) + simpson(f, -1.0, 1.0) + simpson(f, 1.0, 12.0)
    }

    /// Two independent standard normals.
    pub fn marginals() -> Vec<Marginal> {
        vec![Marginal::STANDARD_NORMAL; 2]
    }
}

impl LimitState for Kinked {
    fn dim(&self) -> usize {
        2
    }
    fn name(&self) -> String {
        format!("kinked two-input problem (c = {})", self.c)
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let g = x[1] + (x[0] - 1.0).abs() + (x[0] + 1.0).abs() - self.c;
        checked("kinked", g, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_branch_branches_by_hand() {
        let g = FourBranch::K6;
        // At the origin the linear branches give k / sqrt 2 = 4.243 and the quadratic ones 3.
        assert!((g.eval(&[0.0, 0.0]).expect("eval") - 3.0).abs() < 1e-15);
        // On the diagonal x1 = x2 = t: 3 - sqrt 2 t, zero at t = 3 / sqrt 2.
        let t = 3.0 / 2f64.sqrt();
        assert!(g.eval(&[t, t]).expect("eval").abs() < 1e-14);
        // Along x1 = -x2 = t: the linear branch -2t + k/sqrt 2 crosses zero at t = k/(2 sqrt 2)
        // before the quadratic ones (3 + 0.4 t^2 > 0).
        let t = 6.0 / (2.0 * 2f64.sqrt());
        assert!(g.eval(&[-t, t]).expect("eval").abs() < 1e-14);
    }

    #[test]
    fn oscillator_by_hand() {
        // Mean point: w0 = sqrt(1.1), g = 1.5 - |2/1.1 sin(sqrt(1.1)/2)|.
        let x = [1.0, 1.0, 0.1, 0.5, 1.0, 1.0];
        let w0 = 1.1f64.sqrt();
        let want = 1.5 - (2.0 / 1.1 * (w0 / 2.0).sin()).abs();
        assert!((Oscillator.eval(&x).expect("eval") - want).abs() < 1e-15);
    }

    #[test]
    fn own_benchmarks_against_plain_monte_carlo() {
        use crate::mc::monte_carlo;
        let s3 = Series::THREE;
        assert!((s3.exact_pf() - 2.446e-3).abs() < 1e-5, "{}", s3.exact_pf());
        for s in Series::SET {
            let closed = 1.0 - ormp_core::normal::cdf(s.beta).powi(s.dim as i32);
            assert!((s.exact_pf() - closed).abs() < 1e-12 * closed.max(1e-3));
            assert!((1.5e-3..3e-3).contains(&s.exact_pf()), "{s:?}");
        }
        let k = Kinked::STANDARD;
        let pk = k.exact_pf();
        assert!((0.4..0.6).contains(&pk), "{pk}");
        let p = Parabolic::STANDARD;
        let pp = p.exact_pf();
        assert!((1.07e-4..1.09e-4).contains(&pp), "{pp}");
        // Without curvature the parabola is the line x2 = beta: Pf = Phi(-beta).
        let flat = Parabolic { beta: 3.6, k: 0.0 };
        assert!((flat.exact_pf() / ormp_core::normal::cdf(-3.6) - 1.0).abs() < 1e-10);
        let mut cases: Vec<(Box<dyn LimitState>, Vec<Marginal>, f64)> = Series::SET
            .iter()
            .map(|s| {
                (
                    Box::new(*s) as Box<dyn LimitState>,
                    s.marginals(),
                    s.exact_pf(),
                )
            })
            .collect();
        cases.push((Box::new(k), Kinked::marginals(), pk));
        cases.push((Box::new(p), Parabolic::marginals(), pp));
        for (ls, m, exact) in cases {
            let est = monte_carlo(ls.as_ref(), &m, 2_000_000, 3).expect("mc");
            assert!(
                (est.pf - exact).abs() < 3.0 * est.cov * est.pf,
                "{}: mc {} vs {exact}",
                ls.name(),
                est.pf
            );
        }
    }
}
