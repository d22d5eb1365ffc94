//! The flexible tyre on soil stiff enough to flatten it (PHYSICS-NOTES §5; Bekker's
//! flexible-wheel model as given in Wong, *Theory of Ground Vehicles*, ch. 2): the contact is
//! a flat patch at the tyre's ground pressure `p_g = p_i + p_c`.
//!
//! * sinkage `z = (p_g / k)^(1/n)`;
//! * patch length `l = W / (b p_g)`;
//! * compaction resistance `Rc = b k z^(n+1) / (n + 1) = b p_g^((n+1)/n) / ((n+1) k^(1/n))`;
//! * thrust of a uniform patch with shear displacement `j = i x`:
//!   `H = (b l c + W tan(phi)) [1 - K/(i l) (1 - exp(-i l / K))]` (Janosi & Hanamoto);
//! * torque `T = H r`: the thrust acts at the tyre's effective rolling radius, taken as the
//!   unloaded radius `r`, the radius the slip is referred to (`V = r omega (1 - i)`). One
//!   radius for thrust and slip keeps the power balance `T omega - DP V = H r omega i +
//!   Rc V >= 0` at every slip; with the thrust at the deflected radius `r_e = sqrt(r^2 -
//!   l^2/4)` and the slip at `r` the tyre delivered more power than it received below
//!   `i = 1 - r_e / r` (1.8 % for the HMMWV at its static load). The unloaded radius is the
//!   right one of the two for a belted radial tyre, whose belt keeps its length as the
//!   carcass deflects, so that it rolls nearly as far per turn as it would undeflected;
//!   `r_e` stays as the patch geometry ([`FlexibleForces::contact_length`]).

use crate::soil::Soil;

/// A flexible tyre of unloaded radius `r`, width `b` and ground pressure `p_g` on one soil.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleContact {
    radius: f64,
    width: f64,
    ground_pressure: f64,
    cohesion: f64,
    tan_phi: f64,
    janosi_k: f64,
    sinkage: f64,
    compaction: f64,
}

/// Forces of the flat patch at one load and slip, with slip and load derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlexibleForces {
    /// Patch length `l` (m).
    pub contact_length: f64,
    /// Lever arm of the thrust (m): the effective rolling radius, the unloaded `r`.
    pub torque_arm: f64,
    /// Gross thrust `H` (N).
    pub thrust: f64,
    /// Compaction resistance `Rc` (N).
    pub resistance: f64,
    /// Drawbar pull `H - Rc` (N).
    pub drawbar_pull: f64,
    /// Torque `H r_e` (N m).
    pub torque: f64,
    /// `dT/di` (N m).
    pub dtorque_dslip: f64,
    /// `dDP/di` (N).
    pub ddp_dslip: f64,
    /// `dT/dW` (m).
    pub dtorque_dload: f64,
    /// `dDP/dW`.
    pub ddp_dload: f64,
}

/// `S(x) = 1 - (1 - e^-x)/x` and `S'(x)`, with series near 0.
fn patch_factor(x: f64) -> (f64, f64) {
    if x < 1e-4 {
        (x / 2.0 - x * x / 6.0, 0.5 - x / 3.0)
    } else {
        let e = (-x).exp();
        let one_e = -(-x).exp_m1();
        (1.0 - one_e / x, one_e / (x * x) - e / x)
    }
}

impl FlexibleContact {
    /// A tyre with ground pressure `ground_pressure = p_i + p_c` (Pa) on `soil`.
    pub fn new(radius: f64, width: f64, ground_pressure: f64, soil: &Soil) -> Self {
        let k = soil.modulus(width);
        let n = soil.n;
        let sinkage = if k > 0.0 {
            (ground_pressure / k).powf(1.0 / n)
        } else {
            f64::INFINITY
        };
        let compaction = if k > 0.0 {
            width * k * sinkage.powf(n + 1.0) / (n + 1.0)
        } else {
            f64::INFINITY
        };
        FlexibleContact {
            radius,
            width,
            ground_pressure,
            cohesion: soil.cohesion,
            tan_phi: soil.tan_phi(),
            janosi_k: soil.janosi_k,
            sinkage,
            compaction,
        }
    }

    /// Sinkage `z` (m), independent of load.
    pub fn sinkage(&self) -> f64 {
        self.sinkage
    }

    /// Ground pressure `p_g` (Pa).
    pub fn ground_pressure(&self) -> f64 {
        self.ground_pressure
    }

    /// Forces at load `w` (N) and slip `i` (signed; driving positive).
    pub fn forces(&self, w: f64, slip: f64) -> FlexibleForces {
        if !(w > 0.0) {
            return FlexibleForces {
                torque_arm: self.radius,
                ..FlexibleForces::default()
            };
        }
        let b = self.width;
        let pg = self.ground_pressure;
        let l_raw = w / (b * pg);
        // The patch cannot be longer than the tyre's diameter; keep it just short of that.
        let l_max = 1.98 * self.radius;
        let (l, dl_dw) = if l_raw < l_max {
            (l_raw, 1.0 / (b * pg))
        } else {
            (l_max, 0.0)
        };
        let r = self.radius;
        let strength = b * l * self.cohesion + w * self.tan_phi;
        let dstrength_dw = b * dl_dw * self.cohesion + self.tan_phi;
        let x = slip.abs() * l / self.janosi_k;
        let (s, ds) = patch_factor(x);
        let sign = if slip >= 0.0 { 1.0 } else { -1.0 };
        let thrust = sign * strength * s;
        // dH/di = strength S'(x) l / K (even in i); dH/dW through strength and x(l(W)).
        let dh_di = strength * ds * l / self.janosi_k;
        let dh_dw = sign * (dstrength_dw * s + strength * ds * slip.abs() * dl_dw / self.janosi_k);
        let rc = self.compaction;
        FlexibleForces {
            contact_length: l,
            torque_arm: r,
            thrust,
            resistance: rc,
            drawbar_pull: thrust - rc,
            torque: thrust * r,
            dtorque_dslip: dh_di * r,
            ddp_dslip: dh_di,
            dtorque_dload: dh_dw * r,
            ddp_dload: dh_dw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patch_closed_forms_and_derivatives() {
        let soil = Soil {
            name: "t".into(),
            k_phi: 1e8,
            k_c: 0.0,
            n: 1.0,
            cohesion: 1000.0,
            friction_angle: 30.0,
            janosi_k: 0.01,
            elastic_k: None,
            damping: None,
        };
        let f = FlexibleContact::new(0.467, 0.254, 1.5e5, &soil);
        // z = p/k for n = 1; Rc = b k z^2 / 2.
        assert!((f.sinkage() - 1.5e-3).abs() < 1e-12);
        let w = 6000.0;
        let a = f.forces(w, 0.2);
        assert!((a.resistance - 0.254 * 1e8 * 1.5e-3 * 1.5e-3 / 2.0).abs() < 1e-6);
        // Full slip on a long patch approaches the Mohr-Coulomb limit.
        let full = f.forces(w, 1.0);
        let l = w / (0.254 * 1.5e5);
        let limit = 0.254 * l * 1000.0 + w * (30f64).to_radians().tan();
        assert!(
            full.thrust < limit && full.thrust > 0.9 * limit,
            "{} {limit}",
            full.thrust
        );
        // Derivatives against finite differences.
        let h = 1e-6;
        let p = f.forces(w, 0.2 + h);
        let m = f.forces(w, 0.2 - h);
        assert!(
            ((p.torque - m.torque) / (2.0 * h) - a.dtorque_dslip).abs()
                < 1e-4 * a.dtorque_dslip.abs()
        );
        let p = f.forces(w + 1e-3, 0.2);
        let m = f.forces(w - 1e-3, 0.2);
        assert!(((p.torque - m.torque) / 2e-3 - a.dtorque_dload).abs() < 1e-6);
        assert!(((p.drawbar_pull - m.drawbar_pull) / 2e-3 - a.ddp_dload).abs() < 1e-6);
        // Zero slip, zero thrust; braking slip, negative thrust.
        assert_eq!(f.forces(w, 0.0).thrust, 0.0);
        assert!(f.forces(w, -0.1).thrust < 0.0);
    }
}
