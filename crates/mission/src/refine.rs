//! Map refinement (beyond the dissertation): a speed surrogate learned by AK-MCS over the
//! whole Table 4.2 box is least accurate exactly where a map's SMR is decided, at the
//! statistics of the map's slope/soil combinations (Table 4.3's soils sit at the box's
//! edges). The second stage continues AK-MCS from the first stage's design on a population
//! made of the map's own SMR samples (Eq. 4.8's samples of every ID combination present,
//! drawn from the `map-refine` streams, apart from the final maps' `smr-combo` streams), so
//! the points it adds are those that decide the map's cells.
//!
//! Coordinates: the limit state and the GP work in the schema's coordinates (`log10` of the
//! sinkage moduli), as in the first stage.

use ormp_core::schema::InputSchema;
use ormp_core::streams::{Streams, domains};
use reliability::mc::monte_carlo_population;
use reliability::smr::{SmrOptions, combo_samples};
use reliability::{AkMcs, AkMcsOptions, AkMcsResult, Estimate, Iteration, LimitState, Population};
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::tables::StatsTable;

use crate::error::{MissionError, Result};

/// Options of map refinement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RefineOptions {
    /// SMR samples per ID combination in the refinement population.
    pub n_mcs: usize,
    /// Simulator calls the second stage may add to the first stage's design.
    pub max_added_calls: usize,
    /// AK-MCS settings of the second stage (its `max_calls` is set from the first stage's
    /// calls plus `max_added_calls`).
    pub akmcs: AkMcsOptions,
    /// Seed of the refinement samples.
    pub seed: u64,
}

/// What map refinement found.
#[derive(Debug, Clone)]
pub struct Refined {
    /// The second stage's AK-MCS result (its `model` is the refined GP).
    pub result: AkMcsResult,
    /// Size of the refinement population.
    pub population: usize,
    /// The limit state evaluated over the whole refinement population (the reference for
    /// the refined surrogate's Pf there).
    pub reference: Estimate,
    /// The second stage's AK-MCS options as run (`max_calls` set from the first stage).
    pub akmcs: AkMcsOptions,
}

/// The distinct `(slope ID, soil ID)` pairs of two ID maps (NODATA cells skipped), sorted.
pub fn id_pairs(slope_ids: &Grid<i32>, soil_ids: &Grid<i32>) -> Vec<(i32, i32)> {
    let nd = slope_ids.geo().nodata;
    let mut keys: Vec<(i32, i32)> = slope_ids
        .data()
        .iter()
        .zip(soil_ids.data())
        .filter(|(a, b)| f64::from(**a) != nd && f64::from(**b) != nd)
        .map(|(a, b)| (*a, *b))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// The refinement population: `n_mcs` SMR samples of every pair, in the schema's
/// coordinates.
pub fn refinement_population(
    pairs: &[(i32, i32)],
    table: &StatsTable,
    schema: &InputSchema,
    n_mcs: usize,
    seed: u64,
    threshold: f64,
) -> Result<Population> {
    let opts = SmrOptions {
        threshold,
        n_mcs,
        seed: Streams::new(seed).domain(domains::MAP_REFINE).seed_for(0),
        mode: reliability::smr::SmrMode::Mean,
    };
    let d = schema.dim();
    let mut rows = Vec::with_capacity(pairs.len() * n_mcs * d);
    for &(sl, so) in pairs {
        rows.extend(schema.to_coords(&combo_samples(table, sl, so, &opts)?));
    }
    Ok(Population::from_rows(rows, d)?)
}

/// Runs the second stage: AK-MCS on the refinement population of `pairs`, started from
/// `stage1`'s design; `ls` is the limit state in the schema's coordinates.
#[allow(clippy::too_many_arguments)]
pub fn refine_on_map<L: LimitState + ?Sized>(
    ls: &L,
    stage1: &AkMcsResult,
    pairs: &[(i32, i32)],
    table: &StatsTable,
    schema: &InputSchema,
    threshold: f64,
    opts: &RefineOptions,
    observer: &mut dyn FnMut(&Iteration),
) -> Result<Refined> {
    if opts.n_mcs == 0 {
        return Err(MissionError::invalid(
            "refine n_mcs",
            0,
            "needs at least one sample",
        ));
    }
    if pairs.is_empty() {
        return Err(MissionError::invalid(
            "pairs",
            "[]",
            "the map has no ID combination",
        ));
    }
    let mut pop = refinement_population(pairs, table, schema, opts.n_mcs, opts.seed, threshold)?;
    let ak = AkMcsOptions {
        max_calls: stage1.calls + opts.max_added_calls,
        ..opts.akmcs.clone()
    };
    let design = stage1.model.train_x().to_vec();
    let result = AkMcs::new(ak.clone()).run_with_design(ls, &mut pop, &design, observer)?;
    let reference = monte_carlo_population(ls, &pop)?;
    Ok(Refined {
        result,
        population: pop.len(),
        reference,
        akmcs: ak,
    })
}
