//! The steady state under a fixed shift schedule (Chrono's automatic transmission).
//!
//! With [`crate::vehicle::ShiftSchedule`] the gear is not the best one at the current
//! speed but follows from the run: at full throttle from rest in first gear, the gearbox
//! shifts up when the in-gear shaft passes `upshift_rpm` and down when it falls below
//! `downshift_rpm`. For a required output torque `T_req` (constant in speed, as on a slope
//! without aerodynamic drag) the course is followed gear by gear on the full-throttle
//! output-torque curves `T_k(w)` of [`Powertrain::output_torque`]:
//!
//! 1. in gear `k`, accelerating from `w`: the first `w* >= w` where `T_k` falls to `T_req`
//!    is the steady state unless the in-gear shaft reaches `upshift_rpm` first (at output
//!    speed `w_up = upshift g_k`);
//! 2. after an upshift at `w_up`, gear `k + 1` accelerates on if `T_{k+1}(w_up) > T_req`
//!    (step 1 again); otherwise the vehicle slows to the highest `w < w_up` where
//!    `T_{k+1}` is back at `T_req`, steady there unless that lies below the downshift speed
//!    `downshift g_{k+1}`;
//! 3. below the downshift speed the gearbox returns to gear `k`, which accelerates again to
//!    `w_up`: the schedule hunts between the two gears and there is no steady state.
//!
//! The shift latency is left out: a run held in the lower gear for the latency overshoots the
//! upshift speed, and at the edge of a hunting window that can carry it to where the upper
//! gear pulls (the Chrono-equivalent HMMWV without its converter on LETE sand at 16.5 deg:
//! hunting here, steady at 13.6 m/s in top gear in the time domain; at 16.6 deg both hunt).

use super::Powertrain;
use crate::numeric::roots::{Bracket, RootOptions, brent};

/// Where the full-throttle run settles under a shift schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScheduledSpeed {
    /// Steady at gearbox-output speed `w_out` (rad/s) in gear index `gear`.
    Steady {
        /// Gearbox-output speed (rad/s).
        w_out: f64,
        /// Gear index.
        gear: usize,
    },
    /// No steady state: the gearbox hunts between `gear` and `gear + 1`, the output speed
    /// cycling between about `w_low` (downshift) and `w_high` (upshift).
    Hunting {
        /// The lower of the two gears.
        gear: usize,
        /// Output speed of the downshift (rad/s).
        w_low: f64,
        /// Output speed of the upshift (rad/s).
        w_high: f64,
    },
}

impl Powertrain {
    /// The steady state of a full-throttle run from rest under the shift schedule for the
    /// required gearbox-output torque `t_req` (see the module docs); `None` when first gear
    /// cannot deliver `t_req` even at stall. Without a schedule, the envelope's first
    /// crossing ([`Powertrain::speed_at_output_torque`]) as a steady state.
    pub fn scheduled_speed_at_output_torque(&self, t_req: f64) -> Option<ScheduledSpeed> {
        let Some((up, down)) = self.schedule else {
            return self
                .speed_at_output_torque(t_req)
                .map(|(w_out, gear)| ScheduledSpeed::Steady { w_out, gear });
        };
        let n = self.gears.len();
        if !(self.output_torque(0, 0.0) >= t_req) {
            return None;
        }
        let (mut k, mut w) = (0usize, 0.0);
        loop {
            let w_up = if k + 1 < n {
                up * self.gears[k]
            } else {
                f64::INFINITY
            };
            if let Some(c) = self.first_fall(k, t_req, w, w_up) {
                return Some(ScheduledSpeed::Steady { w_out: c, gear: k });
            }
            if !w_up.is_finite() {
                // Top gear never falls to the requirement within its map (held beyond it).
                return None;
            }
            // Shift up at w_up.
            k += 1;
            w = w_up;
            if self.output_torque(k, w) > t_req {
                continue;
            }
            let w_down = down * self.gears[k];
            return Some(match self.last_rise_below(k, t_req, w_down, w) {
                Some(r) => ScheduledSpeed::Steady { w_out: r, gear: k },
                None => ScheduledSpeed::Hunting {
                    gear: k - 1,
                    w_low: w_down,
                    w_high: w_up,
                },
            });
        }
    }

    /// The gear of a traction-limited run at output speed `w_out` (the engine not at full
    /// throttle): under the schedule the first gear whose in-gear shaft is not above the
    /// upshift speed (the run shifted up through the others), else the envelope's best gear.
    pub fn gear_at(&self, w_out: f64) -> usize {
        match self.schedule {
            Some((up, _)) => (0..self.gears.len())
                .find(|&k| w_out / self.gears[k] <= up)
                .unwrap_or(self.gears.len() - 1),
            None => self.best_gear(w_out).0,
        }
    }

    /// Spacing of the static turbine table in output speed of gear `k`.
    fn node_step(&self, k: usize) -> f64 {
        self.map_max_speed * self.gears[k] / (self.static_map.len().max(2) - 1) as f64
    }

    /// The exact crossing of `T_k(w) = t_req` near the table's crossing between `a` and `b`
    /// (within a node or two of it: the table interpolates the exact map), clamped to
    /// `[lo, hi]`; the table's own crossing when no exact bracket is found.
    fn refine(&self, k: usize, t_req: f64, a: f64, b: f64, lo: f64, hi: f64) -> f64 {
        let f = |x: f64| self.output_torque(k, x) - t_req;
        let opts = RootOptions {
            x_tol: 1e-10,
            f_tol: 1e-10 * t_req.abs().max(1e-6),
            max_iter: 100,
        };
        let h = self.node_step(k);
        for widen in [0.0, 1.0, 3.0] {
            let (x0, x1) = ((a - widen * h).max(lo), (b + widen * h).min(hi));
            if let Some(br) = Bracket::new(x0, f(x0), x1, f(x1)) {
                return brent(f, br, opts).x;
            }
        }
        let (fa, fb) = (
            self.table_torque(k, a) - t_req,
            self.table_torque(k, b) - t_req,
        );
        if fa != fb {
            (a + (b - a) * fa / (fa - fb)).clamp(a.min(b), a.max(b))
        } else {
            b
        }
    }

    /// The first output speed in `[w_from, w_to]` where gear `k`'s full-throttle torque
    /// falls to `t_req` (it is above `t_req` at `w_from`), if any: a scan of the table node
    /// by node, refined on the exact map.
    fn first_fall(&self, k: usize, t_req: f64, w_from: f64, w_to: f64) -> Option<f64> {
        let h = self.node_step(k);
        let w_end = w_to.min(self.map_max_speed * self.gears[k] * 4.0);
        let mut a = w_from;
        while a < w_end {
            let b = (a + h).min(w_end);
            if self.table_torque(k, b) <= t_req {
                let c = self.refine(k, t_req, a, b, w_from, w_end);
                // The exact map may cross just past `w_to` where the table crossed before it.
                return (c <= w_to).then_some(c);
            }
            a = b;
        }
        None
    }

    /// The highest output speed in `[w_min, w_hi)` where gear `k`'s full-throttle torque is
    /// back up at `t_req` (it is below `t_req` at `w_hi`), if any.
    fn last_rise_below(&self, k: usize, t_req: f64, w_min: f64, w_hi: f64) -> Option<f64> {
        let h = self.node_step(k);
        let mut b = w_hi;
        while b > w_min {
            let a = (b - h).max(w_min);
            if self.table_torque(k, a) >= t_req {
                let c = self.refine(k, t_req, a, b, w_min, w_hi);
                return (c >= w_min).then_some(c);
            }
            b = a;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::RPM;
    use crate::vehicle::{ShiftSchedule, Vehicle};

    /// The default HMMWV with the engine coupled directly to the gearbox (no converter), so
    /// that the in-gear shaft turns at engine speed, and Chrono's 2500 / 1200 rpm schedule.
    fn direct() -> (Vehicle, Powertrain) {
        let mut v = Vehicle::hmmwv().expect("vehicle");
        v.torque_converter = None;
        v.transmission.shift_schedule = Some(ShiftSchedule {
            upshift_rpm: 2500.0,
            downshift_rpm: 1200.0,
        });
        let pt = Powertrain::new(&v).expect("powertrain");
        (v, pt)
    }

    /// Net full-throttle engine torque (N m) at `rpm` by linear interpolation of the RON
    /// tables themselves (torque map plus losses).
    fn net(v: &Vehicle, rpm: f64) -> f64 {
        let lerp = |t: &[(f64, f64)]| {
            let k = t.partition_point(|p| p.0 <= rpm).clamp(1, t.len() - 1);
            let ((x0, y0), (x1, y1)) = (t[k - 1], t[k]);
            if rpm <= x0 {
                return y0;
            }
            if rpm >= x1 {
                return y1;
            }
            y0 + (y1 - y0) * (rpm - x0) / (x1 - x0)
        };
        lerp(&v.engine.torque_curve) + lerp(&v.engine.friction_curve)
    }

    /// The in-gear speed (rpm) in `[lo, hi]` where the net torque falls to `t` (bisection on
    /// the tables, falling branch).
    fn falls_to(v: &Vehicle, t: f64, lo: f64, hi: f64) -> f64 {
        let (mut a, mut b) = (lo, hi);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if net(v, m) > t { a = m } else { b = m }
        }
        0.5 * (a + b)
    }

    #[test]
    fn a_light_load_settles_in_top_gear_where_the_engine_torque_falls_to_it() {
        let (v, pt) = direct();
        let eta = v.driveline.efficiency;
        // 500 N m at the output in top gear (0.8) asks 400 N m of the engine, which it
        // gives up to between 2500 and 2700 rpm; first and second gear reach 2500 rpm first.
        let t_req = 500.0;
        let rpm = falls_to(&v, t_req * 0.8 / eta, 2500.0, 2700.0);
        let want = rpm * RPM * 0.8;
        match pt.scheduled_speed_at_output_torque(t_req) {
            Some(ScheduledSpeed::Steady { w_out, gear }) => {
                assert_eq!(gear, 2);
                assert!((w_out - want).abs() < 1e-6 * want, "{w_out} vs {want}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_load_top_gear_cannot_pull_at_the_upshift_hunts_between_second_and_top() {
        let (v, pt) = direct();
        let eta = v.driveline.efficiency;
        // Second gear reaches 2500 rpm (its torque there exceeds the load); top gear at the
        // 1250 rpm it lands on cannot carry it, and its torque only falls on the way down to
        // 1200 rpm: no steady state.
        let t_req = 1000.0;
        assert!(eta * net(&v, 0.0) / 0.2 > t_req, "first gear starts");
        assert!(eta * net(&v, 2500.0) / 0.4 > t_req);
        assert!(eta * net(&v, 1250.0) / 0.8 < t_req);
        assert!(
            eta * net(&v, 1600.0) / 0.8 < t_req,
            "the peak torque is short too"
        );
        match pt.scheduled_speed_at_output_torque(t_req) {
            Some(ScheduledSpeed::Hunting {
                gear,
                w_low,
                w_high,
            }) => {
                assert_eq!(gear, 1);
                assert!((w_low - 1200.0 * RPM * 0.8).abs() < 1e-9);
                assert!((w_high - 2500.0 * RPM * 0.4).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
        // A load second gear cannot pull to 2500 rpm settles in second gear, below it.
        let t_req = eta * net(&v, 2500.0) / 0.4 * 1.05;
        assert!(eta * net(&v, 0.0) / 0.2 > t_req && eta * net(&v, 1250.0) / 0.4 > t_req);
        let rpm = falls_to(&v, t_req * 0.4 / eta, 1600.0, 2500.0);
        match pt.scheduled_speed_at_output_torque(t_req) {
            Some(ScheduledSpeed::Steady { w_out, gear }) => {
                assert_eq!(gear, 1);
                assert!((w_out - rpm * RPM * 0.4).abs() < 1e-6 * w_out);
            }
            other => panic!("{other:?}"),
        }
        // More than first gear gives at stall: no speed at all.
        assert_eq!(
            pt.scheduled_speed_at_output_torque(1.01 * eta * net(&v, 0.0) / 0.2),
            None
        );
    }

    #[test]
    fn without_a_schedule_the_envelope_decides() {
        let mut v = Vehicle::hmmwv().expect("vehicle");
        v.transmission.shift_schedule = None;
        let pt = Powertrain::new(&v).expect("powertrain");
        for t_req in [300.0, 800.0, 1500.0, 2500.0] {
            let (w, g) = pt.speed_at_output_torque(t_req).expect("crossing");
            assert_eq!(
                pt.scheduled_speed_at_output_torque(t_req),
                Some(ScheduledSpeed::Steady { w_out: w, gear: g })
            );
        }
    }
}
