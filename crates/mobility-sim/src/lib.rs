//! # mobility-sim
//!
//! The physics-based vehicle mobility model that stands where PyChrono stood in the
//! dissertation (Secs. 2.1.1, 4.1.1, 4.2.1, 5.1.2): a wheeled vehicle on deformable soil in
//! Chrono SCM units, and the maximum speed it attains on a constant slope when it accelerates
//! from rest at full throttle (Fig. 4.7), the quantity the surrogate and reliability layers
//! learn from (Eq. 4.11, Table 4.2 inputs).
//!
//! ## Tour
//!
//! * [`vehicle`]: typed vehicle descriptions loaded from `fixtures/vehicles/*.ron` (HMMWV with
//!   the dissertation's mass, wheelbase, track and AWD; a Gator-class UTV), validated once,
//!   errors naming the field.
//! * [`soil`]: the six SCM soil parameters (`k_phi` N/m^(n+2), `k_c` N/m^(n+1), `n`, `c` Pa,
//!   `phi` deg, Janosi `K` m), from `fixtures/soils/*.ron` or a Table 4.2 input vector.
//! * [`terramechanics`]: Bekker pressure-sinkage and closed forms ([`terramechanics::bekker`]),
//!   the Wong-Reece rigid wheel with Janosi-Hanamoto shear, slip-dependent stress
//!   distributions and sinkage from vertical equilibrium
//!   ([`terramechanics::wong_reece`]), the flexible tyre on stiff soil
//!   ([`terramechanics::flexible`]) and the per-wheel model that blends them
//!   ([`terramechanics::wheel`]).
//! * [`powertrain`]: engine map, torque converter, gearbox with best-gear shifting, final
//!   drive (Chrono's HMMWV powertrain).
//! * [`speed`]: the longitudinal balance on a slope (weight transfer, grade, rolling and
//!   aerodynamic resistance, open differentials) and its two solvers,
//!   [`speed::time_domain`] (accelerate from rest until a certified steady state) and
//!   [`speed::quasi_static`] (a few root finds); they agree to about 1e-4.
//! * [`ride`]: vertical ride dynamics along a path (Sec. 2.1.1.2, Fig. 2.2): pure-pursuit
//!   steering, fixed throttle or a speed profile, a 7-DOF heave/pitch/roll + four-wheel
//!   model with bump stops and lift-off tyres on a [`terrain_field::Grid`] height field,
//!   semi-implicit Euler; per step `t, s, x, y`, terrain height, CoM vertical acceleration,
//!   speed.
//! * [`simulator`]: the [`Simulator`] trait (`x -> y`, batched with rayon, deterministic),
//!   [`MaxSpeedSimulator`] and the subprocess adapter
//!   [`simulator::external::ExternalSimulator`] (JSON lines; `echo-sim` is a reference
//!   implementation).
//! * [`inputs`]: the Table 4.2 input schema and its seeded sweep design; [`numeric`]: the small
//!   numerical kernels (Gauss-Legendre, Brent, interpolation, dense solves).
//!
//! ## Example
//!
//! ```
//! use mobility_sim::{MaxSpeedSimulator, Simulator, SpeedMethod, Vehicle};
//!
//! let hmmwv = Vehicle::hmmwv()?;
//! let sim = MaxSpeedSimulator::new(hmmwv, SpeedMethod::QuasiStatic)?;
//! // Table 4.2 order: slope (deg), k_phi, k_c, n, c (Pa), phi (deg), K (m). LETE sand at 10 deg.
//! let v = sim.eval(&[10.0, 5.301e6, 1.02e5, 0.79, 1300.0, 31.1, 0.012])?[0];
//! assert!(v > 5.0 && v < 15.0);
//! // Frictionless, cohesionless soil: immobile.
//! assert_eq!(sim.eval(&[0.0, 1e9, 0.0, 1.0, 0.0, 0.0, 0.01])?[0], 0.0);
//! # Ok::<(), mobility_sim::SimError>(())
//! ```
//!
//! ## Conventions
//!
//! SI units throughout (engine maps in rpm as their sources give them); slope positive
//! uphill (ISO 8855); driving slip `i = 1 - V/(r omega)`, braking slip `r omega / V - 1`
//! (PHYSICS-NOTES §2). Speed 0 means immobile, with the reason in the solvers' reports
//! ([`speed::Immobility`]).

pub mod error;
pub mod inputs;
pub mod numeric;
pub mod powertrain;
pub mod ride;
pub mod simulator;
pub mod soil;
pub mod speed;
pub mod terramechanics;
pub mod vehicle;

pub use error::{Result, SimError};
pub use simulator::{MaxSpeedSimulator, Simulator, SpeedMethod};
pub use soil::Soil;
pub use vehicle::Vehicle;
