//! Case study `ch5` (dissertation Sec. 5.3): reliability-based path planning of an off-road
//! vehicle subject to two failure modes, the maximum attainable speed (Eqs. 5.4-5.10) and the
//! vertical acceleration (Eqs. 5.11-5.29).
//!
//! This module is the **data half** and a library for the planning half (Table 5.2, Figs.
//! 5.12-5.15), which calls [`run_data`] (or its steps) and plans on what it returns:
//!
//! 1. [`map`]: the 200 m x 200 m map of Fig. 5.8, the mean height `mu(x)` (Eq. 5.6) on
//!    0.5 m cells with a steep knoll across the straight START-GOAL line and a rough patch
//!    beside it, and the soil-ID map of Table 5.1 ([`build_map`]).
//! 2. [`speed`]: the adaptive GP of the maximum attainable speed by AK-MCS with U learning
//!    (Eqs. 5.7-5.9, Fig. 5.9) on a population from the map's own fields; a
//!    [`reliability::smr::GpSpeedModel`] on rows `[slope_deg, k_phi, k_c, n, cohesion,
//!    friction_angle, janosi_k]` ([`build_speed_model`]).
//! 3. [`accel`] (data in [`rides`]): DENA-GP, DENA-Net and GP-NARX of the vertical
//!    acceleration (Eqs. 5.11-5.27, Figs. 5.10-5.11), trained on seven full-throttle rides
//!    over one realization of the map and tested on an eighth; their input is the height
//!    increment per `ds` (see [`accel`]'s docs), lags (5, 5), lead 0 ([`build_accel_models`]).
//!
//! The map-wide Monte Carlo fields for the planners come from [`Ch5Map::map_samples`]
//! (Table 5.1 over this map with the study's KL settings). Outputs go to
//! `target/case-studies/ch5/` with `summary.json`, `summary.txt`, `README.md` and
//! `manifest.json` ([`run`]).

pub mod accel;
pub mod config;
pub mod fig515;
mod figures;
pub mod map;
pub mod physics;
pub mod planning;
pub mod report;
pub mod rides;
pub mod setup;
pub mod speed;
#[cfg(test)]
mod tests;

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use serde::Serialize;

pub use accel::{AccelModel, AccelStage, build_accel_models};
pub use config::{Ch5Config, DISSERTATION_CLUSTERS, DISSERTATION_ITERATIONS};
pub use map::{Ch5Map, Region, build_map, write_map};
pub use report::{DataSummary, write_reports};
pub use speed::{SpeedStage, build_speed_model};

/// Timings of the phases (s).
#[derive(Debug, Default, Clone, Copy, Serialize)]
pub struct Timings {
    /// The map and its files.
    pub map_s: f64,
    /// The speed surrogate (population, AK-MCS, Pf check, figures).
    pub speed_s: f64,
    /// The acceleration models (terrain, rides, training, scores, timing, figures).
    pub accel_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// What the data half gives the planning half.
#[derive(Debug, Clone)]
pub struct Ch5Data {
    /// The map.
    pub map: Ch5Map,
    /// The speed surrogate and its AK-MCS record.
    pub speed: SpeedStage,
    /// The acceleration models (DENA-GP, DENA-Net, GP-NARX) and their test scores.
    pub accel: AccelStage,
    /// Phase timings.
    pub timings: Timings,
    /// Files written so far (names in the output directory).
    pub outputs: Vec<String>,
    /// The data half's summary (`summary.json`).
    pub summary: DataSummary,
}

/// Builds the map, the speed surrogate and the acceleration models, writing their files into
/// `dir` (created if missing). Deterministic in `cfg.seed`.
pub fn run_data(cfg: &Ch5Config, dir: &Path) -> anyhow::Result<Ch5Data> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let t_all = Instant::now();
    let mut tm = Timings::default();
    let mut outputs = Vec::new();

    let t = Instant::now();
    let sp = crate::ch4::output::spinner("ch5 map");
    let map = build_map(cfg)?;
    write_map(&map, cfg, dir, &mut outputs)?;
    sp.finish_and_clear();
    tm.map_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let speed = build_speed_model(cfg, &map, dir, &mut outputs)?;
    tm.speed_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let accel = build_accel_models(cfg, &map, dir, &mut outputs)?;
    tm.accel_s = t.elapsed().as_secs_f64();
    tm.total_s = t_all.elapsed().as_secs_f64();

    let summary = DataSummary {
        study: "ch5".into(),
        size: cfg.size.clone(),
        seed: cfg.seed,
        dir: dir.display().to_string(),
        decisions: report::decisions(cfg),
        map: map.summary(),
        speed: speed.summary.clone(),
        accel: accel.summary.clone(),
        planning: report::PlanningSettings {
            v_e: cfg.v_e,
            a_th: cfg.a_th,
            r_v: cfg.r_v,
            r_a: cfg.r_a,
            samples: cfg.planning_samples,
            verification_samples: cfg.verification_samples,
        },
        timings: tm,
        outputs: outputs.clone(),
    };
    Ok(Ch5Data {
        map,
        speed,
        accel,
        timings: tm,
        outputs,
        summary,
    })
}

/// Runs the study into `dir` (for now the data half) and writes its summaries; returns the
/// summary.
pub fn run(cfg: &Ch5Config, dir: &Path) -> anyhow::Result<DataSummary> {
    let mut data = run_data(cfg, dir)?;
    let plan = planning::run_planning(cfg, &data)?;
    let text = planning::write_planning(&plan, dir, &mut data.outputs)?;
    data.outputs
        .push(planning::draw_fig_5_12(&data, &plan, dir)?);
    if !plan.rrt_extremes.0.is_empty() {
        let (v, a) = &plan.rrt_extremes;
        data.outputs.extend(fig515::draw(cfg, v, a, "RRT*", dir)?);
    }
    let k = match cfg.size.as_str() {
        "full" => 20,
        "quick" => 6,
        _ => 2,
    };
    let paths: Vec<(String, Vec<[f64; 2]>)> = plan
        .rows
        .iter()
        .flat_map(|r| {
            [
                (r.planner.clone(), r.path.clone()),
                (format!("{} (shortcut)", r.planner), r.shortcut.clone()),
            ]
        })
        .collect();
    let sp = crate::ch4::output::spinner("ch5: physics re-check of the paths");
    let phys = physics::physics_check(cfg, &data, &paths, k, plan.settings.speed_spacing)?;
    sp.finish_and_clear();
    let text = format!(
        "{text}\n{}",
        physics::physics_text(&phys, cfg.a_th, cfg.v_e)
    );
    std::fs::write(
        dir.join("physics_check.json"),
        serde_json::to_string_pretty(&phys)? + "\n",
    )?;
    data.outputs.push("physics_check.json".into());
    eprintln!("{text}");
    write_reports(cfg, dir, &data.summary, &text)?;
    Ok(data.summary)
}
