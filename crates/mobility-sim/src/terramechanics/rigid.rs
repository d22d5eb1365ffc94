//! The rigid-cylinder contact of a wheel: SCM's column model ([`ScmWheel`], the default) or
//! the Wong-Reece wheel ([`WongReece`]), behind one interface in `theta1` (the angle at which
//! the wheel circle crosses the original soil surface, sinkage `r (1 - cos theta1)`) and slip.
//!
//! When each is right: SCM is what Chrono's deformable terrain computes, so it is the model
//! to use wherever results stand in for PyChrono runs (the dissertation's case studies): its
//! pressure is vertical, so compaction costs torque and not drawbar pull, and its columns keep
//! their history, so wheels in a rut reload elastically. Wong-Reece is the classic
//! rigid-wheel model of the terramechanics literature (stresses along the wheel radius, the
//! empirical `theta_m` of the pressure peak, fresh soil under every wheel): it is the one to
//! compare with single-wheel test-rig data and textbook results, and it is more
//! conservative on soft soil.

use serde::{Deserialize, Serialize};

use crate::soil::Soil;
use crate::terramechanics::scm::{ScmOptions, ScmWheel, Strip};
use crate::terramechanics::wong_reece::{
    ContactGradient, ContactIntegrals, Sinkage, WongReece, WongReeceOptions, solve_vertical,
};

/// Which rigid-wheel soil model a tyre uses (`terramechanics` in the vehicle file; default
/// SCM).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Terramechanics {
    /// Chrono SCM's column model in steady rolling ([`ScmWheel`]).
    #[default]
    Scm,
    /// The Wong-Reece rigid wheel ([`WongReece`]).
    WongReece,
}

/// A rigid-cylinder contact model (module docs).
#[derive(Debug, Clone)]
pub enum RigidContact {
    /// SCM columns.
    Scm(ScmWheel),
    /// Wong-Reece.
    WongReece(WongReece),
}

macro_rules! both {
    ($self:ident, $w:ident => $e:expr) => {
        match $self {
            RigidContact::Scm($w) => $e,
            RigidContact::WongReece($w) => $e,
        }
    };
}

impl RigidContact {
    /// The `model` wheel of `radius` and `width` on `soil`, sinkage capped at
    /// `max_sinkage`.
    pub fn new(
        model: Terramechanics,
        radius: f64,
        width: f64,
        soil: &Soil,
        max_sinkage: f64,
        opt: WongReeceOptions,
    ) -> Self {
        match model {
            Terramechanics::Scm => RigidContact::Scm(ScmWheel::new(
                radius,
                width,
                soil,
                max_sinkage,
                ScmOptions::default(),
            )),
            Terramechanics::WongReece => {
                RigidContact::WongReece(WongReece::new(radius, width, soil, max_sinkage, opt))
            }
        }
    }

    /// The same contact travelling at `v` (m/s): SCM's damping depends on it
    /// ([`ScmWheel::with_travel_speed`]); Wong-Reece is returned unchanged.
    pub fn with_travel_speed(&self, v: f64) -> Self {
        match self {
            RigidContact::Scm(w) => RigidContact::Scm(w.with_travel_speed(v)),
            RigidContact::WongReece(_) => self.clone(),
        }
    }

    /// The SCM entry angle at load `fz` where it is the same at every slip (no damping at
    /// the wheel's speed), `None` for Wong-Reece, with damping, or when the wheel bottoms.
    pub fn slip_free_entry(&self, fz: f64, guess: Option<f64>) -> Option<f64> {
        match self {
            RigidContact::Scm(w) if w.load_independent_of_slip() => {
                match scm_vertical(w, fz, 0.0, guess) {
                    Sinkage::Equilibrium { theta1, .. } => Some(theta1),
                    Sinkage::Bottomed { .. } => None,
                }
            }
            _ => None,
        }
    }

    /// Whether the forces depend on the travel speed (SCM on a soil with damping).
    pub fn speed_dependent(&self) -> bool {
        matches!(self, RigidContact::Scm(w) if w.speed_dependent())
    }

    /// Which model this is.
    pub fn model(&self) -> Terramechanics {
        match self {
            RigidContact::Scm(_) => Terramechanics::Scm,
            RigidContact::WongReece(_) => Terramechanics::WongReece,
        }
    }

    /// The same contact running over `strips` (SCM; Wong-Reece has no soil memory and is
    /// returned unchanged).
    pub fn with_strips(&self, strips: &[Strip]) -> Self {
        match self {
            RigidContact::Scm(w) => RigidContact::Scm(w.with_strips(strips)),
            RigidContact::WongReece(_) => self.clone(),
        }
    }

    /// Wheel radius (m).
    pub fn radius(&self) -> f64 {
        both!(self, w => w.radius())
    }

    /// Wheel width (m).
    pub fn width(&self) -> f64 {
        both!(self, w => w.width())
    }

    /// The soil.
    pub fn soil(&self) -> &Soil {
        both!(self, w => w.soil())
    }

    /// Largest admissible `theta1` (rad).
    pub fn theta_cap(&self) -> f64 {
        both!(self, w => w.theta_cap())
    }

    /// `theta1` for sinkage `z` (m).
    pub fn theta_for_sinkage(&self, z: f64) -> f64 {
        both!(self, w => w.theta_for_sinkage(z))
    }

    /// Sinkage (m) for `theta1`.
    pub fn sinkage_for_theta(&self, theta1: f64) -> f64 {
        both!(self, w => w.sinkage_for_theta(theta1))
    }

    /// A starting `theta1` for load `fz` (Bekker's parabolic sinkage).
    pub fn initial_theta(&self, fz: f64) -> f64 {
        both!(self, w => w.initial_theta(fz))
    }

    /// Contact integrals at `theta1` and slip `i`.
    pub fn integrate(&self, theta1: f64, slip: f64) -> ContactIntegrals {
        both!(self, w => w.integrate(theta1, slip))
    }

    /// Contact integrals and their derivatives with respect to `theta1` and slip.
    pub fn integrate_with_gradient(
        &self,
        theta1: f64,
        slip: f64,
    ) -> (ContactIntegrals, ContactGradient) {
        both!(self, w => w.integrate_with_gradient(theta1, slip))
    }

    /// Vertical equilibrium `W(theta1) = fz` at slip `i` ([`solve_vertical`]).
    pub fn solve_with_gradient(
        &self,
        fz: f64,
        slip: f64,
        guess: Option<f64>,
    ) -> (Sinkage, ContactGradient) {
        match self {
            RigidContact::WongReece(w) => w.solve_with_gradient(fz, slip, guess),
            RigidContact::Scm(w) => {
                // The load does not depend on the shear: Newton on the pressure alone, then
                // the shear integrals once at the solution.
                let sol = scm_vertical(w, fz, slip, guess);
                match sol {
                    Sinkage::Equilibrium { theta1, .. } => {
                        let (c, g) = w.integrate_with_gradient(theta1, slip);
                        let s = Sinkage::Equilibrium {
                            theta1,
                            sinkage: w.sinkage_for_theta(theta1),
                            integrals: c,
                        };
                        (s, g)
                    }
                    bottomed => (bottomed, ContactGradient::default()),
                }
            }
        }
    }

    /// As [`RigidContact::solve_with_gradient`] without the gradient (for SCM one pass of the
    /// integrals where the gradient takes three).
    pub fn solve(&self, fz: f64, slip: f64, guess: Option<f64>) -> Sinkage {
        match self {
            RigidContact::WongReece(w) => w.solve(fz, slip, guess),
            RigidContact::Scm(w) => match scm_vertical(w, fz, slip, guess) {
                Sinkage::Equilibrium { theta1, .. } => Sinkage::Equilibrium {
                    theta1,
                    sinkage: w.sinkage_for_theta(theta1),
                    integrals: w.integrate(theta1, slip),
                },
                bottomed => bottomed,
            },
        }
    }

    /// Whether the wheel bottoms out at load `fz` and slip `i`: the verdict of
    /// [`RigidContact::solve`] without its integrals (for SCM the vertical solve alone, which
    /// depends on slip only through the damping).
    pub fn bottoms(&self, fz: f64, slip: f64) -> bool {
        let sol = match self {
            RigidContact::WongReece(w) => w.solve(fz, slip, None),
            RigidContact::Scm(w) => scm_vertical(w, fz, slip, None),
        };
        matches!(sol, Sinkage::Bottomed { .. })
    }
}

/// SCM's vertical equilibrium on the pressure alone ([`ScmWheel::load_only`]); the
/// integrals of the returned state hold only the load.
fn scm_vertical(w: &ScmWheel, fz: f64, slip: f64, guess: Option<f64>) -> Sinkage {
    let start = match guess {
        Some(g) if g > 0.0 && g.is_finite() => g.min(w.theta_cap()),
        _ => w.initial_theta(fz),
    };
    solve_vertical(fz, w.theta_cap(), start, w.radius(), |th| {
        let (load, dload) = w.load_only(th, slip);
        let c = ContactIntegrals {
            load,
            ..ContactIntegrals::default()
        };
        let mut g = ContactGradient::default();
        g.d_theta1[0] = dload;
        (c, g)
    })
    .0
}
