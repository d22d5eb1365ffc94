//! Maximum attainable speed on a constant slope in one soil (dissertation Sec. 4.2.1,
//! Fig. 4.7): the vehicle starts from rest at full throttle and accelerates until its speed
//! is steady. Two solvers share the force models of this module:
//!
//! * [`time_domain`]: integrates vehicle speed, wheel spin, engine speed and gear shifts
//!   from rest until a certified steady state;
//! * [`quasi_static`]: solves the steady balance directly with a few root finds.
//!
//! Balance (straight climb, left and right wheels alike, ISO 8855 axes, slope `theta > 0`
//! uphill; PHYSICS-NOTES §6, Wong TGV ch. 3):
//!
//! * axle loads `Wf = [W (b' cos theta - h sin theta) - h (m a + Ra)] / L`,
//!   `Wr = W cos theta - Wf`, halved per wheel;
//! * resistance outside the soil: grade `W sin theta`, tyre rolling resistance
//!   `sum f_r Fz`, aerodynamic drag `Ra = 0.5 rho Cd A V^2` at the centre of gravity;
//! * soil: each wheel's drawbar pull `DP = H - R` (thrust less compaction resistance) and
//!   soil torque `T` at its slip;
//! * open differentials: every driven wheel carries the same torque, so the weakest wheel
//!   limits the total thrust;
//! * immobile (speed 0) when the wheels bottom out (sinkage beyond the ground clearance), the
//!   front axle unloads (tip-over), or the vehicle cannot break away from rest: with the
//!   weakest driven wheel spinning at full slip (or the engine at stall, whichever gives
//!   less torque) the drawbar pull does not exceed the resistance. A vehicle held at rest
//!   does not roll back (speed is clamped at 0). The reason is an [`Immobility`].

mod capped;
mod course;
mod dig_in;
mod engine_speed;
mod joint;
pub mod quasi_static;
mod ruts;
pub mod time_domain;
mod traction;

use crate::error::{Result, SimError};
use crate::powertrain::Powertrain;
use crate::soil::Soil;
use crate::terramechanics::scm::Strip;
use crate::terramechanics::wheel::{WheelSoil, WheelState};
use crate::terramechanics::wong_reece::WongReeceOptions;
use crate::vehicle::Vehicle;

/// Standard gravity (m/s^2).
pub const GRAVITY: f64 = 9.806_65;

/// Why a vehicle cannot move.
///
/// Serialised (reports, JSON) as its [`Immobility::name`], e.g. `"no_breakaway"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Immobility {
    /// A wheel sinks beyond the ground clearance (or its radius).
    Bottomed,
    /// The front axle carries no load on this slope: the vehicle tips over backwards.
    TipOver,
    /// No breakaway from rest: thrust at full slip (or engine stall) is below the resistance.
    NoBreakaway,
    /// The engine cannot supply the torque the steady state needs.
    EngineLimited,
}

impl Immobility {
    /// Every variant, in declaration order.
    pub const ALL: [Immobility; 4] = [
        Immobility::Bottomed,
        Immobility::TipOver,
        Immobility::NoBreakaway,
        Immobility::EngineLimited,
    ];

    /// A short, stable snake_case name for CSV and JSON (`"bottomed"`, `"tip_over"`,
    /// `"no_breakaway"`, `"engine_limited"`); the same string serde writes.
    pub fn name(self) -> &'static str {
        match self {
            Immobility::Bottomed => "bottomed",
            Immobility::TipOver => "tip_over",
            Immobility::NoBreakaway => "no_breakaway",
            Immobility::EngineLimited => "engine_limited",
        }
    }
}

impl std::fmt::Display for Immobility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One speed problem: a vehicle on one soil at one slope, with per-axle wheel models.
#[derive(Debug, Clone)]
pub struct SpeedProblem<'a> {
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// Its powertrain.
    pub powertrain: &'a Powertrain,
    /// The soil.
    pub soil: Soil,
    /// Slope angle (rad), positive uphill.
    pub slope: f64,
    /// Wheel-soil models `[front, rear]`.
    pub wheels: [WheelSoil; 2],
    /// Total weight `m g` (N).
    pub weight: f64,
    /// Whether the rear wheels run in the front wheels' rut
    /// ([`SpeedProblem::with_front_rut`]).
    pub rear_in_rut: bool,
}

impl<'a> SpeedProblem<'a> {
    /// Sets up the problem; `slope_deg` in degrees (must lie in `[0, 90)`).
    pub fn new(
        vehicle: &'a Vehicle,
        powertrain: &'a Powertrain,
        soil: &Soil,
        slope_deg: f64,
        opt: WongReeceOptions,
    ) -> Result<Self> {
        if !(slope_deg.is_finite() && (0.0..90.0).contains(&slope_deg)) {
            return Err(SimError::InvalidInput {
                index: 0,
                name: "slope_deg".into(),
                value: slope_deg,
                reason: "must lie in [0, 90) degrees (uphill)".into(),
            });
        }
        let weight = vehicle.mass * GRAVITY;
        let max_sinkage = vehicle.ground_clearance;
        let l = vehicle.wheelbase;
        let nominal = [
            0.5 * weight * vehicle.cog_to_rear_axle() / l,
            0.5 * weight * vehicle.cog_to_front_axle / l,
        ];
        let axles = vehicle.axles();
        let wheels = [
            WheelSoil::new(&axles[0].tyre, soil, max_sinkage, nominal[0], opt),
            WheelSoil::new(&axles[1].tyre, soil, max_sinkage, nominal[1], opt),
        ];
        Ok(SpeedProblem {
            vehicle,
            powertrain,
            soil: soil.clone(),
            slope: slope_deg.to_radians(),
            wheels,
            weight,
            rear_in_rut: false,
        })
    }

    /// The problem with the rear wheels running in the rut the front wheels leave in state
    /// `front` (multi-pass: the overlap [`Vehicle::rut_overlap`] of each rear tyre runs on
    /// the front's plastic sinkage, yield stress and accumulated shear, the rest of its
    /// width on fresh soil). `None` when the vehicle has `multipass` off, the tyres do not
    /// overlap, or the front contact keeps no soil state (Wong-Reece, flexible or blended).
    pub fn with_front_rut(&self, front: &WheelState) -> Option<SpeedProblem<'a>> {
        if !self.vehicle.multipass {
            return None;
        }
        let overlap = self
            .vehicle
            .rut_overlap()
            .min(self.wheels[1].rigid().width());
        if !(overlap > 0.0) {
            return None;
        }
        let rut = self.wheels[0].rut_left(front)?;
        let mut q = self.clone();
        q.wheels[1] = self.wheels[1].with_strips(&[Strip {
            width: overlap,
            rut,
        }]);
        q.rear_in_rut = true;
        Some(q)
    }

    /// Whether the wheel forces depend on the travel speed (SCM damping,
    /// [`WheelSoil::speed_dependent`]).
    pub fn speed_dependent(&self) -> bool {
        self.wheels.iter().any(WheelSoil::speed_dependent)
    }

    /// The problem with the wheels travelling at `v` (m/s,
    /// [`WheelSoil::with_travel_speed`]): this problem itself when nothing depends on the
    /// speed, else a copy.
    pub fn at_speed(&self, v: f64) -> std::borrow::Cow<'_, SpeedProblem<'a>> {
        if !self.speed_dependent() {
            return std::borrow::Cow::Borrowed(self);
        }
        let mut q = self.clone();
        q.wheels = [
            self.wheels[0].with_travel_speed(v),
            self.wheels[1].with_travel_speed(v),
        ];
        std::borrow::Cow::Owned(q)
    }

    /// Per-wheel loads `[front, rear]` (N) at longitudinal acceleration `accel` (m/s^2) and
    /// aerodynamic drag `drag` (N): the slope weight-transfer formula of the module docs.
    pub fn wheel_loads(&self, accel: f64, drag: f64) -> [f64; 2] {
        let v = self.vehicle;
        let (s, c) = self.slope.sin_cos();
        let h = v.cog_height;
        let wf = (self.weight * (v.cog_to_rear_axle() * c - h * s) - h * (v.mass * accel + drag))
            / v.wheelbase;
        let wr = self.weight * c - wf;
        [0.5 * wf, 0.5 * wr]
    }

    /// Resistance outside the soil (N): grade, tyre rolling resistance at `loads`, drag.
    pub fn external_resistance(&self, loads: [f64; 2], drag: f64) -> f64 {
        let axles = self.vehicle.axles();
        let roll: f64 = (0..2)
            .map(|k| 2.0 * axles[k].tyre.rolling_resistance * loads[k].max(0.0))
            .sum();
        self.weight * self.slope.sin() + roll + drag
    }

    /// Which axles are driven.
    pub fn driven(&self) -> [bool; 2] {
        [self.vehicle.front.driven, self.vehicle.rear.driven]
    }

    /// Per-wheel torque (N m) from gearbox-output torque `t_out`.
    pub fn wheel_torque_from_output(&self, t_out: f64) -> f64 {
        t_out / (self.powertrain.final_drive * self.vehicle.driven_wheels() as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::Immobility;

    #[test]
    fn immobility_names_are_stable_and_match_serde() {
        let names: Vec<&str> = Immobility::ALL.iter().map(|r| r.name()).collect();
        assert_eq!(
            names,
            ["bottomed", "tip_over", "no_breakaway", "engine_limited"]
        );
        for r in Immobility::ALL {
            let json = serde_json::to_string(&r).expect("serialises");
            assert_eq!(json, format!("\"{}\"", r.name()));
            assert_eq!(
                serde_json::from_str::<Immobility>(&json).expect("parses"),
                r
            );
            assert_eq!(r.to_string(), r.name());
        }
    }
}
