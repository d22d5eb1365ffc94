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

/// A series system of three orthogonal linear branches in standard normal space (a problem
/// of this crate, for the population-growth and screening tests):
///
/// `g = min{ beta - x1, beta - x2, beta - x3 }`, `Pf = 1 - Phi(beta)^3` exactly.
///
/// With `beta = 3.15` (the [`SeriesThree::STANDARD`] problem) `Pf = 2.45e-3`; the failure
/// domain is the union of three half-spaces, with kinks of the limit state where two
/// branches meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesThree {
    /// Reliability index `beta` of each branch.
    pub beta: f64,
}

impl SeriesThree {
    /// `beta = 3.15`, `Pf = 2.45e-3`.
    pub const STANDARD: SeriesThree = SeriesThree { beta: 3.15 };

    /// The exact `Pf = 1 - Phi(beta)^3`.
    pub fn exact_pf(&self) -> f64 {
        // 1 - (1 - q)^3 with q = Phi(-beta), without the cancellation.
        let q = ormp_core::normal::cdf(-self.beta);
        q * (3.0 - 3.0 * q + q * q)
    }

    /// Three independent standard normals.
    pub fn marginals() -> Vec<Marginal> {
        vec![Marginal::STANDARD_NORMAL; 3]
    }
}

impl LimitState for SeriesThree {
    fn dim(&self) -> usize {
        3
    }
    fn name(&self) -> String {
        format!("three-branch series system (beta = {})", self.beta)
    }
    fn eval(&self, x: &[f64]) -> Result<f64> {
        let g = (self.beta - x[0])
            .min(self.beta - x[1])
            .min(self.beta - x[2]);
        checked("three-branch series", g, x)
    }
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
        let simpson = |a: f64, b: f64| {
            let m = 20_000;
            let h = (b - a) / m as f64;
            let mut acc = f(a) + f(b);
            for k in 1..m {
                acc += if k % 2 == 1 { 4.0 } else { 2.0 } * f(a + k as f64 * h);
            }
            acc * h / 3.0
        };
        simpson(-12.0, -1.0) + simpson(-1.0, 1.0) + simpson(1.0, 12.0)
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
        let s3 = SeriesThree::STANDARD;
        let pf = s3.exact_pf();
        assert!((pf - 2.446e-3).abs() < 1e-5, "{pf}");
        assert!((pf - (1.0 - ormp_core::normal::cdf(3.15).powi(3))).abs() < 1e-12);
        let k = Kinked::STANDARD;
        let pk = k.exact_pf();
        assert!((0.4..0.6).contains(&pk), "{pk}");
        for (ls, m, exact) in [
            (&s3 as &dyn LimitState, SeriesThree::marginals(), pf),
            (&k, Kinked::marginals(), pk),
        ] {
            let est = monte_carlo(ls, &m, 2_000_000, 3).expect("mc");
            assert!(
                (est.pf - exact).abs() < 3.0 * est.cov * est.pf,
                "{}: mc {} vs {exact}",
                ls.name(),
                est.pf
            );
        }
    }
}
