//! Whether a launch from rest digs a wheel in under its own load transfer (used by
//! [`super::quasi_static::launch`]).

use super::SpeedProblem;
use super::quasi_static::Launch;
use super::traction::torque_state;
use crate::terramechanics::wheel::WheelSolve;

/// Whether the launch acceleration moves enough load onto a wheel to bottom it out.
///
/// Accelerating at `a` moves `m a h / L` from the front axle to the rear, which lowers the
/// front wheels' full-slip torque, hence (open differentials) the common launch torque and
/// the surplus `Phi(a)`: the launch acceleration is the fixed point `a* = Phi(a*) / m`, below
/// the `Phi(0) / m` of the loads at rest. With `a_b` the smallest acceleration at whose loads
/// a wheel bottoms out (at its launch slip), the launch digs in when `a_b <= Phi(0) / m` and
/// the surplus at `a_b` still drives the vehicle at least that hard, `Phi(a_b) / m >= a_b`
/// (the fixed point lies beyond `a_b`). With the SCM wheel, whose sinkage depends on the load
/// alone, this decides soils whose static load is just below what they carry at the ground
/// clearance, as the time-domain run from rest does.
pub(super) fn launch_digs_in(p: &SpeedProblem, l: &Launch) -> bool {
    let m = p.vehicle.mass;
    let loads0 = p.wheel_loads(0.0, 0.0);
    let phi0: f64 = (0..2).map(|k| 2.0 * l.states[k].drawbar_pull).sum::<f64>()
        - p.external_resistance(loads0, 0.0);
    if !(phi0 > 0.0) {
        return false;
    }
    let bottoms = |a: f64| {
        let loads = p.wheel_loads(a, 0.0);
        (0..2).any(|k| p.wheels[k].bottoms(loads[k], l.states[k].slip))
    };
    let a0 = phi0 / m;
    if !bottoms(a0) {
        return false;
    }
    // The threshold a_b in (0, a0]: bottoms(0) is false (the launch found states at rest).
    let (mut lo, mut hi) = (0.0, a0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if bottoms(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // The surplus just below the threshold, at the launch torque those loads allow.
    let loads = p.wheel_loads(lo, 0.0);
    let driven = p.driven();
    let mut t = l.t_cap;
    for k in 0..2 {
        if driven[k] {
            match p.wheels[k].at_slip(loads[k], 1.0, None) {
                WheelSolve::State(s) => t = t.min(s.torque),
                WheelSolve::Bottomed => return true,
            }
        }
    }
    let mut phi = -p.external_resistance(loads, 0.0);
    for k in 0..2 {
        let tk = if driven[k] { t } else { 0.0 };
        match torque_state(&p.wheels[k], loads[k], tk, Some(&l.states[k]), None) {
            Some(s) => phi += 2.0 * s.drawbar_pull,
            None => return true,
        }
    }
    phi / m >= lo
}
