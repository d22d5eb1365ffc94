//! Learning functions of AK-MCS: `U` (Eq. 4.12) and the expected feasibility function (Bichon
//! et al. 2008).

use statrs::function::erf::erfc;

/// Standard normal CDF.
fn phi_cdf(x: f64) -> f64 {
    0.5 * erfc(-x * std::f64::consts::FRAC_1_SQRT_2)
}

/// Standard normal density.
fn phi_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// The expected feasibility function at threshold 0 with `eps = 2 sigma` (Bichon et al.
/// 2008, Eq. 9).
pub fn eff(mu: f64, sigma: f64) -> f64 {
    if !(sigma > 0.0) {
        return 0.0;
    }
    let eps = 2.0 * sigma;
    let t0 = -mu / sigma;
    let tm = (-eps - mu) / sigma;
    let tp = (eps - mu) / sigma;
    mu * (2.0 * phi_cdf(t0) - phi_cdf(tm) - phi_cdf(tp))
        - sigma * (2.0 * phi_pdf(t0) - phi_pdf(tm) - phi_pdf(tp))
        + eps * (phi_cdf(tp) - phi_cdf(tm))
}

/// `U = |mu| / sigma`, infinite where `sigma = 0`.
pub fn u_value(mu: f64, sigma: f64) -> f64 {
    if sigma > 0.0 {
        mu.abs() / sigma
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eff_against_numerical_integration() {
        // EFF = E[eps - min(|G|, eps)] restricted to |G| < eps, G ~ N(mu, sigma^2):
        // integrate (eps - |g|) phi((g - mu)/sigma)/sigma over |g| < eps by Simpson.
        for &(mu, s) in &[(0.0, 1.0), (0.7, 0.5), (-1.3, 2.0), (3.0, 0.4)] {
            let eps: f64 = 2.0 * s;
            let m = 20_000;
            let h = 2.0 * eps / m as f64;
            let f = |g: f64| (eps - g.abs()) * phi_pdf((g - mu) / s) / s;
            let mut acc = f(-eps) + f(eps);
            for k in 1..m {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                acc += w * f(-eps + k as f64 * h);
            }
            let num = acc * h / 3.0;
            assert!(
                (eff(mu, s) - num).abs() < 1e-8,
                "mu {mu} s {s}: {} vs {num}",
                eff(mu, s)
            );
        }
    }

    #[test]
    fn u_value_is_infinite_at_zero_sigma() {
        assert_eq!(u_value(1.0, 0.0), f64::INFINITY);
        assert!((u_value(-3.0, 1.5) - 2.0).abs() < 1e-15);
    }
}
