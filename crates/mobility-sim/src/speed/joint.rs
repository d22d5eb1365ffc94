//! The fast path of the quasi-static solver: one damped Newton iteration on all unknowns of
//! the steady state at once, `u = [theta1_f, i_f, theta1_r, i_r, V]`, with residuals
//!
//! * `W_k(theta1_k, i_k) - Fz_k(V)` for each rigid axle (`theta1_k` itself for a flexible
//!   one, whose load needs no entry angle);
//! * the differential: `T_f - T_r` (both driven) or `T_k` of the undriven axle (towed);
//! * the force balance `2 DP_f + 2 DP_r - F(V)`;
//! * the engine: `T_driven - T_w(omega_out)` with `omega_out = V mean_driven(1/(r q_k)) / fd`
//!   and `T_w` the full-throttle envelope per wheel.
//!
//! The Jacobian is analytic for the wheels (the contact gradient) and a one-sided difference
//! for the engine envelope. The result is accepted only when every residual vanishes to
//! `1e-9` relative and the solution is admissible; the caller then checks breakaway, the
//! first crossing of the envelope and that every driven wheel sits where its torque rises
//! with slip (a root where it falls is a wheel-spin state no run from rest settles in), and
//! falls back to the bracketed solver otherwise.

use super::SpeedProblem;
use crate::numeric::linalg;
use crate::terramechanics::bekker;
use crate::terramechanics::wheel::{ContactMode, WheelSoil, WheelState};
use crate::terramechanics::wong_reece::WongReece;

/// A converged joint solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointSolution {
    pub states: [WheelState; 2],
    pub speed: f64,
    pub gear: usize,
    pub torque: f64,
}

/// Per-axle values and partials at the current iterate.
#[derive(Debug, Clone, Copy, Default)]
struct AxleEval {
    rigid: bool,
    /// Load carried minus load required (rigid), else `theta1`.
    w_res: f64,
    w_th: f64,
    w_i: f64,
    t: f64,
    t_th: f64,
    t_i: f64,
    t_fz: f64,
    dp: f64,
    dp_th: f64,
    dp_i: f64,
    dp_fz: f64,
}

/// Runs the joint Newton iteration; `t_start` bounds the driven-wheel torque (breakaway).
pub(crate) fn solve_joint(p: &SpeedProblem, t_start: f64) -> Option<JointSolution> {
    let c = Constants::new(p);
    let mut u = c.initial_guess(t_start);
    // The engine envelope and maps are piecewise smooth (gear changes, table kinks) and
    // Newton can two-cycle across a kink: when the scaled residual grows, the step is damped
    // (halved), and the damping relaxes again while the residual falls.
    let mut last_merit = f64::INFINITY;
    let mut damping = 1.0f64;
    for _ in 0..60 {
        let it = c.evaluate(&u)?;
        let (r, j) = it.system(&c);
        if it.converged(&c, &r) {
            return it.solution(p, &u, t_start);
        }
        let merit = it.merit(&c, &r);
        damping = if merit > last_merit {
            (0.5 * damping).max(1.0 / 64.0)
        } else {
            (1.5 * damping).min(1.0)
        };
        last_merit = merit;
        let d = linalg::solve(j, [-r[0], -r[1], -r[2], -r[3], -r[4]])?;
        if !apply_step(&mut u, &d, &it.ax, damping) {
            return None;
        }
    }
    None
}

/// The fixed data of one problem the iteration reads at every step.
struct Constants<'p, 'a> {
    p: &'p SpeedProblem<'a>,
    driven: [bool; 2],
    /// Number of driven axles.
    n_da: f64,
    /// Number of driven wheels.
    n_dw: f64,
    /// Final-drive ratio.
    fd: f64,
    /// Unloaded tyre radii `[front, rear]`.
    radii: [f64; 2],
    /// `h / L`: load transfer per unit of drag.
    hl: f64,
    /// Rolling-resistance coefficients `[front, rear]`.
    rr: [f64; 2],
    /// Mean tyre radius.
    r_mean: f64,
    /// Torque scale of the convergence test and the merit function.
    t_scale: f64,
}

/// The residual-relevant quantities at one iterate `u`.
struct Iterate {
    /// Vehicle speed `u[4]`.
    v: f64,
    /// Per-wheel loads at this speed's drag.
    loads: [f64; 2],
    /// Partials of the loads in `V`.
    dload: [f64; 2],
    /// External resistance `F(V)`.
    f: f64,
    /// `dF/dV`.
    df: f64,
    /// Per-axle wheel values and partials.
    ax: [AxleEval; 2],
    /// Gearbox output speed per unit vehicle speed.
    kappa: f64,
    /// Partials of `kappa` in the slips.
    dkappa: [f64; 2],
    /// Best gear at the output speed.
    gear: usize,
    /// Full-throttle envelope torque per wheel.
    tw: f64,
    /// Its partial in the output speed.
    dtw_dw: f64,
    /// The driven axle whose torque the engine row matches.
    d_axle: usize,
}

impl<'p, 'a> Constants<'p, 'a> {
    /// Reads the vehicle and powertrain constants of `p`.
    fn new(p: &'p SpeedProblem<'a>) -> Self {
        let veh = p.vehicle;
        let driven = p.driven();
        let radii = [veh.front.tyre.radius, veh.rear.tyre.radius];
        let r_mean = 0.5 * (radii[0] + radii[1]);
        Constants {
            p,
            driven,
            n_da: driven.iter().filter(|d| **d).count() as f64,
            n_dw: veh.driven_wheels() as f64,
            fd: p.powertrain.final_drive,
            radii,
            hl: veh.cog_height / veh.wheelbase,
            rr: [
                veh.front.tyre.rolling_resistance,
                veh.rear.tyre.rolling_resistance,
            ],
            r_mean,
            t_scale: 1e-3 * p.weight * r_mean,
        }
    }

    /// Initial guess: Bekker sinkage, small driving slip, the speed at which the engine gives
    /// the torque of the resistance plus Bekker's compaction resistance.
    fn initial_guess(&self, t_start: f64) -> [f64; 5] {
        let p = self.p;
        let veh = p.vehicle;
        let loads0 = p.wheel_loads(0.0, 0.0);
        let f0 = p.external_resistance(loads0, 0.0);
        let mut u = [0.0f64; 5];
        let mut rc = 0.0;
        for k in 0..2 {
            u[2 * k] = p.wheels[k].rigid().initial_theta(loads0[k]);
            u[2 * k + 1] = if self.driven[k] { 0.05 } else { 0.0 };
            let z = bekker::parabolic_sinkage(
                &p.soil,
                veh.axles()[k].tyre.width,
                2.0 * self.radii[k],
                loads0[k],
            );
            rc += 2.0 * bekker::compaction_resistance(&p.soil, veh.axles()[k].tyre.width, z);
        }
        let t_guess = (self.r_mean * (f0 + rc) / self.n_dw).min(0.9 * t_start);
        let w_out = p
            .powertrain
            .speed_at_output_torque(t_guess * self.fd * self.n_dw)
            .map_or(1.0, |(w, _)| w);
        u[4] = (w_out * self.fd * self.r_mean * 0.95).max(0.1);
        u
    }

    /// Loads, resistance, wheel values and the engine envelope at `u`; `None` when the
    /// iterate is inadmissible (front axle unloaded, entry angle out of range, no flexible
    /// model, a vanishing velocity ratio).
    fn evaluate(&self, u: &[f64; 5]) -> Option<Iterate> {
        let p = self.p;
        let veh = p.vehicle;
        let v = u[4];
        let drag = veh.aero_drag(v);
        let ddrag = veh.aero.air_density * veh.aero.drag_coefficient * veh.aero.frontal_area * v;
        let loads = p.wheel_loads(0.0, drag);
        if !(loads[0] > 0.0) {
            return None;
        }
        let dload = [-0.5 * self.hl * ddrag, 0.5 * self.hl * ddrag];
        let f = p.external_resistance(loads, drag);
        let df = ddrag + 2.0 * (self.rr[0] * dload[0] + self.rr[1] * dload[1]);
        let mut ax = [AxleEval::default(); 2];
        for k in 0..2 {
            ax[k] = axle_eval(&p.wheels[k], loads[k], u[2 * k], u[2 * k + 1])?;
        }
        let (kappa, dkappa) = self.output_speed_ratio(u)?;
        let pt = p.powertrain;
        let w_out = kappa * v;
        // The exact envelope (best gear), continuous across gear changes.
        let (gear, t_out) = pt.envelope(w_out);
        let h = 1e-6 * w_out.max(1.0);
        let denv = (pt.output_torque(gear, w_out + h) - t_out) / h;
        Some(Iterate {
            v,
            loads,
            dload,
            f,
            df,
            ax,
            kappa,
            dkappa,
            gear,
            tw: t_out / (self.fd * self.n_dw),
            dtw_dw: denv / (self.fd * self.n_dw),
            d_axle: if self.driven[0] { 0 } else { 1 },
        })
    }

    /// Engine side: the gearbox output speed per unit vehicle speed,
    /// `kappa = mean_driven(1/(r q_k)) / fd`, and its partials in the slips; `None` when a
    /// driven wheel's velocity ratio vanishes.
    fn output_speed_ratio(&self, u: &[f64; 5]) -> Option<(f64, [f64; 2])> {
        let mut kappa = 0.0;
        let mut dkappa = [0.0f64; 2];
        for k in 0..2 {
            if self.driven[k] {
                let i = u[2 * k + 1];
                let q = WongReece::velocity_ratio(i);
                if !(q > 1e-6) {
                    return None;
                }
                let dq = if i >= 0.0 { -1.0 } else { -q * q };
                kappa += 1.0 / (self.radii[k] * q);
                dkappa[k] = -dq / (self.radii[k] * q * q);
            }
        }
        kappa /= self.n_da * self.fd;
        dkappa[0] /= self.n_da * self.fd;
        dkappa[1] /= self.n_da * self.fd;
        Some((kappa, dkappa))
    }
}

/// One axle's load residual, torque and drawbar pull with their partials at entry angle
/// `th`, slip `i` and load `load`; `None` when the iterate is inadmissible.
fn axle_eval(w: &WheelSoil, load: f64, th: f64, i: f64) -> Option<AxleEval> {
    if w.mode(load) == ContactMode::Flexible {
        let fl = w.flexible()?.forces(load, i);
        // No entry angle: a trivial row keeps theta1 where it is.
        return Some(AxleEval {
            rigid: false,
            w_res: 0.0,
            w_th: 1.0,
            t: fl.torque,
            t_i: fl.dtorque_dslip,
            t_fz: fl.dtorque_dload,
            dp: fl.drawbar_pull,
            dp_i: fl.ddp_dslip,
            dp_fz: fl.ddp_dload,
            ..AxleEval::default()
        });
    }
    if !(th > 0.0 && th <= w.rigid().theta_cap()) {
        return None;
    }
    let (c, g) = w.rigid().integrate_with_gradient(th, i);
    let mut e = AxleEval {
        rigid: true,
        w_res: c.load - load,
        w_th: g.d_theta1[0],
        w_i: g.d_slip[0],
        t: c.torque,
        t_th: g.d_theta1[3],
        t_i: g.d_slip[3],
        t_fz: 0.0,
        dp: c.drawbar_pull,
        dp_th: g.d_theta1[1] - g.d_theta1[2],
        dp_i: g.d_slip[1] - g.d_slip[2],
        dp_fz: 0.0,
    };
    // In the rigid-flexible transition, blend torque and drawbar pull.
    let (wgt, dwgt) = w.flexible_weight(load);
    if wgt > 0.0 {
        let fl = w.flexible()?.forces(load, i);
        e.t_fz = wgt * fl.dtorque_dload + dwgt * (fl.torque - e.t);
        e.dp_fz = wgt * fl.ddp_dload + dwgt * (fl.drawbar_pull - e.dp);
        e.t = (1.0 - wgt) * e.t + wgt * fl.torque;
        e.t_th *= 1.0 - wgt;
        e.t_i = (1.0 - wgt) * e.t_i + wgt * fl.dtorque_dslip;
        e.dp = (1.0 - wgt) * e.dp + wgt * fl.drawbar_pull;
        e.dp_th *= 1.0 - wgt;
        e.dp_i = (1.0 - wgt) * e.dp_i + wgt * fl.ddp_dslip;
    }
    Some(e)
}

impl Iterate {
    /// Residuals `r` and Jacobian `j` of the module docs: load rows, differential row, force
    /// balance row, engine row.
    fn system(&self, c: &Constants) -> ([f64; 5], [[f64; 5]; 5]) {
        let (ax, dload, driven) = (&self.ax, &self.dload, c.driven);
        let d_axle = self.d_axle;
        let mut r = [0.0f64; 5];
        let mut j = [[0.0f64; 5]; 5];
        for k in 0..2 {
            r[k] = ax[k].w_res;
            j[k][2 * k] = ax[k].w_th;
            j[k][2 * k + 1] = ax[k].w_i;
            if ax[k].rigid {
                j[k][4] = -dload[k];
            }
        }
        // Differential row.
        let (ka, sign_b, kb) = if driven[0] && driven[1] {
            (0, -1.0, Some(1))
        } else if driven[0] {
            (1, 0.0, None)
        } else {
            (0, 0.0, None)
        };
        r[2] = ax[ka].t + kb.map_or(0.0, |b| sign_b * ax[b].t);
        j[2][2 * ka] = ax[ka].t_th;
        j[2][2 * ka + 1] = ax[ka].t_i;
        j[2][4] = ax[ka].t_fz * dload[ka];
        if let Some(b) = kb {
            j[2][2 * b] = sign_b * ax[b].t_th;
            j[2][2 * b + 1] = sign_b * ax[b].t_i;
            j[2][4] += sign_b * ax[b].t_fz * dload[b];
        }
        // Force balance row.
        r[3] = 2.0 * (ax[0].dp + ax[1].dp) - self.f;
        for k in 0..2 {
            j[3][2 * k] = 2.0 * ax[k].dp_th;
            j[3][2 * k + 1] = 2.0 * ax[k].dp_i;
            j[3][4] += 2.0 * ax[k].dp_fz * dload[k];
        }
        j[3][4] -= self.df;
        // Engine row.
        r[4] = ax[d_axle].t - self.tw;
        j[4][2 * d_axle] = ax[d_axle].t_th;
        j[4][2 * d_axle + 1] = ax[d_axle].t_i;
        for k in 0..2 {
            j[4][2 * k + 1] -= self.dtw_dw * self.v * self.dkappa[k];
        }
        j[4][4] = ax[d_axle].t_fz * dload[d_axle] - self.dtw_dw * self.kappa;
        (r, j)
    }

    /// Whether every residual `r` vanishes to `1e-9` relative (loads of rigid axles, torque
    /// scale, weight).
    fn converged(&self, c: &Constants, r: &[f64; 5]) -> bool {
        let (ax, loads) = (&self.ax, &self.loads);
        (0..2).all(|k| {
            if ax[k].rigid {
                r[k].abs() <= 1e-9 * loads[k]
            } else {
                true
            }
        }) && r[2].abs() <= 1e-9 * c.t_scale.max(ax[self.d_axle].t.abs())
            && r[3].abs() <= 1e-9 * c.p.weight
            && r[4].abs() <= 1e-9 * c.t_scale.max(self.tw.abs())
    }

    /// The scaled squared residual that steers the damping.
    fn merit(&self, c: &Constants, r: &[f64; 5]) -> f64 {
        let t_scale = c.t_scale;
        (r[0] / self.loads[0]).powi(2)
            + (r[1] / self.loads[1]).powi(2)
            + (r[2] / t_scale.max(self.ax[self.d_axle].t.abs())).powi(2)
            + (r[3] / c.p.weight).powi(2)
            + (r[4] / t_scale.max(self.tw.abs())).powi(2)
    }

    /// The converged solution at `u`, or `None` when it needs more than the breakaway torque
    /// `t_start` or a negative speed.
    fn solution(&self, p: &SpeedProblem, u: &[f64; 5], t_start: f64) -> Option<JointSolution> {
        let (v, loads) = (self.v, self.loads);
        if !(self.tw <= t_start * (1.0 + 1e-9)) || !(v >= 0.0) {
            return None;
        }
        let mut states = [
            p.wheels[0].evaluate(loads[0], u[1], u[0]).0,
            p.wheels[1].evaluate(loads[1], u[3], u[2]).0,
        ];
        for (k, s) in states.iter_mut().enumerate() {
            s.load = loads[k];
        }
        Some(JointSolution {
            states,
            speed: v,
            gear: self.gear,
            torque: self.ax[self.d_axle].t,
        })
    }
}

/// Applies the Newton step `d` to `u`, scaled by `damping` and limited so that slips move
/// by at most 0.2, entry angles by 30 % and the speed by half (or 1 m/s); false when the
/// new iterate leaves the admissible slips `[-0.95, 1]` or speeds `>= 0`.
fn apply_step(u: &mut [f64; 5], d: &[f64; 5], ax: &[AxleEval; 2], damping: f64) -> bool {
    let v = u[4];
    let mut scale = damping;
    for k in 0..2 {
        if d[2 * k + 1].abs() > 0.2 {
            scale = scale.min(0.2 / d[2 * k + 1].abs());
        }
        if ax[k].rigid && d[2 * k].abs() > 0.3 * u[2 * k] {
            scale = scale.min(0.3 * u[2 * k] / d[2 * k].abs());
        }
    }
    let dv_max = (0.5 * v).max(1.0);
    if d[4].abs() > dv_max {
        scale = scale.min(dv_max / d[4].abs());
    }
    for k in 0..5 {
        u[k] += scale * d[k];
    }
    for k in 0..2 {
        if u[2 * k + 1] > 1.0 || u[2 * k + 1] < -0.95 {
            return false;
        }
    }
    if u[4] < 0.0 {
        return false;
    }
    true
}
