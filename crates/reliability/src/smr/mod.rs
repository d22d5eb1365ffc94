//! State mobility reliability (SMR, Eq. 4.6) by Monte Carlo over a speed model (Eq. 4.8),
//! SMR and mean-speed maps (Fig. 4.17), GO/NO-GO maps (Eqs. 4.15-4.16, Fig. 4.18) and the
//! worst-case-slope variant from a height map (Eqs. 5.33-5.36).
//!
//! *Inputs.* A speed model maps the seven Table 4.2 inputs
//! `[slope_deg, k_phi, k_c, n, c, phi_deg, K]` to the maximum attainable speed `V` (m/s): a
//! fitted surrogate ([`GpSpeedModel`]) or the simulator itself ([`SimSpeedModel`]). The
//! random inputs of a cell are independent normals from a statistics table (Table 4.3: one
//! slope ID map, one soil ID map).
//!
//! *Slope unit.* A table's slope statistics are in its slope unit
//! ([`terrain_field::tables::SlopeUnit`]): degrees, or percent grade, whose samples are
//! turned into degrees one by one (`atan(s / 100)`) before the model sees them. Table 4.3
//! prints degrees; `StatsTable::with_slope_unit` reads the same numbers as percent grade
//! (the Ch. 4 planning cases; `DESIGN.md`, "Known slips").
//!
//! *Options.* [`SmrOptions`] are checked once at each public entry point
//! ([`SmrOptions::check`] into [`ValidSmrOptions`]); the estimators below it take only the
//! validated options.
//!
//! *Sharing.* SMR depends on a cell only through its slope and soil IDs, so a map is
//! evaluated once per ID combination present and the values are scattered to the cells
//! (exact, not an approximation). With a continuous slope map (e.g. the maximum slope of a
//! height map) every cell is its own combination.
//!
//! *Seeds.* Combination `(slope_id, soil_id)` draws from stream `(slope_id, soil_id)` of the
//! seed's `smr-combo` domain (`ormp_core::streams`), so its samples do not depend on which
//! other IDs the map holds or on the thread count. Per-cell maps use common random numbers:
//! every cell of a soil ID uses the same soil samples (stream `soil_id` of `smr-soil`).
//!
//! *Extrapolation.* A surrogate is trusted only inside its training range; every estimate
//! counts the samples that fall outside it ([`SmrCell::extrapolated`]).
//!
//! Layout: [`model`] (speed models), [`options`] (options and their validated form),
//! [`marginals`] (input marginals from a statistics table), [`estimate`] (SMR of one
//! location or ID combination), [`maps`] (SMR maps) and [`mod@go_no_go`] (GO/NO-GO maps).

pub mod estimate;
pub mod go_no_go;
pub mod maps;
pub mod marginals;
pub mod model;
pub mod options;

pub use estimate::{SmrCell, check_sample_budget, combo_samples, smr_for_ids, smr_point};
pub use go_no_go::{GO, NO_DATA, NO_GO, go_no_go};
pub use maps::{SmrMaps, smr_map_by_id, smr_map_with_slope, worst_case_smr_map};
pub use marginals::{id_marginals, soil_marginals};
pub use model::{GpSpeedModel, SPEED_INPUTS, SimSpeedModel, SpeedModel};
pub use options::{SmrMode, SmrOptions, ValidSmrOptions};
