//! Bekker's pressure-sinkage relation and his closed forms for a towed rigid wheel
//! (PHYSICS-NOTES §2, §4; Wong, *Theory of Ground Vehicles*, ch. 2), plus the exact
//! plate-pressure integral they approximate, used as a reference by the tests and as the
//! rigid/flexible criterion of the tyre model.

use crate::numeric::quadrature::adaptive_simpson;
use crate::numeric::roots::{Bracket, RootOptions, brent};
use crate::soil::Soil;

/// Plate pressure `p = (k_c/b + k_phi) z^n` in Pa at sinkage `z` (m) under a contact of
/// width `b` (m). Zero for `z <= 0`.
pub fn pressure(soil: &Soil, width: f64, z: f64) -> f64 {
    if z <= 0.0 {
        0.0
    } else {
        soil.modulus(width) * z.powf(soil.n)
    }
}

/// Bekker's closed-form sinkage of a towed rigid wheel of diameter `d` and width `b` under
/// load `w` (N): `z0 = [3W / ((3 - n)(k_c + b k_phi) sqrt(D))]^(2/(2n+1))`.
///
/// `None` for `n >= 3`, where the formula breaks down. The formula assumes no shear in the
/// vertical balance, the plate pressure at equal depth, the front arc only, a parabolic arc
/// (`z0 << D`) and a series truncation exact only at `n = 0, 1` (PHYSICS-NOTES §4).
pub fn closed_form_sinkage(soil: &Soil, width: f64, diameter: f64, w: f64) -> Option<f64> {
    let n = soil.n;
    if n >= 3.0 {
        return None;
    }
    let kb = soil.k_c + width * soil.k_phi;
    if !(kb > 0.0) {
        return None;
    }
    Some((3.0 * w / ((3.0 - n) * kb * diameter.sqrt())).powf(2.0 / (2.0 * n + 1.0)))
}

/// Bekker's compaction resistance of a rigid wheel at sinkage `z0`:
/// `Rc = (k_c + b k_phi) z0^(n+1) / (n + 1)` (N). It equals the work of making a rut of
/// depth `z0` and width `b` per unit length, so it is exact for the front-arc plate-pressure
/// model at any `n` given the sinkage.
pub fn compaction_resistance(soil: &Soil, width: f64, z0: f64) -> f64 {
    if z0 <= 0.0 {
        return 0.0;
    }
    (soil.k_c + width * soil.k_phi) * z0.powf(soil.n + 1.0) / (soil.n + 1.0)
}

/// Sinkage of the same towed wheel with the parabolic-arc approximation kept but the series
/// truncation removed: `W = b k z0^(n+1/2) sqrt(D) B(n)` with
/// `B(n) = sqrt(pi) Gamma(n+1) / (2 Gamma(n+3/2))` (PHYSICS-NOTES §4, "exact factor";
/// Bekker's `(3-n)/3` replaces `B(n)`). Valid for any `n > 0`; used as the rigid-tyre
/// ground pressure of the flexible-tyre criterion.
pub fn parabolic_sinkage(soil: &Soil, width: f64, diameter: f64, w: f64) -> f64 {
    let k = soil.modulus(width);
    let n = soil.n;
    if !(k > 0.0) || !(w > 0.0) {
        return if w > 0.0 { f64::INFINITY } else { 0.0 };
    }
    let b_n = parabolic_factor(n);
    (w / (width * k * diameter.sqrt() * b_n)).powf(1.0 / (n + 0.5))
}

/// `B(n) = integral_0^1 (1 - u^2)^n du = sqrt(pi) Gamma(n+1) / (2 Gamma(n+3/2))`.
pub fn parabolic_factor(n: f64) -> f64 {
    0.5 * std::f64::consts::PI.sqrt() * (ln_gamma(n + 1.0) - ln_gamma(n + 1.5)).exp()
}

/// Load (N) carried by a towed rigid wheel of radius `r` at sinkage `z0` in the plate-pressure
/// model: `W = b integral_0^x1 k (z0 - r + sqrt(r^2 - x^2))^n dx`, `x1 = sqrt(2 r z0 - z0^2)`
/// (PHYSICS-NOTES §4 "Check"), by adaptive Simpson to relative `1e-10`. A slow reference.
pub fn plate_integral_load(soil: &Soil, width: f64, radius: f64, z0: f64) -> f64 {
    if z0 <= 0.0 {
        return 0.0;
    }
    let z0 = z0.min(radius);
    let k = soil.modulus(width);
    let n = soil.n;
    let x1 = (2.0 * radius * z0 - z0 * z0).max(0.0).sqrt();
    // Substitute x = x1 (1 - s^2) so the (x1 - x)^n endpoint behaviour becomes smooth.
    let f = |s: f64| {
        let x = x1 * (1.0 - s * s);
        let z = z0 - radius + (radius * radius - x * x).max(0.0).sqrt();
        if z <= 0.0 {
            0.0
        } else {
            k * z.powf(n) * 2.0 * x1 * s
        }
    };
    width * adaptive_simpson(0.0, 1.0, 1e-11, &f)
}

/// Sinkage `z0` (m) at which [`plate_integral_load`] equals `w`, by Brent on `(0, r]`;
/// `None` when even `z0 = r` cannot carry the load.
pub fn plate_integral_sinkage(soil: &Soil, width: f64, radius: f64, w: f64) -> Option<f64> {
    let f = |z: f64| plate_integral_load(soil, width, radius, z) - w;
    let hi = radius;
    let fhi = f(hi);
    if fhi < 0.0 {
        return None;
    }
    let lo = 1e-12 * radius;
    let br = Bracket::new(lo, f(lo), hi, fhi)?;
    let root = brent(
        f,
        br,
        RootOptions {
            x_tol: 1e-14,
            f_tol: 1e-12 * w,
            max_iter: 200,
        },
    );
    root.converged.then_some(root.x)
}

/// Natural log of the gamma function for `x > 0` (Lanczos approximation, g = 7, 9 terms;
/// relative error below 1e-13 on the range used here).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection formula.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (k, c) in C.iter().enumerate().skip(1) {
        a += c / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn soil(k_phi: f64, k_c: f64, n: f64) -> Soil {
        Soil {
            name: "t".into(),
            k_phi,
            k_c,
            n,
            cohesion: 0.0,
            friction_angle: 30.0,
            janosi_k: 0.01,
            elastic_k: None,
            damping: None,
        }
    }

    #[test]
    fn gamma_values() {
        assert!((ln_gamma(1.0)).abs() < 1e-13);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        // B(1) = 2/3, B(0) = 1.
        assert!((parabolic_factor(1.0) - 2.0 / 3.0).abs() < 1e-12);
        assert!((parabolic_factor(0.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn physics_notes_table_values() {
        // PHYSICS-NOTES §4 table: HMMWV rigid tyre D 0.934 m, b 0.254 m, W 6.3 kN.
        let demo = soil(2e6, 0.0, 1.1);
        let z = closed_form_sinkage(&demo, 0.254, 0.934, 6300.0).expect("n < 3");
        assert!((z - 0.087).abs() < 0.0015, "{z}");
        let zn = plate_integral_sinkage(&demo, 0.254, 0.467, 6300.0).expect("carries");
        assert!((zn - 0.088).abs() < 0.0015, "{zn}");
        let rc = compaction_resistance(&demo, 0.254, z) / 6300.0;
        assert!((rc - 0.23).abs() < 0.01, "{rc}");
        let d1 = soil(1e9, 5e8, 2.8);
        let z = closed_form_sinkage(&d1, 0.254, 0.934, 6300.0).expect("n < 3");
        assert!((z - 0.066).abs() < 0.0015, "{z}");
        let zn = plate_integral_sinkage(&d1, 0.254, 0.467, 6300.0).expect("carries");
        assert!((zn - 0.037).abs() < 0.0015, "{zn}");
    }
}
