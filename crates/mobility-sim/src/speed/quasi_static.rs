//! Quasi-static maximum speed: the steady balance of [`super`] solved directly.
//!
//! 1. Breakaway from rest: at `V = 0` every spinning wheel is at full slip, so the driven
//!    wheels can carry at most `T_start = min(T_stall, min_k T_k(i = 1))` each (open
//!    differentials); the other driven axle sits at the slip where its soil torque equals
//!    `T_start`, undriven axles at zero torque. No breakaway (`sum 2 DP <= resistance`) means
//!    immobile.
//! 2. Traction balance: the common wheel torque `T` with `Phi(T) = sum 2 DP_k(T) - F = 0`,
//!    where `F` is grade, rolling and aerodynamic resistance; Newton steps on `T` with
//!    `dPhi/dT = sum 2 (dDP/di)/(dT/di)`, safeguarded by the bracket `[0, T_start]`
//!    (`Phi(T_start) > 0`). Each `DP_k(T)` is an exact Wong-Reece (or flexible-tyre) state
//!    at vertical equilibrium, found by the robust torque inversion of the crate-private
//!    `speed::traction` module (warm start, cold start, slip bisection). A bracket that
//!    closes without a balance is an error, not an immobility.
//! 3. Engine: the gearbox output speed at which the full-throttle envelope (best gear) falls
//!    to the required output torque; vehicle speed from the wheel slips,
//!    `V = r omega (1 - i)`.
//! 4. Aerodynamic drag and its load transfer depend on `V`: steps 2-3 are repeated as a
//!    secant iteration on `V = S(V)` until the speed changes by less than `1e-8` relative
//!    (the inner solves leave `S` a few `1e-9` of noise; no convergence in 60 steps is an
//!    error). Where the wheels depend on the speed too (SCM damping,
//!    [`SpeedProblem::at_speed`]) the required torque grows with it and the run is followed
//!    in speed instead ([`super::course`]; the joint fast path is not used).
//! 5. Where full throttle would dig in at rest, the launch control of the time-domain model
//!    holds the wheels at the best-traction torque `t_cap` ([`launch`]); if even `t_cap`
//!    cannot balance the resistance at the engine's speed, the steady state is
//!    traction-limited, at the speed where `Phi(t_cap; V) = 0` (drag makes `Phi` fall with
//!    speed).
//! 6. Multi-pass (vehicle `multipass: true`, SCM rigid contact): in the steady state the rear
//!    wheels run in the rut the front wheels leave in that same state
//!    ([`SpeedProblem::with_front_rut`]); steps 2-5 are repeated with that rut until the
//!    speed is a fixed point (the launch is still judged on fresh soil). The time-domain
//!    solver records the front rut along the way and meets it a wheelbase later instead.

use super::engine_speed::{EngineSpeed, first_crossing, speed_for};
use super::traction::{
    Equilibrium, Unreachable, equilibrium, interior_peak, torque_by_slip_bisection, torque_state,
};
use super::{Immobility, SpeedProblem, joint};
use crate::error::{Result, SimError};
use crate::terramechanics::wheel::{WheelSolve, WheelState};

/// The steady state found by [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiStaticSolution {
    /// Maximum attainable speed (m/s); 0 when immobile.
    pub speed: f64,
    /// Why the vehicle is immobile, if it is.
    pub immobility: Option<Immobility>,
    /// Wheel states `[front, rear]` at the steady state (`None` when immobile).
    pub wheels: Option<[WheelState; 2]>,
    /// Gear index at the steady state.
    pub gear: usize,
    /// Torque per driven wheel (N m).
    pub wheel_torque: f64,
    /// Under a shift schedule that hunts between two gears (no steady state): the band of
    /// speeds `(low, high)` (m/s) the run cycles through; `speed` is then its low end.
    pub hunting: Option<(f64, f64)>,
}

impl QuasiStaticSolution {
    /// Speed 0, immobile for `reason`.
    pub(super) fn immobile(reason: Immobility) -> Self {
        QuasiStaticSolution {
            speed: 0.0,
            immobility: Some(reason),
            wheels: None,
            gear: 0,
            wheel_torque: 0.0,
            hunting: None,
        }
    }
}

/// How the vehicle gets going from rest (shared by both solvers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Launch {
    /// Driven-wheel torque available at rest, `min(T_stall, min_k T_k(i = 1))` (N m).
    pub t_start: f64,
    /// Largest driven-wheel torque the launch may use (N m): `t_start` when the wheels may
    /// spin freely, else the torque of best traction found by [`launch`], below which the
    /// drawbar-pull surplus is positive.
    pub t_cap: f64,
    /// Whether `t_cap < t_start`, i.e. full throttle would dig the wheels in at rest and the
    /// driver (or traction control) must hold the wheel torque at `t_cap` to break away.
    pub limited: bool,
    /// Wheel states at rest at `t_cap` (driven) and zero torque (undriven).
    pub states: [WheelState; 2],
}

/// The launch from rest, or why there is none.
///
/// At `V = 0` a spinning wheel is at full slip, where Wong-Reece slip-sinkage may leave
/// less drawbar pull than at moderate slip. The vehicle is mobile when *some* common
/// driven-wheel torque `T <= t_start` gives `Phi(T) = sum 2 DP_k(T) - F > 0` ("immobile
/// only when no slip gives enough thrust", DESIGN.md). `Phi(t_start)` is tried first; if it
/// is not positive, `Phi` is maximised, over the slip of the weakest driven wheel when it
/// limits the start (its torque may fall towards full slip, so `Phi` is searched whatever
/// the sign of `dPhi/dT` at `t_start`), else over `[0, t_start]` by a secant search on
/// `dPhi/dT`; the maximiser is the launch torque (the largest traction margin). Every wheel
/// state comes from the robust torque inversion of the crate-private `speed::traction` module.
///
/// When a driven wheel's torque-slip curve has an interior first peak below the stall
/// torque (full throttle would spin it past the peak), the launch holds the torque
/// [`LAUNCH_TORQUE_RESERVE`] below the lowest such peak with those wheels on the rising
/// branch, lowered further until it keeps that reserve at the loads of the acceleration
/// its own surplus gives (`hold_under_transfer`).
///
/// Last, the launch must not dig a wheel in under its own load transfer
/// (`speed::dig_in`): [`Immobility::Bottomed`] when it does.
pub fn launch(p: &SpeedProblem) -> std::result::Result<Launch, Immobility> {
    let l = launch_at_rest(p)?;
    if super::dig_in::launch_digs_in(p, &l) {
        return Err(Immobility::Bottomed);
    }
    Ok(l)
}

/// The launch analysis at the loads at rest (see [`launch`]).
fn launch_at_rest(p: &SpeedProblem) -> std::result::Result<Launch, Immobility> {
    let driven = p.driven();
    let loads0 = p.wheel_loads(0.0, 0.0);
    if !(loads0[0] > 0.0) {
        return Err(Immobility::TipOver);
    }
    let f0 = p.external_resistance(loads0, 0.0);
    if thrust_bound(p, loads0) <= f0 {
        return Err(Immobility::NoBreakaway);
    }
    let t_stall = p.wheel_torque_from_output(p.powertrain.envelope(0.0).1);
    let full = full_slip_states(p, loads0)?;
    let t_full = full
        .iter()
        .flatten()
        .map(|s| s.torque)
        .fold(f64::INFINITY, f64::min);
    let t_start = t_stall.min(t_full);
    if !(t_start > 0.0) {
        return Err(Immobility::NoBreakaway);
    }
    // A driven wheel whose torque-slip curve peaks inside the slip range, below what the
    // engine delivers at stall, would spin past the peak to full slip at full throttle: the
    // launch control then holds the torque the reserve below the lowest such peak, with
    // those wheels on the rising branch of their curves.
    let mut max_slip = [1.0; 2];
    let mut t_hold = f64::INFINITY;
    for k in 0..2 {
        if driven[k]
            && let Some((i_peak, t_peak)) = interior_peak(&p.wheels[k], loads0[k])
            && t_peak < t_stall
        {
            max_slip[k] = i_peak;
            t_hold = t_hold.min((1.0 - LAUNCH_TORQUE_RESERVE) * t_peak);
        }
    }
    let rest = RestBalance {
        p,
        driven,
        loads0,
        f0,
        full,
        max_slip,
    };
    let mut states = rest.towed_states()?;
    if t_hold.is_finite() {
        let t = t_hold.min(t_start);
        let (phi, dphi) = rest
            .eval(t, &mut states, true)
            .ok_or(Immobility::Bottomed)?;
        if phi > 0.0 {
            let (t_cap, states) = hold_under_transfer(p, &rest, t, states)?;
            return Ok(Launch {
                t_start,
                t_cap,
                limited: true,
                states,
            });
        }
        if dphi >= 0.0 {
            return Err(Immobility::NoBreakaway);
        }
        let best = rest.maximize_by_torque(states, t, dphi)?;
        let (t_cap, states) = hold_under_transfer(p, &rest, best.t_cap, best.states)?;
        return Ok(Launch {
            t_cap,
            states,
            ..best
        });
    }
    let (phi_s, dphi_s) = rest
        .eval(t_start, &mut states, true)
        .ok_or(Immobility::Bottomed)?;
    if phi_s > 0.0 {
        return Ok(Launch {
            t_start,
            t_cap: t_start,
            limited: false,
            states,
        });
    }
    // When the weakest driven wheel limits the start, search over its slip instead (no
    // torque inversion for it; the other driven axle follows by a warm Newton solve). Its
    // torque may fall towards full slip (`dT/di < 0` there), so the sign of `dPhi/dT` at
    // `t_start` says nothing about the surplus at lower slips: search whatever that sign.
    if t_full <= t_stall
        && let Some(result) = maximize_by_weak_slip(p, loads0, f0, states, t_start)
    {
        return result;
    }
    if dphi_s >= 0.0 {
        return Err(Immobility::NoBreakaway);
    }
    rest.maximize_by_torque(states, t_start, dphi_s)
}

/// Torque reserve of the launch control, as a fraction of the first peak of a driven
/// wheel's torque-slip curve.
///
/// On some soils `T(i)` peaks near zero slip, dips and rises again towards full slip. A
/// wheel held at a torque near that first peak is marginally stable (`dT/di = 0`): any
/// disturbance, e.g. the load transfer of the launch acceleration itself (1-3 % of the
/// front load for the HMMWV), lowers the peak below the held torque and the wheel spins up
/// to a high slip with less (often negative) pull. The launch control therefore holds the
/// torque this margin below the first peak, at the loads of the launch acceleration. With
/// it, the time-domain run from rest reproduces the quasi-static launch verdict (issue #9,
/// item 3: without it, points that launched quasi-statically at the peak torque spun in
/// place in the time domain).
pub const LAUNCH_TORQUE_RESERVE: f64 = 0.02;

/// The held launch torque `t` (the reserve below the interior torque peaks at rest) checked
/// under the load transfer of the acceleration its surplus gives, `a = Phi / m`: the peaks
/// of the held wheels at the transferred loads are lower (the front axle unloads), so `t`
/// is lowered to the reserve below them, a few fixed-point steps, while the surplus stays
/// positive; every other driven wheel must carry `t` on a rising branch. Returns the torque
/// and the wheel states at rest; [`Immobility::NoBreakaway`] when the surplus vanishes.
fn hold_under_transfer(
    p: &SpeedProblem,
    rest: &RestBalance,
    t: f64,
    states: [WheelState; 2],
) -> std::result::Result<(f64, [WheelState; 2]), Immobility> {
    let (mut t, mut states) = (t, states);
    for _ in 0..6 {
        let (phi, _) = rest
            .eval(t, &mut states, false)
            .ok_or(Immobility::NoBreakaway)?;
        if !(phi > 0.0) {
            return Err(Immobility::NoBreakaway);
        }
        let loads = p.wheel_loads(phi / p.vehicle.mass, 0.0);
        if !(loads[0] > 0.0) {
            return Err(Immobility::TipOver);
        }
        let t_ok = (0..2)
            .filter(|&k| rest.driven[k] && rest.max_slip[k] < 1.0)
            .filter_map(|k| interior_peak(&p.wheels[k], loads[k]))
            .map(|(_, peak)| (1.0 - LAUNCH_TORQUE_RESERVE) * peak)
            .fold(t, f64::min);
        if t_ok >= t * (1.0 - 1e-6) {
            return Ok((t, states));
        }
        t = t_ok;
    }
    let (phi, _) = rest
        .eval(t, &mut states, false)
        .ok_or(Immobility::NoBreakaway)?;
    if phi > 0.0 {
        Ok((t, states))
    } else {
        Err(Immobility::NoBreakaway)
    }
}

/// Mohr-Coulomb bound on the thrust at rest (N): `H <= Fz tan(phi) + c b x` per wheel, with
/// `x` the contact's horizontal extent (at most the diameter), since shear support only adds
/// to the load the normal stress must carry. No thrust can beat a resistance above it.
fn thrust_bound(p: &SpeedProblem, loads0: [f64; 2]) -> f64 {
    let tan_phi = p.soil.tan_phi();
    let axles = p.vehicle.axles();
    (0..2)
        .map(|k| {
            2.0 * (loads0[k] * tan_phi
                + p.soil.cohesion * axles[k].tyre.width * 2.0 * axles[k].tyre.radius)
        })
        .sum()
}

/// The full-slip (`i = 1`) states of the driven wheels at rest (`None` for undriven axles);
/// [`Immobility::Bottomed`] when one of them bottoms out.
fn full_slip_states(
    p: &SpeedProblem,
    loads0: [f64; 2],
) -> std::result::Result<[Option<WheelState>; 2], Immobility> {
    let driven = p.driven();
    let mut full: [Option<WheelState>; 2] = [None, None];
    for k in 0..2 {
        if driven[k] {
            match p.wheels[k].at_slip(loads0[k], 1.0, None) {
                WheelSolve::State(s) => full[k] = Some(s),
                WheelSolve::Bottomed => return Err(Immobility::Bottomed),
            }
        }
    }
    Ok(full)
}

/// The traction surplus at rest, `Phi(T) = sum 2 DP_k(T) - F`, as a function of the common
/// driven-wheel torque `T` (the search space of [`launch`]).
struct RestBalance<'p, 'a> {
    p: &'p SpeedProblem<'a>,
    driven: [bool; 2],
    /// Static wheel loads.
    loads0: [f64; 2],
    /// Resistance at rest.
    f0: f64,
    /// Full-slip states of the driven wheels.
    full: [Option<WheelState>; 2],
    /// Largest admissible slip per wheel: the slip of an interior torque peak the launch
    /// holds below (states on the rising branch), else 1.
    max_slip: [f64; 2],
}

impl RestBalance<'_, '_> {
    /// The torque at which wheel `k` saturates (just above its full-slip torque), if driven.
    fn t_sat(&self, k: usize) -> Option<f64> {
        self.full[k].map(|s| s.torque * (1.0 + 1e-6) + 1e-9)
    }

    /// Empty states for the driven axles and towed (zero-torque) states for the others;
    /// [`Immobility::Bottomed`] when a towed wheel has no state.
    fn towed_states(&self) -> std::result::Result<[WheelState; 2], Immobility> {
        let (p, loads0) = (self.p, self.loads0);
        let mut states = [
            p.wheels[0].empty_state(loads0[0]),
            p.wheels[1].empty_state(loads0[1]),
        ];
        for k in 0..2 {
            if !self.driven[k] {
                states[k] = torque_state(&p.wheels[k], loads0[k], 0.0, None, None)
                    .ok_or(Immobility::Bottomed)?;
            }
        }
        Ok(states)
    }

    /// `(Phi(t), dPhi/dT)` with the driven axles at torque `t` (warm-started from `states`
    /// unless `first`), updating `states`; `None` when a driven wheel has no state at `t`.
    fn eval(&self, t: f64, states: &mut [WheelState; 2], first: bool) -> Option<(f64, f64)> {
        let mut dphi = 0.0;
        for (k, state) in states.iter_mut().enumerate() {
            if self.driven[k] {
                let s = match self.full[k] {
                    Some(fs)
                        if self.max_slip[k] >= 1.0 && (fs.torque - t).abs() <= 1e-12 * t.abs() =>
                    {
                        fs
                    }
                    _ => {
                        let guess = if first { None } else { Some(&*state) };
                        let w = &self.p.wheels[k];
                        let s = torque_state(w, self.loads0[k], t, guess, self.t_sat(k))?;
                        if s.slip > self.max_slip[k] {
                            torque_by_slip_bisection(w, self.loads0[k], t, self.max_slip[k])?
                        } else {
                            s
                        }
                    }
                };
                if s.dtorque_dslip > 0.0 {
                    dphi += 2.0 * s.ddp_dslip / s.dtorque_dslip;
                }
                *state = s;
            }
        }
        Some((
            2.0 * (states[0].drawbar_pull + states[1].drawbar_pull) - self.f0,
            dphi,
        ))
    }

    /// Maximises `Phi` on `[0, t_start]` by a secant (Illinois) search on `dPhi/dT`, from
    /// the breakaway `states` at `t_start` (where the slope is `dphi_s < 0`); the maximiser
    /// is the launch torque if its surplus is positive.
    fn maximize_by_torque(
        &self,
        mut states: [WheelState; 2],
        t_start: f64,
        dphi_s: f64,
    ) -> std::result::Result<Launch, Immobility> {
        let start_states = states;
        let mut lo_states = states;
        let (phi0, dphi0) = self
            .eval(0.0, &mut lo_states, true)
            .ok_or(Immobility::Bottomed)?;
        if phi0 > 0.0 {
            return Ok(Launch {
                t_start,
                t_cap: 0.0,
                limited: true,
                states: lo_states,
            });
        }
        if dphi0 <= 0.0 {
            return Err(Immobility::NoBreakaway);
        }
        let (mut a, mut da) = (0.0, dphi0);
        let (mut b, mut db) = (t_start, dphi_s);
        let mut side = 0i32;
        let mut best: Option<(f64, f64, [WheelState; 2])> = None;
        states = start_states;
        for _ in 0..40 {
            let t = if (da - db).abs() > 0.0 {
                (a * db - b * da) / (db - da)
            } else {
                0.5 * (a + b)
            };
            let t = if t > a && t < b { t } else { 0.5 * (a + b) };
            let (phi, dphi) = self
                .eval(t, &mut states, false)
                .ok_or(Immobility::Bottomed)?;
            if best
                .as_ref()
                .is_none_or(|bb: &(f64, f64, [WheelState; 2])| phi > bb.0)
            {
                best = Some((phi, t, states));
            }
            if b - a <= 1e-4 * t_start || dphi.abs() <= 1e-12 {
                break;
            }
            if dphi > 0.0 {
                a = t;
                da = dphi;
                if side == 1 {
                    db *= 0.5;
                }
                side = 1;
            } else {
                b = t;
                db = dphi;
                if side == -1 {
                    da *= 0.5;
                }
                side = -1;
            }
        }
        match best {
            Some((phi, t, states)) if phi > 0.0 => Ok(Launch {
                t_start,
                t_cap: t,
                limited: true,
                states,
            }),
            _ => Err(Immobility::NoBreakaway),
        }
    }
}

/// `max_s Phi(s)` over the slip `s` of the weakest driven wheel (the other driven axle at the
/// same torque), by an Illinois secant search on `dPhi/ds` from `s = 1` (where
/// `dPhi/ds < 0`) and a small slip (where it is positive). `states` hold the full-slip
/// state of the weakest wheel and the matching state of the other axle. `None` when no
/// point with `dPhi/ds > 0` is found, for the caller's torque search to take over.
fn maximize_by_weak_slip(
    p: &SpeedProblem,
    loads0: [f64; 2],
    f0: f64,
    states: [WheelState; 2],
    t_start: f64,
) -> Option<std::result::Result<Launch, Immobility>> {
    let driven = p.driven();
    let weak = (0..2).find(|&k| driven[k] && (states[k].slip - 1.0).abs() < 1e-12)?;
    let other = (0..2).find(|&k| driven[k] && k != weak);
    let slope = |st: &[WheelState; 2]| {
        let w = &st[weak];
        let mut d = 2.0 * w.ddp_dslip;
        if let Some(o) = other
            && st[o].dtorque_dslip > 0.0
        {
            d += 2.0 * st[o].ddp_dslip / st[o].dtorque_dslip * w.dtorque_dslip;
        }
        d
    };
    let eval = |s: f64, st: &mut [WheelState; 2]| -> Option<(f64, f64)> {
        let guess = Some(st[weak].theta1).filter(|t| *t > 0.0);
        let WheelSolve::State(w) = p.wheels[weak].at_slip(loads0[weak], s, guess) else {
            return None;
        };
        st[weak] = w;
        if let Some(o) = other {
            st[o] = torque_state(&p.wheels[o], loads0[o], w.torque, Some(&st[o]), None)?;
        }
        Some((
            2.0 * (st[0].drawbar_pull + st[1].drawbar_pull) - f0,
            slope(st),
        ))
    };
    let (mut b, mut gb) = (1.0, slope(&states));
    let mut best = (
        2.0 * (states[0].drawbar_pull + states[1].drawbar_pull) - f0,
        states,
    );
    let mut st = states;
    let mut left = None;
    for s0 in [0.05, 0.0] {
        let (phi, g) = eval(s0, &mut st)?;
        if phi > best.0 {
            best = (phi, st);
        }
        if g > 0.0 {
            left = Some((s0, g));
            break;
        }
    }
    let (mut a, mut ga) = left?;
    let mut side = 0i32;
    for _ in 0..40 {
        if b - a <= 1e-4 {
            break;
        }
        let s = (a * gb - b * ga) / (gb - ga);
        let s = if s > a && s < b { s } else { 0.5 * (a + b) };
        let (phi, g) = eval(s, &mut st)?;
        if phi > best.0 {
            best = (phi, st);
        }
        if g > 0.0 {
            a = s;
            ga = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = s;
            gb = g;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    let (phi, states) = best;
    Some(if phi > 0.0 {
        Ok(Launch {
            t_start,
            t_cap: states[weak].torque,
            limited: true,
            states,
        })
    } else {
        Err(Immobility::NoBreakaway)
    })
}

/// Solves the quasi-static maximum speed: the joint Newton fast path (the crate-private
/// module `speed::joint`: one damped Newton iteration on all unknowns at once) when it
/// converges to an admissible first crossing with every driven wheel on the rising branch
/// of its torque-slip curve (`dT/di > 0`), else the bracketed sequence of the module docs.
pub fn solve(p: &SpeedProblem) -> Result<QuasiStaticSolution> {
    solve_with(p, true)
}

/// As [`solve`]; `fast = false` skips the joint Newton fast path (used to test the two
/// against each other).
pub fn solve_with(p: &SpeedProblem, fast: bool) -> Result<QuasiStaticSolution> {
    let l = match launch(p) {
        Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
        Ok(l) => l,
    };
    let mut sol = steady(p, &l, fast)?;
    // 6. Multi-pass: the rear wheels run in the front wheels' rut of the same steady state;
    // the fixed point is found by substitution (the rut's depth and yield stress depend on
    // the front load only, its shear on the front slip, which the rear changes little).
    for _ in 0..MULTIPASS_ITERATIONS {
        let Some(front) = sol.wheels.map(|w| w[0]) else {
            break;
        };
        let Some(q) = p.with_front_rut(&front) else {
            break;
        };
        let next = steady(&q, &l, fast)?;
        let done = next.immobility == sol.immobility
            && (next.speed - sol.speed).abs() <= MULTIPASS_TOL * sol.speed.max(1e-3);
        sol = next;
        if done {
            break;
        }
    }
    Ok(sol)
}

/// The traction balance at speed `V` (steps 2 of the module docs, the wheels at `V`), warm
/// started from and updating `warm`; `Err(reason)` when the vehicle is immobile there.
pub(super) fn balance_at(
    p: &SpeedProblem,
    v: f64,
    t_start: f64,
    warm: &mut [WheelState; 2],
) -> Result<std::result::Result<Equilibrium, Immobility>> {
    let drag = p.vehicle.aero_drag(v);
    let loads = p.wheel_loads(0.0, drag);
    if !(loads[0] > 0.0) {
        return Ok(Err(Immobility::EngineLimited));
    }
    let f = p.external_resistance(loads, drag);
    Ok(
        match equilibrium(&p.at_speed(v), loads, f, t_start, warm)? {
            Ok(eq) => {
                *warm = eq.states;
                Ok(eq)
            }
            // An undriven wheel bottoms out towed (reported as engine-limited, as the other
            // failures of the speed map).
            Err(Unreachable::Towed) => Err(Immobility::EngineLimited),
            Err(Unreachable::Bottomed) => Err(Immobility::Bottomed),
        },
    )
}

/// Relative tolerance of the speed fixed point `V = S(V)` (module docs, step 4).
const SPEED_FIXED_POINT_TOL: f64 = 1e-8;

/// Substitution steps of the multi-pass fixed point at most, and its relative tolerance on
/// the speed.
const MULTIPASS_ITERATIONS: usize = 12;
const MULTIPASS_TOL: f64 = 1e-10;

/// Steps 2-5 of the module docs (and the joint fast path) for the launch `l`: the steady state
/// of `p`, whose rear wheels may run in a rut ([`SpeedProblem::with_front_rut`]) while the
/// launch was judged on fresh soil.
fn steady(p: &SpeedProblem, l: &Launch, fast: bool) -> Result<QuasiStaticSolution> {
    let t_start = l.t_cap;
    let start = l.states;
    // Fast path, accepted only on the rising branch of every driven wheel's torque-slip
    // curve: where `dT/di < 0` (the torque may fall past a peak near zero slip) the wheel
    // spin is unstable, no run from rest settles there, and the bracketed solve finds the
    // steady state the vehicle reaches.
    // The joint solution (engine row on the envelope) is accepted when the engine side,
    // solved again on its own (envelope or shift schedule), gives the same speed and gear.
    let engine_agrees = |js: &joint::JointSolution| {
        (0..2).all(|k| !p.driven()[k] || js.states[k].dtorque_dslip > 0.0)
            && first_crossing(p, &js.states, js.torque).is_some_and(|(v, g)| {
                g == js.gear && (v - js.speed).abs() <= 1e-6 * js.speed.max(1e-3)
            })
    };
    // Under a shift schedule the run mostly settles below the envelope's gear, where the joint
    // solve is rejected: it is skipped (measured: 988 against 904 us mean per mobile call).
    // With SCM damping the wheels depend on the speed, which the joint solve holds fixed.
    let joint = (fast && p.powertrain.schedule.is_none() && !p.speed_dependent())
        .then(|| joint::solve_joint(p, t_start))
        .flatten()
        .filter(|js| engine_agrees(js));
    if let Some(js) = joint {
        return Ok(QuasiStaticSolution {
            speed: js.speed,
            immobility: None,
            wheels: Some(js.states),
            gear: js.gear,
            wheel_torque: js.torque,
            hunting: None,
        });
    }
    // 2-4. Equilibrium and speed, iterated on the drag. `Err(reason)`: immobile.
    let mut warm = start;
    if p.speed_dependent() {
        // The required torque grows with the speed: follow the run in speed.
        return super::course::steady(p, l, &mut warm);
    }
    type Step = std::result::Result<(EngineSpeed, Equilibrium), Immobility>;
    let map = |v: f64, warm: &mut [WheelState; 2]| -> Result<Step> {
        let eq = match balance_at(p, v, t_start, warm)? {
            Ok(eq) => eq,
            Err(reason) => return Ok(Err(reason)),
        };
        let Some(at) = speed_for(p, &eq) else {
            return Ok(Err(Immobility::EngineLimited));
        };
        Ok(Ok((at, eq)))
    };
    let (mut at, mut eq) = match map(0.0, &mut warm)? {
        Ok(step) => step,
        Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
    };
    let mut v1 = at.speed;
    if p.vehicle.aero_drag(1.0) > 0.0 && v1 > 0.0 {
        // Secant on h(V) = S(V) - V, starting from V0 = 0, V1 = S(0).
        let (mut va, mut ha) = (0.0, v1);
        let mut vb = v1;
        let mut converged = false;
        for _ in 0..60 {
            let (a, e) = match map(vb, &mut warm)? {
                Ok(step) => step,
                Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
            };
            let s = a.speed;
            let hb = s - vb;
            eq = e;
            at = a;
            v1 = s;
            // S(V) carries the inner solves' noise, a few 1e-9 relative.
            if hb.abs() <= SPEED_FIXED_POINT_TOL * s.max(1e-3) {
                converged = true;
                break;
            }
            let slope = (hb - ha) / (vb - va);
            let next = if slope.abs() > 1e-12 && (slope < 0.0) {
                vb - hb / slope
            } else {
                s
            };
            va = vb;
            ha = hb;
            vb = if next.is_finite() && next >= 0.0 {
                next
            } else {
                s
            };
        }
        if !converged {
            return Err(SimError::numerical(
                "steady speed",
                format!(
                    "the speed fixed point V = S(V) (drag, SCM damping) did not converge in 60 \
                     secant steps (last {vb} m/s, S = {v1} m/s)"
                ),
            ));
        }
    }
    if eq.capped {
        // Traction-limited: with the wheels held at the cap torque (the launch control keeps
        // them at the best-traction torque) the pull balances the resistance at a speed below
        // the engine's; find it by Brent on the surplus Phi(t_cap; V) over [0, V_engine].
        return super::capped::capped_speed(p, t_start, v1, &mut warm);
    }
    Ok(QuasiStaticSolution {
        speed: v1,
        immobility: None,
        wheels: Some(eq.states),
        gear: at.gear,
        wheel_torque: eq.torque,
        hunting: at.hunting,
    })
}
