//! # reliability
//!
//! Mobility reliability for ORMP (dissertation Secs. 3.2.2.2, 4.1.3.2, 4.2.1, 4.3.2, 5.2.4.2):
//!
//! - [`mc`]: crude Monte Carlo of `Pf = Pr{g(X) < 0}` with its coefficient of variation and
//!   a Wilson 95 % interval, parallel and thread-count independent ([`population`] for the
//!   seeded chunked draws).
//! - [`akmcs`]: AK-MCS active learning (Eqs. 4.11-4.13) with the U, EFF and variance
//!   learning functions, a population grown to a COV target and a bounded prediction
//!   screen ([`akmcs::screen`]), batches of points per iteration by the kriging believer
//!   ([`akmcs::batch`]), plus the global-surrogate comparator of Fig. 4.16b.
//! - [`smr`]: state mobility reliability per slope/soil ID (Eqs. 4.6, 4.8), SMR and
//!   mean-speed maps (Fig. 4.17), GO/NO-GO maps (Eqs. 4.15-4.16) and the worst-case-slope
//!   map from a height field (Eqs. 5.33-5.36).
//! - [`benchmarks`]: the four-branch series system and the non-linear oscillator of Echard
//!   et al. (2011), with their published results, and two problems of this crate with exact
//!   `Pf` (a three-branch series system, `Pf = 2.45e-3`; a kinked two-input problem,
//!   `Pf = 0.446`).
//!
//! Sign convention: a limit state `g(x) >= 0` is safe; for mobility `g = V - e`.
//!
//! ```
//! use reliability::{benchmarks::FourBranch, mc::monte_carlo};
//!
//! let est = monte_carlo(&FourBranch::K6, &FourBranch::marginals(), 200_000, 1)?;
//! // Published Pf = 4.416e-3 (10^6 samples); 2e5 samples give it within a few per cent.
//! assert!((est.pf - FourBranch::K6_PF).abs() < 3.0 * est.cov * est.pf);
//! assert!(est.ci95.0 < est.pf && est.pf < est.ci95.1);
//! # Ok::<(), reliability::ReliabilityError>(())
//! ```

pub mod akmcs;
pub mod benchmarks;
pub mod coords;
mod error;
pub mod limit_state;
pub mod mc;
pub mod mmr;
pub mod population;
pub mod smr;

pub use akmcs::{
    AkMcs, AkMcsOptions, AkMcsResult, Iteration, Learning, Refit, StopReason, ValidAkMcsOptions,
};
pub use coords::CoordLimitState;
pub use error::{ReliabilityError, Result};
pub use limit_state::{FnLimitState, LimitState, SimulatorLimitState};
pub use mc::Estimate;
pub use population::Population;
