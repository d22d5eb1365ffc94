//! One wheel on one soil: the rigid Wong-Reece wheel, the flexible tyre
//! (PHYSICS-NOTES §5) and the smooth transition between them; exact solves at a given slip
//! or torque, and the one-step linearisation the time-domain integrator uses with a cached
//! entry angle.
//!
//! Rigid or flexible: Bekker's criterion compares the tyre's ground pressure `p_g = p_i + p_c`
//! with the pressure a rigid wheel would exert at its lowest point, `p_r = k z0^n` (towed,
//! parabolic sinkage `z0`, [`bekker::parabolic_sinkage`]). A sharp switch at `p_r = p_g`
//! makes traction jump (the two contact models differ there), so the flexible share
//! `w = smoothstep((p_r/p_g - 1) / (RHO_FULL - 1))` rises from 0 at `p_r = p_g` to 1 at
//! `p_r = RHO_FULL p_g` and forces are blended `(1 - w) rigid + w flexible`: a tyre flattens
//! progressively as the soil stiffens.

use crate::soil::Soil;
use crate::terramechanics::bekker;
use crate::terramechanics::flexible::FlexibleContact;
use crate::terramechanics::rigid::RigidContact;
use crate::terramechanics::scm::{Rut, Strip};
use crate::terramechanics::wong_reece::{
    ContactGradient, ContactIntegrals, Sinkage, WongReeceOptions,
};
use crate::vehicle::{ContactModel, Tyre};

/// Ratio `p_rigid / p_tyre` at which the tyre counts as fully flexible.
pub const RHO_FULL: f64 = 2.0;

/// Which contact model carries a wheel at a given load.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMode {
    /// Rigid wheel (Wong-Reece).
    Rigid,
    /// Flexible tyre with a flat patch at its ground pressure.
    Flexible,
    /// In the transition: a blend of both.
    Blended,
}

/// A wheel's state at one load and slip, with the derivatives of torque and drawbar pull
/// along vertical equilibrium (`W = Fz` held).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelState {
    /// Contact model in use.
    pub mode: ContactMode,
    /// Flexible share `w` of the blend (0 rigid, 1 flexible).
    pub flex_weight: f64,
    /// Vertical load (N).
    pub load: f64,
    /// Slip `i`.
    pub slip: f64,
    /// Entry angle `theta1` of the rigid part (rad; 0 when fully flexible).
    pub theta1: f64,
    /// Sinkage (m).
    pub sinkage: f64,
    /// Soil torque on the wheel, `T` (N m).
    pub torque: f64,
    /// Drawbar pull `DP` (N).
    pub drawbar_pull: f64,
    /// Gross thrust `H` (N).
    pub thrust: f64,
    /// Motion (compaction) resistance `R` (N).
    pub resistance: f64,
    /// Radius for the slip kinematics `V = r omega (1 - i)` (m): the unloaded radius in all
    /// modes, which is also the flexible tyre's lever arm of the thrust (one effective
    /// rolling radius, see [`crate::terramechanics::flexible`]).
    pub rolling_radius: f64,
    /// `dT/di` at constant load (N m).
    pub dtorque_dslip: f64,
    /// `dDP/di` at constant load (N).
    pub ddp_dslip: f64,
    /// `dT/dFz` at constant slip (m).
    pub dtorque_dload: f64,
    /// `dDP/dFz` at constant slip.
    pub ddp_dload: f64,
    /// `d theta1 / di` at constant load.
    pub dtheta_dslip: f64,
    /// `d theta1 / dFz` at constant slip (rad/N).
    pub dtheta_dload: f64,
}

/// Result of a solve at given load: a state, or bottoming out (immobile).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WheelSolve {
    /// Vertical equilibrium found.
    State(WheelState),
    /// The wheel sinks to the cap (belly or rim on the soil).
    Bottomed,
}

/// A tyre on a soil.
#[derive(Debug, Clone)]
pub struct WheelSoil {
    rigid: RigidContact,
    flexible: Option<FlexibleContact>,
    flexible_above: f64,
    pressure_exponent: f64,
    radius: f64,
    max_sinkage: f64,
}

impl WheelSoil {
    /// The wheel model of `tyre` on `soil`. `max_sinkage` (m) is the sinkage at which the
    /// vehicle bottoms out; `nominal_load` (N) is the wheel's load on level ground, used only
    /// to estimate the carcass stiffness contribution `p_c` to the ground pressure.
    pub fn new(
        tyre: &Tyre,
        soil: &Soil,
        max_sinkage: f64,
        nominal_load: f64,
        opt: WongReeceOptions,
    ) -> Self {
        let rigid = RigidContact::new(
            tyre.terramechanics,
            tyre.radius,
            tyre.width,
            soil,
            max_sinkage,
            opt,
        );
        let flexible = match tyre.contact {
            ContactModel::Rigid => None,
            ContactModel::Auto => {
                let pg = tyre.inflation_pressure + carcass_pressure(tyre, nominal_load);
                Some(FlexibleContact::new(tyre.radius, tyre.width, pg, soil))
            }
        };
        // Load at which the parabolic rigid-wheel sinkage equals the flexible tyre's:
        // W* = b k sqrt(D) B(n) z_flex^(n + 1/2) (bekker::parabolic_sinkage inverted).
        let flexible_above = match &flexible {
            None => f64::INFINITY,
            Some(f) => {
                let k = soil.modulus(tyre.width);
                let z = f.sinkage();
                let w = tyre.width
                    * k
                    * (2.0 * tyre.radius).sqrt()
                    * bekker::parabolic_factor(soil.n)
                    * z.powf(soil.n + 0.5);
                if w.is_finite() && w > 0.0 {
                    w
                } else {
                    f64::INFINITY
                }
            }
        };
        WheelSoil {
            rigid,
            flexible,
            flexible_above,
            pressure_exponent: soil.n / (soil.n + 0.5),
            radius: tyre.radius,
            max_sinkage: max_sinkage.min(tyre.radius),
        }
    }

    /// The same wheel with its rigid contact running over `strips` (soil left by wheels
    /// ahead, [`crate::terramechanics::scm::Strip`]); the flexible part, if any, still sees
    /// fresh soil, and Wong-Reece has no soil memory.
    pub fn with_strips(&self, strips: &[Strip]) -> Self {
        WheelSoil {
            rigid: self.rigid.with_strips(strips),
            ..self.clone()
        }
    }

    /// The same wheel travelling at `v` (m/s), the speed SCM's damping is evaluated at
    /// ([`RigidContact::with_travel_speed`]).
    pub fn with_travel_speed(&self, v: f64) -> Self {
        WheelSoil {
            rigid: self.rigid.with_travel_speed(v),
            ..self.clone()
        }
    }

    /// Whether the wheel's forces depend on its travel speed (SCM with damping).
    pub fn speed_dependent(&self) -> bool {
        self.rigid.speed_dependent()
    }

    /// What a pass in `state` leaves in the soil under the wheel's first strip (on fresh
    /// soil: the whole width): `None` unless the contact is SCM and the state purely rigid.
    pub fn rut_left(&self, state: &WheelState) -> Option<Rut> {
        match &self.rigid {
            RigidContact::Scm(w) if state.flex_weight == 0.0 && state.theta1 > 0.0 => w
                .integrate_with_outcome(state.theta1, state.slip)
                .1
                .first()
                .map(|o| o.rut),
            _ => None,
        }
    }

    /// The rigid-wheel model.
    pub fn rigid(&self) -> &RigidContact {
        &self.rigid
    }

    /// The flexible-tyre model, when the tyre's contact model allows it.
    pub fn flexible(&self) -> Option<&FlexibleContact> {
        self.flexible.as_ref()
    }

    /// The load (N) above which the rigid-wheel ground pressure exceeds the tyre's (the
    /// flexible share starts to grow); infinite for a rigid-only tyre.
    pub fn flexible_above(&self) -> f64 {
        self.flexible_above
    }

    /// Flexible share `w` at load `fz` and `dw/dFz` (module docs). The rigid-wheel ground
    /// pressure grows as `Fz^(n/(n+1/2))`, so `p_r/p_g = (Fz/W*)^(n/(n+1/2))`.
    pub fn flexible_weight(&self, fz: f64) -> (f64, f64) {
        if self.flexible.is_none() || !(fz > self.flexible_above) {
            return (0.0, 0.0);
        }
        let rho = (fz / self.flexible_above).powf(self.pressure_exponent);
        let x = (rho - 1.0) / (RHO_FULL - 1.0);
        if x >= 1.0 {
            return (1.0, 0.0);
        }
        let w = x * x * (3.0 - 2.0 * x);
        let dw_dx = 6.0 * x * (1.0 - x);
        let drho = rho * self.pressure_exponent / fz;
        (w, dw_dx * drho / (RHO_FULL - 1.0))
    }

    /// Contact mode at load `fz`.
    pub fn mode(&self, fz: f64) -> ContactMode {
        match self.flexible_weight(fz).0 {
            w if w <= 0.0 => ContactMode::Rigid,
            w if w >= 1.0 => ContactMode::Flexible,
            _ => ContactMode::Blended,
        }
    }

    /// Blends a rigid state with the flexible tyre at the same load and slip.
    fn blend(&self, r: WheelState) -> WheelSolve {
        let (w, dw) = self.flexible_weight(r.load);
        if w <= 0.0 {
            return WheelSolve::State(r);
        }
        let WheelSolve::State(f) = self.flexible_state(r.load, r.slip) else {
            return WheelSolve::Bottomed;
        };
        if w >= 1.0 {
            return WheelSolve::State(f);
        }
        let mix = |a: f64, b: f64| (1.0 - w) * a + w * b;
        WheelSolve::State(WheelState {
            mode: ContactMode::Blended,
            flex_weight: w,
            sinkage: mix(r.sinkage, f.sinkage),
            torque: mix(r.torque, f.torque),
            drawbar_pull: mix(r.drawbar_pull, f.drawbar_pull),
            thrust: mix(r.thrust, f.thrust),
            resistance: mix(r.resistance, f.resistance),
            dtorque_dslip: mix(r.dtorque_dslip, f.dtorque_dslip),
            ddp_dslip: mix(r.ddp_dslip, f.ddp_dslip),
            dtorque_dload: mix(r.dtorque_dload, f.dtorque_dload) + dw * (f.torque - r.torque),
            ddp_dload: mix(r.ddp_dload, f.ddp_dload) + dw * (f.drawbar_pull - r.drawbar_pull),
            ..r
        })
    }

    /// The state at load `fz`, slip `i` and a given rigid-part entry angle `theta1`, without
    /// solving vertical equilibrium, and the load the rigid contact actually carries there
    /// (`fz` when fully flexible). Used by solvers that iterate on `theta1` themselves.
    pub fn evaluate(&self, fz: f64, slip: f64, theta1: f64) -> (WheelState, f64) {
        if self.mode(fz) == ContactMode::Flexible {
            return match self.flexible_state(fz, slip) {
                WheelSolve::State(s) => (s, fz),
                WheelSolve::Bottomed => (self.zero_state(fz, slip), 0.0),
            };
        }
        let (c, g) = self.rigid.integrate_with_gradient(theta1, slip);
        let sinkage = self.rigid.sinkage_for_theta(theta1);
        let r = rigid_state(fz, slip, theta1, sinkage, &c, &g, self.radius);
        match self.blend(r) {
            WheelSolve::State(s) => (s, c.load),
            WheelSolve::Bottomed => (r, c.load),
        }
    }

    /// A placeholder state carrying nothing at load `fz` (zero slip, zero forces).
    pub fn empty_state(&self, fz: f64) -> WheelState {
        self.zero_state(fz, 0.0)
    }

    fn zero_state(&self, fz: f64, slip: f64) -> WheelState {
        WheelState {
            mode: ContactMode::Rigid,
            flex_weight: 0.0,
            load: fz,
            slip,
            theta1: 0.0,
            sinkage: 0.0,
            torque: 0.0,
            drawbar_pull: 0.0,
            thrust: 0.0,
            resistance: 0.0,
            rolling_radius: self.radius,
            dtorque_dslip: 0.0,
            ddp_dslip: 0.0,
            dtorque_dload: 0.0,
            ddp_dload: 0.0,
            dtheta_dslip: 0.0,
            dtheta_dload: 0.0,
        }
    }

    /// Exact state at load `fz` and slip `i`; `guess` is a previous entry angle.
    pub fn at_slip(&self, fz: f64, slip: f64, guess: Option<f64>) -> WheelSolve {
        if self.mode(fz) == ContactMode::Flexible {
            return self.flexible_state(fz, slip);
        }
        match self.rigid.solve_with_gradient(fz, slip, guess) {
            (Sinkage::Bottomed { .. }, _) => WheelSolve::Bottomed,
            (
                Sinkage::Equilibrium {
                    theta1,
                    sinkage,
                    integrals,
                },
                g,
            ) => self.blend(rigid_state(
                fz,
                slip,
                theta1,
                sinkage,
                &integrals,
                &g,
                self.radius,
            )),
        }
    }

    /// The torque of [`WheelSoil::at_slip`] and its entry angle, without the state's
    /// derivatives (for scans of the torque-slip curve); `None` where it bottoms out.
    pub fn torque_at(&self, fz: f64, slip: f64, guess: Option<f64>) -> Option<(f64, f64)> {
        let flexible = || match self.flexible_state(fz, slip) {
            WheelSolve::State(f) => Some(f),
            WheelSolve::Bottomed => None,
        };
        if self.mode(fz) == ContactMode::Flexible {
            return flexible().map(|f| (f.torque, f.theta1));
        }
        let Sinkage::Equilibrium {
            theta1, integrals, ..
        } = self.rigid.solve(fz, slip, guess)
        else {
            return None;
        };
        let (w, _) = self.flexible_weight(fz);
        if w <= 0.0 {
            return Some((integrals.torque, theta1));
        }
        let f = flexible()?;
        if w >= 1.0 {
            return Some((f.torque, f.theta1));
        }
        Some(((1.0 - w) * integrals.torque + w * f.torque, theta1))
    }

    /// For scans of the torque-slip curve at load `fz`: a closure giving the torque of
    /// [`WheelSoil::torque_at`] at each slip. On a purely rigid SCM contact without damping
    /// the entry angle does not depend on slip and is solved once (each slip then costs
    /// one integration); otherwise each slip is solved, warm-started from the last.
    pub fn torque_curve(&self, fz: f64) -> impl Fn(f64) -> Option<f64> + '_ {
        let entry = (self.mode(fz) == ContactMode::Rigid && self.flexible_weight(fz).0 <= 0.0)
            .then(|| self.rigid.slip_free_entry(fz, None))
            .flatten();
        let guess = std::cell::Cell::new(None);
        move |i: f64| match entry {
            Some(theta1) => Some(self.rigid.integrate(theta1, i).torque),
            None => {
                let (t, theta1) = self.torque_at(fz, i, guess.get())?;
                guess.set(Some(theta1).filter(|t| *t > 0.0));
                Some(t)
            }
        }
    }

    /// Where [`WheelSoil::torque_curve`] solves the entry angle once (a purely rigid SCM
    /// contact without damping), the torque and its slip derivative at each slip, one
    /// integration each; `None` otherwise.
    pub fn torque_slope_curve(&self, fz: f64) -> Option<impl Fn(f64) -> (f64, f64) + '_> {
        if !(self.mode(fz) == ContactMode::Rigid && self.flexible_weight(fz).0 <= 0.0) {
            return None;
        }
        let RigidContact::Scm(w) = &self.rigid else {
            return None;
        };
        let theta1 = self.rigid.slip_free_entry(fz, None)?;
        Some(move |i: f64| w.torque_and_slip_slope(theta1, i))
    }

    /// Whether [`WheelSoil::at_slip`] would report [`WheelSolve::Bottomed`] at load `fz` and
    /// slip `i`, without computing the state's integrals and derivatives.
    pub fn bottoms(&self, fz: f64, slip: f64) -> bool {
        let flex_bottoms = || {
            self.flexible
                .as_ref()
                .is_none_or(|f| f.sinkage() >= self.max_sinkage)
        };
        if self.mode(fz) == ContactMode::Flexible {
            return flex_bottoms();
        }
        self.rigid.bottoms(fz, slip) || (self.flexible_weight(fz).0 > 0.0 && flex_bottoms())
    }

    fn flexible_state(&self, fz: f64, slip: f64) -> WheelSolve {
        let Some(f) = &self.flexible else {
            return WheelSolve::Bottomed;
        };
        if f.sinkage() >= self.max_sinkage {
            return WheelSolve::Bottomed;
        }
        let p = f.forces(fz, slip);
        WheelSolve::State(WheelState {
            mode: ContactMode::Flexible,
            flex_weight: 1.0,
            load: fz,
            slip,
            theta1: 0.0,
            sinkage: f.sinkage(),
            torque: p.torque,
            drawbar_pull: p.drawbar_pull,
            thrust: p.thrust,
            resistance: p.resistance,
            rolling_radius: self.radius,
            dtorque_dslip: p.dtorque_dslip,
            ddp_dslip: p.ddp_dslip,
            dtorque_dload: p.dtorque_dload,
            ddp_dload: p.ddp_dload,
            dtheta_dslip: 0.0,
            dtheta_dload: 0.0,
        })
    }

    /// Exact state at load `fz` carrying soil torque `torque`: slip found along vertical
    /// equilibrium (slip bracketed in `[-0.99, 1]`). `None` when even full slip (`i = 1`)
    /// gives less torque, or the wheel bottoms out; `guess` is a previous state to start
    /// from.
    pub fn at_torque(
        &self,
        fz: f64,
        torque: f64,
        guess: Option<&WheelState>,
    ) -> Option<WheelState> {
        self.at_torque_saturating(fz, torque, guess, None)
    }

    /// As [`WheelSoil::at_torque`], with `t_sat` a torque the wheel never reaches (e.g. just
    /// above its full-slip torque), which speeds up solves close to saturation.
    pub fn at_torque_saturating(
        &self,
        fz: f64,
        torque: f64,
        guess: Option<&WheelState>,
        t_sat: Option<f64>,
    ) -> Option<WheelState> {
        // The joint Newton step is fast from a nearby state (warm starts inside the speed
        // solvers) but unreliable from far away, where the bracketed solve takes over.
        let near = |g: &WheelState| {
            (torque - g.torque).abs() <= 0.1 * g.torque.abs().max(1e-3 * fz * self.radius)
                && (fz - g.load).abs() <= 0.1 * fz
        };
        if let Some(g) = guess
            && g.mode == ContactMode::Rigid
            && self.mode(fz) == ContactMode::Rigid
            && near(g)
            && let Some(s) = self.at_torque_newton(fz, torque, g, t_sat)
        {
            return Some(s);
        }
        self.at_torque_bracketed(fz, torque, guess, t_sat)
    }

    /// Joint Newton iteration on `(theta1, i)` for `W = fz`, `T = torque` from a nearby
    /// rigid state (one contact evaluation per iteration); `None` when it leaves the
    /// admissible region or does not settle in a few steps.
    fn at_torque_newton(
        &self,
        fz: f64,
        torque: f64,
        g: &WheelState,
        t_sat: Option<f64>,
    ) -> Option<WheelState> {
        let tol_t = 1e-9 * torque.abs().max(1e-3 * fz * self.radius);
        let phi = saturation_map(torque, t_sat);
        let target = phi(torque).0;
        let (pg, dpg) = phi(g.torque);
        let mut di0 = if g.dtorque_dslip > 0.0 {
            (target - pg) / (dpg * g.dtorque_dslip)
        } else {
            0.0
        };
        di0 = di0.clamp(-0.5, 0.5);
        let mut i = (g.slip + di0).clamp(-0.99, 1.0);
        let mut theta = g.theta1 + g.dtheta_dslip * (i - g.slip) + g.dtheta_dload * (fz - g.load);
        if !(theta > 0.0) {
            theta = g.theta1;
        }
        let cap = self.rigid.theta_cap();
        for _ in 0..20 {
            if !(theta > 0.0 && theta <= cap) {
                return None;
            }
            let (c, gr) = self.rigid.integrate_with_gradient(theta, i);
            let r1 = c.load - fz;
            if r1.abs() <= 1e-9 * fz && (c.torque - torque).abs() <= tol_t {
                let sinkage = self.rigid.sinkage_for_theta(theta);
                return Some(rigid_state(fz, i, theta, sinkage, &c, &gr, self.radius));
            }
            let (pt, dpt) = phi(c.torque);
            let r2 = pt - target;
            let jac = [
                [gr.d_theta1[0], gr.d_slip[0]],
                [dpt * gr.d_theta1[3], dpt * gr.d_slip[3]],
            ];
            let d = crate::numeric::linalg::solve(jac, [-r1, -r2])?;
            // Damped step: at most 0.5 in slip and 30 % in entry angle.
            let scale = 1f64
                .min(0.5 / d[1].abs().max(1e-300))
                .min(0.3 * theta / d[0].abs().max(1e-300));
            let (dt, dis) = (scale * d[0], scale * d[1]);
            let ni = i + dis;
            if ni > 1.0 + 1e-9 {
                // The torque needs more than full slip, or the step overshoots: let the
                // bracketed solve decide.
                if i >= 1.0 {
                    return None;
                }
                i = 1.0;
            } else {
                i = ni.max(-0.99);
            }
            theta += dt;
        }
        None
    }

    /// Bracketed version of [`WheelSoil::at_torque`]: safeguarded Newton on `phi(T(i))`
    /// with an exact sinkage solve per slip.
    fn at_torque_bracketed(
        &self,
        fz: f64,
        torque: f64,
        guess: Option<&WheelState>,
        t_sat: Option<f64>,
    ) -> Option<WheelState> {
        let phi = saturation_map(torque, t_sat);
        let target = phi(torque).0;
        let (mut lo, mut hi) = (-0.99, 1.0);
        let (mut i, mut theta) = match guess {
            Some(g) if g.dtorque_dslip > 0.0 => {
                let (pg, dpg) = phi(g.torque);
                let i = (g.slip + (target - pg) / (dpg * g.dtorque_dslip)).clamp(lo, hi);
                (
                    i,
                    Some(g.theta1 + g.dtheta_dslip * (i - g.slip)).filter(|t| *t > 0.0),
                )
            }
            Some(g) => (g.slip, Some(g.theta1).filter(|t| *t > 0.0)),
            None => (0.05, None),
        };
        let tol = 1e-9 * torque.abs().max(1e-3 * fz * self.radius);
        let mut hi_checked = false;
        // A purely rigid SCM contact without damping has one entry angle at every slip: the
        // iterations then need only the torque and its slope there (one integration each),
        // and the full state is built once at the end.
        let fixed = match &self.rigid {
            RigidContact::Scm(w)
                if self.mode(fz) == ContactMode::Rigid && self.flexible_weight(fz).0 <= 0.0 =>
            {
                self.rigid
                    .slip_free_entry(fz, theta.or(guess.map(|g| g.theta1)))
                    .map(|t| (w, t))
            }
            _ => None,
        };
        let full = |i: f64, theta: Option<f64>| match fixed {
            Some((_, th)) => self.at_slip(fz, i, Some(th)),
            None => self.at_slip(fz, i, theta),
        };
        for _ in 0..60 {
            let cheap = fixed.map(|(w, th)| w.torque_and_slip_slope(th, i));
            let eval = match cheap {
                Some((t, s)) => Ok((t, s)),
                None => Err(full(i, theta)),
            };
            let st = match eval {
                Ok((t, s)) => Probe::Cheap {
                    torque: t,
                    slope: s,
                },
                Err(WheelSolve::State(s)) => Probe::Full(s),
                Err(WheelSolve::Bottomed) => {
                    // Deeper slip-sinkage bottoms first: treat as "too much slip".
                    if i <= lo + 1e-12 {
                        return None;
                    }
                    hi = i;
                    hi_checked = true;
                    i = 0.5 * (lo + hi);
                    continue;
                }
            };
            let (st_torque, st_slope) = st.torque_and_slope();
            if (st_torque - torque).abs() <= tol {
                return st.state(|| full(i, theta));
            }
            let (p, dp) = phi(st_torque);
            let f = p - target;
            if f < 0.0 {
                lo = i;
                if i >= 1.0 {
                    return None;
                }
            } else {
                hi = i;
                hi_checked = true;
            }
            if hi - lo < 1e-13 {
                return st.state(|| full(i, theta));
            }
            let slope = dp * st_slope;
            let newton = if slope > 0.0 { i - f / slope } else { f64::NAN };
            let next = if newton > lo && newton < hi {
                newton
            } else if !hi_checked && f < 0.0 {
                hi_checked = true;
                1.0
            } else {
                0.5 * (lo + hi)
            };
            if let Probe::Full(st) = &st {
                theta = Some((st.theta1 + st.dtheta_dslip * (next - i)).max(0.5 * st.theta1))
                    .filter(|t| *t > 0.0);
            }
            i = next;
        }
        None
    }

    /// One Newton step of vertical equilibrium from the cached entry angle `theta_prev` at
    /// load `fz` and slip `i`, returning the first-order corrected state (with the new entry
    /// angle to cache). At a steady state the step vanishes and the state is exact.
    pub fn linearize(&self, fz: f64, slip: f64, theta_prev: f64) -> WheelSolve {
        if self.mode(fz) == ContactMode::Flexible {
            return self.flexible_state(fz, slip);
        }
        if !(theta_prev > 0.0) || !(fz > 0.0) {
            return self.at_slip(fz, slip, None);
        }
        let (c, g) = self.rigid.integrate_with_gradient(theta_prev, slip);
        let wt = g.d_theta1[0];
        if !(wt > 0.0) {
            return self.at_slip(fz, slip, Some(theta_prev));
        }
        let dtheta = (fz - c.load) / wt;
        // Large corrections mean the cache is stale: solve properly instead.
        if dtheta.abs() > 0.05 * theta_prev || theta_prev + dtheta > self.rigid.theta_cap() {
            return self.at_slip(fz, slip, Some(theta_prev));
        }
        let theta = theta_prev + dtheta;
        let corrected = ContactIntegrals {
            load: fz,
            thrust: c.thrust + g.d_theta1[1] * dtheta,
            resistance: c.resistance + g.d_theta1[2] * dtheta,
            drawbar_pull: c.drawbar_pull + (g.d_theta1[1] - g.d_theta1[2]) * dtheta,
            torque: c.torque + g.d_theta1[3] * dtheta,
            peak_pressure: c.peak_pressure,
        };
        let sinkage = self.rigid.sinkage_for_theta(theta);
        self.blend(rigid_state(
            fz,
            slip,
            theta,
            sinkage,
            &corrected,
            &g,
            self.radius,
        ))
    }
}

fn saturation_map(target: f64, t_sat: Option<f64>) -> impl Fn(f64) -> (f64, f64) {
    let sat = t_sat.filter(|&ts| target > 0.0 && ts > target);
    move |t: f64| match sat {
        Some(ts) if t < ts => (-(1.0 - t / ts).ln(), 1.0 / (ts - t)),
        Some(ts) => {
            let d = 1.0 / (ts - target);
            (-(1.0 - target / ts).ln() + (t - target) * d, d)
        }
        None => (t, 1.0),
    }
}

/// One probe of the bracketed torque inversion: a full state, or the torque and its slip
/// slope alone at a fixed entry angle.
enum Probe {
    Full(WheelState),
    Cheap { torque: f64, slope: f64 },
}

impl Probe {
    fn torque_and_slope(&self) -> (f64, f64) {
        match self {
            Probe::Full(s) => (s.torque, s.dtorque_dslip),
            Probe::Cheap { torque, slope } => (*torque, *slope),
        }
    }

    /// The full state (built by `full` for a cheap probe).
    fn state(self, full: impl FnOnce() -> WheelSolve) -> Option<WheelState> {
        match self {
            Probe::Full(s) => Some(s),
            Probe::Cheap { .. } => match full() {
                WheelSolve::State(s) => Some(s),
                WheelSolve::Bottomed => None,
            },
        }
    }
}

/// A rigid-wheel state with derivatives along `W = Fz` from the contact gradient.
fn rigid_state(
    fz: f64,
    slip: f64,
    theta1: f64,
    sinkage: f64,
    c: &ContactIntegrals,
    g: &ContactGradient,
    radius: f64,
) -> WheelState {
    let wt = g.d_theta1[0];
    let (dth_di, dth_dfz) = if wt > 0.0 {
        (-g.d_slip[0] / wt, 1.0 / wt)
    } else {
        (0.0, 0.0)
    };
    let dp_t = g.d_theta1[1] - g.d_theta1[2];
    let dp_i = g.d_slip[1] - g.d_slip[2];
    WheelState {
        mode: ContactMode::Rigid,
        flex_weight: 0.0,
        load: fz,
        slip,
        theta1,
        sinkage,
        torque: c.torque,
        drawbar_pull: c.drawbar_pull,
        thrust: c.thrust,
        resistance: c.resistance,
        rolling_radius: radius,
        dtorque_dslip: g.d_slip[3] + g.d_theta1[3] * dth_di,
        ddp_dslip: dp_i + dp_t * dth_di,
        dtorque_dload: g.d_theta1[3] * dth_dfz,
        ddp_dload: dp_t * dth_dfz,
        dtheta_dslip: dth_di,
        dtheta_dload: dth_dfz,
    }
}

/// Carcass contribution `p_c` to the ground pressure (Pa): the mean pressure of the tyre's
/// hard-ground footprint at `nominal_load` less the inflation pressure, floored at zero
/// (PHYSICS-NOTES §5: "pc from hard-ground deflection"). Deflection `W / k_t`, footprint
/// length `2 sqrt(2 r d - d^2)`, width `b`.
pub fn carcass_pressure(tyre: &Tyre, nominal_load: f64) -> f64 {
    if !(nominal_load > 0.0) {
        return 0.0;
    }
    let d = (nominal_load / tyre.vertical_stiffness).min(tyre.radius);
    let l = 2.0 * (2.0 * tyre.radius * d - d * d).max(0.0).sqrt();
    if !(l > 0.0) {
        return 0.0;
    }
    (nominal_load / (tyre.width * l) - tyre.inflation_pressure).max(0.0)
}

#[cfg(test)]
#[path = "wheel_tests.rs"]
mod tests;
