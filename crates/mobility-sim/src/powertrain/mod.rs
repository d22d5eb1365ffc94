//! Engine, torque converter, gearbox and final drive (PHYSICS-NOTES §6; Chrono
//! `ChEngineShafts`, `ChShaftsTorqueConverter`, `ChAutomaticTransmissionShafts`).
//!
//! * Engine torque at full throttle: `T_e(w) = map(w) + losses(w)` (piecewise linear, held
//!   constant outside the tables, as Chrono's `ChFunctionInterp`).
//! * Torque converter at speed ratio `SR = w_t / w_e`: impeller torque `C(SR) w_e^2` with
//!   capacity `C = 1/K(SR)^2`, turbine torque `TR(SR)` times that. Chrono reflects the maps
//!   for `SR > 1` (reverse flow, torque ratio 1), which leaves a torque jump at `SR = 1`;
//!   here the signed capacity is blended linearly through zero over `|SR - 1| < 0.02` so
//!   the torque is continuous (a converter transmits no torque without slip).
//! * Gearbox ratios and the final drive are `w_out / w_in` (Chrono's convention); the
//!   wheel torque of `n` driven wheels behind open differentials is
//!   `eta T_turbine / (g fd n)` each.
//! * Shifting: by default the gear with the largest full-throttle output torque at the
//!   current output speed (the envelope of the tractive-effort curves, Wong TGV ch. 3), after
//!   a latency; it defines a unique steady state. With a
//!   [`crate::vehicle::ShiftSchedule`] (Chrono's HMMWV: 2500 / 1200 rpm of the in-gear
//!   shaft) the gear follows the run instead ([`schedule`]): the steady state may sit in a
//!   lower gear than the envelope's (the in-gear shaft never reaches the upshift speed), and
//!   on some loads the schedule hunts between two gears.

pub mod schedule;

pub use schedule::ScheduledSpeed;

use crate::error::{Result, SimError};
use crate::numeric::PiecewiseLinear;
use crate::numeric::roots::{Bracket, RootOptions, brent};
use crate::vehicle::Vehicle;

/// rpm to rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

/// Half-width of the speed-ratio band over which the converter torque passes through zero.
const LOCK_BAND: f64 = 0.02;

/// Number of nodes of the static full-throttle turbine-torque table.
const MAP_NODES: usize = 768;

/// The torque converter's maps.
#[derive(Debug, Clone)]
pub struct TorqueConverterModel {
    capacity_factor: PiecewiseLinear,
    torque_ratio: PiecewiseLinear,
    /// Turbine-side inertia (kg m^2).
    pub turbine_inertia: f64,
}

/// Torques of the converter and their partials.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConverterTorques {
    /// Torque absorbed from the engine by the impeller (N m; negative when driven).
    pub impeller: f64,
    /// Torque delivered to the turbine shaft (N m).
    pub turbine: f64,
    /// `d impeller / d w_e`.
    pub impeller_de: f64,
    /// `d impeller / d w_t`.
    pub impeller_dt: f64,
    /// `d turbine / d w_e`.
    pub turbine_de: f64,
    /// `d turbine / d w_t`.
    pub turbine_dt: f64,
}

impl TorqueConverterModel {
    /// Signed capacity `C(SR)` and `dC/dSR`.
    fn capacity(&self, sr: f64) -> (f64, f64) {
        let c_of = |s: f64| {
            let (k, dk) = self.capacity_factor.eval_with_slope(s.clamp(0.0, 1.0));
            let dk = if (0.0..=1.0).contains(&s) { dk } else { 0.0 };
            (1.0 / (k * k), -2.0 * dk / (k * k * k))
        };
        if sr <= 1.0 - LOCK_BAND {
            c_of(sr)
        } else if sr < 1.0 + LOCK_BAND {
            let (c0, _) = c_of(1.0 - LOCK_BAND);
            let t = (sr - (1.0 - LOCK_BAND)) / (2.0 * LOCK_BAND);
            (c0 * (1.0 - 2.0 * t), -c0 / LOCK_BAND)
        } else {
            // Reverse flow: Chrono's reflection SR -> 2 - SR, turbine driving the impeller.
            let (c, dc) = c_of(2.0 - sr);
            (-c, dc)
        }
    }

    /// Torques at engine speed `we` and turbine speed `wt` (rad/s).
    pub fn torques(&self, we: f64, wt: f64) -> ConverterTorques {
        let we_s = we.max(1e-6);
        let sr = (wt / we_s).max(0.0);
        let (c, dc) = self.capacity(sr);
        let imp = c * we_s * we_s;
        // d/dwe of C(wt/we) we^2 = 2 C we - C' wt ; d/dwt = C' we.
        let imp_de = 2.0 * c * we_s - dc * wt.max(0.0);
        let imp_dt = if wt > 0.0 { dc * we_s } else { 0.0 };
        let (tr, dtr) = if sr < 1.0 {
            self.torque_ratio.eval_with_slope(sr)
        } else {
            (1.0, 0.0)
        };
        let dsr_de = -sr / we_s;
        let dsr_dt = if wt > 0.0 { 1.0 / we_s } else { 0.0 };
        ConverterTorques {
            impeller: imp,
            turbine: tr * imp,
            impeller_de: imp_de,
            impeller_dt: imp_dt,
            turbine_de: dtr * dsr_de * imp + tr * imp_de,
            turbine_dt: dtr * dsr_dt * imp + tr * imp_dt,
        }
    }
}

/// The powertrain of one vehicle, ready for the speed models.
#[derive(Debug, Clone)]
pub struct Powertrain {
    engine: PiecewiseLinear,
    engine_full: PiecewiseLinear,
    engine_loss: Option<PiecewiseLinear>,
    /// Engine-side inertia (kg m^2).
    pub engine_inertia: f64,
    /// Engine speed at the start of a run (rad/s).
    pub idle_speed: f64,
    /// Torque converter, if any.
    pub converter: Option<TorqueConverterModel>,
    /// Gear ratios `w_out / w_in`.
    pub gears: Vec<f64>,
    /// Final-drive ratio `w_wheel / w_out`.
    pub final_drive: f64,
    /// Driveline efficiency.
    pub efficiency: f64,
    /// Inertia at gearbox-output speed (kg m^2).
    pub output_inertia: f64,
    /// Minimum time between shifts (s).
    pub shift_latency: f64,
    /// Shift schedule as in-gear shaft speeds `(upshift, downshift)` (rad/s), if any
    /// ([`crate::vehicle::ShiftSchedule`]); `None` shifts by the tractive-effort envelope.
    pub schedule: Option<(f64, f64)>,
    /// Static full-throttle turbine torque on a uniform turbine-speed grid `0..map_max_speed`
    /// (for shift decisions and root bracketing; exact values come from
    /// [`Powertrain::turbine_torque_static`]).
    static_map: Vec<f64>,
    /// Engine speed at full-throttle equilibrium on the same grid (start of Newton solves).
    engine_map: Vec<f64>,
    /// Highest turbine speed of the static table (rad/s).
    map_max_speed: f64,
    /// Envelope (best gear) of the full-throttle output torque on a uniform output-speed grid
    /// `0..envelope_max_speed`, its running minimum, and the best gear per node.
    envelope_tab: Vec<f64>,
    envelope_min: Vec<f64>,
    envelope_gear: Vec<usize>,
    envelope_max_speed: f64,
}
impl Powertrain {
    /// Builds the powertrain of `vehicle` (validated).
    pub fn new(vehicle: &Vehicle) -> Result<Self> {
        let e = &vehicle.engine;
        let mut xs: Vec<f64> = e
            .torque_curve
            .iter()
            .chain(&e.friction_curve)
            .map(|p| p.0)
            .collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let full = table(&e.torque_curve, "engine.torque_curve")?;
        let loss = if e.friction_curve.is_empty() {
            None
        } else {
            Some(table(&e.friction_curve, "engine.friction_curve")?)
        };
        let pts: Vec<(f64, f64)> = xs
            .iter()
            .map(|&x| {
                (
                    x * RPM,
                    full.eval(x) + loss.as_ref().map_or(0.0, |l| l.eval(x)),
                )
            })
            .collect();
        let engine = PiecewiseLinear::new(&pts)
            .ok_or_else(|| SimError::numerical("engine map", "not increasing"))?;
        let to_rad = |t: &[(f64, f64)]| -> Vec<(f64, f64)> {
            t.iter().map(|&(x, y)| (x * RPM, y)).collect()
        };
        let engine_full = table(&to_rad(&e.torque_curve), "engine.torque_curve")?;
        let engine_loss = if e.friction_curve.is_empty() {
            None
        } else {
            Some(table(&to_rad(&e.friction_curve), "engine.friction_curve")?)
        };
        let converter = match &vehicle.torque_converter {
            None => None,
            Some(tc) => Some(TorqueConverterModel {
                capacity_factor: table(&tc.capacity_factor, "torque_converter.capacity_factor")?,
                torque_ratio: table(&tc.torque_ratio, "torque_converter.torque_ratio")?,
                turbine_inertia: tc.turbine_inertia,
            }),
        };
        let top_rpm = xs.last().copied().unwrap_or(3000.0).max(1.0);
        let map_max_speed = 1.25 * top_rpm * RPM;
        let mut pt = Powertrain {
            engine,
            engine_full,
            engine_loss,
            engine_inertia: e.inertia,
            idle_speed: e.idle_rpm * RPM,
            converter,
            gears: vehicle.transmission.gear_ratios.clone(),
            final_drive: vehicle.driveline.final_drive_ratio,
            efficiency: vehicle.driveline.efficiency,
            output_inertia: vehicle.driveline.output_inertia,
            shift_latency: vehicle.transmission.shift_latency,
            schedule: vehicle
                .transmission
                .shift_schedule
                .map(|s| (s.upshift_rpm * RPM, s.downshift_rpm * RPM)),
            static_map: Vec::new(),
            engine_map: Vec::new(),
            map_max_speed,
            envelope_tab: Vec::new(),
            envelope_min: Vec::new(),
            envelope_gear: Vec::new(),
            envelope_max_speed: 0.0,
        };
        // Engine-speed table first (Brent, as the table is still empty), then torques.
        pt.engine_map = (0..MAP_NODES)
            .map(|k| pt.engine_equilibrium(map_max_speed * k as f64 / (MAP_NODES - 1) as f64))
            .collect();
        pt.static_map = (0..MAP_NODES)
            .map(|k| pt.turbine_torque_static(map_max_speed * k as f64 / (MAP_NODES - 1) as f64))
            .collect();
        if pt.static_map.iter().any(|t| !t.is_finite()) {
            return Err(SimError::numerical(
                "static engine map",
                "non-finite turbine torque",
            ));
        }
        let g_top = pt.gears.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        pt.envelope_max_speed = map_max_speed * g_top;
        let n = 2 * MAP_NODES;
        let mut run_min = f64::INFINITY;
        for k in 0..n {
            let w = pt.envelope_max_speed * k as f64 / (n - 1) as f64;
            let (g, t) = pt.best_gear(w);
            run_min = run_min.min(t);
            pt.envelope_tab.push(t);
            pt.envelope_min.push(run_min);
            pt.envelope_gear.push(g);
        }
        Ok(pt)
    }

    /// Full-throttle net engine torque and its slope at engine speed `w` (rad/s).
    #[inline]
    pub fn engine_torque(&self, w: f64) -> (f64, f64) {
        self.engine.eval_with_slope(w)
    }

    /// Net engine torque and its slope at engine speed `w` (rad/s) and throttle `u` in
    /// `[0, 1]`: `u map(w) + losses(w)` (Chrono `ChEngineShafts`).
    #[inline]
    pub fn engine_torque_throttle(&self, w: f64, u: f64) -> (f64, f64) {
        if u >= 1.0 {
            return self.engine.eval_with_slope(w);
        }
        let (t, dt) = self.engine_full.eval_with_slope(w);
        let (l, dl) = self
            .engine_loss
            .as_ref()
            .map_or((0.0, 0.0), |m| m.eval_with_slope(w));
        (u * t + l, u * dt + dl)
    }

    /// Full-throttle turbine torque (N m) with the engine in equilibrium
    /// (`T_e(w_e) = impeller torque`) at turbine speed `wt`, or the engine torque at `wt`
    /// without a converter.
    pub fn turbine_torque_static(&self, wt: f64) -> f64 {
        let Some(tc) = &self.converter else {
            return self.engine_torque(wt.max(0.0)).0;
        };
        let wt = wt.max(0.0);
        tc.torques(self.engine_equilibrium(wt), wt).turbine
    }

    /// Engine speed (rad/s) at which the full-throttle engine torque balances the impeller
    /// torque at turbine speed `wt`: Newton from the tabulated equilibrium (two or three
    /// steps), Brent on a bracket if Newton does not settle. Without a converter, `wt`.
    pub fn engine_equilibrium(&self, wt: f64) -> f64 {
        let Some(tc) = &self.converter else { return wt };
        let wt = wt.max(0.0);
        let f = |we: f64| {
            let (te, dte) = self.engine_torque(we);
            let c = tc.torques(we, wt);
            (te - c.impeller, dte - c.impeller_de, te)
        };
        let n = self.engine_map.len();
        if n >= 2 && wt < self.map_max_speed {
            let u = wt / self.map_max_speed * (n - 1) as f64;
            let k = (u as usize).min(n - 2);
            let fr = u - k as f64;
            let mut we = self.engine_map[k] * (1.0 - fr) + self.engine_map[k + 1] * fr;
            for _ in 0..8 {
                let (r, dr, te) = f(we);
                if r.abs() <= 1e-11 * (1.0 + te.abs()) {
                    return we;
                }
                if !(dr < 0.0) {
                    break;
                }
                let next = we - r / dr;
                if !(next > 0.0) || (next - we).abs() > 0.2 * we {
                    break;
                }
                we = next;
            }
        }
        let g = |we: f64| f(we).0;
        let lo = 1e-3;
        let mut hi = (1.5 * wt).max(self.map_max_speed).max(10.0);
        let flo = g(lo);
        let mut fhi = g(hi);
        let mut k = 0;
        while fhi > 0.0 && k < 40 {
            hi *= 1.5;
            fhi = g(hi);
            k += 1;
        }
        let Some(br) = Bracket::new(lo, flo, hi, fhi) else {
            return lo;
        };
        brent(
            g,
            br,
            RootOptions {
                x_tol: 1e-11,
                f_tol: 1e-11,
                max_iter: 100,
            },
        )
        .x
    }

    /// Static turbine torque from the precomputed table (fast, for shift decisions).
    #[inline]
    pub fn turbine_torque_table(&self, wt: f64) -> f64 {
        let n = self.static_map.len();
        if n < 2 {
            return self.turbine_torque_static(wt);
        }
        if wt >= self.map_max_speed {
            // Far beyond the governed speed: the last (most negative) tabulated torque.
            return self.static_map[n - 1];
        }
        let u = wt.max(0.0) / self.map_max_speed * (n - 1) as f64;
        let k = (u as usize).min(n - 2);
        let f = u - k as f64;
        self.static_map[k] * (1.0 - f) + self.static_map[k + 1] * f
    }

    /// Full-throttle gearbox-output torque `eta T_t(w_out / g) / g` in gear index `k` at
    /// output speed `w_out` (exact).
    pub fn output_torque(&self, gear: usize, w_out: f64) -> f64 {
        let g = self.gears[gear.min(self.gears.len() - 1)];
        self.efficiency * self.turbine_torque_static(w_out / g) / g
    }

    /// Gear index `k`'s full-throttle output torque at output speed `w_out` from the static
    /// table (fast, for shift decisions and scans; [`Powertrain::output_torque`] is exact).
    pub fn table_torque(&self, k: usize, w_out: f64) -> f64 {
        let g = self.gears[k.min(self.gears.len() - 1)];
        self.efficiency * self.turbine_torque_table(w_out / g) / g
    }

    /// The gear (index) of largest full-throttle output torque at output speed `w_out`, by
    /// the table, and that torque.
    pub fn best_gear(&self, w_out: f64) -> (usize, f64) {
        let mut best = (0, f64::NEG_INFINITY);
        for k in 0..self.gears.len() {
            let t = self.table_torque(k, w_out);
            if t > best.1 {
                best = (k, t);
            }
        }
        best
    }

    /// The full-throttle output-torque envelope (best gear) at `w_out`, exact, with the gear.
    pub fn envelope(&self, w_out: f64) -> (usize, f64) {
        let mut best = (0, f64::NEG_INFINITY);
        for k in 0..self.gears.len() {
            let t = self.output_torque(k, w_out);
            if t > best.1 {
                best = (k, t);
            }
        }
        best
    }

    /// Smallest output speed `w_out >= 0` at which the full-throttle envelope falls to
    /// `t_req` (N m at the gearbox output), with the gear there; `None` when even the stall
    /// torque is below `t_req`. A binary search on the running minimum of the tabulated
    /// envelope finds the first crossing; Brent on the exact envelope refines it.
    pub fn speed_at_output_torque(&self, t_req: f64) -> Option<(f64, usize)> {
        let n = self.envelope_min.len();
        if n < 2 || self.envelope_tab[0] < t_req {
            return None;
        }
        let k = self.envelope_min.partition_point(|&m| m > t_req);
        if k >= n {
            return None;
        }
        let h = self.envelope_max_speed / (n - 1) as f64;
        let gear = self.envelope_gear[k];
        let fx = |x: f64| self.envelope(x).1 - t_req;
        let opts = RootOptions {
            x_tol: 1e-10,
            f_tol: 1e-10 * t_req.abs().max(1e-6),
            max_iter: 100,
        };
        // The exact crossing lies within a node or two of the tabulated one.
        for widen in [1.0, 3.0, 10.0] {
            let a = ((k as f64 - widen) * h).max(0.0);
            let b = (k as f64 + widen) * h;
            if let Some(br) = Bracket::new(a, fx(a), b, fx(b)) {
                let root = brent(fx, br, opts);
                return Some((root.x, self.envelope(root.x).0));
            }
        }
        // Fall back to linear interpolation of the table.
        let (t0, t1) = (self.envelope_tab[k.saturating_sub(1)], self.envelope_tab[k]);
        let frac = if t0 > t1 {
            ((t0 - t_req) / (t0 - t1)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        Some(((k.saturating_sub(1) as f64 + frac) * h, gear))
    }

    /// Highest turbine speed of the static table (rad/s).
    pub fn map_max_speed(&self) -> f64 {
        self.map_max_speed
    }
}

fn table(points: &[(f64, f64)], field: &str) -> Result<PiecewiseLinear> {
    PiecewiseLinear::new(points)
        .ok_or_else(|| SimError::numerical(field, "table must be finite and increasing"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hmmwv_converter_and_envelope() {
        let v = Vehicle::hmmwv().expect("fixture");
        let p = Powertrain::new(&v).expect("valid");
        // Engine map: 793 N m at 1600 rpm less 60 N m losses (interpolated 1000-2000 rpm).
        let (t, _) = p.engine_torque(1600.0 * RPM);
        assert!((t - (793.0 - 62.0)).abs() < 1e-9, "{t}");
        // Stall: engine and impeller in balance, turbine torque = 2 x impeller torque.
        let stall = p.turbine_torque_static(0.0);
        assert!(stall > 500.0 && stall < 800.0, "{stall}");
        // Torque is continuous through SR = 1.
        let tc = p.converter.as_ref().expect("converter");
        let a = tc.torques(250.0, 250.0 * (1.0 - 1e-9)).impeller;
        let b = tc.torques(250.0, 250.0 * (1.0 + 1e-9)).impeller;
        assert!((a - b).abs() < 1e-3 && a.abs() < 1e-3, "{a} {b}");
        // The envelope falls with speed, and the crossing solver inverts it.
        let (w, gear) = p.speed_at_output_torque(500.0).expect("reachable");
        assert!((p.envelope(w).1 - 500.0).abs() < 1e-6, "{w}");
        assert_eq!(gear, p.envelope(w).0);
        assert!(p.speed_at_output_torque(1e6).is_none());
        // Partial derivatives of the converter torques.
        let (we, wt) = (220.0, 150.0);
        let c = tc.torques(we, wt);
        let h = 1e-5;
        let de = (tc.torques(we + h, wt).turbine - tc.torques(we - h, wt).turbine) / (2.0 * h);
        let dt = (tc.torques(we, wt + h).turbine - tc.torques(we, wt - h).turbine) / (2.0 * h);
        assert!(
            (de - c.turbine_de).abs() < 1e-5 * (1.0 + de.abs()),
            "{de} {}",
            c.turbine_de
        );
        assert!(
            (dt - c.turbine_dt).abs() < 1e-5 * (1.0 + dt.abs()),
            "{dt} {}",
            c.turbine_dt
        );
    }
}
