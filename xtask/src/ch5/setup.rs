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
use terrain_field::GeoRef;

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

/// The GO/NO-GO map of Eqs. 5.33-5.36: a cell is GO when at least `R_v` of the first `n`
/// samples are mobile at its centre on its steepest grade (central differences over
/// `slope_step` along x and y of the sample's heights). The border ring is NO-GO: a grade
/// needs heights on both sides of a point. Rows of cells are read in one batch each
/// ([`MapSamples::load_batch`]) and run in parallel; the map does not depend on the
/// thread count.
pub fn gonogo_map(
    cfg: &Ch5Config,
    ms: &MapSamples,
    model: &dyn SpeedModel,
    cell: f64,
    n: usize,
) -> anyhow::Result<GoMap> {
    use rayon::prelude::*;
    let [x0, y0, x1, y1] = ms.soil_ids().extent();
    let (nc, nr) = (
        ((x1 - x0) / cell).floor() as usize,
        ((y1 - y0) / cell).floor() as usize,
    );
    let n = n.min(ms.samples());
    let rows: Vec<Vec<bool>> = (0..nr)
        .into_par_iter()
        .map(|r| gonogo_row(cfg, ms, model, cell, n, r, [nc, nr]))
        .collect::<anyhow::Result<_>>()?;
    let geo = GeoRef {
        xll: x0,
        yll: y0,
        cellsize: cell,
        nodata: -9999.0,
    };
    Ok(GoMap::from_mask(nc, nr, geo, rows.concat())?)
}

/// Row `r` of [`gonogo_map`]'s cells.
fn gonogo_row(
    cfg: &Ch5Config,
    ms: &MapSamples,
    model: &dyn SpeedModel,
    cell: f64,
    n: usize,
    r: usize,
    [nc, nr]: [usize; 2],
) -> anyhow::Result<Vec<bool>> {
    let [x0, y0, ..] = ms.soil_ids().extent();
    let h = 0.5 * cfg.slope_step_m;
    let mut go = vec![false; nc];
    if r == 0 || r + 1 == nr {
        return Ok(go);
    }
    // Interior cells with soil fields; per cell its centre, then east, west, north, south.
    let mut cells = Vec::new();
    let mut pts = Vec::new();
    for c in 1..nc.saturating_sub(1) {
        let p = [x0 + (c as f64 + 0.5) * cell, y0 + (r as f64 + 0.5) * cell];
        if let Some(id) = ms.soil_at(p) {
            cells.push((c, id));
            pts.extend([
                p,
                [p[0] + h, p[1]],
                [p[0] - h, p[1]],
                [p[0], p[1] + h],
                [p[0], p[1] - h],
            ]);
        }
    }
    if cells.is_empty() {
        return Ok(go);
    }
    let all = ms.samples();
    let mut t = ms.batch_terms();
    ms.load_batch(&pts, &mut t);
    let mut hs = vec![0.0; pts.len() * all];
    ms.heights_batch(&t, &mut hs)?;
    let dim = model.dim();
    let mut rows = vec![0.0; cells.len() * n * dim];
    let at = |j: usize, s: usize| hs[j * all + s];
    for (i, _) in cells.iter().enumerate() {
        let b = 5 * i;
        for s in 0..n {
            let gx = (at(b + 1, s) - at(b + 2, s)) / cfg.slope_step_m;
            let gy = (at(b + 3, s) - at(b + 4, s)) / cfg.slope_step_m;
            rows[(i * n + s) * dim] = gx.hypot(gy).atan().to_degrees();
        }
    }
    let mut ids: Vec<i32> = cells.iter().map(|c| c.1).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut vals = Vec::new();
    for id in ids {
        let is: Vec<usize> = (0..cells.len()).filter(|&i| cells[i].1 == id).collect();
        let which: Vec<usize> = is.iter().map(|&i| 5 * i).collect();
        vals.resize(which.len() * all, 0.0);
        for k in 0..dim - 1 {
            ms.soil_values_batch(id, k, &t, &which, &mut vals)?;
            for (w, &i) in is.iter().enumerate() {
                for s in 0..n {
                    rows[(i * n + s) * dim + 1 + k] = vals[w * all + s];
                }
            }
        }
    }
    let mut mean = vec![0.0; cells.len() * n];
    model.predict(&rows, &mut mean, None)?;
    for (i, &(c, _)) in cells.iter().enumerate() {
        let mobile = mean[i * n..(i + 1) * n]
            .iter()
            .filter(|&&m| m >= cfg.v_e)
            .count();
        go[c] = mobile as f64 >= cfg.r_v * n as f64;
    }
    Ok(go)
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
