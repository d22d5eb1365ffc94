//! The traction-limited steady state (step 5 of [`super::quasi_static`]): the wheels held
//! at the launch's cap torque, the speed where their pull balances the resistance.

use super::quasi_static::QuasiStaticSolution;
use super::traction::torque_state;
use super::{Immobility, SpeedProblem};
use crate::error::{Result, SimError};
use crate::numeric::roots::{Bracket, RootOptions, brent};
use crate::terramechanics::wheel::WheelState;
use crate::terramechanics::wong_reece::WongReece;

/// Steady speed with the driven wheels at torque `t_cap`: the root in `(0, v_engine]` of
/// `Phi(V) = sum 2 DP_k(t_cap; Fz_k(V)) - F(V)`, which falls with speed through the drag.
pub(super) fn capped_speed(
    p: &SpeedProblem,
    t_cap: f64,
    v_engine: f64,
    warm: &mut [WheelState; 2],
) -> Result<QuasiStaticSolution> {
    let driven = p.driven();
    let surplus = |v: f64, warm: &mut [WheelState; 2]| -> Option<f64> {
        let drag = p.vehicle.aero_drag(v);
        let loads = p.wheel_loads(0.0, drag);
        if !(loads[0] > 0.0) {
            return None;
        }
        let pv = p.at_speed(v);
        for k in 0..2 {
            let target = if driven[k] { t_cap } else { 0.0 };
            warm[k] = torque_state(&pv.wheels[k], loads[k], target, Some(&warm[k]), None)?;
        }
        Some(
            2.0 * (warm[0].drawbar_pull + warm[1].drawbar_pull)
                - p.external_resistance(loads, drag),
        )
    };
    let fail = |message: String| Err(SimError::numerical("traction-limited speed", message));
    let (Some(f0), Some(f1)) = (surplus(0.0, warm), surplus(v_engine, warm)) else {
        return fail(format!(
            "no wheel state at the cap torque {t_cap} N m at rest or at {v_engine} m/s"
        ));
    };
    // The launch (fresh soil) found a surplus at the cap at rest; with the rear wheels in the
    // front ruts it can be gone: the vehicle breaks away, then stops in its ruts.
    if p.rear_in_rut && !(f0 > 0.0) {
        return Ok(QuasiStaticSolution::immobile(Immobility::NoBreakaway));
    }
    // `capped` means a deficit at the engine's speed: else a solver inconsistency.
    let Some(br) = Bracket::new(0.0, f0, v_engine, f1).filter(|_| f0 > 0.0) else {
        return fail(format!(
            "the surplus at the cap torque {t_cap} N m, {f0} N at rest and {f1} N at \
             {v_engine} m/s, brackets no speed"
        ));
    };
    let mut states = *warm;
    let root = brent(
        |v| surplus(v, &mut states).unwrap_or(f64::NAN),
        br,
        RootOptions {
            x_tol: 1e-10 * v_engine.max(1e-3),
            f_tol: 1e-10 * p.weight,
            max_iter: 100,
        },
    );
    if !(root.converged && root.fx.is_finite()) {
        return fail(format!(
            "no convergence in [0, {v_engine}] m/s at the cap torque {t_cap} N m (last {} m/s, \
             surplus {} N)",
            root.x, root.fx
        ));
    }
    let v = root.x;
    let mut states = *warm;
    surplus(v, &mut states);
    let w_out = {
        let pt = p.powertrain;
        let n_axles = driven.iter().filter(|d| **d).count() as f64;
        let mut kappa = 0.0;
        for k in 0..2 {
            if driven[k] {
                kappa += 1.0
                    / (states[k].rolling_radius
                        * WongReece::velocity_ratio(states[k].slip).max(1e-12));
            }
        }
        v * kappa / (n_axles * pt.final_drive)
    };
    Ok(QuasiStaticSolution {
        speed: v,
        immobility: None,
        wheels: Some(states),
        gear: p.powertrain.gear_at(w_out),
        wheel_torque: t_cap,
        hunting: None,
    })
}
