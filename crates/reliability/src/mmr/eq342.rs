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
        let [y1, y2, y3, y4] = *y;
        let v = speed_poly(y1, y2, y3, y4);
        if v.is_nan() {
            speed_libm(y1, y2, y3, y4)
        } else {
            v
        }
    }
}

/// `pi / 180` and `pi / 45` as factors (a product is cheaper than a quotient).
const DEG: f64 = std::f64::consts::PI / 180.0;
const DEG4: f64 = std::f64::consts::PI / 45.0;

/// Largest `|argument|` of the exponential on the polynomial path (far inside its range).
const EXP_MAX: f64 = 700.0;

/// Eq. 3.42 with the library's `exp`, `cos` and `sin` (the fallback of [`speed_poly`]).
fn speed_libm(y1: f64, y2: f64, y3: f64, y4: f64) -> f64 {
    (0.013 * y2 * y2 + 0.8 * (DEG * (0.5 * y1 - 1.5 * y3)).cos() + (DEG4 * y4).sin()).exp()
        + y3 * y4
        - 0.207
}

/// Eq. 3.42 by polynomials, without branches (so that a loop over samples vectorises):
/// NaN where an angle exceeds [`SMALL`] or the exponent [`EXP_MAX`] in magnitude (and for
/// NaN inputs), where [`speed_libm`] takes over.
#[inline(always)]
fn speed_poly(y1: f64, y2: f64, y3: f64, y4: f64) -> f64 {
    let (a, b) = (DEG * (0.5 * y1 - 1.5 * y3), DEG4 * y4);
    let e = 0.013 * y2 * y2 + 0.8 * cos_poly(a) + sin_poly(b);
    let v = exp_poly(e) + y3 * y4 - 0.207;
    let ok = a.abs() <= SMALL && b.abs() <= SMALL && e.abs() <= EXP_MAX;
    if ok { v } else { f64::NAN }
}

/// `exp x` for `|x| <= 709` (clamped there): Cody-Waite reduction `x = k ln 2 + r`,
/// `|r| <= ln 2 / 2`, and the degree-13 Taylor polynomial of `e^r` (truncation below
/// `5e-18`, evaluated by [`estrin`]), with separate multiplications and additions (no fused multiply-add, so scalar
/// and vector code give the same bits on every machine).
#[inline(always)]
fn exp_poly(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: the high part has 11 trailing zero bits, so `k LN2_HI` is
    // exact for `|k| < 2^11`.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5 * 2^52: adding it rounds to the nearest integer and leaves it in the low bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // 1/k! for k = 0..=13.
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let x = x.clamp(-709.0, 709.0);
    let t = x * LOG2E + SHIFT;
    let kf = t - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let p = estrin(&C, r);
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    p * f64::from_bits((k.wrapping_add(1023) as u64) << 52)
}

/// Below this (rad) the Taylor polynomials are used: their first omitted terms, `x^19 / 19!`
/// and `x^20 / 20!`, are below `2e-19` there, far under half an ulp of the result.
const SMALL: f64 = 0.8;

/// `sin x` by its Taylor polynomial to `x^17`, for `|x| <= 0.8` rad (Table 3.1's bulk
/// densities give `pi Y4 / 45 <= 0.2`).
#[inline(always)]
fn sin_poly(x: f64) -> f64 {
    let x2 = x * x;
    // (-1)^k / (2k+1)! for k = 1..=8, as a polynomial in x^2.
    const C: [f64; 8] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    x + x * x2 * estrin(&C, x2)
}

/// `cos x` by its Taylor polynomial to `x^18`, for `|x| <= 0.8` rad (Table 3.1's slopes and
/// friction give `|pi (0.5 Y1 - 1.5 Y3) / 180| <= 0.25`).
#[inline(always)]
fn cos_poly(x: f64) -> f64 {
    let x2 = x * x;
    // (-1)^k / (2k)! for k = 1..=9, as a polynomial in x^2.
    const C: [f64; 9] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
    ];
    1.0 + x2 * estrin(&C, x2)
}

/// `sum_k c[k] x^k` by Estrin's scheme: neighbouring coefficients paired as
/// `c[2i] + c[2i+1] x`, then the pairs with `x^2`, and so on, a dependency chain of
/// `log2(len)` steps instead of Horner's `len`, so that a vector loop keeps its units busy
/// (separate multiplications and additions, as everywhere here).
#[inline(always)]
fn estrin<const N: usize>(c: &[f64; N], x: f64) -> f64 {
    let mut buf = *c;
    let (mut n, mut xp) = (N, x);
    while n > 1 {
        let half = n.div_ceil(2);
        for i in 0..half {
            buf[i] = if 2 * i + 1 < n {
                buf[2 * i] + buf[2 * i + 1] * xp
            } else {
                buf[2 * i]
            };
        }
        n = half;
        xp *= xp;
    }
    buf[0]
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
        predict_rows(x, mean);
        if let Some(s) = std {
            s.fill(0.0);
        }
        Ok(())
    }

    fn predict_columns(&self, cols: &[&[f64]], mean: &mut [f64]) -> Result<()> {
        match cols {
            [a, b, c, d] if cols.iter().all(|c| c.len() == mean.len()) => {
                predict_columns([a, b, c, d], mean);
                Ok(())
            }
            _ => Err(ReliabilityError::DimensionMismatch {
                what: "Eq. 3.42 input columns (4 of one value per row)",
                expected: 4 * mean.len(),
                got: cols.iter().map(|c| c.len()).sum(),
            }),
        }
    }
}

/// Rows per block of [`predict_rows`] (its four input columns live on the stack).
const ROWS: usize = 64;

/// Eq. 3.42 at the rows of `x` (4 inputs each) into `out`: blocks of [`ROWS`] rows split
/// into input columns, then [`columns_kernel`]. The same bits as [`Eq342::speed`] row by row.
fn predict_rows(x: &[f64], out: &mut [f64]) {
    use faer::traits::pulp::{Arch, Simd, WithSimd};
    struct Op<'a>(&'a [f64], &'a mut [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) {
            let Op(x, out) = self;
            for (xb, ob) in x.chunks(4 * ROWS).zip(out.chunks_mut(ROWS)) {
                let mut y = [[0.0f64; ROWS]; 4];
                for (i, row) in xb.chunks_exact(4).enumerate() {
                    for (c, yc) in y.iter_mut().enumerate() {
                        yc[i] = row[c];
                    }
                }
                let m = ob.len();
                let [y1, y2, y3, y4] = &y;
                columns_kernel([&y1[..m], &y2[..m], &y3[..m], &y4[..m]], ob);
            }
        }
    }
    Arch::new().dispatch(Op(x, out));
}

/// Eq. 3.42 at inputs given as four columns (`Y1` to `Y4`, as long as `out`), through
/// faer's runtime SIMD dispatch (AVX2 where the CPU has it).
fn predict_columns(cols: [&[f64]; 4], out: &mut [f64]) {
    use faer::traits::pulp::{Arch, Simd, WithSimd};
    struct Op<'a>([&'a [f64]; 4], &'a mut [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) {
            columns_kernel(self.0, self.1);
        }
    }
    Arch::new().dispatch(Op(cols, out));
}

/// [`speed_poly`] over columns in one vectorisable loop, then [`speed_libm`] for the rare
/// rows the polynomials do not cover (inline in a dispatched caller).
#[inline(always)]
fn columns_kernel([y1, y2, y3, y4]: [&[f64]; 4], out: &mut [f64]) {
    let m = out.len();
    let (y1, y2, y3, y4) = (&y1[..m], &y2[..m], &y3[..m], &y4[..m]);
    for (i, o) in out.iter_mut().enumerate() {
        *o = speed_poly(y1[i], y2[i], y3[i], y4[i]);
    }
    for (i, o) in out.iter_mut().enumerate() {
        if o.is_nan() {
            *o = speed_libm(y1[i], y2[i], y3[i], y4[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_sin_and_cos_match_the_library() {
        let mut worst: f64 = 0.0;
        for k in -2000..=2000 {
            let x = SMALL * f64::from(k) / 2000.0;
            for (a, b) in [(sin_poly(x), x.sin()), (cos_poly(x), x.cos())] {
                worst = worst.max((a - b).abs());
            }
        }
        // Within two ulps of 1 over the polynomials' range.
        assert!(worst <= 2.0 * f64::EPSILON, "worst {worst:e}");
    }

    #[test]
    fn polynomial_exp_matches_the_library_to_two_ulps() {
        let mut worst: f64 = 0.0;
        for k in -20_000..=20_000 {
            // Dense on [-5, 5] (Eq. 3.42's exponents), sparse out to +-700.
            for x in [
                5.0 * f64::from(k) / 20_000.0,
                EXP_MAX * f64::from(k) / 20_000.0,
            ] {
                let (a, b) = (exp_poly(x), x.exp());
                worst = worst.max((a - b).abs() / b);
            }
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp_poly(0.0), 1.0);
    }

    #[test]
    fn vectorised_rows_equal_the_scalar_speed_bit_for_bit() {
        // Table 3.1-like rows, and rows off the polynomials (slope 120 deg: angle 1.05 rad;
        // density 50: 3.5 rad; cohesion 300: exponent 1170, an infinite speed; NaN).
        let mut x = Vec::new();
        for k in 0..1000 {
            let t = f64::from(k) / 1000.0;
            x.extend([
                5.0 + 25.0 * t,
                0.2 + 10.0 * t,
                0.01 + 0.6 * t,
                0.05 + 2.0 * t,
            ]);
        }
        x.extend([
            120.0, 2.0, 0.4, 1.2, 10.0, 2.0, 0.4, 50.0, 10.0, 300.0, 0.4, 1.2,
        ]);
        x.extend([f64::NAN, 2.0, 0.4, 1.2]);
        let mut got = vec![0.0; x.len() / 4];
        Eq342.predict(&x, &mut got, None).expect("predict");
        for (row, g) in x.chunks_exact(4).zip(&got) {
            let want = Eq342::speed(&[row[0], row[1], row[2], row[3]]);
            assert!(g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()));
            let libm = speed_libm(row[0], row[1], row[2], row[3]);
            assert!(
                (g - libm).abs() <= 1e-14 * libm.abs()
                    || (g.is_nan() && libm.is_nan())
                    || g == &libm
            );
        }
        let cols: Vec<Vec<f64>> = (0..4)
            .map(|c| x.chunks_exact(4).map(|r| r[c]).collect())
            .collect();
        let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
        let mut by_cols = vec![0.0; got.len()];
        Eq342.predict_columns(&refs, &mut by_cols).expect("columns");
        for (a, b) in got.iter().zip(&by_cols) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
        assert_eq!(got[1000], speed_libm(120.0, 2.0, 0.4, 1.2));
        assert_eq!(got[1001], speed_libm(10.0, 2.0, 0.4, 50.0));
        assert_eq!(got[1002], f64::INFINITY);
        assert!(got[1003].is_nan());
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
