//! Special functions of the variational updates: `ln Γ`, the digamma function `ψ` and
//! `ln B(a, b)`, for positive real arguments (the Wishart normaliser, Bishop Eq. B.79; the
//! expectations `E[ln v]`, `E[ln |Λ|]` of Eqs. 10.65-10.66; the Beta normalisers of the
//! stick-breaking posteriors).
//!
//! Both use the recurrence up to an argument of at least 10, then the asymptotic (Stirling /
//! de Moivre) series, which is accurate to a few units in the last place there. Arguments
//! that are not positive give NaN.

/// Below this the recurrences `ln Γ(x) = ln Γ(x + 1) - ln x`, `ψ(x) = ψ(x + 1) - 1/x` are
/// applied first.
const ASYMPTOTIC_FROM: f64 = 10.0;

/// `ln Γ(x)` for `x > 0` (NaN otherwise).
pub(crate) fn ln_gamma(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return if x == f64::INFINITY { x } else { f64::NAN };
    }
    let mut shift = 0.0;
    let mut z = x;
    let mut prod = 1.0;
    while z < ASYMPTOTIC_FROM {
        prod *= z;
        z += 1.0;
        // Keep the product representable for tiny x.
        if prod < 1e-250 {
            shift += prod.ln();
            prod = 1.0;
        }
    }
    let zi = 1.0 / z;
    let zi2 = zi * zi;
    // Stirling's series: B_2k / (2k (2k - 1) z^(2k - 1)), k = 1..7.
    let series = zi
        * (1.0 / 12.0
            + zi2
                * (-1.0 / 360.0
                    + zi2
                        * (1.0 / 1260.0
                            + zi2
                                * (-1.0 / 1680.0
                                    + zi2
                                        * (1.0 / 1188.0
                                            + zi2 * (-691.0 / 360_360.0 + zi2 * (1.0 / 156.0)))))));
    let half_ln_2pi = 0.918_938_533_204_672_8;
    (z - 0.5) * z.ln() - z + half_ln_2pi + series - prod.ln() - shift
}

/// The digamma function `ψ(x) = d ln Γ(x) / dx` for `x > 0` (NaN otherwise).
pub(crate) fn digamma(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return if x == f64::INFINITY { x } else { f64::NAN };
    }
    let mut acc = 0.0;
    let mut z = x;
    while z < ASYMPTOTIC_FROM {
        acc -= 1.0 / z;
        z += 1.0;
    }
    let zi2 = 1.0 / (z * z);
    // ψ(z) ~ ln z - 1/(2z) - Σ B_2k / (2k z^(2k)), k = 1..7.
    let series = zi2
        * (1.0 / 12.0
            + zi2
                * (-1.0 / 120.0
                    + zi2
                        * (1.0 / 252.0
                            + zi2
                                * (-1.0 / 240.0
                                    + zi2
                                        * (1.0 / 132.0
                                            + zi2 * (-691.0 / 32_760.0 + zi2 * (1.0 / 12.0)))))));
    acc + z.ln() - 0.5 / z - series
}

/// `ln B(a, b) = ln Γ(a) + ln Γ(b) - ln Γ(a + b)`.
pub(crate) fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_known_values() {
        // Γ(n) = (n - 1)!, Γ(1/2) = sqrt(π).
        let mut fact = 1.0_f64;
        for n in 1..30 {
            if n > 1 {
                fact *= (n - 1) as f64;
            }
            let want = fact.ln();
            assert!(
                (ln_gamma(n as f64) - want).abs() <= 1e-13 * want.abs().max(1.0),
                "n = {n}"
            );
        }
        let half = 0.5 * std::f64::consts::PI.ln();
        assert!((ln_gamma(0.5) - half).abs() < 1e-14);
        // ln Γ(0.1) = 2.252712651734206 (reference value).
        assert!((ln_gamma(0.1) - 2.252_712_651_734_206).abs() < 1e-13);
        assert!((ln_gamma(1e-8) - 18.420_680_738_180_21).abs() < 1e-9);
        assert!(ln_gamma(-1.0).is_nan());
    }

    #[test]
    fn digamma_matches_known_values() {
        let euler = 0.577_215_664_901_532_9;
        assert!((digamma(1.0) + euler).abs() < 1e-14);
        assert!((digamma(0.5) + euler + 2.0 * 2f64.ln()).abs() < 1e-14);
        // ψ(n + 1) = H_n - γ.
        let mut h = 0.0;
        for n in 1..40 {
            h += 1.0 / n as f64;
            assert!(
                (digamma(n as f64 + 1.0) - (h - euler)).abs() < 1e-13,
                "n = {n}"
            );
        }
        // ψ(0.1) = -10.423754940411076 (reference value).
        assert!((digamma(0.1) + 10.423_754_940_411_076).abs() < 1e-12);
        assert!(digamma(0.0).is_nan());
    }

    #[test]
    fn digamma_is_the_derivative_of_ln_gamma() {
        for &x in &[0.3, 1.7, 5.5, 12.0, 250.0, 1.0e4] {
            let h = 1e-5 * x;
            let fd = (ln_gamma(x + h) - ln_gamma(x - h)) / (2.0 * h);
            assert!(
                (fd - digamma(x)).abs() < 1e-6 * digamma(x).abs().max(1.0),
                "x = {x}"
            );
        }
    }
}
