//! Stationary correlation kernels with anisotropic correlation lengths (Eqs. 2.3, 3.7, 5.5):
//! squared exponential, exponential (separable and radial), Matérn 3/2 and 5/2.
//!
//! Every kernel is a *correlation* function: `corr(0, 0) = 1`. Lengths `lx`, `ly` are in the
//! same units as the point coordinates (metres for world coordinates).
//!
//! # Relation to the dissertation's parameters
//!
//! Eqs. 2.3 and 3.7 write the squared exponential as
//! `rho = exp(-beta_1 (d_1i - d_1j)^2 - beta_2 (d_2i - d_2j)^2)`; this module writes it as
//! `exp(-(dx/lx)^2 - (dy/ly)^2)`, so `beta_k = 1 / l_k^2` ([`Kernel::from_beta`]). Eq. 5.5
//! writes `k_12 = exp(-((x_1 - x_2)/theta_x)^2)`, i.e. `lx = ly = theta_x`
//! ([`Kernel::from_theta`]). Table 3.1's "correlation length" (see `DESIGN.md`) is read as
//! `exp(-(dd1/beta1)^2 - (dd2/beta2)^2)` in map cells: there `l_k = beta_k * cellsize`.
//!
//! ```
//! use terrain_field::kernel::Kernel;
//! let k = Kernel::SquaredExponential { lx: 10.0, ly: 5.0 };
//! k.check().unwrap();
//! assert!((k.corr(10.0, 0.0) - (-1.0f64).exp()).abs() < 1e-15);
//! assert_eq!(Kernel::from_beta(0.01, 0.04).unwrap(), k);
//! ```

use crate::error::{FieldError, Result};
use serde::{Deserialize, Serialize};

/// A stationary correlation kernel `rho(dx, dy)` on the plane (the `rho` of Eqs. 2.3, 3.7, 5.5).
///
/// `r = sqrt((dx/lx)^2 + (dy/ly)^2)` below is the anisotropically scaled distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Kernel {
    /// `exp(-(dx/lx)^2 - (dy/ly)^2) = exp(-r^2)` (Eqs. 2.3, 3.7 with `beta_k = 1/l_k^2`).
    /// Separable and infinitely smooth.
    SquaredExponential {
        /// Correlation length along x.
        lx: f64,
        /// Correlation length along y.
        ly: f64,
    },
    /// Separable exponential (a product of two Ornstein-Uhlenbeck kernels):
    /// `exp(-|dx|/lx - |dy|/ly)`. This is the form used when the text says "exponential";
    /// it is separable, so the Kronecker sampler applies.
    Exponential {
        /// Correlation length along x.
        lx: f64,
        /// Correlation length along y.
        ly: f64,
    },
    /// Radial exponential on the scaled distance, `exp(-r)` (Matérn 1/2). Not separable.
    ExponentialRadial {
        /// Correlation length along x.
        lx: f64,
        /// Correlation length along y.
        ly: f64,
    },
    /// Matérn 3/2 on the scaled distance: `(1 + sqrt(3) r) exp(-sqrt(3) r)`. Not separable.
    Matern32 {
        /// Correlation length along x.
        lx: f64,
        /// Correlation length along y.
        ly: f64,
    },
    /// Matérn 5/2 on the scaled distance: `(1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r)`.
    /// Not separable.
    Matern52 {
        /// Correlation length along x.
        lx: f64,
        /// Correlation length along y.
        ly: f64,
    },
}

/// A one-dimensional correlation kernel, a factor of a separable [`Kernel`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Kernel1d {
    /// `exp(-(d/l)^2)`.
    SquaredExponential {
        /// Correlation length.
        l: f64,
    },
    /// `exp(-|d|/l)` (Ornstein-Uhlenbeck).
    Exponential {
        /// Correlation length.
        l: f64,
    },
}

impl Kernel1d {
    /// Correlation at separation `d`.
    #[inline]
    pub fn corr(&self, d: f64) -> f64 {
        match *self {
            Kernel1d::SquaredExponential { l } => {
                let t = d / l;
                (-t * t).exp()
            }
            Kernel1d::Exponential { l } => (-d.abs() / l).exp(),
        }
    }

    /// The correlation length `l`.
    pub fn length(&self) -> f64 {
        match *self {
            Kernel1d::SquaredExponential { l } | Kernel1d::Exponential { l } => l,
        }
    }

    /// Checks that the length is positive and finite; the error names the parameter `l`.
    pub fn check(&self) -> Result<()> {
        check_length("l", self.length())
    }
}

fn check_length(name: &str, value: f64) -> Result<()> {
    if !value.is_finite() || value <= 0.0 {
        return Err(FieldError::invalid(
            name,
            value,
            "a correlation length must be positive and finite",
        ));
    }
    Ok(())
}

impl Kernel {
    /// The squared exponential from the `beta` form of Eqs. 2.3 / 3.7:
    /// `exp(-beta_1 dx^2 - beta_2 dy^2)`, i.e. `lx = 1/sqrt(beta_1)`, `ly = 1/sqrt(beta_2)`.
    /// Errors name `beta1` / `beta2` when they are not positive and finite.
    pub fn from_beta(beta1: f64, beta2: f64) -> Result<Self> {
        for (name, b) in [("beta1", beta1), ("beta2", beta2)] {
            if !b.is_finite() || b <= 0.0 {
                return Err(FieldError::invalid(
                    name,
                    b,
                    "beta must be positive and finite",
                ));
            }
        }
        Ok(Kernel::SquaredExponential {
            lx: 1.0 / beta1.sqrt(),
            ly: 1.0 / beta2.sqrt(),
        })
    }

    /// The isotropic squared exponential of Eq. 5.5, `exp(-(|x1 - x2| / theta_x)^2)`.
    /// The error names `theta_x` when it is not positive and finite.
    pub fn from_theta(theta_x: f64) -> Result<Self> {
        check_length("theta_x", theta_x)?;
        Ok(Kernel::SquaredExponential {
            lx: theta_x,
            ly: theta_x,
        })
    }

    /// The correlation lengths `(lx, ly)`.
    pub fn lengths(&self) -> (f64, f64) {
        match *self {
            Kernel::SquaredExponential { lx, ly }
            | Kernel::Exponential { lx, ly }
            | Kernel::ExponentialRadial { lx, ly }
            | Kernel::Matern32 { lx, ly }
            | Kernel::Matern52 { lx, ly } => (lx, ly),
        }
    }

    /// A short name of the kernel family, as used in messages.
    pub fn name(&self) -> &'static str {
        match self {
            Kernel::SquaredExponential { .. } => "SquaredExponential",
            Kernel::Exponential { .. } => "Exponential",
            Kernel::ExponentialRadial { .. } => "ExponentialRadial",
            Kernel::Matern32 { .. } => "Matern32",
            Kernel::Matern52 { .. } => "Matern52",
        }
    }

    /// Checks that both lengths are positive and finite. The error is
    /// [`CoreError::InvalidParameter`](ormp_core::CoreError::InvalidParameter) naming `lx` or `ly`.
    pub fn check(&self) -> Result<()> {
        let (lx, ly) = self.lengths();
        check_length("lx", lx)?;
        check_length("ly", ly)
    }

    /// Correlation between two points separated by `(dx, dy)`.
    #[inline]
    pub fn corr(&self, dx: f64, dy: f64) -> f64 {
        match *self {
            Kernel::SquaredExponential { lx, ly } => {
                let (a, b) = (dx / lx, dy / ly);
                (-(a * a) - b * b).exp()
            }
            Kernel::Exponential { lx, ly } => (-dx.abs() / lx - dy.abs() / ly).exp(),
            Kernel::ExponentialRadial { lx, ly } => (-scaled_distance(dx, dy, lx, ly)).exp(),
            Kernel::Matern32 { lx, ly } => {
                let s = 3f64.sqrt() * scaled_distance(dx, dy, lx, ly);
                (1.0 + s) * (-s).exp()
            }
            Kernel::Matern52 { lx, ly } => {
                let r = scaled_distance(dx, dy, lx, ly);
                let s = 5f64.sqrt() * r;
                (1.0 + s + 5.0 * r * r / 3.0) * (-s).exp()
            }
        }
    }

    /// Correlation between points `a` and `b`.
    #[inline]
    pub fn corr_points(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        self.corr(a[0] - b[0], a[1] - b[1])
    }

    /// True when `corr(dx, dy) = kx(dx) * ky(dy)`, see [`Kernel::factors`].
    pub fn is_separable(&self) -> bool {
        self.factors().is_some()
    }

    /// The 1-D factors `(kx, ky)` with `corr(dx, dy) = kx.corr(dx) * ky.corr(dy)`, for the
    /// separable kernels (squared exponential and separable exponential); `None` otherwise.
    pub fn factors(&self) -> Option<(Kernel1d, Kernel1d)> {
        match *self {
            Kernel::SquaredExponential { lx, ly } => Some((
                Kernel1d::SquaredExponential { l: lx },
                Kernel1d::SquaredExponential { l: ly },
            )),
            Kernel::Exponential { lx, ly } => Some((
                Kernel1d::Exponential { l: lx },
                Kernel1d::Exponential { l: ly },
            )),
            Kernel::ExponentialRadial { .. }
            | Kernel::Matern32 { .. }
            | Kernel::Matern52 { .. } => None,
        }
    }
}

#[inline]
fn scaled_distance(dx: f64, dy: f64, lx: f64, ly: f64) -> f64 {
    (dx / lx).hypot(dy / ly)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // In tests a panic is the failure report.
mod tests {
    use super::*;
    use ormp_core::CoreError;

    fn all(lx: f64, ly: f64) -> [Kernel; 5] {
        [
            Kernel::SquaredExponential { lx, ly },
            Kernel::Exponential { lx, ly },
            Kernel::ExponentialRadial { lx, ly },
            Kernel::Matern32 { lx, ly },
            Kernel::Matern52 { lx, ly },
        ]
    }

    #[test]
    fn unit_at_origin_symmetric_and_decaying() {
        for k in all(3.0, 1.5) {
            assert_eq!(k.corr(0.0, 0.0), 1.0, "{}", k.name());
            for (dx, dy) in [(0.7, -0.2), (-2.0, 1.0), (5.0, 5.0)] {
                let c = k.corr(dx, dy);
                assert_eq!(c, k.corr(-dx, -dy));
                assert_eq!(c, k.corr(-dx, dy), "{} is even in each axis", k.name());
                assert!(c > 0.0 && c < 1.0);
                assert!(k.corr(2.0 * dx, 2.0 * dy) < c);
            }
        }
    }

    #[test]
    fn closed_forms_at_one_length() {
        let (lx, ly) = (2.0, 4.0);
        let e = (-1.0f64).exp();
        assert!((Kernel::SquaredExponential { lx, ly }.corr(2.0, 0.0) - e).abs() < 1e-15);
        assert!((Kernel::SquaredExponential { lx, ly }.corr(0.0, 4.0) - e).abs() < 1e-15);
        assert!((Kernel::Exponential { lx, ly }.corr(-2.0, 4.0) - e * e).abs() < 1e-15);
        // Radial forms at scaled distance r = 1.
        assert!((Kernel::ExponentialRadial { lx, ly }.corr(0.0, 4.0) - e).abs() < 1e-15);
        let s3 = 3f64.sqrt();
        assert!(
            (Kernel::Matern32 { lx, ly }.corr(2.0, 0.0) - (1.0 + s3) * (-s3).exp()).abs() < 1e-15
        );
        let s5 = 5f64.sqrt();
        let m52 = (1.0 + s5 + 5.0 / 3.0) * (-s5).exp();
        assert!((Kernel::Matern52 { lx, ly }.corr(0.0, -4.0) - m52).abs() < 1e-15);
        // r = sqrt(2) on the diagonal for the radial exponential.
        let c = Kernel::ExponentialRadial { lx, ly }.corr(2.0, 4.0);
        assert!((c - (-(2f64.sqrt())).exp()).abs() < 1e-15);
    }

    #[test]
    fn beta_and_theta_conversions() {
        let k = Kernel::from_beta(0.25, 0.0625).unwrap();
        assert_eq!(k, Kernel::SquaredExponential { lx: 2.0, ly: 4.0 });
        // Eq. 3.7 evaluated directly agrees with the length form.
        let (b1, b2, dx, dy): (f64, f64, f64, f64) = (0.25, 0.0625, 1.3, -2.1);
        let direct = (-b1 * dx * dx - b2 * dy * dy).exp();
        assert!((k.corr(dx, dy) - direct).abs() < 1e-15);
        assert_eq!(
            Kernel::from_theta(7.0).unwrap(),
            Kernel::SquaredExponential { lx: 7.0, ly: 7.0 }
        );
        assert!(matches!(
            Kernel::from_beta(0.0, 1.0),
            Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "beta1"
        ));
        assert!(matches!(
            Kernel::from_beta(1.0, f64::NAN),
            Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "beta2"
        ));
        assert!(matches!(
            Kernel::from_theta(-1.0),
            Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "theta_x"
        ));
    }

    #[test]
    fn separable_factors_reproduce_the_kernel() {
        for k in all(2.5, 0.8) {
            match k.factors() {
                Some((kx, ky)) => {
                    assert!(k.is_separable());
                    for (dx, dy) in [(0.3, 0.4), (-1.7, 2.2), (4.0, -0.1)] {
                        assert!((k.corr(dx, dy) - kx.corr(dx) * ky.corr(dy)).abs() < 1e-15);
                    }
                    assert_eq!((kx.length(), ky.length()), (2.5, 0.8));
                }
                None => assert!(matches!(
                    k,
                    Kernel::ExponentialRadial { .. }
                        | Kernel::Matern32 { .. }
                        | Kernel::Matern52 { .. }
                )),
            }
        }
    }

    #[test]
    fn bad_lengths_name_the_parameter() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            for k in all(bad, 1.0) {
                match k.check() {
                    Err(FieldError::Core(CoreError::InvalidParameter { name, .. })) => {
                        assert_eq!(name, "lx")
                    }
                    other => panic!("{} lx={bad}: {other:?}", k.name()),
                }
            }
            for k in all(1.0, bad) {
                match k.check() {
                    Err(FieldError::Core(CoreError::InvalidParameter { name, .. })) => {
                        assert_eq!(name, "ly")
                    }
                    other => panic!("{} ly={bad}: {other:?}", k.name()),
                }
            }
            assert!(matches!(
                Kernel1d::Exponential { l: bad }.check(),
                Err(FieldError::Core(CoreError::InvalidParameter { ref name, .. })) if name == "l"
            ));
        }
        for k in all(1.0, 2.0) {
            k.check().unwrap();
        }
    }

    #[test]
    fn ron_round_trip() {
        for k in all(3.0, 4.0) {
            let s = ron::to_string(&k).unwrap();
            let back: Kernel = ron::from_str(&s).unwrap();
            assert_eq!(back, k);
        }
        let k: Kernel = ron::from_str("Matern52(lx: 12.0, ly: 3.5)").unwrap();
        assert_eq!(k, Kernel::Matern52 { lx: 12.0, ly: 3.5 });
    }
}
