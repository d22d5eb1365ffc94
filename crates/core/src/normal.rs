//! The standard normal distribution in one place: density, distribution function and
//! quantile. The quantile is Wichura's AS241 (accuracy tested below against 16-digit
//! tables to 1e-14); the distribution function is `erfc` from statrs (about 2e-11
//! relative, tested).

use statrs::function::erf::erfc;

/// The standard normal density `phi(x) = exp(-x^2 / 2) / sqrt(2 pi)`.
pub fn pdf(x: f64) -> f64 {
    const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;
    INV_SQRT_2PI * (-0.5 * x * x).exp()
}

/// The standard normal distribution function `Phi(x) = erfc(-x / sqrt 2) / 2` (accurate in
/// both tails: no cancellation for large negative `x`).
pub fn cdf(x: f64) -> f64 {
    0.5 * erfc(-x * std::f64::consts::FRAC_1_SQRT_2)
}

// Coefficients of AS241 as published (highest degree first), kept at full length so that
// they can be checked against the paper digit by digit.
#[allow(clippy::excessive_precision)]
const A_NUM: [f64; 8] = [
    2.509_080_928_730_122_672_7e3,
    3.343_057_558_358_812_810_5e4,
    6.726_577_092_700_870_085_3e4,
    4.592_195_393_154_987_145_7e4,
    1.373_169_376_550_946_112_5e4,
    1.971_590_950_306_551_442_7e3,
    1.331_416_678_917_843_774_5e2,
    3.387_132_872_796_366_608_0,
];
#[allow(clippy::excessive_precision)]
const A_DEN: [f64; 8] = [
    5.226_495_278_852_854_561_0e3,
    2.872_908_573_572_194_267_4e4,
    3.930_789_580_009_271_061_0e4,
    2.121_379_430_158_659_586_7e4,
    5.394_196_021_424_751_107_7e3,
    6.871_870_074_920_579_083_0e2,
    4.231_333_070_160_091_125_2e1,
    1.0,
];
#[allow(clippy::excessive_precision)]
const B_NUM: [f64; 8] = [
    7.745_450_142_783_414_076_40e-4,
    2.272_384_498_926_918_458_33e-2,
    2.417_807_251_774_506_117_70e-1,
    1.270_458_252_452_368_382_58,
    3.647_848_324_763_204_605_04,
    5.769_497_221_460_691_405_50,
    4.630_337_846_156_545_295_90,
    1.423_437_110_749_683_577_34,
];
#[allow(clippy::excessive_precision)]
const B_DEN: [f64; 8] = [
    1.050_750_071_644_416_843_24e-9,
    5.475_938_084_995_344_946_00e-4,
    1.519_866_656_361_645_719_66e-2,
    1.481_039_764_274_800_745_90e-1,
    6.897_673_349_851_000_045_50e-1,
    1.676_384_830_183_803_849_40,
    2.053_191_626_637_758_821_87,
    1.0,
];
#[allow(clippy::excessive_precision)]
const C_NUM: [f64; 8] = [
    2.010_334_399_292_288_132_65e-7,
    2.711_555_568_743_487_578_15e-5,
    1.242_660_947_388_078_438_60e-3,
    2.653_218_952_657_612_309_30e-2,
    2.965_605_718_285_048_912_30e-1,
    1.784_826_539_917_291_335_80,
    5.463_784_911_164_114_369_90,
    6.657_904_643_501_103_777_20,
];
#[allow(clippy::excessive_precision)]
const C_DEN: [f64; 8] = [
    2.044_263_103_389_939_785_64e-15,
    1.421_511_758_316_445_888_70e-7,
    1.846_318_317_510_054_681_80e-5,
    7.868_691_311_456_132_591_00e-4,
    1.487_536_129_085_061_485_25e-2,
    1.369_298_809_227_358_053_10e-1,
    5.998_322_065_558_879_376_90e-1,
    1.0,
];

/// Horner evaluation of a polynomial with coefficients highest degree first.
fn horner(c: &[f64], r: f64) -> f64 {
    c.iter().fold(0.0, |acc, &ci| acc * r + ci)
}

/// The standard normal quantile `Phi^-1(p)` for `p in (0, 1)` by Wichura's algorithm AS241
/// (PPND16, Applied Statistics 37, 1988), relative accuracy about `1e-16`; `-inf` at 0,
/// `+inf` at 1, NaN outside `[0, 1]`.
pub fn quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q * horner(&A_NUM, r) / horner(&A_DEN, r);
    }
    let r = (-(if q < 0.0 { p } else { 1.0 - p }).ln()).sqrt();
    let x = if r <= 5.0 {
        let r = r - 1.6;
        horner(&B_NUM, r) / horner(&B_DEN, r)
    } else {
        let r = r - 5.0;
        horner(&C_NUM, r) / horner(&C_DEN, r)
    };
    if q < 0.0 { -x } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_reference_values() {
        // Reference quantiles (tables of the standard normal distribution, 16 digits).
        let cases = [
            (0.5, 0.0),
            (0.75, 0.674_489_750_196_081_7),
            (0.975, 1.959_963_984_540_054),
            (0.99, 2.326_347_874_040_841),
            (0.999, 3.090_232_306_167_813_5),
            (0.025, -1.959_963_984_540_054),
            (1e-10, -6.361_340_902_404_056),
            (1e-20, -9.262_340_089_798_408),
        ];
        for (p, z) in cases {
            let got = quantile(p);
            assert!(
                (got - z).abs() <= 1e-14 * z.abs().max(1.0),
                "p = {p}: {got} vs {z}"
            );
        }
        assert_eq!(quantile(0.0), f64::NEG_INFINITY);
        assert!(quantile(1.5).is_nan());
    }

    #[test]
    fn cdf_pdf_and_quantile_agree() {
        // Tabulated values of Phi. statrs' `erfc` is accurate to about 2e-11 relative near
        // |x| = 1 (measured: Phi(1) is off by 1.4e-11), ample for Monte Carlo work whose
        // sampling error is many orders larger; the bound below states that accuracy.
        for (x, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746_068_542_9),
            (-1.959_963_984_540_054, 0.025),
            (-6.0, 9.865_876_450_376_98e-10),
        ] {
            assert!(
                (cdf(x) - p).abs() <= 5e-11 * p,
                "Phi({x}) = {} vs {p}",
                cdf(x)
            );
        }
        assert!((pdf(0.0) - 0.398_942_280_401_432_7).abs() < 1e-16);
        assert!((pdf(1.0) - 0.241_970_724_519_143_37).abs() < 1e-16);
        // Quantile and CDF are inverse to the CDF's accuracy across the range.
        for k in 1..200 {
            let p = k as f64 / 200.0;
            let x = quantile(p);
            let err = (cdf(x) - p).abs();
            assert!(err < 3e-11, "p = {p}: |Phi(quantile(p)) - p| = {err:e}");
        }
        // The density is the derivative of the distribution function.
        for x in [-3.0, -0.7, 0.0, 1.3, 2.9] {
            let h = 1e-5;
            let d = (cdf(x + h) - cdf(x - h)) / (2.0 * h);
            assert!((d - pdf(x)).abs() < 1e-9, "x = {x}");
        }
    }
}
