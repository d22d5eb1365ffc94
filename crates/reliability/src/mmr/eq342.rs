//! The analytic mobility model of the Ch. 3 case study (Eq. 3.42).

use crate::error::{ReliabilityError, Result};
use crate::smr::model::SpeedModel;

/// Eq. 3.42: `V = exp(0.013 Y2^2 + 0.8 cos(pi (0.5 Y1 - 1.5 Y3) / 180) + sin(pi Y4 / 45))
/// + Y3 Y4 - 0.207` with `Y1` the slope (deg), `Y2` the cohesive strength, `Y3` the friction
/// coefficient and `Y4` the bulk density (Table 3.1's parameters, in its order).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Eq342;

impl Eq342 {
    /// The speed at `y = [Y1, Y2, Y3, Y4]`.
    pub fn speed(y: &[f64; 4]) -> f64 {
        use std::f64::consts::PI;
        // pi / 180 and pi / 45 as factors (a product is cheaper than a quotient).
        const DEG: f64 = PI / 180.0;
        const DEG4: f64 = PI / 45.0;
        let [y1, y2, y3, y4] = *y;
        (0.013 * y2 * y2 + 0.8 * cos(DEG * (0.5 * y1 - 1.5 * y3)) + sin(DEG4 * y4)).exp() + y3 * y4
            - 0.207
    }
}

/// Below this (rad) the Taylor polynomials are used: their first omitted terms, `x^19 / 19!`
/// and `x^20 / 20!`, are below `2e-19` there, far under half an ulp of the result.
const SMALL: f64 = 0.8;

/// `sin x`: a Taylor polynomial to `x^17` for `|x| <= 0.8` rad (Table 3.1's bulk densities
/// give `pi Y4 / 45 <= 0.2`), the library's `sin` elsewhere.
fn sin(x: f64) -> f64 {
    if x.abs() > SMALL {
        return x.sin();
    }
    let x2 = x * x;
    // 1/(2k+1)! for k = 1..8, Horner from the highest term.
    const C: [f64; 8] = [
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5040.0,
        1.0 / 362_880.0,
        1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    // p = C0 - x^2 (C1 - x^2 (C2 - ...)), the alternating series in Horner form.
    let p = C.iter().rev().fold(0.0, |p, c| c - x2 * p);
    x - x * x2 * p
}

/// `cos x`: a Taylor polynomial to `x^18` for `|x| <= 0.8` rad (Table 3.1's slopes and
/// friction give `|pi (0.5 Y1 - 1.5 Y3) / 180| <= 0.25`), the library's `cos` elsewhere.
fn cos(x: f64) -> f64 {
    if x.abs() > SMALL {
        return x.cos();
    }
    let x2 = x * x;
    // 1/(2k)! for k = 1..9.
    const C: [f64; 9] = [
        1.0 / 2.0,
        1.0 / 24.0,
        1.0 / 720.0,
        1.0 / 40_320.0,
        1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        1.0 / 6_402_373_705_728_000.0,
    ];
    // p = C0 - x^2 (C1 - x^2 (C2 - ...)), the alternating series in Horner form.
    let p = C.iter().rev().fold(0.0, |p, c| c - x2 * p);
    1.0 - x2 * p
}

impl SpeedModel for Eq342 {
    fn dim(&self) -> usize {
        4
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        if x.len() != 4 * mean.len() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "Eq. 3.42 rows (4 inputs each)",
                expected: 4 * mean.len(),
                got: x.len(),
            });
        }
        for (m, row) in mean.iter_mut().zip(x.chunks_exact(4)) {
            *m = Eq342::speed(&[row[0], row[1], row[2], row[3]]);
        }
        if let Some(s) = std {
            s.fill(0.0);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_sin_and_cos_match_the_library() {
        let mut worst: f64 = 0.0;
        for k in -2000..=2000 {
            let x = 1.2 * f64::from(k) / 2000.0;
            for (a, b) in [(sin(x), x.sin()), (cos(x), x.cos())] {
                worst = worst.max((a - b).abs());
            }
        }
        // Within two ulps of 1 over the whole range, either branch.
        assert!(worst <= 2.0 * f64::EPSILON, "worst {worst:e}");
        assert_eq!(sin(2.0), 2.0_f64.sin());
        assert_eq!(cos(-3.0), (-3.0_f64).cos());
    }

    #[test]
    fn eq_3_42_at_a_hand_computed_point() {
        // Slope 10, cohesion 2, friction 0.4, density 1.2 (Table 3.1 IDs 2):
        // exp(0.052 + 0.8 cos(pi 4.4 / 180) + sin(pi 1.2 / 45)) + 0.48 - 0.207.
        let want = (0.052
            + 0.8 * (std::f64::consts::PI * 4.4 / 180.0).cos()
            + (std::f64::consts::PI * 1.2 / 45.0).sin())
        .exp()
            + 0.48
            - 0.207;
        let got = Eq342::speed(&[10.0, 2.0, 0.4, 1.2]);
        assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        // The same formula evaluated in Python (math.exp, math.cos, math.sin).
        assert!((got - 2.815_937_846_467_21).abs() < 1e-12, "{got}");
    }
}
