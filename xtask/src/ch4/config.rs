//! The settings of the `ch4` study: every number written down, no `Default`.

use ormp_core::schema::InputSchema;
use serde::Serialize;
use surrogate_gp::GpParams;
use terrain_field::tables::{SlopeUnit, StatsTable};

/// The dissertation's AK-MCS iteration count to `U_min >= 2` (Sec. 4.3.2).
pub const DISSERTATION_ITERATIONS: usize = 60;

/// Settings of the `ch4` study. Every number is written down; there is no `Default`.
#[derive(Debug, Clone, Serialize)]
pub struct Ch4Config {
    /// Seed of every random choice (population, designs, GP starts, maps, SMR samples).
    pub seed: u64,
    /// Mobility threshold `e` (m/s): `g = V - e`.
    pub threshold: f64,
    /// Upper bound of `n` in the GP's box (Table 4.2 says 2.0; widened, see module docs).
    pub n_upper: f64,
    /// AK-MCS population size.
    pub population: usize,
    /// Initial Latin-hypercube design over the GP box.
    pub initial: usize,
    /// Stop of U learning: `min U >= u_stop`.
    pub u_stop: f64,
    /// Hyperparameter refit when the design has grown by this factor.
    pub refit_ratio: f64,
    /// Call budget of AK-MCS (initial design included).
    pub max_calls: usize,
    /// Optimiser starts of every GP fit.
    pub gp_restarts: usize,
    /// Size of the global surrogate's Latin hypercube.
    pub global_points: usize,
    /// Cell size of the 60 x 60 ID maps (m).
    pub cellsize: f64,
    /// Monte Carlo samples per ID combination for the surrogate's SMR.
    pub smr_n_mcs: usize,
    /// Monte Carlo samples per ID combination for the simulator-direct SMR.
    pub sim_n_mcs: usize,
    /// Reliability targets `R_t` of the GO/NO-GO maps.
    pub reliability_targets: Vec<f64>,
    /// Map refinement (beyond the dissertation): AK-MCS samples per ID combination of the
    /// map in the second, map-specific population.
    pub refine_n_mcs: usize,
    /// Map refinement: simulator calls it may add to the first stage's design.
    pub refine_max_calls: usize,
    /// Timed repetitions of each planning solve (the tables report the median).
    pub planning_repeats: usize,
    /// How Table 4.3's slope column is read: percent grade (the planning cases, the default)
    /// or degrees as printed (`--slopes as-printed`). See [`slope_reading_note`].
    pub slopes: SlopeUnit,
}

impl Ch4Config {
    /// The dissertation's sizes (Sec. 4.3.2).
    pub fn full(seed: u64) -> Self {
        Ch4Config {
            seed,
            threshold: 2.0,
            n_upper: 3.0,
            population: 100_000,
            initial: 100,
            u_stop: 2.0,
            refit_ratio: 1.1,
            max_calls: 600,
            gp_restarts: 5,
            global_points: 1300,
            cellsize: 1.0,
            smr_n_mcs: 10_000,
            sim_n_mcs: 2000,
            reliability_targets: vec![0.8, 0.9, 0.95],
            refine_n_mcs: 2000,
            refine_max_calls: 400,
            planning_repeats: 5,
            slopes: SlopeUnit::PercentGrade,
        }
    }

    /// The same study with Table 4.3's slope column read in `slopes`.
    pub fn with_slopes(self, slopes: SlopeUnit) -> Self {
        Ch4Config { slopes, ..self }
    }

    /// Table 4.3 read as this study reads it (the numbers as printed, the slope column in
    /// [`Ch4Config::slopes`]).
    pub fn table(&self) -> anyhow::Result<StatsTable> {
        Ok(terrain_field::tables::builtin::table_4_3().with_slope_unit(self.slopes)?)
    }

    /// The output directory's name under the case-studies root: `ch4` for the percent-grade
    /// reading, `ch4_as_printed` for the degrees, so that both can stand side by side.
    pub fn dir_name(&self) -> &'static str {
        match self.slopes {
            SlopeUnit::PercentGrade => "ch4",
            SlopeUnit::Degrees => "ch4_as_printed",
        }
    }

    /// A smaller version for CI smoke runs (same code paths).
    pub fn quick(seed: u64) -> Self {
        Ch4Config {
            population: 20_000,
            max_calls: 300,
            gp_restarts: 2,
            global_points: 400,
            smr_n_mcs: 2000,
            sim_n_mcs: 500,
            refine_n_mcs: 400,
            refine_max_calls: 200,
            planning_repeats: 3,
            ..Ch4Config::full(seed)
        }
    }

    /// A very small version for unit tests.
    pub fn tiny(seed: u64) -> Self {
        Ch4Config {
            population: 3000,
            initial: 50,
            max_calls: 120,
            gp_restarts: 2,
            global_points: 150,
            smr_n_mcs: 200,
            sim_n_mcs: 200,
            refine_n_mcs: 100,
            refine_max_calls: 80,
            planning_repeats: 1,
            ..Ch4Config::full(seed)
        }
    }

    /// The study's input schema: Table 4.2's (log10 sinkage moduli) with `n` up to
    /// `n_upper`. The AK-MCS population is uniform over its coordinates.
    pub fn schema(&self) -> anyhow::Result<InputSchema> {
        Ok(mobility_sim::inputs::table_4_2().with_bounds("n", 0.8, self.n_upper)?)
    }

    pub(crate) fn gp_params(&self) -> GpParams {
        GpParams {
            restarts: self.gp_restarts,
            seed: self.seed,
            ..GpParams::default()
        }
    }
}

/// The slope reading in words: which one, why, and how to run the other (for the summary,
/// the printed summary and the output's README).
pub fn slope_reading_note(slopes: SlopeUnit) -> String {
    let why = "Table 4.3 prints its slope column in degrees (17.5-39 deg), which on its soils \
               (friction angles 25-37.5 deg) is beyond any HMMWV (39 deg is an 81 % grade): \
               read so, slope IDs 1-5 can never be GO and Fig. 4.18's maps cannot be \
               reproduced (DESIGN.md, \"Known slips\")";
    match slopes {
        SlopeUnit::PercentGrade => format!(
            "Table 4.3's slope column read as percent grade (17.5-39 % = 9.9-21.3 deg; each \
             sample s becomes atan(s / 100)), the reading of the Ch. 4 planning cases. Why: \
             {why}. The as-printed reading (degrees) is a reported variant: \
             `cargo xtask case-study ch4 --slopes as-printed` (into ch4_as_printed/)."
        ),
        SlopeUnit::Degrees => format!(
            "Table 4.3's slope column read as printed, in degrees (17.5-39 deg): the reported \
             variant. {why}. The planning cases read it as percent grade (9.9-21.3 deg): \
             `cargo xtask case-study ch4` (into ch4/)."
        ),
    }
}
