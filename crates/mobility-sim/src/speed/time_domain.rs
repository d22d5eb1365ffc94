//! Time-domain maximum speed: accelerate from rest at full throttle until the speed is
//! steady (dissertation Sec. 4.2.1, Fig. 4.7).
//!
//! States: vehicle speed `V`, spin speed `omega_k` of each axle's wheels and, with a torque
//! converter, engine speed `omega_e`. Equations (straight climb, left and right alike):
//!
//! * `m dV/dt = sum_k 2 DP_k - W sin(theta) - sum f_r Fz - Ra(V)`;
//! * wheels and driveline, Lagrange with open differentials: the gearbox output turns at
//!   `omega_o = mean_{driven k} omega_k / fd`, so
//!   `M d(omega)/dt = -2 T_k + 2 T_w [k driven]` with the mass matrix
//!   `M_kl = 2 J_k delta_kl + J_refl c_k c_l`, `c_k = d omega_o / d omega_k`,
//!   `J_refl = J_out + J_turbine / g^2` (plus `J_engine / g^2` without a converter), and
//!   `T_w = eta T_turbine / (g fd n_driven_wheels)`;
//! * engine: `J_e d(omega_e)/dt = T_e(omega_e) - T_impeller(omega_e, omega_t)`,
//!   `omega_t = omega_o / g`;
//! * slip `i = (r omega - V) / max(r omega, V, v_eps)` (driving and braking slip of
//!   PHYSICS-NOTES §2, regularised below `v_eps` so that the start from rest is defined);
//! * axle loads from the slope weight transfer with the previous step's acceleration;
//! * wheel forces from the Wong-Reece (or flexible-tyre) model with the entry angle cached
//!   from the previous step and corrected by one Newton step of vertical equilibrium per
//!   step (exact at a steady state);
//! * gear: the best full-throttle gear at the current output speed after the shift latency,
//!   with 0.1 % hysteresis;
//! * launch control: when full throttle at rest would spin the weakest wheel into slip-sinkage
//!   with too little drawbar pull ([`super::quasi_static::launch`]), brake-based traction
//!   control holds the net torque of each driven wheel at the launch analysis'
//!   best-traction torque (as an electronic traction control does by braking the spinning
//!   wheels, or a driver by feathering the throttle); it is inactive at every steady state;
//! * a wheel that is not turning while the vehicle is at rest (or creeping slower than its
//!   stuck slip allows, see `Run::stick`) sticks: the soil balances the applied torque (the
//!   Wong-Reece state of that torque) instead of reacting as if rolling at zero slip.
//!
//! Integration: linearly implicit (Rosenbrock-)Euler with the analytic Jacobian, fixed step
//! (default 0.02 s). The wheel-slip dynamics are stiff (relaxation times of milliseconds);
//! the implicit step keeps them stable and its fixed points are exactly the equilibria of
//! the equations, so the steady speed does not depend on the step.
//!
//! Steady state: the Newton correction `-J^{-1} F` of the speed at the current state (the
//! distance to the equilibrium to first order) is below `steady_tol` relative, and the
//! acceleration below `accel_tol`, for `hold_time` seconds. Immobile: the speed stays
//! clamped at 0 with a steady spin for `hold_time` seconds, or a wheel bottoms out.

use super::ruts::RutTrack;
use super::{Immobility, SpeedProblem};
use crate::error::Result;
use crate::numeric::linalg;
use crate::terramechanics::wheel::{WheelSoil, WheelSolve, WheelState};
use crate::terramechanics::wong_reece::WongReece;

/// Settings of the time-domain run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeDomainOptions {
    /// Fixed time step (s).
    pub dt: f64,
    /// Longest simulated time (s).
    pub t_max: f64,
    /// Shortest simulated time before a steady state may be declared (s).
    pub t_min: f64,
    /// Slip regularisation speed `v_eps` (m/s).
    pub v_eps: f64,
    /// Relative distance of the speed to the equilibrium (Newton correction) that counts as
    /// steady.
    pub steady_tol: f64,
    /// Acceleration that counts as steady (m/s^2).
    pub accel_tol: f64,
    /// Time the steady criteria must hold (s).
    pub hold_time: f64,
    /// Gear-shift hysteresis on the full-throttle output torque (fraction).
    pub shift_hysteresis: f64,
    /// Keep a trajectory sample every this many steps (0: none).
    pub record_every: usize,
}

impl Default for TimeDomainOptions {
    /// `dt` 0.02 s, up to 3600 s, at least 2 s, `v_eps` 0.05 m/s, steady when the speed is
    /// within 1e-4 (relative) of the equilibrium and `|a| < 1e-3 m/s^2` for 1 s; 0.1 %
    /// shift hysteresis; no trajectory.
    fn default() -> Self {
        TimeDomainOptions {
            dt: 0.02,
            t_max: 3600.0,
            t_min: 2.0,
            v_eps: 0.05,
            steady_tol: 1e-4,
            accel_tol: 1e-3,
            hold_time: 1.0,
            shift_hysteresis: 0.001,
            record_every: 0,
        }
    }
}

/// One recorded instant of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Vehicle speed (m/s).
    pub speed: f64,
    /// Wheel spin speeds `[front, rear]` (rad/s).
    pub omega: [f64; 2],
    /// Slips `[front, rear]`.
    pub slip: [f64; 2],
    /// Engine speed (rad/s).
    pub engine_speed: f64,
    /// Gear index.
    pub gear: usize,
    /// Whether the launch-control brakes are limiting the drive torque.
    pub launch_brake: bool,
}

/// Result of a time-domain run.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDomainSolution {
    /// Steady speed (m/s); 0 when immobile.
    pub speed: f64,
    /// Why the vehicle is immobile, if it is.
    pub immobility: Option<Immobility>,
    /// Simulated time at the end (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// True when a steady state (or immobility) was certified before `t_max`.
    pub converged: bool,
    /// Gear at the end.
    pub gear: usize,
    /// Recorded samples (empty unless requested).
    pub trajectory: Vec<Sample>,
}

/// Slip and its partials `(i, di/dV, di/d(omega))` for wheel radius `r`.
fn slip(v: f64, omega: f64, r: f64, v_eps: f64) -> (f64, f64, f64) {
    let u = r * omega;
    if u >= v {
        if u >= v_eps {
            (((u - v) / u).min(1.0), -1.0 / u, r * v / (u * u))
        } else {
            ((u - v) / v_eps, -1.0 / v_eps, r / v_eps)
        }
    } else if v >= v_eps {
        let i = (u - v) / v;
        if i <= -0.99 {
            (-0.99, 0.0, 0.0)
        } else {
            (i, -u / (v * v), r / v)
        }
    } else {
        (((u - v) / v_eps).max(-0.99), -1.0 / v_eps, r / v_eps)
    }
}

/// Runs the vehicle from rest.
pub fn simulate(p: &SpeedProblem, opt: &TimeDomainOptions) -> Result<TimeDomainSolution> {
    let mut out = TimeDomainSolution {
        speed: 0.0,
        immobility: None,
        time: 0.0,
        steps: 0,
        converged: false,
        gear: 0,
        trajectory: Vec::new(),
    };
    let static_loads = p.wheel_loads(0.0, 0.0);
    if !(static_loads[0] > 0.0) {
        out.immobility = Some(Immobility::TipOver);
        out.converged = true;
        return Ok(out);
    }
    let Some(theta) = initial_entry_angles(p, static_loads) else {
        out.immobility = Some(Immobility::Bottomed);
        out.converged = true;
        return Ok(out);
    };
    let run = Run::new(p, opt);
    let mut s = State::at_rest(&run, theta);
    let dt = opt.dt;
    let n_steps = (opt.t_max / dt).ceil() as usize;
    for step in 0..n_steps {
        let t = step as f64 * dt;
        let Some((sample, steady)) = run.step(&mut s, t)? else {
            out.immobility = Some(Immobility::Bottomed);
            out.converged = true;
            out.time = t;
            out.steps = step;
            out.gear = s.gear;
            return Ok(out);
        };
        if opt.record_every > 0 && step % opt.record_every == 0 {
            out.trajectory.push(sample);
        }
        s.hold = if steady { s.hold + dt } else { 0.0 };
        if s.hold >= opt.hold_time && t >= opt.t_min {
            out.speed = s.v;
            out.converged = true;
            if s.v <= 0.0 {
                out.immobility = Some(Immobility::NoBreakaway);
            }
            out.time = t + dt;
            out.steps = step + 1;
            out.gear = s.gear;
            return Ok(out);
        }
    }
    out.speed = s.v;
    out.time = n_steps as f64 * dt;
    out.steps = n_steps;
    out.gear = s.gear;
    Ok(out)
}

/// Entry angles of the wheels rolling at zero slip under the static loads, the cache the
/// first step starts from; `None` when a wheel bottoms out.
fn initial_entry_angles(p: &SpeedProblem, static_loads: [f64; 2]) -> Option<[f64; 2]> {
    let mut theta = [0.0f64; 2];
    for k in 0..2 {
        match p.wheels[k].at_slip(static_loads[k], 0.0, None) {
            WheelSolve::State(s) => theta[k] = s.theta1,
            WheelSolve::Bottomed => return None,
        }
    }
    Some(theta)
}

/// The fixed data of one run.
struct Run<'p, 'a> {
    p: &'p SpeedProblem<'a>,
    opt: &'p TimeDomainOptions,
    driven: [bool; 2],
    /// Number of driven wheels.
    n_dw: f64,
    /// Unloaded tyre radii `[front, rear]`.
    radii: [f64; 2],
    /// Spin inertia of one wheel per axle.
    spin: [f64; 2],
    /// `c_k = d omega_o / d omega_k`: `1 / (n_driven_axles fd)` for a driven axle, else 0.
    c: [f64; 2],
    /// Whether a torque converter (and so an engine-speed state) is present.
    has_tc: bool,
    /// Launch control: the best-traction drive torque per wheel, when full throttle would
    /// dig the wheels in at rest.
    t_cap: Option<f64>,
}

/// The integrated state and the caches carried from step to step.
struct State {
    /// Vehicle speed (m/s).
    v: f64,
    /// Wheel spin speeds `[front, rear]` (rad/s).
    w: [f64; 2],
    /// Engine speed (rad/s); the turbine speed without a converter.
    we: f64,
    /// Gear index.
    gear: usize,
    /// Time of the last gear shift (s).
    last_shift: f64,
    /// Acceleration of the previous step (m/s^2), for the load transfer.
    accel: f64,
    /// Entry angles cached from the previous step.
    theta: [f64; 2],
    /// Last stuck-wheel states, warm starts of the next stick test.
    stick_cache: [Option<WheelState>; 2],
    /// How long the steady criteria have held (s).
    hold: f64,
    /// Front ruts on their way to the rear axle (multi-pass).
    ruts: RutTrack,
}

/// The powertrain at the current state: torques, partials and the launch-control brake.
struct Drive {
    /// Current gear ratio.
    g: f64,
    /// Partial of the turbine (or engine) torque in the turbine speed.
    ct_dt: f64,
    /// Partial of the turbine torque in the engine speed.
    ct_de: f64,
    /// Net engine torque `T_e - T_impeller`.
    f_e: f64,
    /// Its partial in the engine speed.
    fe_de: f64,
    /// Its partial in the turbine speed.
    fe_dt: f64,
    /// Driveline inertia reflected to the gearbox output.
    j_refl: f64,
    /// Wheel torque per unit turbine torque, `eta / (g fd n_driven_wheels)`.
    k_w: f64,
    /// Whether the launch-control brakes limit the drive torque.
    capped: bool,
    /// Net drive torque per driven wheel.
    t_w: f64,
    /// 0 while the brakes hold the drive torque (it then does not depend on the speeds).
    drive_gain: f64,
}

/// Loads, slips and wheel forces at the current state.
struct Contact {
    /// Per-wheel loads `[front, rear]`.
    loads: [f64; 2],
    /// Aerodynamic drag.
    drag: f64,
    /// Its partial in the speed.
    ddrag: f64,
    /// Slips and partials `(i, di/dV, di/d(omega))` per axle.
    sl: [(f64, f64, f64); 2],
    /// Wheels sticking at rest.
    stuck: [bool; 2],
    /// Soil torque per wheel.
    tq: [f64; 2],
    /// Drawbar pull per wheel.
    dp: [f64; 2],
    /// Partial of the torque in the slip.
    dtq: [f64; 2],
    /// Partial of the drawbar pull in the slip.
    ddp: [f64; 2],
    /// The front wheel state (for the rut it leaves).
    front: Option<WheelState>,
}

impl<'p, 'a> Run<'p, 'a> {
    /// Reads the constants of `p` and runs the launch analysis.
    fn new(p: &'p SpeedProblem<'a>, opt: &'p TimeDomainOptions) -> Self {
        let veh = p.vehicle;
        let pt = p.powertrain;
        let driven = p.driven();
        let n_driven_axles = driven.iter().filter(|d| **d).count() as f64;
        let c = [
            if driven[0] {
                1.0 / (n_driven_axles * pt.final_drive)
            } else {
                0.0
            },
            if driven[1] {
                1.0 / (n_driven_axles * pt.final_drive)
            } else {
                0.0
            },
        ];
        // Launch control: where full throttle would dig the wheels in at rest, the drive
        // torque per wheel is held at the best-traction torque of the launch analysis.
        let t_cap = match super::quasi_static::launch(p) {
            Ok(l) if l.limited => Some(l.t_cap.max(1e-6)),
            _ => None,
        };
        Run {
            p,
            opt,
            driven,
            n_dw: veh.driven_wheels() as f64,
            radii: [veh.front.tyre.radius, veh.rear.tyre.radius],
            spin: [veh.front.tyre.spin_inertia, veh.rear.tyre.spin_inertia],
            c,
            has_tc: pt.converter.is_some(),
            t_cap,
        }
    }

    /// One implicit step from time `t`: gear, powertrain, wheel forces, the linearly
    /// implicit update of `s`, and the sample and steadiness after it; `None` when a wheel
    /// bottoms out.
    fn step(&self, s: &mut State, t: f64) -> Result<Option<(Sample, bool)>> {
        let w_out = (self.c[0] * s.w[0] + self.c[1] * s.w[1]).max(0.0);
        self.shift(s, t, w_out);
        let d = self.drive(s, w_out);
        let Some(ct) = self.contact(s, d.t_w) else {
            return Ok(None);
        };
        let (f, jac) = self.residuals(&d, &ct);
        let (dy, clamped_rest) = self.increment(s.v, &d, &ct, &f, &jac, t)?;
        self.advance(s, &dy);
        s.ruts.advance(self.p, ct.front.as_ref(), s.v * self.opt.dt);
        let sample = Sample {
            t,
            speed: s.v,
            omega: s.w,
            slip: [ct.sl[0].0, ct.sl[1].0],
            engine_speed: s.we,
            gear: s.gear,
            launch_brake: d.capped,
        };
        Ok(Some((sample, self.steady(s, &f, &jac, &dy, clamped_rest))))
    }

    /// Gear choice at output speed `w_out`, after the shift latency: by the shift schedule
    /// when the vehicle has one, else the best gear of the static full-throttle map with the
    /// shift hysteresis; a shift restarts the hold time.
    fn shift(&self, s: &mut State, t: f64, w_out: f64) {
        let pt = self.p.powertrain;
        if pt.gears.len() > 1
            && t - s.last_shift >= pt.shift_latency
            && let Some((up, down)) = pt.schedule
        {
            // Chrono's state machine on the in-gear shaft speed `w_out / g`.
            let w_in = w_out / pt.gears[s.gear];
            let next = if w_in > up && s.gear + 1 < pt.gears.len() {
                s.gear + 1
            } else if w_in < down && s.gear > 0 {
                s.gear - 1
            } else {
                s.gear
            };
            if next != s.gear {
                s.gear = next;
                s.last_shift = t;
                s.hold = 0.0;
            }
            return;
        }
        if pt.gears.len() > 1 && t - s.last_shift >= pt.shift_latency {
            let (best, t_best) = pt.best_gear(w_out);
            let t_cur = pt.table_torque(s.gear, w_out);
            if best != s.gear && t_best > (1.0 + self.opt.shift_hysteresis) * t_cur.max(0.0) {
                s.gear = best;
                s.last_shift = t;
                s.hold = 0.0;
            }
        }
    }

    /// The powertrain at output speed `w_out` (turbine speed `omega_o / g`): converter and
    /// engine torques with their partials, or the engine coupled to the turbine without a
    /// converter (which sets the engine speed); then launch control by the brakes of the
    /// driven wheels, which hold the net drive torque at most at `t_cap`.
    fn drive(&self, s: &mut State, w_out: f64) -> Drive {
        let pt = self.p.powertrain;
        let g = pt.gears[s.gear];
        let wt = w_out / g;
        let ct_dt;
        let mut ct_de = 0.0;
        let t_turb;
        let mut f_e = 0.0;
        let mut fe_de = 0.0;
        let mut fe_dt = 0.0;
        let j_refl;
        if let Some(tc) = &pt.converter {
            let ct = tc.torques(s.we, wt);
            let (te, dte) = pt.engine_torque(s.we);
            t_turb = ct.turbine;
            ct_dt = ct.turbine_dt;
            ct_de = ct.turbine_de;
            f_e = te - ct.impeller;
            fe_de = dte - ct.impeller_de;
            fe_dt = -ct.impeller_dt;
            j_refl = pt.output_inertia + tc.turbine_inertia / (g * g);
        } else {
            let (te, dte) = pt.engine_torque(wt);
            t_turb = te;
            ct_dt = dte;
            j_refl = pt.output_inertia + pt.engine_inertia / (g * g);
            s.we = wt;
        }
        let k_w = pt.efficiency / (g * pt.final_drive * self.n_dw);
        let capped = self.t_cap.is_some_and(|cap| k_w * t_turb > cap);
        let t_w = match self.t_cap {
            Some(cap) if capped => cap,
            _ => k_w * t_turb,
        };
        Drive {
            g,
            ct_dt,
            ct_de,
            f_e,
            fe_de,
            fe_dt,
            j_refl,
            k_w,
            capped,
            t_w,
            drive_gain: if capped { 0.0 } else { 1.0 },
        }
    }

    /// Loads (with the previous step's acceleration) and wheel forces, each driven wheel
    /// under drive torque `t_w`; a lifted wheel has no soil forces. Updates the entry-angle
    /// and stick caches; `None` when a wheel bottoms out.
    fn contact(&self, s: &mut State, t_w: f64) -> Option<Contact> {
        let p = self.p;
        let veh = p.vehicle;
        let v = s.v;
        let drag = veh.aero_drag(v);
        let ddrag =
            veh.aero.air_density * veh.aero.drag_coefficient * veh.aero.frontal_area * v.abs();
        let loads = p.wheel_loads(s.accel, drag);
        let mut st: [Option<WheelState>; 2] = [None, None];
        let mut sl = [(0.0, 0.0, 0.0); 2];
        let mut stuck = [false; 2];
        let rear = s.ruts.rear();
        for k in 0..2 {
            sl[k] = slip(v, s.w[k], self.radii[k], self.opt.v_eps);
            if loads[k] <= 0.0 {
                continue; // wheel lifted: no soil forces
            }
            // The rear wheels in the front wheels' rut once it has reached them.
            let wheel = match (k, &rear) {
                (1, Some(r)) => r.as_ref(),
                _ => &p.wheels[k],
            };
            // SCM damping: the wheel surface moves at r omega = V_eq / q(i).
            let moving;
            let wheel = if wheel.speed_dependent() {
                let q = WongReece::velocity_ratio(sl[k].0);
                moving = wheel.with_travel_speed(self.radii[k] * s.w[k] * q);
                &moving
            } else {
                wheel
            };
            let applied = if self.driven[k] { t_w } else { 0.0 };
            if let Some(ws) = self.stick(s, k, wheel, loads[k], applied) {
                stuck[k] = true;
                st[k] = Some(ws);
                continue;
            }
            match wheel.linearize(loads[k], sl[k].0, s.theta[k]) {
                WheelSolve::State(ws) => {
                    if ws.theta1 > 0.0 {
                        s.theta[k] = ws.theta1;
                    }
                    st[k] = Some(ws);
                }
                WheelSolve::Bottomed => return None,
            }
        }
        let mut tq = [0.0; 2];
        let mut dp = [0.0; 2];
        let mut dtq = [0.0; 2];
        let mut ddp = [0.0; 2];
        for k in 0..2 {
            if let Some(ws) = st[k] {
                tq[k] = ws.torque;
                dp[k] = ws.drawbar_pull;
                dtq[k] = ws.dtorque_dslip;
                ddp[k] = ws.ddp_dslip;
            }
        }
        Some(Contact {
            loads,
            drag,
            ddrag,
            sl,
            stuck,
            tq,
            dp,
            dtq,
            ddp,
            front: st[0],
        })
    }

    /// A wheel that is not turning sticks while the vehicle is at rest or still creeping:
    /// the soil balances the `applied` torque (the state of equal soil torque, at a
    /// non-positive equivalent slip `i_s`) rather than reacting as if rolling at zero slip.
    /// It keeps sticking while its kinematic slip at zero spin, `-V / max(V, v_eps)`, is
    /// not below `i_s`: the handover to rolling is then continuous in the slip (at
    /// `V = -i_s v_eps`), where an earlier release would meet a far more negative
    /// regularised slip and throw the wheel into a spin. The stuck state of wheel `k`, if
    /// it sticks.
    fn stick(
        &self,
        s: &mut State,
        k: usize,
        w: &WheelSoil,
        load: f64,
        applied: f64,
    ) -> Option<WheelState> {
        if s.w[k] > 0.0 {
            return None;
        }
        let ws = super::traction::torque_state(w, load, applied, s.stick_cache[k].as_ref(), None)?;
        let creep = slip(s.v, 0.0, self.radii[k], self.opt.v_eps).0;
        if ws.slip > 0.0 || (s.v > 0.0 && creep < ws.slip) {
            return None;
        }
        s.stick_cache[k] = Some(ws);
        if ws.theta1 > 0.0 {
            s.theta[k] = ws.theta1;
        }
        Some(WheelState {
            torque: applied,
            dtorque_dslip: 0.0,
            ddp_dslip: 0.0,
            ..ws
        })
    }

    /// Residuals `F` and Jacobian `J` of the equations of motion (`y = [V, w_f, w_r, w_e]`);
    /// a stuck wheel's row pins its spin, and without a converter the engine row is a
    /// placeholder (`w_e` is not a state).
    fn residuals(&self, d: &Drive, ct: &Contact) -> ([f64; 4], [[f64; 4]; 4]) {
        let (c, sl) = (self.c, &ct.sl);
        let (dp, ddp, tq, dtq) = (ct.dp, ct.ddp, ct.tq, ct.dtq);
        let f_ext = self.p.external_resistance(ct.loads, ct.drag);
        let mut f = [0.0f64; 4];
        let mut jac = [[0.0f64; 4]; 4];
        f[0] = 2.0 * (dp[0] + dp[1]) - f_ext;
        jac[0][0] = 2.0 * (ddp[0] * sl[0].1 + ddp[1] * sl[1].1) - ct.ddrag;
        for k in 0..2 {
            jac[0][1 + k] = 2.0 * ddp[k] * sl[k].2;
            let drive = if self.driven[k] { 2.0 * d.t_w } else { 0.0 };
            f[1 + k] = -2.0 * tq[k] + drive;
            jac[1 + k][0] = -2.0 * dtq[k] * sl[k].1;
            jac[1 + k][1 + k] = -2.0 * dtq[k] * sl[k].2;
            if self.driven[k] {
                for l in 0..2 {
                    jac[1 + k][1 + l] += d.drive_gain * 2.0 * d.k_w * d.ct_dt * c[l] / d.g;
                }
                jac[1 + k][3] = d.drive_gain * 2.0 * d.k_w * d.ct_de;
            }
        }
        for k in 0..2 {
            if ct.stuck[k] {
                f[1 + k] = 0.0;
                jac[1 + k] = [0.0; 4];
                jac[1 + k][1 + k] = 1.0;
            }
        }
        if self.has_tc {
            f[3] = d.f_e;
            jac[3][3] = d.fe_de;
            for l in 0..2 {
                jac[3][1 + l] = d.fe_dt * c[l] / d.g;
            }
        } else {
            jac[3][3] = 1.0; // placeholder row: w_e is not a state
        }
        (f, jac)
    }

    /// The mass matrix `M` of the module docs (`M_kl = 2 J_k delta_kl + J_refl c_k c_l` for
    /// the wheels), with a unit placeholder for `w_e` without a converter.
    fn mass_matrix(&self, j_refl: f64) -> [[f64; 4]; 4] {
        let c = self.c;
        let mut mass = [[0.0f64; 4]; 4];
        mass[0][0] = self.p.vehicle.mass;
        for k in 0..2 {
            for l in 0..2 {
                mass[1 + k][1 + l] =
                    j_refl * c[k] * c[l] + if k == l { 2.0 * self.spin[k] } else { 0.0 };
            }
        }
        mass[3][3] = if self.has_tc {
            self.p.powertrain.engine_inertia
        } else {
            1.0
        };
        mass
    }

    /// The linearly implicit Euler increment `dy` solving `(M - dt J) dy = dt F` from speed
    /// `v` at time `t`, and whether the speed is clamped at rest: it is held at 0 at rest
    /// under a non-positive net force, and clamped at 0 if the step would reverse it; stuck
    /// wheels keep their spin.
    fn increment(
        &self,
        v: f64,
        d: &Drive,
        ct: &Contact,
        f: &[f64; 4],
        jac: &[[f64; 4]; 4],
        t: f64,
    ) -> Result<([f64; 4], bool)> {
        let (dt, has_tc) = (self.opt.dt, self.has_tc);
        let mass = self.mass_matrix(d.j_refl);
        let mut a = [[0.0f64; 4]; 4];
        let mut rhs = [0.0f64; 4];
        for r in 0..4 {
            for cc in 0..4 {
                a[r][cc] = mass[r][cc]
                    - if has_tc || (r < 3 && cc < 3) {
                        dt * jac[r][cc]
                    } else {
                        0.0
                    };
            }
            rhs[r] = dt * f[r];
        }
        if !has_tc {
            a[3] = [0.0, 0.0, 0.0, 1.0];
            rhs[3] = 0.0;
        }
        let clamped_rest = v <= 0.0 && f[0] <= 0.0;
        if clamped_rest {
            a[0] = [1.0, 0.0, 0.0, 0.0];
            rhs[0] = 0.0;
        }
        for k in 0..2 {
            if ct.stuck[k] {
                a[1 + k] = [0.0; 4];
                a[1 + k][1 + k] = 1.0;
                rhs[1 + k] = 0.0;
            }
        }
        let singular = || {
            crate::error::SimError::numerical("time-domain step", format!("singular at t = {t}"))
        };
        let mut dy = linalg::solve(a, rhs).ok_or_else(singular)?;
        if clamped_rest {
            dy[0] = 0.0;
        } else if v + dy[0] < 0.0 {
            a[0] = [1.0, 0.0, 0.0, 0.0];
            rhs[0] = -v;
            dy = linalg::solve(a, rhs).ok_or_else(singular)?;
            dy[0] = -v;
        }
        Ok((dy, clamped_rest))
    }

    /// Applies the increment `dy`: acceleration, speed and spins (clamped at 0), engine
    /// speed (at least 1e-3 rad/s) with a converter.
    fn advance(&self, s: &mut State, dy: &[f64; 4]) {
        s.accel = dy[0] / self.opt.dt;
        s.v = (s.v + dy[0]).max(0.0);
        s.w[0] = (s.w[0] + dy[1]).max(0.0);
        s.w[1] = (s.w[1] + dy[2]).max(0.0);
        if self.has_tc {
            s.we = (s.we + dy[3]).max(1e-3);
        }
    }

    /// Steady-state certificate after the step: at rest, the spin has settled under a
    /// non-positive net force `f[0]`; moving, the Newton correction `-J^{-1} F` of the speed
    /// is within `steady_tol` relative and the acceleration below `accel_tol`.
    fn steady(
        &self,
        s: &State,
        f: &[f64; 4],
        jac: &[[f64; 4]; 4],
        dy: &[f64; 4],
        clamped_rest: bool,
    ) -> bool {
        let (v, opt) = (s.v, self.opt);
        if clamped_rest || v <= 0.0 {
            // At rest: steady when the spin has settled.
            let spin_rate =
                (dy[1].abs() + dy[2].abs() + if self.has_tc { dy[3].abs() } else { 0.0 }) / opt.dt;
            v <= 0.0 && f[0] <= 0.0 && spin_rate < 1e-3 * (1.0 + s.w[0] + s.w[1] + s.we)
        } else {
            let mut neg_f = [-f[0], -f[1], -f[2], -f[3]];
            if !self.has_tc {
                neg_f[3] = 0.0;
            }
            match linalg::solve(*jac, neg_f) {
                Some(delta) => {
                    delta[0].abs() <= opt.steady_tol * v.max(opt.v_eps)
                        && s.accel.abs() < opt.accel_tol
                }
                None => false,
            }
        }
    }
}

impl State {
    /// At rest, in first gear, the engine at idle (with a converter), entry angles `theta`.
    fn at_rest(run: &Run, theta: [f64; 2]) -> Self {
        State {
            v: 0.0,
            w: [0.0; 2],
            we: if run.has_tc {
                run.p.powertrain.idle_speed.max(1.0)
            } else {
                0.0
            },
            gear: 0,
            last_shift: f64::NEG_INFINITY,
            accel: 0.0,
            theta,
            stick_cache: [None, None],
            hold: 0.0,
            ruts: RutTrack::new(run.p),
        }
    }
}
