//! Vertical ride dynamics along a path (dissertation Sec. 2.1.1.2, Fig. 2.2): the vehicle
//! follows a path over a height field (Fig. 2.2(a)) under a steering controller and a fixed
//! throttle (Ch. 2: 100 %) or a speed profile; a 7-DOF model (Fig. 2.2(b)) gives the CoM
//! vertical acceleration along the path (Fig. 2.2(c)), the NARX output of Sec. 2.3.1.
//!
//! ## Model
//!
//! * Planar layer ([`sim`]): kinematic bicycle about the rear axle (`yaw' = v tan(delta)/L`),
//!   steered by [`PurePursuit`] on a polyline [`Path`]; longitudinal
//!   `m v' = F - m g (sin(gamma) + f_r cos(gamma)) - R_a` with the grade `gamma` from the
//!   ground under the axles and `F` from the powertrain's full-throttle envelope
//!   ([`crate::powertrain::Powertrain::best_gear`], no wheel slip) times the throttle, or a
//!   PI speed tracker with feed-forward; both limited by friction.
//! * Vertical layer ([`vertical`]): sprung heave `z`, pitch `theta`, roll `phi` (small
//!   angles, inertias from the fixture) and four unsprung heights; per corner a linear
//!   spring, an asymmetric damper and stops (the fixture's table, beyond `bump_travel` and
//!   `rebound_travel` from static); tyres `F_t = max(0, k_t delta + c_t delta')` for
//!   `delta = h_i + r_0 - z_ui > 0`, else 0 (lift-off, no tension); `h_i` is the
//!   rigid-circle envelope of the [`terrain_field::Grid`]'s bilinear surface along the
//!   wheel's heading (default, [`TyreContact::Envelope`], equations in [`contact`]) or the
//!   bilinear height at the wheel centre ([`TyreContact::Point`]). Inertial
//!   load transfer `-m_s a_x h`, `m_s a_y h` acts on pitch and roll.
//! * Integration: semi-implicit (symplectic) Euler with a fixed step (default 1e-3 s). It
//!   costs one force evaluation per step, keeps the undamped energy bounded (no drift) and
//!   is stable for `omega dt < 2`; the nonsmooth contact and stops gain little from RK4.
//! * [`linear`]: the linearised model, its frequency response and modes, used by the tests.
//!
//! ## Example
//!
//! ```
//! use mobility_sim::Vehicle;
//! use mobility_sim::ride::{Drive, Path, RideOptions, simulate_ride};
//! use terrain_field::{GeoRef, Grid};
//!
//! let flat = Grid::filled(60, 20, GeoRef { xll: -10.0, yll: -10.0, ..GeoRef::default() }, 0.0)
//!     .expect("grid");
//! let path = Path::new(&[[0.0, 0.0], [40.0, 0.0]])?;
//! let mut opts = RideOptions::new(Drive::SpeedProfile { profile: vec![(0.0, 5.0)], kp: 1.0, ki: 0.2 });
//! opts.initial_speed = 5.0;
//! opts.t_end = 2.0;
//! let rec = simulate_ride(&Vehicle::hmmwv()?, &flat, &path, opts)?;
//! let last = rec.last().expect("records");
//! assert!((last.speed - 5.0).abs() < 1e-6 && last.vertical_acceleration.abs() < 1e-6);
//! # Ok::<(), mobility_sim::SimError>(())
//! ```
//!
//! Leaving the map is an error ([`crate::SimError::OffMap`], naming the wheel and the
//! position); the run stops cleanly at `t_end` or when the CoG reaches the end of an open
//! path.

pub mod contact;
pub mod linear;
pub mod params;
pub mod path;
pub mod profile;
pub mod sim;
pub mod vertical;

pub use contact::{Envelope, TyreContact, envelope_of_profile};
pub use linear::{Complex, LinearRide};
pub use params::{Corner, RideParams};
pub use path::{Path, Projection, PurePursuit};
pub use profile::{CorneringLimit, cornering_profile};
pub use sim::{Drive, RideOptions, RideRecord, RideSim, simulate_ride};
pub use vertical::{VerticalAccel, VerticalModel, VerticalState};
