//! Vehicle descriptions: the typed form of `fixtures/vehicles/*.ron` (HMMWV default,
//! dissertation Sec. 2.3.1), checked once by [`Vehicle::validate`] so that every number the
//! physics uses is finite and in range, with errors that name the field.
//!
//! All quantities are SI: kg, m, N, N m, Pa, rad/s inside the model (engine maps are written
//! in rpm because that is how every source gives them).

mod validate;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use ormp_core::ron_io::{parse_ron, read_ron};

/// The HMMWV fixture, compiled in so the default vehicle exists on a fresh machine.
pub const HMMWV_RON: &str = include_str!("../../../../fixtures/vehicles/hmmwv.ron");

/// The lighter utility vehicle fixture (Chrono's John Deere Gator-class UTV).
pub const GATOR_RON: &str = include_str!("../../../../fixtures/vehicles/gator.ron");

/// A wheeled vehicle with two axles, as the longitudinal-speed and ride models need it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Name for reports.
    pub name: String,
    /// Total vehicle mass `m` (kg) carried by the four wheels.
    pub mass: f64,
    /// Wheelbase `L` (m).
    pub wheelbase: f64,
    /// Track width (m) of the front axle, and of the rear unless `rear_track` is given.
    pub track: f64,
    /// Track width (m) of the rear axle when it differs from the front's. With the tyre
    /// widths it sets how much of each rear tyre runs in the front tyre's rut
    /// ([`Vehicle::rut_overlap`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rear_track: Option<f64>,
    /// Whether the rear wheels run in the ruts the front wheels leave on SCM soil
    /// (multi-pass, [`crate::speed::quasi_static`] step 6); off by default while the two
    /// speed solvers still disagree with it on (23 of the 10^4 points of the agreement test,
    /// 22 of them time-domain runs that never settle: they hunt between first and second
    /// gear, as on firm ground between 33.95 and 34.0 deg with the Chrono HMMWV, where the
    /// quasi-static verdict is no breakaway).
    #[serde(default)]
    pub multipass: bool,
    /// Horizontal distance from the front axle back to the centre of gravity (m); the rear
    /// distance is `wheelbase - cog_to_front_axle`.
    pub cog_to_front_axle: f64,
    /// Height of the centre of gravity above the ground (m).
    pub cog_height: f64,
    /// Ground clearance (m): a wheel sinking deeper than this puts the belly on the soil
    /// and the vehicle is immobile.
    pub ground_clearance: f64,
    /// Moments of inertia of the sprung mass about its centre of gravity (kg m^2).
    pub sprung_inertia: Inertia,
    /// Front axle.
    pub front: Axle,
    /// Rear axle.
    pub rear: Axle,
    /// Engine.
    pub engine: Engine,
    /// Hydrodynamic torque converter between engine and gearbox; `None` for a direct
    /// (locked) coupling.
    pub torque_converter: Option<TorqueConverter>,
    /// Gearbox.
    pub transmission: Transmission,
    /// Final drive and differentials.
    pub driveline: Driveline,
    /// Aerodynamic drag.
    pub aero: Aero,
}

/// Principal moments of inertia (kg m^2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inertia {
    /// About the longitudinal axis.
    pub roll: f64,
    /// About the lateral axis.
    pub pitch: f64,
    /// About the vertical axis.
    pub yaw: f64,
}

/// One axle: two identical wheel stations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axle {
    /// Whether the axle is driven (through an open differential).
    pub driven: bool,
    /// Unsprung mass per wheel station (kg): wheel, tyre, upright, spindle and the outboard
    /// share of the control arms.
    pub unsprung_mass: f64,
    /// Tyre.
    pub tyre: Tyre,
    /// Suspension, as seen at the wheel centre.
    pub suspension: Suspension,
}

/// How a tyre meets deformable soil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactModel {
    /// Always a rigid cylinder (Chrono's RIGID tyre on SCM, the dissertation's set-up).
    Rigid,
    /// Rigid on soft soil, flexible (flat contact at the tyre's ground pressure) on soil
    /// stiff enough to deflect the tyre (Bekker's criterion, PHYSICS-NOTES §5).
    Auto,
}

/// Tyre and wheel (per wheel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tyre {
    /// Unloaded radius `r` (m).
    pub radius: f64,
    /// Section width `b` (m) used in the pressure-sinkage relation.
    pub width: f64,
    /// Spin inertia of wheel, tyre, spindle and half-shaft about the axle (kg m^2).
    pub spin_inertia: f64,
    /// Radial (vertical) stiffness on hard ground (N/m).
    pub vertical_stiffness: f64,
    /// Radial damping (N s/m).
    pub vertical_damping: f64,
    /// Inflation pressure `p_i` (Pa, gauge).
    pub inflation_pressure: f64,
    /// Rolling-resistance coefficient of the tyre itself (hysteresis, bearings), applied as
    /// `f_r W cos(theta)` on top of the soil's compaction resistance.
    pub rolling_resistance: f64,
    /// Contact model on deformable soil.
    pub contact: ContactModel,
    /// Soil model of the rigid part of the contact (`Scm`, the default, or `WongReece`; see
    /// [`crate::terramechanics::rigid`] for when each is right).
    #[serde(default)]
    pub terramechanics: crate::terramechanics::rigid::Terramechanics,
}

/// Suspension of one wheel station, as rates at the wheel centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension {
    /// Spring rate at the wheel (N/m).
    pub wheel_rate: f64,
    /// Damping in compression (bump) at the wheel (N s/m).
    pub damping_compression: f64,
    /// Damping in extension (rebound) at the wheel (N s/m).
    pub damping_rebound: f64,
    /// Travel from static to the bump stop (m).
    pub bump_travel: f64,
    /// Travel from static to full droop (m).
    pub rebound_travel: f64,
    /// Bump-stop force table `(penetration m, force N)`, strictly increasing penetration.
    pub bump_stop: Vec<(f64, f64)>,
}

/// Engine full-load and friction maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Engine {
    /// Full-throttle torque `(rpm, N m)`, strictly increasing rpm; held constant outside.
    pub torque_curve: Vec<(f64, f64)>,
    /// Friction and pumping losses `(rpm, N m)` (non-positive torques), added to the
    /// full-throttle torque; may be empty.
    pub friction_curve: Vec<(f64, f64)>,
    /// Rotating inertia on the engine side of the torque converter (kg m^2).
    pub inertia: f64,
    /// Engine speed at the start of a time-domain run (rpm).
    pub idle_rpm: f64,
}

/// Torque converter maps against speed ratio `SR = omega_turbine / omega_engine`
/// (Chrono `ChShaftsTorqueConverter`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueConverter {
    /// Capacity factor `K(SR)` in (rad/s)/sqrt(N m): impeller torque `(omega_e / K)^2`.
    pub capacity_factor: Vec<(f64, f64)>,
    /// Torque ratio `TR(SR)`: turbine torque over impeller torque.
    pub torque_ratio: Vec<(f64, f64)>,
    /// Rotating inertia on the turbine side, up to the gearbox input (kg m^2).
    pub turbine_inertia: f64,
}

/// Gearbox.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transmission {
    /// Forward gear ratios as `omega_out / omega_in` (Chrono's convention), first gear first.
    pub gear_ratios: Vec<f64>,
    /// Minimum time between two shifts (s).
    pub shift_latency: f64,
    /// Fixed shift speeds of the in-gear shaft (the gearbox input, behind the torque
    /// converter), as Chrono's automatic transmission shifts; `None` (the default) picks the
    /// gear of largest full-throttle tractive effort instead ([`crate::powertrain`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift_schedule: Option<ShiftSchedule>,
}

/// Shift speeds of the in-gear shaft (rpm): one gear up above `upshift_rpm`, one down below
/// `downshift_rpm`, at most once per shift latency (Chrono `ChAutomaticTransmissionShafts`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftSchedule {
    /// In-gear shaft speed above which the gearbox shifts up (rpm).
    pub upshift_rpm: f64,
    /// In-gear shaft speed below which the gearbox shifts down (rpm).
    pub downshift_rpm: f64,
}

/// Final drive, differentials and losses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driveline {
    /// Final-drive (bevel) ratio as `omega_wheel / omega_gearbox_out`.
    pub final_drive_ratio: f64,
    /// Mechanical efficiency from gearbox input to the wheels (0, 1].
    pub efficiency: f64,
    /// Rotating inertia of propeller shafts and differential cages at gearbox-output speed
    /// (kg m^2).
    pub output_inertia: f64,
}

/// Aerodynamic drag `Ra = 0.5 rho Cd A V^2`, acting at the centre of gravity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    /// Drag coefficient `Cd`.
    pub drag_coefficient: f64,
    /// Frontal area `A` (m^2).
    pub frontal_area: f64,
    /// Air density `rho` (kg/m^3).
    pub air_density: f64,
}

impl Vehicle {
    /// The built-in HMMWV (`fixtures/vehicles/hmmwv.ron`).
    pub fn hmmwv() -> Result<Self> {
        Self::from_ron_str(HMMWV_RON, "fixtures/vehicles/hmmwv.ron")
    }

    /// The built-in Gator-class utility vehicle (`fixtures/vehicles/gator.ron`).
    pub fn gator() -> Result<Self> {
        Self::from_ron_str(GATOR_RON, "fixtures/vehicles/gator.ron")
    }

    /// Reads and validates a vehicle RON file.
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let v: Vehicle = read_ron(path)?;
        v.validate(path)?;
        Ok(v)
    }

    /// Parses and validates vehicle RON text; `path` only labels errors.
    pub fn from_ron_str(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let v: Vehicle = parse_ron(text, path)?;
        v.validate(path)?;
        Ok(v)
    }

    /// Sprung mass (kg): total mass less the four unsprung masses.
    pub fn sprung_mass(&self) -> f64 {
        self.mass - 2.0 * (self.front.unsprung_mass + self.rear.unsprung_mass)
    }

    /// Horizontal distance from the centre of gravity to the rear axle (m).
    pub fn cog_to_rear_axle(&self) -> f64 {
        self.wheelbase - self.cog_to_front_axle
    }

    /// The axles as `[front, rear]`.
    pub fn axles(&self) -> [&Axle; 2] {
        [&self.front, &self.rear]
    }

    /// Number of driven wheels (2 per driven axle).
    pub fn driven_wheels(&self) -> usize {
        2 * self.axles().iter().filter(|a| a.driven).count()
    }

    /// Rear track width (m): `rear_track`, or the front's `track`.
    pub fn rear_track_width(&self) -> f64 {
        self.rear_track.unwrap_or(self.track)
    }

    /// Width (m) of each rear tyre that runs in the front tyre's path on a straight run: the
    /// lateral overlap of the two tyres' sections, centred half a track from the centre line
    /// (0 when they do not overlap).
    pub fn rut_overlap(&self) -> f64 {
        let span = |track: f64, width: f64| (0.5 * (track - width), 0.5 * (track + width));
        let (fa, fb) = span(self.track, self.front.tyre.width);
        let (ra, rb) = span(self.rear_track_width(), self.rear.tyre.width);
        (fb.min(rb) - fa.max(ra)).max(0.0)
    }

    /// Drag force `0.5 rho Cd A V^2` (N) at speed `v` (m/s).
    pub fn aero_drag(&self, v: f64) -> f64 {
        0.5 * self.aero.air_density
            * self.aero.drag_coefficient
            * self.aero.frontal_area
            * v
            * v.abs()
    }
}
