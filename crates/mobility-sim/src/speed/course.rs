//! The quasi-static steady state when the wheels depend on the speed (SCM damping): the
//! full-throttle run from rest followed in speed, with the required torque taken at each
//! speed, on the tractive-effort envelope or gear by gear under a shift schedule (as in
//! [`crate::powertrain::schedule`]).
//!
//! With damping the torque the wheels need grows with the speed, so the fixed point
//! `V = S(V)` of the speed-independent solver can be far from where a secant lands: an
//! iterate past the speed the cap torque can hold reads as traction-limited although the
//! run settles below it on the engine. And the constant-torque schedule ([`crate::powertrain::Powertrain::scheduled_speed_at_output_torque`])
//! decides every shift at one required torque. With damping the requirement grows with the
//! speed, and the fixed point `V = S(V)` of that schedule can be missing: at a slightly lower
//! torque the run shifts up and settles far above, at a slightly higher one it stays below
//! (the Chrono-equivalent HMMWV on LETE sand with damping: `S` jumps from 18.3 to 9.75 m/s
//! across 9.75 m/s). Here the course is followed in vehicle speed `V`. With `w(V) = V
//! kappa(V)` the gearbox output speed and `t(V)` the output torque the traction balance at
//! `V` needs ([`super::engine_speed::drive_ratio`]), the surplus of gear `k` is
//! `f_k(V) = T_k(w(V)) - t(V)` on the full-throttle curve `T_k`:
//!
//! Envelope (no schedule): the steady state is the first `V` where `f(V) = T(w(V)) - t(V)`
//! falls to 0, `T` the envelope. Under a schedule:
//!
//! 1. in gear `k` from `V0` (0 at the start): the run accelerates to the first `V > V0`
//!    where `f_k` falls to 0, steady there, unless the in-gear shaft reaches the upshift
//!    speed first (`w(V_up) = up g_k`);
//! 2. after an upshift at `V_up`: if `f_{k+1}(V_up) > 0` step 1 in gear `k + 1`, else the
//!    run slows to the highest `V < V_up` where `f_{k+1}` is back at 0, steady unless that
//!    lies below the downshift speed (`w = down g_{k+1}`): then the gearbox hunts between
//!    the two gears;
//! 3. a speed the largest torque cannot hold at all (the traction balance's deficit) counts as a
//!    deficit: where the fall found is the edge of such speeds, the steady state is
//!    traction-limited there ([`super::capped`], whose root is that edge).
//!
//! The first fall (or last rise) is looked for on steps of at most [`STEP`] (and at least
//! [`SCAN`] of them) and refined by Brent; a dip narrower than a step is missed (the time
//! domain would see it).
//! `w(V) = target` is solved by Brent on a bracket grown from below (`w` rises with `V`).

use super::capped::capped_speed;
use super::engine_speed::drive_ratio;
use super::quasi_static::{Launch, QuasiStaticSolution, balance_at};
use super::traction::Equilibrium;
use super::{Immobility, SpeedProblem};
use crate::error::{Result, SimError};
use crate::numeric::roots::{Bracket, RootOptions, brent};
use crate::terramechanics::wheel::{WheelSoil, WheelState};

/// Fewest steps of the scan for the first fall or last rise of a surplus.
const SCAN: usize = 8;

/// Longest step of that scan (m/s).
const STEP: f64 = 2.0;

/// The surplus given to a speed the cap torque cannot hold (N m, a deficit beyond any
/// engine's).
const CAPPED_SURPLUS: f64 = -1e9;

/// Highest vehicle speed searched (m/s).
const V_MAX: f64 = 100.0;

/// One point of the course: the balance at `V` and its drive ratio.
enum Point {
    /// Mobile at `V`: output speed per unit speed, required output torque, the balance.
    At {
        kappa: f64,
        t_out: f64,
        eq: Box<Equilibrium>,
    },
    /// Even the cap torque leaves a deficit at `V`: the run cannot reach it.
    Capped,
    /// Immobile at `V`.
    Immobile(Immobility),
}

/// How a scan for a sign change ended.
enum Found {
    /// A sign change of the surplus at this speed (a root or the edge of capped speeds).
    Root(f64),
    /// No sign change in the interval.
    None,
}

/// The full-throttle curve in use: one gear, or the envelope.
#[derive(Clone, Copy)]
enum Curve {
    Gear(usize),
    Envelope,
}

struct Course<'a, 'p> {
    p: &'a SpeedProblem<'p>,
    launch: &'a Launch,
    warm: std::cell::RefCell<[WheelState; 2]>,
}

impl Course<'_, '_> {
    /// The largest driven-wheel torque at `v`: the launch control's cap where it holds one,
    /// else the engine's stall torque or the most the weakest driven wheel takes at `v`
    /// ([`peak_torque`]; with damping more than the full-slip torque at rest, the launch's
    /// `t_start`, and no longer at full slip: a wheel spinning fast rides up on the damping).
    fn torque_bound(&self, v: f64) -> f64 {
        let l = self.launch;
        if l.limited || !(v > 0.0) {
            return l.t_cap;
        }
        let p = self.p;
        let loads = p.wheel_loads(0.0, p.vehicle.aero_drag(v));
        let pv = p.at_speed(v);
        let stall = p.wheel_torque_from_output(p.powertrain.envelope(0.0).1);
        (0..2)
            .filter(|&k| p.driven()[k])
            .map(|k| peak_torque(&pv.wheels[k], loads[k]))
            .fold(stall, f64::min)
    }

    fn at(&self, v: f64) -> Result<Point> {
        let t_hi = self.torque_bound(v);
        let mut warm = self.warm.borrow_mut();
        Ok(match balance_at(self.p, v, t_hi, &mut warm)? {
            Err(reason) => Point::Immobile(reason),
            Ok(eq) if eq.capped => Point::Capped,
            Ok(eq) => match drive_ratio(self.p, &eq) {
                Some((kappa, t_out)) => Point::At {
                    kappa,
                    t_out,
                    eq: Box::new(eq),
                },
                None => Point::Capped,
            },
        })
    }

    /// Surplus of `curve` at `v` ([`CAPPED_SURPLUS`] where the cap torque cannot hold `v`),
    /// `Err(reason)` where the vehicle is immobile.
    fn surplus(&self, curve: Curve, v: f64) -> Result<std::result::Result<f64, Immobility>> {
        let pt = self.p.powertrain;
        Ok(match self.at(v)? {
            Point::At { kappa, t_out, .. } => Ok(match curve {
                Curve::Gear(k) => pt.output_torque(k, v * kappa),
                Curve::Envelope => pt.envelope(v * kappa).1,
            } - t_out),
            Point::Capped => Ok(CAPPED_SURPLUS),
            Point::Immobile(reason) => Err(reason),
        })
    }

    /// The speed at which the gearbox output turns at `w_target`, from `v0` up (`w(V)`
    /// rises with `V`); `None` when it is not reached below [`V_MAX`] or the run cannot be
    /// there.
    fn speed_at_output(&self, w_target: f64, v0: f64) -> Result<Option<f64>> {
        let g = |v: f64| -> Result<Option<f64>> {
            Ok(match self.at(v)? {
                Point::At { kappa, .. } => Some(v * kappa - w_target),
                _ => None,
            })
        };
        let lo = v0.max(0.0);
        let Some(g_lo) = g(lo)? else {
            return Ok(None);
        };
        if g_lo >= 0.0 {
            return Ok(Some(lo));
        }
        let mut hi = (2.0 * lo).max(1.0);
        let g_hi = loop {
            match g(hi.min(V_MAX))? {
                Some(x) if x >= 0.0 => break x,
                Some(_) if hi < V_MAX => hi *= 2.0,
                _ => return Ok(None),
            }
        };
        let hi = hi.min(V_MAX);
        let br = Bracket::new(lo, g_lo, hi, g_hi).ok_or_else(|| {
            SimError::numerical("steady speed", "lost the output-speed bracket".to_string())
        })?;
        let root = brent(
            |v| g(v).ok().flatten().unwrap_or(f64::NAN),
            br,
            RootOptions {
                x_tol: 1e-12 * hi,
                f_tol: 1e-10 * w_target.abs().max(1e-6),
                max_iter: 100,
            },
        );
        if !(root.converged && root.fx.is_finite()) {
            return Err(SimError::numerical(
                "steady speed",
                format!(
                    "the speed of output speed {w_target} rad/s did not converge in [{lo}, {hi}] m/s"
                ),
            ));
        }
        Ok(Some(root.x))
    }

    /// Scans `f_k` from `from` towards `to` (either direction) for the first point where its
    /// sign differs from its sign at `from`, refining by Brent.
    fn first_change(
        &self,
        curve: Curve,
        from: f64,
        to: f64,
    ) -> Result<std::result::Result<Found, Immobility>> {
        let mut a = from;
        let mut fa = match self.surplus(curve, a)? {
            Ok(f) => f,
            Err(r) => return Ok(Err(r)),
        };
        let rising = fa < 0.0;
        let steps = ((to - from).abs() / STEP).ceil().max(SCAN as f64) as usize;
        for j in 1..=steps {
            let b = from + (to - from) * j as f64 / steps as f64;
            let fb = match self.surplus(curve, b)? {
                Ok(f) => f,
                Err(r) => return Ok(Err(r)),
            };
            if (fb >= 0.0) == rising {
                let f = |v: f64| match self.surplus(curve, v) {
                    Ok(Ok(f)) => f,
                    _ => f64::NAN,
                };
                let br = Bracket::new(a, fa, b, fb).ok_or_else(|| {
                    SimError::numerical("steady speed", "lost the bracket".to_string())
                })?;
                let root = brent(
                    f,
                    br,
                    RootOptions {
                        x_tol: 1e-10 * b.abs().max(1e-3),
                        f_tol: 1e-9,
                        max_iter: 100,
                    },
                );
                if !(root.converged && root.fx.is_finite()) {
                    return Err(SimError::numerical(
                        "steady speed",
                        format!("no convergence of the torque surplus between {a} and {b} m/s"),
                    ));
                }
                return Ok(Ok(Found::Root(root.x)));
            }
            (a, fa) = (b, fb);
        }
        Ok(Ok(Found::None))
    }

    /// A steady (or hunting) solution at `v` on `curve` (`gear` reported); at the edge of
    /// the speeds the cap torque can hold (a surplus left at the sign change), or beyond
    /// it, the traction-limited state there.
    fn solution(
        &self,
        v: f64,
        curve: Curve,
        hunting: Option<(f64, f64)>,
    ) -> Result<QuasiStaticSolution> {
        let edge = hunting.is_none()
            && match self.surplus(curve, v)? {
                // A root leaves a residual far below 1e-6 of the stall torque.
                Ok(f) => f.abs() > 1e-6 * self.p.powertrain.output_torque(0, 0.0).abs(),
                Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
            };
        if edge {
            // Just past the edge: the cap cannot hold the speed, Phi(t_cap; V) < 0.
            return self.capped(v * (1.0 + 1e-9) + 1e-12);
        }
        Ok(match self.at(v)? {
            Point::At { eq, kappa, .. } => QuasiStaticSolution {
                speed: v,
                immobility: None,
                wheels: Some(eq.states),
                gear: match curve {
                    Curve::Gear(k) => k,
                    Curve::Envelope => self.p.powertrain.envelope(v * kappa).0,
                },
                wheel_torque: eq.torque,
                hunting,
            },
            Point::Capped => self.capped(v)?,
            Point::Immobile(reason) => QuasiStaticSolution::immobile(reason),
        })
    }

    fn capped(&self, v_wall: f64) -> Result<QuasiStaticSolution> {
        let mut warm = *self.warm.borrow();
        capped_speed(self.p, self.launch.t_cap, v_wall, &mut warm)
    }
}

/// The steady state of the run from rest (module docs), warm started from `warm`.
pub(super) fn steady(
    p: &SpeedProblem,
    launch: &Launch,
    warm: &mut [WheelState; 2],
) -> Result<QuasiStaticSolution> {
    let c = Course {
        p,
        launch,
        warm: std::cell::RefCell::new(*warm),
    };
    let Some((up, down)) = p.powertrain.schedule else {
        return match c.first_change(Curve::Envelope, 0.0, V_MAX)? {
            Err(reason) => Ok(QuasiStaticSolution::immobile(reason)),
            Ok(Found::Root(v)) => c.solution(v, Curve::Envelope, None),
            Ok(Found::None) => Err(SimError::numerical(
                "steady speed",
                format!("the envelope still accelerates at {V_MAX} m/s"),
            )),
        };
    };
    let gears = &p.powertrain.gears;
    let n = gears.len();
    let (mut k, mut v0) = (0usize, 0.0);
    match c.surplus(Curve::Gear(0), 0.0)? {
        Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
        // First gear cannot deliver the torque even at stall.
        Ok(f) if !(f > 0.0) => {
            return Ok(QuasiStaticSolution::immobile(Immobility::EngineLimited));
        }
        Ok(_) => {}
    }
    loop {
        // 1. Accelerate in gear k from v0 up to the upshift (or the search's end in top gear).
        let v_up = if k + 1 < n {
            c.speed_at_output(up * gears[k], v0)?
        } else {
            None
        };
        let end = v_up.unwrap_or(V_MAX);
        match c.first_change(Curve::Gear(k), v0, end)? {
            Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
            Ok(Found::Root(v)) => return c.solution(v, Curve::Gear(k), None),
            Ok(Found::None) => {}
        }
        let Some(v_up) = v_up else {
            // Top gear (or an upshift never reached) still pulls at the end of the search.
            return Err(SimError::numerical(
                "steady speed",
                format!("gear {} still accelerates at {end} m/s", k + 1),
            ));
        };
        // 2. Upshift at v_up.
        k += 1;
        match c.surplus(Curve::Gear(k), v_up)? {
            Err(reason) => return Ok(QuasiStaticSolution::immobile(reason)),
            Ok(f) if f > 0.0 => {
                v0 = v_up;
                continue;
            }
            Ok(_) => {}
        }
        let v_down = c.speed_at_output(down * gears[k], 0.0)?.unwrap_or(0.0);
        return match c.first_change(Curve::Gear(k), v_up, v_down)? {
            Err(reason) => Ok(QuasiStaticSolution::immobile(reason)),
            Ok(Found::Root(v)) => c.solution(v, Curve::Gear(k), None),
            // Hunting: reported as the quasi-static solver does, at the band's low end in
            // the upper gear.
            Ok(Found::None) => c.solution(v_down, Curve::Gear(k), Some((v_down, v_up))),
        };
    }
}

/// The largest soil torque wheel `w` takes at load `fz` over slips in `(0, 1]`: the best of
/// 40 equal steps, refined by golden-section search between its neighbours (0 when the
/// wheel bottoms at every slip).
fn peak_torque(w: &WheelSoil, fz: f64) -> f64 {
    const N: usize = 40;
    let t = |i: f64| {
        w.torque_at(fz, i, None)
            .map_or(f64::NEG_INFINITY, |(t, _)| t)
    };
    let grid: Vec<f64> = (1..=N).map(|j| t(j as f64 / N as f64)).collect();
    let (jbest, tbest) =
        grid.iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (j, x)| if x > b.1 { (j, x) } else { b },
            );
    if !tbest.is_finite() {
        return 0.0;
    }
    let h = 1.0 / N as f64;
    let centre = (jbest + 1) as f64 * h;
    let (mut a, mut b) = ((centre - h).max(0.0), (centre + h).min(1.0));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (t(x1), t(x2));
    for _ in 0..25 {
        if f1 < f2 {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + r * (b - a);
            f2 = t(x2);
        } else {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - r * (b - a);
            f1 = t(x1);
        }
    }
    tbest.max(f1).max(f2)
}
