//! The typed summary (`summary.json`) and manifest extras (`manifest.json`) of the `ch4`
//! study: serde-derived structs, so every field has a name and a type.

use std::collections::BTreeMap;

use mission::refine::RefineOptions;
use ormp_core::doe::Marginal;
use ormp_core::schema::Scale;
use reliability::smr::SmrOptions;
use reliability::{AkMcsOptions, Estimate, StopReason};
use serde::Serialize;
use surrogate_gp::{Gp, GpParams, KernelKind};

use super::Timings;
use super::case::CaseCheck;
use crate::synth::{Ch4Case, Ch4Layout};

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Ch4Summary {
    /// Output directory.
    pub dir: String,
    /// How Table 4.3's slope column was read, why, and how to run the other reading.
    pub slope_reading: SlopeReading,
    /// Modelling decisions and deviations from the dissertation.
    pub decisions: Decisions,
    /// The first stage: AK-MCS with U learning over the schema's box.
    pub akmcs_u: AkMcsSummary,
    /// The second stage: AK-MCS on the map's SMR samples.
    pub map_refinement: RefinementSummary,
    /// The simulator over the whole first-stage population.
    pub pf_true: Estimate,
    /// Fig. 4.16b's three methods against `pf_true`.
    pub methods: Vec<MethodRow>,
    /// Surrogate vs simulator-direct SMR per ID combination.
    pub smr: SmrSummary,
    /// GO cells per reliability target.
    pub go_cells: Vec<GoCells>,
    /// SMR per slope ID over the soils it meets on the map.
    pub smr_by_slope_id: Vec<SlopeIdSmr>,
    /// The planning case (endpoints, obstacle) and its checks on every GO/NO-GO map.
    pub planning_case: PlanningCase,
    /// The second half (Secs. 4.3.3-4.3.4): Tables 4.4-4.5 on the R_t = 0.9 map, or why it
    /// was not run.
    pub planning: Option<super::planning::PlanningOutcome>,
    /// Cells of the map.
    pub cells: usize,
    /// The study's finding, in words.
    pub finding: String,
    /// Phase timings.
    pub timings: Timings,
    /// Files written (besides the summary and manifest).
    pub outputs: Vec<String>,
}

/// The reading of Table 4.3's slope column.
#[derive(Debug, Clone, Serialize)]
pub struct SlopeReading {
    /// `PercentGrade` or `Degrees`.
    pub unit: terrain_field::tables::SlopeUnit,
    /// The reading, why, and how to run the other one.
    pub note: String,
    /// Per slope ID: the table's mean as printed and the mean slope angle (deg) as read.
    pub means: Vec<SlopeMean>,
}

/// One slope ID's mean, as printed and as read.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SlopeMean {
    /// Slope ID.
    pub slope_id: i32,
    /// Table 4.3's value.
    pub printed: f64,
    /// The angle (deg) under the reading.
    pub degrees: f64,
}

/// SMR of one slope ID over the soils it meets on the map.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SlopeIdSmr {
    /// Slope ID.
    pub slope_id: i32,
    /// Its mean slope angle (deg) under the reading.
    pub mean_deg: f64,
    /// Cells of the map with this slope ID.
    pub cells: usize,
    /// Soils it meets on the map.
    pub soils: usize,
    /// Lowest and highest SMR over those soils, refined surrogate.
    pub smr_gp: (f64, f64),
    /// Lowest and highest SMR over those soils, simulator.
    pub smr_sim: (f64, f64),
}

/// The planning case on the maps and its checks.
#[derive(Debug, Clone, Serialize)]
pub struct PlanningCase {
    /// The endpoints and the new obstacle (world coordinates, m).
    pub case: Ch4Case,
    /// The map layout's numbers (cells).
    pub layout: Ch4Layout,
    /// Per reliability target.
    pub checks: Vec<CaseCheck>,
}

/// Modelling decisions.
#[derive(Debug, Clone, Serialize)]
pub struct Decisions {
    /// Input names in order.
    pub inputs: Vec<String>,
    /// Scale of each input in the GP's coordinates.
    pub gp_scales: Vec<Scale>,
    /// The box (uniform marginals) of the GP's coordinates.
    pub gp_box: Vec<Marginal>,
    /// The limit state.
    pub limit_state: String,
    /// Why `n`'s upper bound differs from Table 4.2.
    pub deviation_n_upper: String,
    /// The speed model of the SMR maps.
    pub speed_model_of_maps: String,
}

/// One AK-MCS stage.
#[derive(Debug, Clone, Serialize)]
pub struct AkMcsSummary {
    /// Simulator calls, initial design included.
    pub calls: usize,
    /// Points added by learning.
    pub added_points: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// Calls at the first iteration with `min U >= u_stop`.
    pub first_calls_with_min_u_at_stop: Option<usize>,
    /// The dissertation's iteration count (Sec. 4.3.2).
    pub dissertation_iterations: usize,
    /// `min U` at the end.
    pub final_min_u: Option<f64>,
    /// The final GP.
    pub gp: GpSummary,
}

/// The map refinement stage.
#[derive(Debug, Clone, Serialize)]
pub struct RefinementSummary {
    /// Size of the refinement population.
    pub population: usize,
    /// Samples per ID combination.
    pub samples_per_combination: usize,
    /// Simulator calls, first stage's design included.
    pub calls_total: usize,
    /// Calls added to the first stage's.
    pub added_calls: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// `min U` at the end.
    pub final_min_u: Option<f64>,
    /// Pf of the refined surrogate on the refinement population.
    pub pf_map_population_surrogate: f64,
    /// Pf of the simulator on the refinement population.
    pub pf_map_population_simulator: f64,
    /// The refined GP.
    pub gp: GpSummary,
}

/// One row of Fig. 4.16b.
#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    /// Method name.
    pub method: String,
    /// Simulator calls.
    pub calls: usize,
    /// Its Pf on the population.
    pub pf: f64,
    /// Coefficient of variation of the Monte Carlo estimate.
    pub cov: f64,
    /// `|Pf - Pf_true| / Pf_true`.
    pub rel_error: f64,
}

/// Surrogate vs simulator SMR.
#[derive(Debug, Clone, Serialize)]
pub struct SmrSummary {
    /// ID combinations on the map.
    pub combinations: usize,
    /// Max over combinations of `|SMR_gp - SMR_sim|`, refined surrogate.
    pub max_abs_diff_gp_vs_sim: f64,
    /// The same for the first-stage surrogate.
    pub max_abs_diff_stage1_gp_vs_sim: f64,
    /// The refined surrogate's over slope IDs 1-4.
    pub max_abs_diff_gp_vs_sim_slope_ids_1_4: f64,
    /// Combinations whose simulator SMR reaches the lowest target.
    pub simulator_combos_at_lowest_target: Vec<(i32, i32)>,
    /// SMR samples outside the surrogate's training range.
    pub extrapolated_samples_gp: usize,
    /// Samples per combination, surrogate.
    pub n_mcs_gp: usize,
    /// Samples per combination, simulator.
    pub n_mcs_sim: usize,
}

/// GO cells at one reliability target.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct GoCells {
    /// `R_t`.
    pub r_t: f64,
    /// Cells with `SMR >= R_t`.
    pub go_cells: usize,
}

/// A fitted GP in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct GpSummary {
    /// Correlation kernel.
    pub kernel: KernelKind,
    /// Training points.
    pub n_train: usize,
    /// Length scales per input, in the GP's coordinates.
    pub length_scales_gp_units: BTreeMap<String, f64>,
    /// `sigma^2`.
    pub process_variance: f64,
    /// Noise ratio `lambda`.
    pub noise_ratio: f64,
    /// `sigma^2 lambda`.
    pub noise_variance: f64,
    /// Trend coefficients `beta`.
    pub trend: Vec<f64>,
    /// Jitter added to the diagonal.
    pub jitter: f64,
    /// Log marginal likelihood.
    pub log_likelihood: f64,
}

impl GpSummary {
    /// The summary of `gp`, whose inputs are named `names`.
    pub fn of(gp: &Gp, names: &[String]) -> Self {
        GpSummary {
            kernel: gp.hyperparameters().kernel,
            n_train: gp.n_train(),
            length_scales_gp_units: names.iter().cloned().zip(gp.length_scales()).collect(),
            process_variance: gp.process_variance(),
            noise_ratio: gp.hyperparameters().noise,
            noise_variance: gp.noise_variance(),
            trend: gp.trend_coefficients(),
            jitter: gp.jitter(),
            log_likelihood: gp.log_likelihood(),
        }
    }
}

/// The simulator behind the limit state.
#[derive(Debug, Clone, Serialize)]
pub struct SimulatorUsed {
    /// Vehicle.
    pub vehicle: String,
    /// Speed method.
    pub method: String,
}

/// Every option the study passed to a library, as used (for `manifest.json`).
#[derive(Debug, Clone, Serialize)]
pub struct OptionsUsed {
    /// The simulator.
    pub simulator: SimulatorUsed,
    /// GP fitting of every stage.
    pub gp: GpParams,
    /// First stage, U learning.
    pub akmcs_u: AkMcsOptions,
    /// First stage, variance minimisation.
    pub akmcs_variance: AkMcsOptions,
    /// Map refinement (its `akmcs.max_calls` as run).
    pub refine: RefineOptions,
    /// SMR maps of the surrogates.
    pub smr_gp: SmrOptions,
    /// Simulator-direct SMR.
    pub smr_sim: SmrOptions,
}

/// The study-specific fields of `manifest.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestExtra {
    /// Phase timings.
    pub timings: Timings,
    /// Options as used.
    pub options: OptionsUsed,
}
