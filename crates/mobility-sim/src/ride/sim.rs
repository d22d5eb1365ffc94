//! The ride simulation of Fig. 2.2 / Sec. 2.1.1.2: a kinematic bicycle (rear-axle
//! reference) steered by pure pursuit along a [`Path`], longitudinal dynamics under fixed
//! throttle (Ch. 2 uses 100 %) or a PI speed-profile tracker, and the 7-DOF
//! [`VerticalModel`] fed with the ground heights under the four tyres (the rigid-circle
//! envelope of [`super::contact`] by default, or the bilinear height at the wheel centre),
//! advanced with one fixed step.

use terrain_field::Grid;

use super::contact::{Envelope, TyreContact};
use super::params::{CORNER_NAMES, RideParams};
use super::path::{Path, PurePursuit};
use super::vertical::{VerticalModel, VerticalState};
use crate::error::{Result, SimError};
use crate::powertrain::Powertrain;
use crate::vehicle::Vehicle;

/// How the vehicle is driven along the path.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// Throttle in `[0, 1]` (Ch. 2: 1.0): tractive force = throttle x the powertrain's
    /// full-throttle envelope (best gear, static torque converter, no wheel slip), limited
    /// by friction on the driven wheels.
    FixedThrottle(f64),
    /// Track a target speed `v(s)` (m/s) given as `(arc length m, speed m/s)` points
    /// (piecewise linear, held constant outside): force = feed-forward of grade, rolling
    /// and aerodynamic resistance + mass x (PI on the speed error), limited by the
    /// full-throttle envelope and by friction.
    SpeedProfile {
        /// `(s, v)` points, strictly increasing `s`.
        profile: Vec<(f64, f64)>,
        /// Proportional gain (1/s).
        kp: f64,
        /// Integral gain (1/s^2).
        ki: f64,
    },
}

/// The most fixed steps one ride may take (`t_end / dt`): 10^8 steps of 1 ms is 28 hours
/// of driving; a larger count is a typo (e.g. `--dt 1e-9`) rather than a plan.
pub const MAX_STEPS: u64 = 100_000_000;

/// Options of a ride run, with documented defaults from [`RideOptions::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct RideOptions {
    /// The drive input.
    pub drive: Drive,
    /// Fixed time step (s). Default 1e-3: semi-implicit Euler is stable for
    /// `omega dt < 2`; the stiffest HMMWV mode (wheel on a fully loaded stop,
    /// about 330 rad/s) gives 0.33, wheel hop (70 rad/s) 0.07. The method is first order:
    /// against the linear model the steady heave-acceleration amplitude is off by 0.02 % at
    /// 1 Hz and 1 % at 8 Hz, halving with `dt`.
    pub dt: f64,
    /// Record every k-th step (>= 1). Default 1.
    pub record_every: usize,
    /// Time limit (s). Default 60. The run also stops cleanly when the CoG reaches the end
    /// of an open path.
    pub t_end: f64,
    /// Steering controller.
    pub pursuit: PurePursuit,
    /// Speed at t = 0 (m/s). Default 0.
    pub initial_speed: f64,
    /// Body raised above its static state at t = 0 (m, wheels stay). Default 0.
    pub initial_heave_offset: f64,
    /// Body and wheels raised together at t = 0 (m; a drop test). Default 0.
    pub initial_lift: f64,
    /// Tyre-ground friction coefficient limiting the drive and brake forces. Default 0.9
    /// (Ch. 2's terrain friction).
    pub friction: f64,
    /// Apply the inertial pitch and roll moments `-m_s a_x h` and `m_s a_y h`. Default true.
    pub load_transfer: bool,
    /// Ground height under each tyre: [`TyreContact::Envelope`] (default), the
    /// rigid-circle envelope of the terrain along the heading, or [`TyreContact::Point`],
    /// the bilinear height under the wheel centre (see [`super::contact`]).
    pub contact: TyreContact,
}

impl RideOptions {
    /// Options with the documented defaults and the given drive.
    pub fn new(drive: Drive) -> Self {
        RideOptions {
            drive,
            dt: 1e-3,
            record_every: 1,
            t_end: 60.0,
            pursuit: PurePursuit::default(),
            initial_speed: 0.0,
            initial_heave_offset: 0.0,
            initial_lift: 0.0,
            friction: 0.9,
            load_transfer: true,
            contact: TyreContact::Envelope,
        }
    }

    /// Checks every option; errors name the field.
    pub fn check(&self) -> Result<()> {
        let bad = |f: &str, v: f64, r: &str| SimError::InvalidRide {
            field: format!("options.{f}"),
            value: v.to_string(),
            reason: r.into(),
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.01) {
            return Err(bad("dt", self.dt, "must be in (0, 0.01] s"));
        }
        if self.record_every == 0 {
            return Err(bad("record_every", 0.0, "must be >= 1"));
        }
        if self.t_end.is_finite() && self.t_end >= 0.0 {
            let steps = (self.t_end / self.dt).ceil();
            if steps > MAX_STEPS as f64 {
                return Err(bad(
                    "t_end",
                    self.t_end,
                    &format!(
                        "t_end / dt = {steps:.3e} steps, over the limit of {MAX_STEPS:.0e}; \
                         shorten t_end or raise dt"
                    ),
                ));
            }
            let records = steps / self.record_every as f64;
            ormp_core::budget::check(
                format!("{records:.0} ride records"),
                ormp_core::budget::bytes_for::<RideRecord>(&[records as usize + 1]),
            )?;
        }
        for (f, v) in [
            ("t_end", self.t_end),
            ("initial_speed", self.initial_speed),
            ("friction", self.friction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, v, "must be finite and >= 0"));
            }
        }
        for (f, v) in [
            ("initial_heave_offset", self.initial_heave_offset),
            ("initial_lift", self.initial_lift),
        ] {
            if !v.is_finite() {
                return Err(bad(f, v, "must be finite"));
            }
        }
        self.pursuit.check()?;
        match &self.drive {
            Drive::FixedThrottle(u) => {
                if !(u.is_finite() && (0.0..=1.0).contains(u)) {
                    return Err(bad("drive.throttle", *u, "must be in [0, 1]"));
                }
            }
            Drive::SpeedProfile { profile, kp, ki } => {
                if profile.is_empty() {
                    return Err(bad("drive.profile", 0.0, "needs at least one point"));
                }
                for (k, &(s, v)) in profile.iter().enumerate() {
                    let inc = k == 0 || s > profile[k - 1].0;
                    if !(s.is_finite() && v.is_finite() && v >= 0.0 && inc) {
                        return Err(bad(
                            &format!("drive.profile[{k}]"),
                            v,
                            "needs finite increasing s and finite speed >= 0",
                        ));
                    }
                }
                for (f, g) in [("drive.kp", *kp), ("drive.ki", *ki)] {
                    if !(g.is_finite() && g >= 0.0) {
                        return Err(bad(f, g, "must be finite and >= 0"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// One output record (Fig. 2.2(c), Sec. 2.3.1: terrain elevation and CoM vertical
/// acceleration along the path).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RideRecord {
    /// Time (s).
    pub t: f64,
    /// Distance along the path of the CoG's projection (m; unwrapped on loops).
    pub s: f64,
    /// CoG world x (m).
    pub x: f64,
    /// CoG world y (m).
    pub y: f64,
    /// Terrain height under the CoG (m), the NARX input `u`.
    pub terrain_height: f64,
    /// Vertical (heave) acceleration of the sprung CoG (m/s^2, zero at rest), the NARX
    /// output `a`.
    pub vertical_acceleration: f64,
    /// Forward speed (m/s).
    pub speed: f64,
    /// Signed lateral offset of the CoG from the path (m, left positive).
    pub lateral_error: f64,
}

/// A ride simulation in progress (the lower API tier: step, inspect state and energy).
#[derive(Debug)]
pub struct RideSim<'a> {
    terrain: &'a Grid<f64>,
    path: &'a Path,
    options: RideOptions,
    model: VerticalModel,
    powertrain: Option<Powertrain>,
    /// Mean driven-tyre radius and final-drive ratio for the envelope.
    drive_radius: f64,
    final_drive: f64,
    /// Friction-limited drive force (driven axles' static share) and brake force (N).
    traction_limit: f64,
    brake_limit: f64,
    rolling: f64,
    vehicle: Vehicle,
    mass: f64,
    b: f64,
    wheelbase: f64,
    // Planar state: rear axle, yaw, speed.
    rear: [f64; 2],
    yaw: f64,
    /// `(sin, cos)` of `yaw`, kept with it.
    yaw_sc: (f64, f64),
    speed: f64,
    integral: f64,
    /// Vertical state.
    state: VerticalState,
    ground: [f64; 4],
    prev_ground: [f64; 4],
    envelope: Envelope,
    t: f64,
    steps: usize,
    s_com: f64,
    lat_com: f64,
    s_rear: f64,
    /// Path segments of the last projections (search hints).
    seg_com: usize,
    seg_rear: usize,
    done: bool,
}

impl<'a> RideSim<'a> {
    /// Places the vehicle at the start of `path` (CoG on the first point, heading along the
    /// first segment) in its static state; checks inputs and that the path lies on the map.
    pub fn new(
        vehicle: &Vehicle,
        terrain: &'a Grid<f64>,
        path: &'a Path,
        options: RideOptions,
    ) -> Result<Self> {
        options.check()?;
        for (k, p) in path.points().iter().enumerate() {
            if terrain.sample_bilinear(p[0], p[1]).is_none() {
                return Err(SimError::OffMap {
                    what: format!("path point {k}"),
                    x: p[0],
                    y: p[1],
                    t: 0.0,
                });
            }
        }
        let params = RideParams::from_vehicle(vehicle)?;
        let model = VerticalModel::new(params)?;
        let powertrain = match options.drive {
            Drive::FixedThrottle(0.0) => None,
            _ => Some(Powertrain::new(vehicle)?),
        };
        let driven: Vec<_> = vehicle.axles().into_iter().filter(|a| a.driven).collect();
        let drive_radius = if driven.is_empty() {
            vehicle.front.tyre.radius
        } else {
            driven.iter().map(|a| a.tyre.radius).sum::<f64>() / driven.len() as f64
        };
        let p = model.params();
        let loads = p.static_sprung_loads();
        let g = p.gravity;
        let axle_load = |k: usize| 2.0 * (loads[2 * k] + p.corners[2 * k].unsprung_mass * g);
        let driven_load = [vehicle.front.driven, vehicle.rear.driven]
            .iter()
            .enumerate()
            .filter(|(_, d)| **d)
            .map(|(k, _)| axle_load(k))
            .sum::<f64>();
        let mass = p.total_mass();
        let rolling =
            0.5 * (vehicle.front.tyre.rolling_resistance + vehicle.rear.tyre.rolling_resistance);
        let b = -p.corners[2].x;
        let wheelbase = p.wheelbase();
        let d0 = path.direction_at(0.0);
        let yaw = d0[1].atan2(d0[0]);
        let p0 = path.points()[0];
        let rear = [p0[0] - b * d0[0], p0[1] - b * d0[1]];
        let mut sim = RideSim {
            terrain,
            path,
            traction_limit: options.friction * driven_load,
            brake_limit: options.friction * mass * g,
            model,
            powertrain,
            drive_radius,
            final_drive: vehicle.driveline.final_drive_ratio,
            rolling,
            vehicle: vehicle.clone(),
            mass,
            b,
            wheelbase,
            rear,
            yaw,
            yaw_sc: yaw.sin_cos(),
            speed: options.initial_speed,
            integral: 0.0,
            state: VerticalState::default(),
            ground: [0.0; 4],
            prev_ground: [0.0; 4],
            envelope: Envelope::new(),
            t: 0.0,
            steps: 0,
            s_com: 0.0,
            lat_com: 0.0,
            s_rear: 0.0,
            seg_com: 0,
            seg_rear: 0,
            done: false,
            options,
        };
        sim.ground = sim.wheel_ground()?;
        sim.state = sim.model.static_state(
            &sim.ground,
            sim.options.initial_heave_offset,
            sim.options.initial_lift,
        );
        // Whole-path searches to start the segment hints.
        let all = path.length();
        let (pr, seg) = path.project_walk(rear, 0, 0.0, all);
        (sim.s_rear, sim.seg_rear) = (pr.s, seg);
        let (pc, seg) = path.project_walk(sim.com(), 0, 0.0, all);
        (sim.s_com, sim.lat_com, sim.seg_com) = (pc.s, pc.lateral, seg);
        Ok(sim)
    }

    /// The vertical model.
    pub fn model(&self) -> &VerticalModel {
        &self.model
    }

    /// The current vertical state.
    pub fn state(&self) -> &VerticalState {
        &self.state
    }

    /// Ground heights under the four tyres at the current position (m).
    pub fn ground(&self) -> [f64; 4] {
        self.ground
    }

    /// Mechanical energy of the vertical model (J), see [`VerticalModel::energy`].
    pub fn vertical_energy(&self) -> f64 {
        self.model.energy(&self.state, &self.ground)
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    fn com(&self) -> [f64; 2] {
        let (s, c) = self.yaw_sc;
        [self.rear[0] + self.b * c, self.rear[1] + self.b * s]
    }

    fn wheel_ground(&mut self) -> Result<[f64; 4]> {
        let com = self.com();
        let (sn, cs) = self.yaw_sc;
        let terrain = self.terrain;
        let contact = self.options.contact;
        let mut h = [0.0; 4];
        for (i, c) in self.model.params().corners.iter().enumerate() {
            let x = com[0] + c.x * cs - c.y * sn;
            let y = com[1] + c.x * sn + c.y * cs;
            let z = match contact {
                TyreContact::Point => terrain.sample_bilinear(x, y),
                TyreContact::Envelope => {
                    self.envelope.height(terrain, x, y, [cs, sn], c.tyre_radius)
                }
            };
            h[i] = z.ok_or_else(|| SimError::OffMap {
                what: format!("{} wheel", CORNER_NAMES[i]),
                x,
                y,
                t: self.t,
            })?;
        }
        Ok(h)
    }

    /// Full-throttle tractive force at speed `v` (N), friction-limited.
    fn full_force(&self, v: f64) -> f64 {
        let Some(pt) = &self.powertrain else {
            return 0.0;
        };
        let w_out = v.max(0.0) / (self.drive_radius * self.final_drive);
        let t_out = pt.best_gear(w_out).1;
        (t_out / (self.final_drive * self.drive_radius)).clamp(0.0, self.traction_limit)
    }

    fn target_speed(profile: &[(f64, f64)], s: f64) -> f64 {
        let k = profile.partition_point(|p| p.0 <= s);
        if k == 0 {
            return profile[0].1;
        }
        if k == profile.len() {
            return profile[k - 1].1;
        }
        let (a, b) = (profile[k - 1], profile[k]);
        a.1 + (b.1 - a.1) * (s - a.0) / (b.0 - a.0)
    }

    /// Advances one step; returns the record of the state at the start of the step when it
    /// is a recording step, `Ok(None)` otherwise or once finished (see [`Self::finished`]).
    pub fn step(&mut self) -> Result<Option<RideRecord>> {
        if self.done {
            return Ok(None);
        }
        let dt = self.options.dt;
        let p = self.model.params();
        let g = p.gravity;
        // Longitudinal balance on the local grade (front/rear axle mean heights).
        let h = self.ground;
        let slope = 0.5 * ((h[0] + h[1]) - (h[2] + h[3])) / self.wheelbase;
        let sin_g = slope / (1.0 + slope * slope).sqrt();
        let cos_g = 1.0 / (1.0 + slope * slope).sqrt();
        let v = self.speed;
        let resist = self.mass * g * (sin_g + self.rolling * cos_g * f64::from(v > 0.0))
            + self.vehicle.aero_drag(v);
        let force = match &self.options.drive {
            Drive::FixedThrottle(u) => u * self.full_force(v),
            Drive::SpeedProfile { profile, kp, ki } => {
                let e = Self::target_speed(profile, self.s_com) - v;
                let want = resist + self.mass * (kp * e + ki * self.integral);
                let hi = self.full_force(v);
                let f = want.clamp(-self.brake_limit, hi);
                if f == want {
                    self.integral += e * dt;
                }
                f
            }
        };
        let mut ax = (force - resist) / self.mass;
        if v <= 0.0 && ax < 0.0 && force >= 0.0 {
            // Standing still without drive: static friction holds the vehicle.
            ax = 0.0;
        }
        let steer = self.options.pursuit.steer(
            self.path,
            self.rear,
            self.yaw,
            self.s_rear,
            v,
            self.wheelbase,
        );
        let yaw_rate = v * steer.tan() / self.wheelbase;
        let ay = v * yaw_rate;
        let moments = if self.options.load_transfer {
            let m = p.sprung_mass * p.cog_height;
            [-m * ax, m * ay]
        } else {
            [0.0, 0.0]
        };
        // Ground rate under each tyre: backward difference over the last step, the same
        // interval the semi-implicit Euler velocities stand for.
        let rate = std::array::from_fn(|i| {
            if self.steps == 0 {
                0.0
            } else {
                (h[i] - self.prev_ground[i]) / dt
            }
        });
        let acc = self.model.step(&mut self.state, &h, &rate, moments, dt);
        self.model.check_state(&self.state, self.t)?;
        let com = self.com();
        let record = (self.steps % self.options.record_every == 0).then(|| RideRecord {
            t: self.t,
            s: self.s_com,
            x: com[0],
            y: com[1],
            terrain_height: self
                .terrain
                .sample_bilinear(com[0], com[1])
                .unwrap_or(f64::NAN),
            vertical_acceleration: acc.z,
            speed: v,
            lateral_error: self.lat_com,
        });
        // Planar update (semi-implicit: new speed drives the position).
        self.speed = (v + ax * dt).max(0.0);
        self.yaw += yaw_rate * dt;
        self.yaw_sc = self.yaw.sin_cos();
        let (sn, cs) = self.yaw_sc;
        self.rear[0] += self.speed * cs * dt;
        self.rear[1] += self.speed * sn * dt;
        // The foot points move about `v dt` per step; a metre either side is ample.
        let reach = 1.0 + 2.0 * self.speed * dt;
        self.s_rear = self
            .path
            .project(self.rear, Some(self.s_rear), reach, reach)
            .s;
        let com = self.com();
        let pc = self.path.project(com, Some(self.s_com), reach, reach);
        (self.s_com, self.lat_com) = (pc.s, pc.lateral);
        self.t += dt;
        self.steps += 1;
        self.prev_ground = h;
        self.ground = self.wheel_ground()?;
        let at_end = !self.path.is_closed() && self.s_com >= self.path.length() - 1e-9;
        if self.t >= self.options.t_end - 0.5 * dt || at_end {
            self.done = true;
        }
        Ok(record)
    }

    /// True once the time limit or the end of an open path is reached.
    pub fn finished(&self) -> bool {
        self.done
    }

    /// Runs to the end and returns the records.
    pub fn run(mut self) -> Result<Vec<RideRecord>> {
        let n = (self.options.t_end / self.options.dt) as usize / self.options.record_every + 1;
        let mut out = Vec::with_capacity(n.min(1 << 22));
        while !self.done {
            if let Some(r) = self.step()? {
                out.push(r);
            }
        }
        Ok(out)
    }
}

/// Simulates `vehicle` driving `path` over `terrain` (Fig. 2.2) and returns one record per
/// `options.record_every` steps. Leaving the map is an [`SimError::OffMap`] naming the wheel
/// and position; the run ends cleanly at `options.t_end` or at the end of an open path.
pub fn simulate_ride(
    vehicle: &Vehicle,
    terrain: &Grid<f64>,
    path: &Path,
    options: RideOptions,
) -> Result<Vec<RideRecord>> {
    RideSim::new(vehicle, terrain, path, options)?.run()
}
