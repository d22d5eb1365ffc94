//! The quasi-static traction balance at fixed wheel loads ([`equilibrium`]) and the wheel
//! torque inversion it shares with the launch analysis ([`torque_state`]).
//!
//! Torque inversion. A warm-started [`WheelSoil::at_torque_saturating`] is fast near the
//! state it starts from, but far from it its first (linearised) step can land on a braking
//! slip where the wheel bottoms out, which it reports as "no state" although the torque is
//! reachable (e.g. the HMMWV at slope 4.48 deg on a soft `n < 1` soil: from the launch state
//! at `T = 1445 N m` the step to `T = 723 N m` lands on `i = -0.99`). A failed warm start is
//! therefore retried cold and then by a bisection on the slip, which uses that the soil
//! torque rises with slip and that a wheel bottoms only at slips beyond some valid one (deep
//! braking or driving slip-sinkage): a bottomed slip below a valid one bounds the search from
//! below, one above it from above. Only when all three fail is the torque unreachable at that
//! load (above the full-slip torque, or every slip that could carry it bottoms out).
//!
//! Balance. The common driven-wheel torque `T` in `[0, t_hi]` with
//! `Phi(T) = sum 2 DP_k(T) - F = 0`: safeguarded Newton on a bracket that shrinks from above
//! past unreachable torques. A bracket that closes without a balance, or without any
//! reachable torque, is a solver failure ([`SimError::Numerical`] naming the loads, the
//! resistance and the bracket), never a verdict on the vehicle.

use super::SpeedProblem;
use crate::error::{Result, SimError};
use crate::numeric::roots::{Bracket, RootOptions, brent};
use crate::terramechanics::wheel::{WheelSoil, WheelSolve, WheelState};

/// Traction equilibrium at fixed loads: the common driven-wheel torque and wheel states.
pub(super) struct Equilibrium {
    pub torque: f64,
    pub states: [WheelState; 2],
    /// True when even the cap torque leaves a deficit (`Phi(t_hi) < 0`): the balance then
    /// holds only at a lower resistance (speed) with the wheels at the cap.
    pub capped: bool,
}

/// Why no traction balance exists at the given loads (a verdict on the vehicle, not a
/// solver failure).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Unreachable {
    /// An undriven wheel has no state at zero torque (it bottoms out towed).
    Towed,
    /// A driven wheel bottoms out at every probed slip (with SCM the sinkage does not
    /// depend on slip, so a wheel too heavily loaded for the soil bottoms at all of them).
    Bottomed,
}

/// Exact state of wheel `w` at load `fz` carrying soil torque `torque`, or `None` when no
/// slip gives that torque (module docs): [`WheelSoil::at_torque_saturating`] from `warm`,
/// then from a cold start, then [`torque_by_slip_bisection`].
pub(super) fn torque_state(
    w: &WheelSoil,
    fz: f64,
    torque: f64,
    warm: Option<&WheelState>,
    t_sat: Option<f64>,
) -> Option<WheelState> {
    w.at_torque_saturating(fz, torque, warm, t_sat)
        .or_else(|| warm.and_then(|_| w.at_torque_saturating(fz, torque, None, t_sat)))
        .or_else(|| torque_by_slip_bisection(w, fz, torque, 1.0))
}

/// Slips tried, in order, for a first valid state of [`torque_by_slip_bisection`]: from
/// the usual sinkage minimum (near zero slip) outwards.
const PROBE_SLIPS: [f64; 8] = [0.0, 0.05, -0.05, 0.2, -0.2, 0.5, -0.5, 0.9];

/// The last-resort torque inversion: bisection on the slip `i` in `[-0.99, max_slip]` for
/// `T(i) = torque` at load `fz`, every slip solved for vertical equilibrium from scratch.
/// `max_slip` is tried first (a torque above `T(max_slip)` is not met below it, as `T` rises
/// with slip up to its first peak); a bottomed slip bounds the bracket on its side of the
/// last valid slip (module docs).
pub(super) fn torque_by_slip_bisection(
    w: &WheelSoil,
    fz: f64,
    torque: f64,
    max_slip: f64,
) -> Option<WheelState> {
    let tol = 1e-9 * torque.abs().max(1e-3 * fz * w.rigid().radius());
    let solve = |i: f64, guess: Option<f64>| match w.at_slip(fz, i, guess) {
        WheelSolve::State(s) => Some(s),
        WheelSolve::Bottomed => None,
    };
    let top = solve(max_slip, None);
    if let Some(s) = top {
        if (s.torque - torque).abs() <= tol {
            return Some(s);
        }
        if s.torque < torque {
            return None;
        }
    }
    let mut valid = top.or_else(|| {
        PROBE_SLIPS
            .iter()
            .filter(|&&i| i < max_slip)
            .find_map(|&i| solve(i, None))
    })?;
    let (mut lo, mut hi) = (-0.99, max_slip);
    if valid.torque < torque {
        lo = valid.slip;
    } else {
        hi = valid.slip;
    }
    for _ in 0..100 {
        if (valid.torque - torque).abs() <= tol {
            return Some(valid);
        }
        if hi - lo <= 1e-13 {
            return None;
        }
        let i = 0.5 * (lo + hi);
        match solve(i, Some(valid.theta1).filter(|t| *t > 0.0)) {
            Some(s) => {
                if s.torque < torque {
                    lo = i;
                } else {
                    hi = i;
                }
                valid = s;
            }
            None if i < valid.slip => lo = i,
            None => hi = i,
        }
    }
    None
}

/// The first interior peak of the torque-slip curve `T(i)` of wheel `w` at load `fz`: the
/// slip and torque of the first local maximum in `(-0.3, 1)` (`None` when `T` rises all
/// the way to full slip, the usual case). A scan in steps of 0.05 from the braking side,
/// refined by golden-section search.
///
/// Past such a peak a wheel under a held torque just below it spins up when the peak
/// drops (the curve dips below the torque), so the launch holds the torque below the peak
/// ([`super::quasi_static::LAUNCH_TORQUE_RESERVE`]).
pub(super) fn interior_peak(w: &WheelSoil, fz: f64) -> Option<(f64, f64)> {
    if let Some(curve) = w.torque_slope_curve(fz) {
        return interior_peak_by_slope(curve);
    }
    interior_peak_by_scan(w.torque_curve(fz))
}

/// [`interior_peak`] on the torque alone (`None` where the wheel bottoms).
fn interior_peak_by_scan(torque: impl Fn(f64) -> Option<f64>) -> Option<(f64, f64)> {
    const STEP: f64 = 0.05;
    let mut prev: Option<(f64, f64)> = None;
    let mut rising = false;
    let mut found = None;
    for j in -6..20 {
        let i = f64::from(j) * STEP;
        let Some(t) = torque(i) else {
            (prev, rising) = (None, false);
            continue;
        };
        if let Some((ip, tp)) = prev {
            if t < tp && rising {
                found = Some(ip);
                break;
            }
            rising = t > tp;
        }
        prev = Some((i, t));
    }
    let centre = found?;
    // Golden-section search for the maximum on [centre - STEP, centre + STEP], to a slip
    // interval of 1e-4 (16 steps): the torque is flat at its peak, so the peak torque is
    // then exact to about 1e-9 relative, far inside the launch's 2 % reserve.
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (centre - STEP, (centre + STEP).min(1.0));
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut tc, mut td) = (torque(c)?, torque(d)?);
    for _ in 0..16 {
        if tc > td {
            b = d;
            (d, td) = (c, tc);
            c = b - g * (b - a);
            tc = torque(c)?;
        } else {
            a = c;
            (c, tc) = (d, td);
            d = a + g * (b - a);
            td = torque(d)?;
        }
    }
    let (i, t) = if tc > td { (c, tc) } else { (d, td) };
    Some((i, t))
}

/// [`interior_peak`] where the torque's slip derivative comes with it at the cost of one
/// integration (SCM without damping: the entry angle is the same at every slip): the slope
/// at 13 slips `-0.25, -0.15, ..., 0.95` (clear of the kink at `i = 0`); the first peak is
/// where it turns from rising to falling, refined by Brent on `dT/di = 0` to `1e-7` in slip.
fn interior_peak_by_slope(curve: impl Fn(f64) -> (f64, f64)) -> Option<(f64, f64)> {
    let mut prev: Option<(f64, f64)> = None;
    for j in 0..13 {
        let i = -0.25 + 0.1 * f64::from(j);
        let (t, s) = curve(i);
        if !(t.is_finite() && s.is_finite()) {
            prev = None;
            continue;
        }
        if let Some((ip, sp)) = prev
            && sp > 0.0
            && s <= 0.0
        {
            let br = Bracket::new(ip, sp, i, s)?;
            let root = brent(
                |x| curve(x).1,
                br,
                RootOptions {
                    x_tol: 1e-7,
                    f_tol: 0.0,
                    max_iter: 60,
                },
            );
            let (a, b) = (curve(root.x).0, curve(ip).0.max(curve(i).0));
            return Some(if a >= b { (root.x, a) } else { (ip, b) });
        }
        prev = Some((i, s));
    }
    None
}

/// Relative width (of `t_hi`) below which the torque bracket of [`equilibrium`] counts as
/// closed: the convergence tolerance of the bracket.
const CLOSED: f64 = 1e-13;

/// Traction equilibrium at fixed `loads` and resistance `f`, with the driven-wheel torque in
/// `[0, t_hi]`; `warm` holds the previous states (the breakaway states on the first call).
///
/// `Ok(Err(Unreachable::Towed))` when an undriven wheel has no towed state,
/// `Ok(Err(Unreachable::Bottomed))` when a driven wheel bottoms out at full slip and at every
/// slip of [`PROBE_SLIPS`]; an error when the bracket closes without a balance (module docs).
pub(super) fn equilibrium(
    p: &SpeedProblem,
    loads: [f64; 2],
    f: f64,
    t_hi: f64,
    warm: &[WheelState; 2],
) -> Result<std::result::Result<Equilibrium, Unreachable>> {
    let driven = p.driven();
    for k in 0..2 {
        let bottoms = |i: f64| p.wheels[k].bottoms(loads[k], i);
        if driven[k] && bottoms(1.0) && PROBE_SLIPS.iter().all(|&i| bottoms(i)) {
            return Ok(Err(Unreachable::Bottomed));
        }
    }
    // Undriven axles: towed at zero torque.
    let mut states = *warm;
    for k in 0..2 {
        if !driven[k] {
            match torque_state(&p.wheels[k], loads[k], 0.0, Some(&warm[k]), None) {
                Some(s) => states[k] = s,
                None => return Ok(Err(Unreachable::Towed)),
            }
        }
    }
    let eval = |t: f64, states: &mut [WheelState; 2]| -> Option<(f64, f64)> {
        let mut phi = -f;
        let mut dphi = 0.0;
        for k in 0..2 {
            if driven[k] {
                let s = torque_state(&p.wheels[k], loads[k], t, Some(&states[k]), None)?;
                states[k] = s;
                if s.dtorque_dslip > 0.0 {
                    dphi += 2.0 * s.ddp_dslip / s.dtorque_dslip;
                }
            }
            phi += 2.0 * states[k].drawbar_pull;
        }
        Some((phi, dphi))
    };
    let (mut lo, mut hi) = (0.0, t_hi);
    // Start from the warm torque (the previous solution or T_start).
    let mut t = driven
        .iter()
        .zip(warm)
        .filter(|(d, _)| **d)
        .map(|(_, s)| s.torque)
        .fold(0.0, f64::max)
        .clamp(0.0, t_hi);
    let tol_f = 1e-10 * p.weight;
    let mut reached = false;
    for _ in 0..80 {
        let Some((phi, dphi)) = eval(t, &mut states) else {
            // Not reachable at these loads even by the robust inversion (above full slip):
            // shrink from above.
            hi = t;
            t = 0.5 * (lo + hi);
            continue;
        };
        reached = true;
        if phi.abs() <= tol_f || hi - lo <= CLOSED * t_hi {
            let capped = phi < -tol_f && t >= t_hi * (1.0 - 1e-9);
            return Ok(Ok(Equilibrium {
                torque: t,
                states,
                capped,
            }));
        }
        if phi > 0.0 {
            hi = t;
        } else {
            lo = t;
        }
        let newton = if dphi > 0.0 { t - phi / dphi } else { f64::NAN };
        t = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    let what = if reached {
        "no balance"
    } else {
        "no reachable driven-wheel torque"
    };
    Err(SimError::numerical(
        "traction balance",
        format!(
            "{what} in the torque bracket [{lo}, {hi}] N m (cap {t_hi} N m) at wheel loads \
             {loads:?} N against a resistance of {f} N"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::{interior_peak_by_scan, interior_peak_by_slope};
    use crate::Soil;
    use crate::terramechanics::wheel::WheelSoil;
    use crate::terramechanics::wong_reece::WongReeceOptions;
    use crate::vehicle::Vehicle;

    /// A smooth curve with its first peak at `i0` and a valley after it.
    fn bump(i0: f64) -> impl Fn(f64) -> (f64, f64) {
        move |i: f64| {
            let x = 4.0 * (i - i0);
            (1000.0 * (x.sin() + 0.1 * i), 1000.0 * (4.0 * x.cos() + 0.1))
        }
    }

    #[test]
    fn both_peak_searches_find_a_known_peak() {
        // dT/di = 0 at cos x = -0.025: x = acos(-0.025), i = i0 + x / 4 (the first with x > 0
        // past the rise), and both searches agree with it.
        for i0 in [-0.6, -0.45, -0.2, 0.0] {
            let want = i0 + (-0.025f64).acos() / 4.0;
            if !(-0.25..0.95).contains(&want) {
                continue;
            }
            let c = bump(i0);
            let (is, ts) = interior_peak_by_slope(&c).expect("peak by slope");
            let (ic, tc) = interior_peak_by_scan(|i| Some(c(i).0)).expect("peak by scan");
            assert!((is - want).abs() < 1e-6, "{is} vs {want}");
            assert!((ic - want).abs() < 1e-3, "{ic} vs {want}");
            assert!((ts - c(want).0).abs() < 1e-6 * c(want).0.abs(), "{ts}");
            assert!((tc - ts).abs() < 1e-5 * ts.abs(), "{tc} vs {ts}");
        }
        // A curve that rises to full slip has no interior peak.
        let rising = |i: f64| (i + i * i, 1.0 + 2.0 * i);
        assert!(interior_peak_by_slope(rising).is_none());
        assert!(interior_peak_by_scan(|i| Some(rising(i).0)).is_none());
    }

    #[test]
    fn on_scm_wheels_the_slope_search_agrees_with_the_scan() {
        let v = Vehicle::hmmwv().expect("fixture");
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/soils");
        let mut checked = 0;
        for e in std::fs::read_dir(dir).expect("fixtures") {
            let soil = Soil::from_ron_file(e.expect("entry").path()).expect("soil");
            let mut t = v.front.tyre.clone();
            t.contact = crate::vehicle::ContactModel::Rigid;
            let w = WheelSoil::new(&t, &soil, 0.406, 6000.0, WongReeceOptions::default());
            for fz in [2000.0, 6000.0, 12000.0] {
                let Some(curve) = w.torque_slope_curve(fz) else {
                    continue;
                };
                let slope = interior_peak_by_slope(&curve);
                let scan = interior_peak_by_scan(w.torque_curve(fz));
                match (slope, scan) {
                    (None, None) => {}
                    (Some((_, a)), Some((_, b))) => {
                        assert!((a - b).abs() <= 1e-6 * b.abs(), "{}: {a} vs {b}", soil.name)
                    }
                    other => panic!("{} at {fz} N: {other:?}", soil.name),
                }
                checked += 1;
            }
        }
        assert!(checked >= 20, "{checked}");
    }
}
