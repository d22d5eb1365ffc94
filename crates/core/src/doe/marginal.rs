//! Maps from the unit interval to the marginal distributions of the random inputs (Eq.
//! 3.18's interval scaling, Table 4.2's ranges, normal soil and slope parameters), applied
//! column by column to a design in `[0, 1]^d`.

use crate::error::{CoreError, Result};
use crate::normal::quantile;
use serde::{Deserialize, Serialize};

/// A one-dimensional marginal distribution, reached from `u in [0, 1]` by its inverse CDF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Marginal {
    /// Uniform on `[lower, upper]` (Eq. 3.18: `lower + u (upper - lower)`).
    Uniform {
        /// Left end.
        lower: f64,
        /// Right end (`> lower`).
        upper: f64,
    },
    /// `ln X` uniform on `[ln lower, ln upper]`, `0 < lower < upper`.
    LogUniform {
        /// Left end (positive).
        lower: f64,
        /// Right end.
        upper: f64,
    },
    /// Normal with the given mean and standard deviation (`u = 0` and `u = 1` are clamped
    /// to `1e-300` and `1 - 2^-53`, so every output is finite).
    Normal {
        /// Mean `mu`.
        mean: f64,
        /// Standard deviation `sigma > 0`.
        std: f64,
    },
}

impl Marginal {
    /// The standard normal distribution.
    pub const STANDARD_NORMAL: Marginal = Marginal::Normal {
        mean: 0.0,
        std: 1.0,
    };

    /// Checks the parameters ([`CoreError::InvalidParameter`] named `marginal.lower`,
    /// `marginal.upper` or `marginal.std`).
    pub fn check(&self) -> Result<()> {
        match *self {
            Marginal::Uniform { lower, upper } | Marginal::LogUniform { lower, upper } => {
                let log = matches!(self, Marginal::LogUniform { .. });
                if !lower.is_finite() || (log && !(lower > 0.0)) {
                    return Err(CoreError::invalid(
                        "marginal.lower",
                        lower,
                        "must be finite (and positive for a log-uniform marginal)",
                    ));
                }
                if !(upper.is_finite() && upper > lower) {
                    return Err(CoreError::invalid(
                        "marginal.upper",
                        upper,
                        "must be finite and > lower",
                    ));
                }
            }
            Marginal::Normal { mean, std } => {
                if !mean.is_finite() {
                    return Err(CoreError::invalid("marginal.mean", mean, "must be finite"));
                }
                if !(std > 0.0 && std.is_finite()) {
                    return Err(CoreError::invalid(
                        "marginal.std",
                        std,
                        "must be positive and finite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The inverse CDF at `u in [0, 1]` (parameters assumed checked).
    pub fn from_unit(&self, u: f64) -> f64 {
        match *self {
            Marginal::Uniform { lower, upper } => lower + u * (upper - lower),
            Marginal::LogUniform { lower, upper } => {
                (lower.ln() + u * (upper.ln() - lower.ln())).exp()
            }
            Marginal::Normal { mean, std } => {
                mean + std * quantile(u.clamp(1e-300, 1.0 - f64::EPSILON / 2.0))
            }
        }
    }
}

/// Applies `marginals[k]` to column `k` of the row-major `n x d` design `u` (entries in
/// `[0, 1]`), e.g. an [`crate::doe::lhs`] design. Errors: a marginal's bad parameter, a
/// `marginals` slice whose length is not `d` ([`CoreError::DimensionMismatch`]), or a design
/// entry outside `[0, 1]` ([`CoreError::InvalidParameter`] named `design`).
pub fn transform(u: &[f64], n: usize, d: usize, marginals: &[Marginal]) -> Result<Vec<f64>> {
    if marginals.len() != d {
        return Err(CoreError::dims(
            "marginals per design column",
            d,
            marginals.len(),
        ));
    }
    if u.len() != n * d {
        return Err(CoreError::dims("design length n * d", n * d, u.len()));
    }
    for m in marginals {
        m.check()?;
    }
    let mut out = vec![0.0; n * d];
    for (i, (row, o)) in u
        .chunks_exact(d.max(1))
        .zip(out.chunks_exact_mut(d.max(1)))
        .enumerate()
    {
        for k in 0..d {
            let v = row[k];
            if !(0.0..=1.0).contains(&v) {
                return Err(CoreError::invalid(
                    "design",
                    format!("{v} (row {i}, column {k})"),
                    "design entries must lie in [0, 1]",
                ));
            }
            o[k] = marginals[k].from_unit(v);
        }
    }
    Ok(out)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::doe::lhs;
    use crate::error::CoreError;
    use rand::SeedableRng;

    #[test]
    fn normal_transform_of_an_lhs_has_the_right_moments() {
        let n = 4000;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let u = lhs(n, 2, &mut rng);
        let m = [
            Marginal::Normal {
                mean: 3.0,
                std: 0.5,
            },
            Marginal::STANDARD_NORMAL,
        ];
        let x = transform(&u, n, 2, &m).expect("valid");
        for (k, (mu, sd)) in [(3.0, 0.5), (0.0, 1.0)].into_iter().enumerate() {
            let col: Vec<f64> = (0..n).map(|i| x[i * 2 + k]).collect();
            let mean = col.iter().sum::<f64>() / n as f64;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let skew = col.iter().map(|v| ((v - mean) / sd).powi(3)).sum::<f64>() / n as f64;
            // An LHS stratifies each margin, so the mean error is far below sd / sqrt(n).
            assert!(
                (mean - mu).abs() < 0.2 * sd / (n as f64).sqrt(),
                "mean {mean}"
            );
            assert!((var.sqrt() / sd - 1.0).abs() < 0.01, "std {}", var.sqrt());
            assert!(skew.abs() < 0.02, "skew {skew}");
        }
    }

    #[test]
    fn uniform_and_log_uniform_map_the_ends() {
        let u = Marginal::Uniform {
            lower: 2.0,
            upper: 4.0,
        };
        assert_eq!(u.from_unit(0.0), 2.0);
        assert_eq!(u.from_unit(0.5), 3.0);
        let l = Marginal::LogUniform {
            lower: 1e-3,
            upper: 1e-1,
        };
        assert!((l.from_unit(0.5) - 1e-2).abs() < 1e-15);
        assert!(Marginal::STANDARD_NORMAL.from_unit(0.0).is_finite());
    }

    #[test]
    fn bad_marginals_and_designs_are_rejected() {
        let name = |r: Result<Vec<f64>>| match r {
            Err(CoreError::InvalidParameter { name, .. }) => name,
            other => panic!("unexpected {other:?}"),
        };
        let u = [0.5, 0.5];
        let m = |mm: Marginal| transform(&u, 1, 2, &[mm, Marginal::STANDARD_NORMAL]);
        assert_eq!(
            name(m(Marginal::Uniform {
                lower: 1.0,
                upper: 1.0
            })),
            "marginal.upper"
        );
        assert_eq!(
            name(m(Marginal::LogUniform {
                lower: 0.0,
                upper: 1.0
            })),
            "marginal.lower"
        );
        assert_eq!(
            name(m(Marginal::Normal {
                mean: 0.0,
                std: -1.0
            })),
            "marginal.std"
        );
        assert_eq!(
            name(m(Marginal::Normal {
                mean: f64::NAN,
                std: 1.0
            })),
            "marginal.mean"
        );
        assert_eq!(
            name(transform(
                &[1.5, 0.5],
                1,
                2,
                &[Marginal::STANDARD_NORMAL, Marginal::STANDARD_NORMAL]
            )),
            "design"
        );
        assert!(matches!(
            transform(&u, 1, 2, &[Marginal::STANDARD_NORMAL]),
            Err(CoreError::DimensionMismatch { .. })
        ));
    }
}
