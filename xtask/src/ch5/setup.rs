//! What the four Ch. 5 planners share (Sec. 5.3.3): the settings, the planning samples, the
//! GO/NO-GO map of Eqs. 5.33-5.36, the two reliability constraints and one call that runs a
//! planner by its index, for the case study ([`super::planning`]) and for
//! `cargo xtask bench mc-rrtstar` alike.

use std::time::Instant;

use anyhow::Context as _;
use planners::rrt::{AccelCheck, Reliable, SpeedCheck};
use planners::{GoMap, Obstacles, RrtOptions, Unconstrained, rrt_star};
use reliability::mmr::MapSamples;
use reliability::smr::model::SpeedModel;
use serde::Serialize;

use super::Ch5Data;
use super::config::Ch5Config;

/// The planners, in Table 5.2's order ([`Setup::plan`]'s index).
pub const PLANNERS: [&str; 4] = ["RRT*", "R-RRT*", "MC-RRT*", "MC-RRT*-2"];

/// Settings of the planning half.
#[derive(Debug, Clone, Serialize)]
pub struct PlanSettings {
    /// RRT* iterations of every planner.
    pub iterations: usize,
    /// Longest edge (m).
    pub range: f64,
    /// Goal bias.
    pub goal_bias: f64,
    /// Arc length between speed checks (m).
    pub speed_spacing: f64,
    /// GO/NO-GO cell (m).
    pub gonogo_cell: f64,
    /// Samples per GO/NO-GO cell (Eq. 5.36).
    pub gonogo_samples: usize,
}

impl PlanSettings {
    /// The settings for a study size.
    pub fn for_config(cfg: &Ch5Config) -> PlanSettings {
        let (iterations, gonogo_cell, gonogo_samples) = match cfg.size.as_str() {
            "full" => (3000, 2.0, 1000),
            "quick" => (1500, 4.0, 300),
            _ => (150, 8.0, 100),
        };
        PlanSettings {
            iterations,
            range: 10.0,
            goal_bias: 0.1,
            speed_spacing: 2.0,
            gonogo_cell,
            gonogo_samples,
        }
    }
}

/// The GO/NO-GO map of Eqs. 5.33-5.36 on the first `n` samples: a cell is GO when at least
/// `R_v` of them are mobile at its centre on its steepest grade (central differences over
/// `slope_step` along x and y of the sample's heights); the border ring is NO-GO. This is
/// `mission::gonogo::smr_gonogo` (rows read in batches and run in parallel; the map does
/// not depend on the thread count).
pub fn gonogo_map(
    cfg: &Ch5Config,
    ms: &MapSamples,
    model: &dyn SpeedModel,
    cell: f64,
    n: usize,
) -> anyhow::Result<GoMap> {
    let n = n.min(ms.samples());
    let first;
    let samples = if n == ms.samples() {
        ms
    } else {
        first = ms.resampled(&(0..n).collect::<Vec<_>>())?;
        &first
    };
    let o = mission::gonogo::GoNoGoOptions {
        cell,
        slope_step: cfg.slope_step_m,
        threshold: cfg.v_e,
        target: cfg.r_v,
    };
    Ok(mission::gonogo::smr_gonogo(samples, model, &o)?.gonogo)
}

/// One planner's run.
#[derive(Debug, Clone)]
pub struct Run {
    /// The path (empty when none was found).
    pub path: Vec<[f64; 2]>,
    /// Its length (m; infinite without a path).
    pub cost: f64,
    /// Nodes of the tree.
    pub nodes: usize,
    /// `(iteration, best cost)` history.
    pub history: Vec<(usize, f64)>,
    /// Wall-clock seconds of the search.
    pub time_s: f64,
    /// Edges the reliability check drove (0 for RRT*).
    pub edges_driven: usize,
}

/// The planning samples, the GO/NO-GO map and the RRT* options of a study.
pub struct Setup<'d> {
    cfg: &'d Ch5Config,
    data: &'d Ch5Data,
    /// The settings.
    pub settings: PlanSettings,
    /// The planning samples (map-wide, seed = the study seed).
    pub ms: MapSamples,
    /// The GO/NO-GO map.
    pub gonogo: GoMap,
    /// Seconds to build it.
    pub gonogo_s: f64,
    /// The map without obstacles (a 1 m margin inside its extent).
    pub open: Obstacles,
    /// The RRT* options of every planner.
    pub opts: RrtOptions,
}

impl<'d> Setup<'d> {
    /// Draws the planning samples and builds the GO/NO-GO map.
    pub fn new(cfg: &'d Ch5Config, data: &'d Ch5Data) -> anyhow::Result<Setup<'d>> {
        let settings = PlanSettings::for_config(cfg);
        let map = &data.map;
        let sp = crate::ch4::output::spinner("ch5: planning samples");
        let ms = map.map_samples(cfg, cfg.planning_samples, cfg.seed)?;
        sp.finish_and_clear();
        let t = Instant::now();
        let sp = crate::ch4::output::spinner("ch5: GO/NO-GO map (Eqs. 5.33-5.36)");
        let gonogo = gonogo_map(
            cfg,
            &ms,
            &data.speed.model,
            settings.gonogo_cell,
            settings.gonogo_samples,
        )?;
        sp.finish_and_clear();
        let gonogo_s = t.elapsed().as_secs_f64();
        let [x0, y0, x1, y1] = map.soil_ids.extent();
        let open = Obstacles::new([x0 + 1.0, y0 + 1.0, x1 - 1.0, y1 - 1.0], vec![], vec![])?;
        let opts = RrtOptions {
            iterations: settings.iterations,
            range: settings.range,
            goal_bias: settings.goal_bias,
            seed: cfg.seed,
            ..RrtOptions::default()
        };
        Ok(Setup {
            cfg,
            data,
            settings,
            ms,
            gonogo,
            gonogo_s,
            open,
            opts,
        })
    }

    /// The speed check (Eqs. 5.4, 5.10) with the study's surrogate.
    pub fn speed(&self) -> SpeedCheck<'d> {
        SpeedCheck {
            model: &self.data.speed.model,
            threshold: self.cfg.v_e,
            target: self.cfg.r_v,
            spacing: self.settings.speed_spacing,
            slope_step: self.cfg.slope_step_m,
        }
    }

    /// The acceleration check (Eqs. 5.28-5.29) with DENA-Net.
    pub fn accel(&self) -> anyhow::Result<AccelCheck<'d>> {
        let model = self
            .data
            .accel
            .model(narx_ensemble::Method::DenaNet)
            .context("the DENA-Net acceleration model")?;
        Ok(AccelCheck {
            model,
            threshold: self.cfg.a_th,
            target: self.cfg.r_a,
            ds: self.cfg.ds,
            input: self.data.accel.input,
            heights: None,
        })
    }

    /// R-RRT*'s constraint (`MMR_v`) and MC-RRT*'s (`MMR_v` and `MMR_a`) on `ms`, both to the
    /// Wilson lower bound ([`super::planning`]'s docs).
    pub fn constraints<'s>(
        &'s self,
        ms: &'s MapSamples,
    ) -> anyhow::Result<(Reliable<'s>, Reliable<'s>)> {
        let r_v = Reliable::new(ms, Some(self.speed()), None)?.with_lower_bound(true);
        let r_va = Reliable::new(ms, Some(self.speed()), Some(self.accel()?))?
            .with_rewire_cap(Some(0))
            .with_lower_bound(true);
        Ok((r_v, r_va))
    }

    /// Runs planner `k` of [`PLANNERS`] with the constraints of [`Setup::constraints`].
    pub fn plan(&self, k: usize, r_v: &Reliable<'_>, r_va: &Reliable<'_>) -> anyhow::Result<Run> {
        self.plan_seeded(k, r_v, r_va, self.opts.seed)
    }

    /// [`Setup::plan`] with another RRT* seed (the samples and maps stay).
    pub fn plan_seeded(
        &self,
        k: usize,
        r_v: &Reliable<'_>,
        r_va: &Reliable<'_>,
        seed: u64,
    ) -> anyhow::Result<Run> {
        let (start, goal) = (self.data.map.start, self.data.map.goal);
        let opts = &RrtOptions { seed, ..self.opts };
        let t = Instant::now();
        let before = r_v.edges_driven() + r_va.edges_driven();
        let r = match k {
            0 => strip(rrt_star(&self.gonogo, &Unconstrained, start, goal, opts)?),
            1 => strip(rrt_star(&self.open, r_v, start, goal, opts)?),
            2 => strip(rrt_star(&self.open, r_va, start, goal, opts)?),
            3 => strip(rrt_star(&self.gonogo, r_va, start, goal, opts)?),
            _ => anyhow::bail!("planner index {k} (there are {})", PLANNERS.len()),
        };
        let time_s = t.elapsed().as_secs_f64();
        for c in [r_v, r_va] {
            if let Some(e) = c.take_error() {
                anyhow::bail!("{}: a model failed while planning: {e}", PLANNERS[k]);
            }
        }
        Ok(Run {
            time_s,
            edges_driven: r_v.edges_driven() + r_va.edges_driven() - before,
            ..r
        })
    }

    /// `path` shortcut ([`planners::rrt::shortcut`]) under planner `k`'s workspace and
    /// constraint.
    pub fn shortcut(
        &self,
        k: usize,
        r_v: &Reliable<'_>,
        r_va: &Reliable<'_>,
        path: &[[f64; 2]],
    ) -> Vec<[f64; 2]> {
        match k {
            0 => planners::rrt::shortcut(&self.gonogo, &Unconstrained, path).0,
            1 => planners::rrt::shortcut(&self.open, r_v, path).0,
            2 => planners::rrt::shortcut(&self.open, r_va, path).0,
            _ => planners::rrt::shortcut(&self.gonogo, r_va, path).0,
        }
    }
}

/// A run's path, cost, nodes and history (the time is set by the caller).
fn strip<S>(r: planners::RrtResult<S>) -> Run {
    Run {
        path: r.path,
        cost: r.cost,
        nodes: r.nodes,
        history: r.best_cost_history,
        time_s: 0.0,
        edges_driven: 0,
    }
}
