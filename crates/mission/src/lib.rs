//! ORMP's pipeline as a library, above `reliability` and below the front ends (`ormp`,
//! `xtask`): what a mission needs from the layers, assembled once.
//!
//! - [`smr_maps`]: an SMR-map job (slope source, soil IDs, table, options, reliability
//!   targets) checked once and run with any speed model: SMR and speed maps (Eq. 4.8,
//!   Fig. 4.17) and nested GO/NO-GO maps (Eqs. 4.15-4.16, Fig. 4.18).
//! - [`write`](mod@write): the maps as `.asc` rasters with PNG figures and a combinations CSV.
//! - [`report`]: typed reports of what was run and written.
//! - [`mmr`]: the MMR of a path over slope- and soil-ID maps (Eqs. 3.8, 3.28).
//! - [`update`]: during-mission updating of a path from observations (Eqs. 3.29-3.41):
//!   posteriors, the failure probability of the rest of the path and the RMD CDF.
//! - [`refine`]: map refinement, a second AK-MCS stage that learns a speed surrogate on the
//!   map's own SMR samples (beyond the dissertation, see the Ch. 4 case study).
//!
//! *Invariant:* prints nothing (front ends show progress through observer callbacks).

pub mod error;
pub mod mmr;
pub mod refine;
pub mod report;
pub mod smr_maps;
pub mod update;
pub mod write;

pub use error::{MissionError, Result};
