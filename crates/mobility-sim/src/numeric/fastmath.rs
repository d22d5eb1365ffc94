//! Polynomial sine and cosine for the contact-angle range `|x| <= pi/2`, about twice as
//! fast as `f64::sin_cos` in the Wong-Reece inner loop. Taylor series to degree 15 / 16;
//! absolute error below 1e-11 on `|x| <= pi/2` (tested), falling back to `std` outside.

use std::f64::consts::FRAC_PI_2;

/// `sin(x)`, polynomial on `|x| <= pi/2`.
#[inline]
pub fn sin(x: f64) -> f64 {
    if x.abs() > FRAC_PI_2 {
        return x.sin();
    }
    let x2 = x * x;
    x * (1.0
        + x2 * (-1.0 / 6.0
            + x2 * (1.0 / 120.0
                + x2 * (-1.0 / 5_040.0
                    + x2 * (1.0 / 362_880.0
                        + x2 * (-1.0 / 39_916_800.0
                            + x2 * (1.0 / 6_227_020_800.0 + x2 * (-1.0 / 1_307_674_368_000.0))))))))
}

/// `cos(x)`, polynomial on `|x| <= pi/2`.
#[inline]
pub fn cos(x: f64) -> f64 {
    if x.abs() > FRAC_PI_2 {
        return x.cos();
    }
    let x2 = x * x;
    1.0 + x2
        * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0
                                + x2 * (-1.0 / 87_178_291_200.0
                                    + x2 * (1.0 / 20_922_789_888_000.0))))))))
}

/// `x^y` for `x >= 0` as `exp(y ln x)` (0 at `x = 0` for `y > 0`): about twice as fast as
/// `f64::powf` in the SCM pressure loop, relative error a few ulp times `|y ln x|` (tested
/// against `powf`).
#[inline]
pub fn pow_nonneg(x: f64, y: f64) -> f64 {
    if x > 0.0 {
        (y * x.ln()).exp()
    } else {
        x.max(0.0).powf(y)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn accurate_on_the_contact_range() {
        let mut e: f64 = 0.0;
        for k in 0..=20_000 {
            let x = -FRAC_PI_2 + k as f64 * (std::f64::consts::PI / 20_000.0);
            e = e
                .max((super::sin(x) - x.sin()).abs())
                .max((super::cos(x) - x.cos()).abs());
        }
        assert!(e < 1e-11, "{e:e}");
        assert_eq!(super::sin(3.0), 3f64.sin());
    }

    #[test]
    fn pow_matches_powf() {
        let mut e: f64 = 0.0;
        for &y in &[0.13, 0.5, 0.79, 1.1, 1.8, 2.8, -0.2, 0.1] {
            for k in 0..=2000 {
                let x = 1e-7 * 1.01f64.powi(k);
                let (a, b) = (super::pow_nonneg(x, y), x.powf(y));
                e = e.max((a - b).abs() / b);
            }
        }
        assert!(e < 1e-13, "{e:e}");
        assert_eq!(super::pow_nonneg(0.0, 1.1), 0.0);
        assert_eq!(super::pow_nonneg(-1e-9, 1.1), 0.0);
    }
    use std::f64::consts::FRAC_PI_2;
}
