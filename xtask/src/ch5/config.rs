//! The settings of the `ch5` study: every number written down, no `Default`.
//!
//! Three sizes: [`Ch5Config::full`] (the dissertation's sizes, Sec. 5.3), [`Ch5Config::quick`]
//! (CI: the whole data half in well under a minute on two cores) and [`Ch5Config::tiny`]
//! (unit tests: coarser rasters, small populations and models).

use narx_ensemble::TrainOptions;
use reliability::mmr::MapSamplesOptions;
use serde::Serialize;
use surrogate_gp::GpParams;

/// The dissertation's AK-MCS iteration count to `min U >= 2` (Sec. 5.3.2, Fig. 5.9a).
pub const DISSERTATION_ITERATIONS: usize = 45;

/// The dissertation's DENA cluster count (Sec. 5.3.2: "the cluster number Q is determined to
/// be two").
pub const DISSERTATION_CLUSTERS: usize = 2;

/// The steep knoll across the straight START-GOAL line (Figs. 5.12-5.13's "bump").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnollSpec {
    /// Distance (m) of its centre south-east of the START-GOAL line, measured from the
    /// line's midpoint: the north-west detour is the shorter one.
    pub offset_m: f64,
    /// Standard deviation (m) of the Gaussian along the START-GOAL direction: the steep
    /// axis, the one the straight line climbs.
    pub sigma_along_m: f64,
    /// Standard deviation (m) across the START-GOAL direction (an elongated knoll makes the
    /// detours longer than a round one would).
    pub sigma_across_m: f64,
    /// The amplitude is calibrated so that the steepest uphill grade (deg) along the
    /// straight START-GOAL line on the mean map is this (the HMMWV drops below
    /// `v_e = 2 m/s` at 22.5-24.2 deg on Table 5.1's soils).
    pub line_grade_deg: f64,
}

/// The rough patch north-west of the knoll (Fig. 5.14's "bumpy valley").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoughSpec {
    /// Standard deviation (m) of the added zero-mean Gaussian field.
    pub sd_m: f64,
    /// Its squared-exponential correlation length (m).
    pub length_m: f64,
    /// The patch starts this far (m) north-west of the START-GOAL line (so the line stays
    /// smooth) and runs to the map's north-west edge.
    pub gap_m: f64,
    /// Half-width (m) along the START-GOAL direction, centred on the knoll.
    pub half_width_m: f64,
    /// Width (m) of the smooth blend from 0 to full roughness at the patch's border.
    pub ramp_m: f64,
}

/// Settings of the `ch5` study. Every number is written down; there is no `Default`.
#[derive(Debug, Clone, Serialize)]
pub struct Ch5Config {
    /// Seed of every random choice.
    pub seed: u64,
    /// `full`, `quick` or `tiny`.
    pub size: String,
    /// Side of the square map (m, Sec. 5.3: 200 m x 200 m).
    pub side_m: f64,
    /// Cell (m) of the mean height raster `mu(x)` (Eq. 5.6).
    pub cellsize: f64,
    /// Cell (m) of the soil-ID map and of the smooth base height (`crate::synth::ch5_maps`).
    pub soil_cellsize: f64,
    /// Start of the mission (m).
    pub start: [f64; 2],
    /// Goal of the mission (m).
    pub goal: [f64; 2],
    /// The knoll.
    pub knoll: KnollSpec,
    /// The rough patch.
    pub rough: RoughSpec,
    /// Speed threshold `v_e` (m/s, Eq. 5.4; Sec. 5.3.3: 2 m/s).
    pub v_e: f64,
    /// Vertical-acceleration threshold `a_th` (m/s^2, Eq. 5.28; Sec. 5.3.3: 5 m/s^2).
    pub a_th: f64,
    /// Reliability target `R_v` of the speed (Eq. 5.3).
    pub r_v: f64,
    /// Reliability target `R_a` of the vertical acceleration (Eq. 5.3).
    pub r_a: f64,
    /// Initial Latin hypercube of AK-MCS over the schema box (Sec. 5.3.2: 100).
    pub initial: usize,
    /// Stop of U learning: `min U >= u_stop` (Eq. 5.8: 2).
    pub u_stop: f64,
    /// Call budget of AK-MCS (initial design included).
    pub max_calls: usize,
    /// Hyperparameter refit when the design has grown by this factor.
    pub refit_ratio: f64,
    /// Optimiser starts of every GP fit of AK-MCS.
    pub gp_restarts: usize,
    /// Random map points of the AK-MCS population (uniform on the map, random headings).
    pub pop_points: usize,
    /// Monte Carlo samples of the map's fields per point (population = points x samples).
    pub pop_samples: usize,
    /// Population rows the simulator is run on for the Pf comparison (the first rows).
    pub sim_check_rows: usize,
    /// Base (m) of the central difference of the uphill grade along a heading.
    pub slope_step_m: f64,
    /// Retained KL energy of the map-wide fields ([`MapSamplesOptions::energy`]).
    pub kl_energy: f64,
    /// Node spacing (m) of the map-wide KL expansion ([`MapSamplesOptions::node_spacing`]).
    pub kl_node_spacing: f64,
    /// Spacing (m) of the NARX samples along a path (`SeriesOptions::ds`).
    pub ds: f64,
    /// Throttle of the training rides (Ch. 2: full throttle).
    pub throttle: f64,
    /// Longest simulated time of a ride (s).
    pub ride_t_end: f64,
    /// Training options of DENA-GP, DENA-Net and GP-NARX; lags `p = q = 5`, lead 0 (a
    /// model with a lead cannot be stepped on a tree); `Q` comes from the DP-GMM. The GP
    /// base models use the Matern 5/2 kernel with a noise ratio of at least 1e-2, the
    /// networks a weight decay of 1e-3 (see `ch5::accel`, *Regularisation*).
    pub train: TrainOptions,
    /// Output delay `d` (steps of `ds`): the models are trained to give, at path point `k`,
    /// the acceleration at point `k - d` (see `ch5::accel`, *Output delay*); 2 steps of 1 m
    /// put the front axle's terrain (1.7 m ahead of the HMMWV's CoM) in the window.
    pub output_delay: usize,
    /// Samples of the timed `NarxModel::step_batch` call.
    pub step_samples: usize,
    /// Timed repetitions of it (the median is reported).
    pub step_repeats: usize,
    /// Planning half (placeholder): Monte Carlo samples of the planners' MMR.
    pub planning_samples: usize,
    /// Planning half (placeholder): Monte Carlo samples of the verification (Sec. 5.3.3:
    /// 5000).
    pub verification_samples: usize,
}

impl Ch5Config {
    /// The dissertation's sizes (Sec. 5.3).
    pub fn full(seed: u64) -> Self {
        // The mission's acceleration model trains with the same options.
        let train = mission::accel::train_options(5);
        Ch5Config {
            seed,
            size: "full".into(),
            side_m: 200.0,
            cellsize: 0.5,
            soil_cellsize: 1.0,
            start: [20.0, 20.0],
            goal: [180.0, 180.0],
            knoll: KnollSpec {
                offset_m: 8.0,
                sigma_along_m: 12.0,
                sigma_across_m: 20.0,
                line_grade_deg: 23.0,
            },
            rough: RoughSpec {
                sd_m: 0.2,
                length_m: 7.0,
                gap_m: 1.0,
                half_width_m: 25.0,
                ramp_m: 5.0,
            },
            v_e: 2.0,
            a_th: 5.0,
            r_v: 0.95,
            r_a: 0.95,
            initial: 100,
            u_stop: 2.0,
            max_calls: 300,
            refit_ratio: 1.1,
            gp_restarts: 5,
            pop_points: 5000,
            pop_samples: 40,
            sim_check_rows: 200_000,
            slope_step_m: 2.0,
            kl_energy: 0.999,
            kl_node_spacing: 0.5,
            ds: 1.0,
            throttle: 1.0,
            ride_t_end: 120.0,
            train,
            output_delay: 2,
            step_samples: 5000,
            step_repeats: 5,
            planning_samples: 5000,
            verification_samples: 5000,
        }
    }

    /// A smaller version for CI (same code paths, same map, same rides and models: their
    /// training takes seconds; a smaller population and fewer GP starts).
    pub fn quick(seed: u64) -> Self {
        Ch5Config {
            size: "quick".into(),
            max_calls: 250,
            gp_restarts: 2,
            pop_points: 2000,
            pop_samples: 20,
            sim_check_rows: 40_000,
            step_repeats: 3,
            planning_samples: 1000,
            verification_samples: 2000,
            ..Ch5Config::full(seed)
        }
    }

    /// A very small version for unit tests: coarser rasters, a small population and
    /// small models.
    pub fn tiny(seed: u64) -> Self {
        let mut c = Ch5Config {
            size: "tiny".into(),
            cellsize: 1.0,
            soil_cellsize: 2.0,
            initial: 40,
            max_calls: 90,
            gp_restarts: 1,
            pop_points: 150,
            pop_samples: 8,
            sim_check_rows: 1200,
            kl_node_spacing: 1.0,
            step_samples: 500,
            step_repeats: 1,
            planning_samples: 200,
            verification_samples: 200,
            ..Ch5Config::quick(seed)
        };
        c.train.gp.max_train = 120;
        c.train.gp.gp.restarts = 1;
        c.train.gp.gp.max_iter = 15;
        c.train.net.hidden = vec![16];
        c.train.net.epochs = 10;
        c.train.dena.gmm_max_rows = 600;
        c
    }

    /// Options of the map-wide field samples ([`reliability::mmr::MapSamples`]) with `n`
    /// samples from `seed`, at this study's KL energy and node spacing.
    pub fn map_samples_options(&self, n: usize, seed: u64) -> MapSamplesOptions {
        MapSamplesOptions {
            n,
            seed,
            energy: self.kl_energy,
            node_spacing: self.kl_node_spacing,
        }
    }

    /// The GP options of AK-MCS.
    pub fn gp_params(&self) -> GpParams {
        GpParams {
            restarts: self.gp_restarts,
            seed: self.seed,
            ..GpParams::default()
        }
    }

    /// AK-MCS population rows (points x samples).
    pub fn population(&self) -> usize {
        self.pop_points * self.pop_samples
    }
}
