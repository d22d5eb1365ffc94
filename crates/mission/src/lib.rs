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
//! - [`spec`], [`inputs`], [`speed`], [`gonogo`], [`route`], [`verify`], [`pipeline`]:
//!   one mission from its RON file to a verified path ([`pipeline::run_mission`]): the
//!   inputs cross-checked, an AK-MCS speed surrogate (cached), the SMR and GO/NO-GO maps,
//!   the planner, and MMR_v / MMR_a of the path on fresh samples and physics rides.
//! - [`by_id`]: a mission on a slope-ID map (Chs. 3-4): SMR and GO/NO-GO by ID pair, the
//!   grid planners or RRT*, and MMR_v over the ID maps.
//! - [`refine`]: map refinement, a second AK-MCS stage that learns a speed surrogate on the
//!   map's own SMR samples (beyond the dissertation, see the Ch. 4 case study).
//! - [`accel`]: the NARX model of the vertical acceleration (Eq. 5.11, DENA of Sec. 5.2.3)
//!   that the MC-RRT* planners step along a path, trained on rides over the mission's map
//!   (cached) or read from a model file.
//!
//! *Invariant:* prints nothing (front ends show progress through observer callbacks).

pub mod accel;
pub mod by_id;
pub mod cache;
pub mod during;
pub mod error;
pub mod gonogo;
pub mod inputs;
pub mod mmr;
pub mod outputs;
pub mod pipeline;
pub mod refine;
pub mod replan;
pub mod report;
pub mod route;
pub mod smr_maps;
pub mod spec;
pub mod speed;
pub mod summary;
pub mod update;
pub mod verify;
pub mod write;

pub use error::{MissionError, Result};
