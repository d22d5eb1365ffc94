//! Case study `ch4`: the first half of the dissertation's Ch. 4 case study (Sec. 4.3): an
//! adaptive Kriging surrogate of the HMMWV's maximum attainable speed over the seven Table
//! 4.2 inputs by AK-MCS (Fig. 4.16a), its comparison with variance minimisation and a global
//! surrogate (Fig. 4.16b), the SMR maps of the 60 x 60 six-ID maps with Table 4.3 (Fig. 4.17)
//! and the GO/NO-GO maps (Fig. 4.18).
//!
//! *Coordinates.* The GP works in the Table 4.2 schema's coordinates (`log10` of the sinkage
//! moduli, which span 9-10 decades). AK-MCS fits its GP on the population rows, so the
//! population is drawn in these coordinates and `reliability::CoordLimitState` maps them back
//! before the simulator sees them: `g = V - e`, `e = 2 m/s`.
//!
//! *Deviation.* The upper bound of `n` is widened from Table 4.2's 2.0 to 3.0 because Table
//! 4.3's soils have `n = 1.8-2.8`; a surrogate must not extrapolate.
//!
//! *Slope reading.* Table 4.3's slope column, printed in degrees (17.5-39 deg), is beyond
//! any HMMWV on its soils (DESIGN.md, "Known slips"): read so, slope IDs 1-5 are never GO.
//! The study reads it as percent grade by default (9.9-21.3 deg; each Monte Carlo sample
//! `s` becomes `atan(s / 100)` deg, `terrain_field::tables::SlopeUnit`) and runs the
//! as-printed reading as a variant (`--slopes as-printed`, into `ch4_as_printed/`); the
//! summary and the output's README say which.
//!
//! *Maps and planning case.* The 60 x 60 ID maps are ours (Fig. 4.14 is drawn by hand):
//! `crate::synth::ch4` lays them out as a planning problem (a ridge of steep sand across the
//! straight S-T line, two passes, dunes, flat staging areas around the endpoints), and
//! [`case`] checks the case on every GO/NO-GO map (endpoints GO, the S-T segment through
//! NO-GO, connections with and without the new obstacle).
//!
//! *Speed model of the maps.* The AK-MCS GP models `g = V - e`; its surrogate file records
//! the target `max_speed` (m/s) with offset `e`, so it is a model of `V` (the speed maps are in
//! m/s and SMR is `Pr{V >= e}` as in Eq. 4.8), usable as `ormp smr-map --model`.
//!
//! The orchestration lives in libraries: `mission::refine` (map refinement) and
//! `mission::smr_maps` / `mission::write` (SMR and GO/NO-GO maps); this module configures
//! them and writes the study's figures and summary.

pub mod case;
mod config;
pub(crate) mod output;
pub mod planning;
mod planning_text;
mod reading;
mod report;
mod summary;
#[cfg(test)]
mod tests;

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use mission::refine::{RefineOptions, Refined, id_pairs, refine_on_map};
use mission::smr_maps::{SlopeInput, SmrMapJob, SmrMapProduct, run_smr_maps};
use mission::write::{Stems, write_smr_product};
use mobility_sim::Vehicle;
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use ormp_core::schema::InputSchema;
use ormp_core::streams::{Domain, Streams, domains};
use ormp_viz::{LineChart, Series, line_chart};
use reliability::akmcs::global_surrogate;
use reliability::mc::monte_carlo_population;
use reliability::smr::{GpSpeedModel, SimSpeedModel, SmrMode, SmrOptions, smr_for_ids};
use reliability::{
    AkMcs, AkMcsOptions, AkMcsResult, CoordLimitState, Iteration, Learning, Population, Refit,
    SimulatorLimitState,
};
use serde::Serialize;
use surrogate_gp::{Gp, Surrogate, Target, lhs};
use terrain_field::asc::id_grid_to_f64;

pub use config::{Ch4Config, DISSERTATION_ITERATIONS, slope_reading_note};
pub use output::Combo;
use output::{
    bar, rel_err, spinner, write_combos_csv, write_history_csv, write_relative_error_csv,
};
pub use report::Ch4Summary;
use report::{
    AkMcsSummary, Decisions, GoCells, GpSummary, ManifestExtra, MethodRow, OptionsUsed,
    PlanningCase, RefinementSummary, SimulatorUsed, SmrSummary,
};

/// Timings of the phases (s).
#[derive(Debug, Default, Clone, Serialize)]
pub struct Timings {
    /// Drawing the population and the designs.
    pub setup_s: f64,
    /// AK-MCS with U learning.
    pub akmcs_u_s: f64,
    /// The simulator over the whole population.
    pub true_pf_s: f64,
    /// Variance minimisation.
    pub variance_s: f64,
    /// The global surrogate.
    pub global_s: f64,
    /// Map refinement (second AK-MCS on the map's SMR samples) and its reference Pf.
    pub refine_s: f64,
    /// SMR maps from the surrogate.
    pub smr_gp_s: f64,
    /// The second half: navigation mesh and the planning cases.
    pub planning_s: f64,
    /// SMR per combination from the simulator.
    pub smr_sim_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// A Latin hypercube of `n` points over the schema's coordinate box (row-major), drawn from
/// stream 0 of `domain`.
fn lhs_design(schema: &InputSchema, n: usize, seed: u64, domain: Domain) -> Vec<f64> {
    let marginals = schema.coord_marginals();
    let d = marginals.len();
    let mut x = lhs(n, d, &mut Streams::new(seed).domain(domain).stream(0));
    for (k, v) in x.iter_mut().enumerate() {
        *v = marginals[k % d].from_unit(*v);
    }
    x
}

/// A GP of `g = V - e` in the schema's coordinates as a speed surrogate of `V`.
fn speed_surrogate(gp: Gp, schema: &InputSchema, e: f64) -> anyhow::Result<Surrogate> {
    let target = Target {
        name: mobility_sim::inputs::MAX_SPEED.into(),
        unit: mobility_sim::inputs::MAX_SPEED_UNIT.into(),
        offset: e,
    };
    Ok(Surrogate::new(gp, &schema.inputs, target)?)
}

/// The first stage: AK-MCS with U learning, the reference Pf and the two comparators.
struct StageOne {
    res_u: AkMcsResult,
    res_v: AkMcsResult,
    glob: reliability::akmcs::GlobalResult,
    truth: reliability::Estimate,
    opts_u: AkMcsOptions,
    opts_v: AkMcsOptions,
}

fn stage_one(
    cfg: &Ch4Config,
    ls: &CoordLimitState<'_, SimulatorLimitState<'_, MaxSpeedSimulator>>,
    tm: &mut Timings,
) -> anyhow::Result<StageOne> {
    let t = Instant::now();
    let schema = ls.schema();
    let mut pop = Population::sample(&schema.coord_marginals(), cfg.population, cfg.seed)?;
    let x0 = lhs_design(schema, cfg.initial, cfg.seed, domains::INITIAL_DESIGN);
    let xg = lhs_design(schema, cfg.global_points, cfg.seed, domains::GLOBAL_DESIGN);
    let gp = cfg.gp_params();
    tm.setup_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let opts_u = AkMcsOptions {
        learning: Learning::U,
        u_stop: cfg.u_stop,
        max_calls: cfg.max_calls,
        gp: gp.clone(),
        refit: Refit::Geometric {
            ratio: cfg.refit_ratio,
        },
        seed: cfg.seed,
        ..AkMcsOptions::default()
    };
    let pb = bar(cfg.max_calls as u64, "AK-MCS (U)");
    let mut obs = |it: &Iteration| {
        pb.set_position(it.calls as u64);
        pb.set_message(format!("min U {:.3}  Pf {:.5}", it.criterion, it.pf));
    };
    let res_u = AkMcs::new(opts_u.clone()).run_with_design(ls, &mut pop, &x0, &mut obs)?;
    pb.finish_and_clear();
    tm.akmcs_u_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let sp = spinner("true Pf (simulator)");
    sp.set_message(format!("{} calls", pop.len()));
    let truth = monte_carlo_population(ls, &pop)?;
    sp.finish_and_clear();
    tm.true_pf_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let opts_v = AkMcsOptions {
        learning: Learning::Variance,
        variance_stop: None,
        max_calls: res_u.calls,
        ..opts_u.clone()
    };
    let pb = bar(res_u.calls as u64, "variance minimisation");
    let mut obs = |it: &Iteration| {
        pb.set_position(it.calls as u64);
        pb.set_message(format!("max sd {:.3}  Pf {:.5}", it.criterion, it.pf));
    };
    let res_v = AkMcs::new(opts_v.clone()).run_with_design(ls, &mut pop, &x0, &mut obs)?;
    pb.finish_and_clear();
    tm.variance_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let sp = spinner("global surrogate");
    sp.set_message(format!("{} LHS points", cfg.global_points));
    let glob = global_surrogate(ls, &pop, &xg, &gp)?;
    sp.finish_and_clear();
    tm.global_s = t.elapsed().as_secs_f64();
    Ok(StageOne {
        res_u,
        res_v,
        glob,
        truth,
        opts_u,
        opts_v,
    })
}

/// Fig. 4.16's CSVs and charts.
fn write_fig_4_16(
    cfg: &Ch4Config,
    s1: &StageOne,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let pf_true = s1.truth.pf;
    let (res_u, res_v, glob) = (&s1.res_u, &s1.res_v, &s1.glob);
    write_history_csv(
        &dir.join("fig_4_16a_u_history.csv"),
        &[("U", &res_u.history)],
        pf_true,
    )?;
    outputs.push("fig_4_16a_u_history.csv".to_string());
    let hist_pts = |h: &[Iteration], f: &dyn Fn(&Iteration) -> f64| -> Vec<(f64, f64)> {
        h.iter().map(|it| (it.calls as f64, f(it))).collect()
    };
    let x_lo = cfg.initial as f64;
    let x_hi = res_u.calls.max(cfg.initial + 1) as f64;
    let chart = |title: &str, y_label: &str, series: Vec<Series>, file: &str| {
        line_chart(
            &LineChart {
                title: title.into(),
                x_label: "calls of the simulator".into(),
                y_label: y_label.into(),
                series,
                size: (900, 520),
            },
            &dir.join(file),
        )
        .with_context(|| format!("drawing {file}"))
    };
    chart(
        "AK-MCS (U learning): min U over the population (cf. Fig. 4.16a)",
        "min U",
        vec![
            Series {
                name: "min U".into(),
                points: hist_pts(&res_u.history, &|it| it.criterion),
            },
            Series {
                name: format!("stop level U = {}", cfg.u_stop),
                points: vec![(x_lo, cfg.u_stop), (x_hi, cfg.u_stop)],
            },
        ],
        "fig_4_16a_u_history.png",
    )?;
    chart(
        "AK-MCS (U learning): Pf of the surrogate",
        "Pf",
        vec![
            Series {
                name: "Pf (surrogate)".into(),
                points: hist_pts(&res_u.history, &|it| it.pf),
            },
            Series {
                name: "Pf (simulator over the population)".into(),
                points: vec![(x_lo, pf_true), (x_hi, pf_true)],
            },
        ],
        "fig_4_16a_pf_history.png",
    )?;
    write_relative_error_csv(
        &dir.join("fig_4_16b_relative_error.csv"),
        &res_u.history,
        &res_v.history,
        glob.calls,
        glob.estimate.pf,
        pf_true,
    )?;
    let glob_err = rel_err(glob.estimate.pf, pf_true);
    chart(
        "Relative error of Pf vs calls (cf. Fig. 4.16b)",
        "|Pf_model - Pf_true| / Pf_true",
        vec![
            Series {
                name: "AK-MCS, U learning".into(),
                points: hist_pts(&res_u.history, &|it| rel_err(it.pf, pf_true)),
            },
            Series {
                name: "variance minimisation".into(),
                points: hist_pts(&res_v.history, &|it| rel_err(it.pf, pf_true)),
            },
            Series {
                name: format!(
                    "global surrogate ({} LHS calls; line ends at its cost)",
                    glob.calls
                ),
                points: vec![(x_lo, glob_err), (glob.calls as f64, glob_err)],
            },
        ],
        "fig_4_16b_relative_error.png",
    )?;
    outputs.extend(
        [
            "fig_4_16a_u_history.png",
            "fig_4_16a_pf_history.png",
            "fig_4_16b_relative_error.csv",
            "fig_4_16b_relative_error.png",
        ]
        .map(String::from),
    );
    Ok(())
}

/// The maps' part: refinement, SMR and GO/NO-GO maps (library), simulator-direct SMR.
struct MapStage {
    table: terrain_field::tables::StatsTable,
    refined: Refined,
    product: SmrMapProduct,
    combos: Vec<Combo>,
    refine_opts: RefineOptions,
    smr_opts: SmrOptions,
    sim_opts: SmrOptions,
}

#[allow(clippy::too_many_arguments)]
fn map_stage(
    cfg: &Ch4Config,
    ls: &CoordLimitState<'_, SimulatorLimitState<'_, MaxSpeedSimulator>>,
    sim: &MaxSpeedSimulator,
    s1: &StageOne,
    dir: &Path,
    outputs: &mut Vec<String>,
    tm: &mut Timings,
) -> anyhow::Result<MapStage> {
    let schema = ls.schema();
    let maps = crate::synth::ch4_maps(cfg.cellsize, cfg.seed)?;
    let table = cfg.table()?;
    write_id_maps(&maps, dir, outputs)?;
    let smr_opts = SmrOptions {
        threshold: cfg.threshold,
        n_mcs: cfg.smr_n_mcs,
        seed: cfg.seed,
        mode: SmrMode::Mean,
    };

    // Map refinement (beyond the dissertation; see `mission::refine`).
    let t = Instant::now();
    let pairs = id_pairs(&maps.slope_ids, &maps.soil_ids);
    let pb = bar(
        (s1.res_u.calls + cfg.refine_max_calls) as u64,
        "AK-MCS on the map's samples",
    );
    let mut obs = |it: &Iteration| {
        pb.set_position(it.calls as u64);
        pb.set_message(format!("min U {:.3}  Pf {:.5}", it.criterion, it.pf));
    };
    let refine_opts = RefineOptions {
        n_mcs: cfg.refine_n_mcs,
        max_added_calls: cfg.refine_max_calls,
        akmcs: s1.opts_u.clone(),
        seed: cfg.seed,
    };
    let refined = refine_on_map(
        ls,
        &s1.res_u,
        &pairs,
        &table,
        schema,
        cfg.threshold,
        &refine_opts,
        &mut obs,
    )?;
    pb.finish_and_clear();
    tm.refine_s = t.elapsed().as_secs_f64();
    write_history_csv(
        &dir.join("map_refinement_history.csv"),
        &[("U", &refined.result.history)],
        refined.reference.pf,
    )?;
    outputs.push("map_refinement_history.csv".to_string());

    // SMR and GO/NO-GO maps of the refined surrogate (mission library).
    let t = Instant::now();
    let table_schema = mobility_sim::inputs::table_4_2();
    let stage1_file = speed_surrogate(s1.res_u.model.clone(), schema, cfg.threshold)?;
    let refined_file = speed_surrogate(refined.result.model.clone(), schema, cfg.threshold)?;
    for (name, file) in [
        ("gp_akmcs_u.ron", &stage1_file),
        ("gp_map_refined.ron", &refined_file),
    ] {
        file.save(&dir.join(name))?;
        outputs.push(name.to_string());
    }
    let stage1 = GpSpeedModel::new(stage1_file, &table_schema)?;
    let speed = GpSpeedModel::new(refined_file, &table_schema)?;
    let job = SmrMapJob {
        slope: SlopeInput::Ids(maps.slope_ids.clone()),
        soil_ids: maps.soil_ids.clone(),
        table: table.clone(),
        options: smr_opts,
        targets: cfg.reliability_targets.clone(),
    }
    .check()?;
    let sp = spinner("SMR maps (GP)");
    let product = run_smr_maps(&speed, &job)?;
    let smr_stage1 = run_smr_maps(&stage1, &job)?.maps;
    // With the surrogate's own uncertainty (Phi((mu - e) / sigma) per sample): where it
    // differs from the indicator SMR the surrogate is unsure of the sign.
    let pred_job = SmrMapJob {
        options: SmrOptions {
            mode: SmrMode::Predictive,
            ..smr_opts
        },
        ..job.job().clone()
    }
    .check()?;
    let smr_pred = run_smr_maps(&speed, &pred_job)?.maps;
    sp.finish_and_clear();
    let stems = Stems {
        smr: "fig_4_17_smr".into(),
        speed_at_mean: "fig_4_17_speed_at_mean".into(),
        expected_speed: "fig_4_17_expected_speed".into(),
        go_prefix: "fig_4_18_go_no_go_rt".into(),
        combos: "combos_gp".into(),
        title_prefix: "Ch. 4, refined AK-MCS surrogate (cf. Figs. 4.17-4.18): ".into(),
        max_side_px: 600,
    };
    let files = write_smr_product(&product, dir, &stems)?;
    for f in [&files.smr, &files.speed_at_mean, &files.expected_speed]
        .into_iter()
        .chain(files.go_nogo.iter().map(|g| &g.file))
    {
        push_names(f, outputs);
    }
    outputs.push("combos_gp.csv".into());
    tm.smr_gp_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let sim_opts = SmrOptions {
        n_mcs: cfg.sim_n_mcs,
        ..smr_opts
    };
    let combos = simulator_combos(sim, &table, &product, &smr_pred, &smr_stage1, sim_opts)?;
    tm.smr_sim_s = t.elapsed().as_secs_f64();
    write_combos_csv(&dir.join("combos.csv"), &combos)?;
    outputs.push("combos.csv".to_string());
    Ok(MapStage {
        table,
        refined,
        product,
        combos,
        refine_opts,
        smr_opts,
        sim_opts,
    })
}

/// The slope and soil ID maps (Fig. 4.14) as ASCII grids and figures.
fn write_id_maps(
    maps: &crate::synth::Ch4Maps,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    for (stem, grid, title, label) in [
        (
            "ch4_slope_ids",
            &maps.slope_ids,
            "Ch. 4 slope IDs (cf. Fig. 4.14a)",
            "slope ID",
        ),
        (
            "ch4_soil_ids",
            &maps.soil_ids,
            "Ch. 4 soil IDs (cf. Fig. 4.14b)",
            "soil ID",
        ),
    ] {
        let legend = ormp_viz::LegendKind::Categorical {
            labels: Default::default(),
        };
        let f = mission::write::write_raster(
            dir,
            stem,
            &id_grid_to_f64(grid),
            title,
            label,
            legend,
            600,
        )?;
        push_names(&f, outputs);
    }
    Ok(())
}

/// Records the file names of one written raster (grid and, if drawn, figure).
fn push_names(f: &mission::write::RasterFile, outputs: &mut Vec<String>) {
    for p in std::iter::once(&f.asc).chain(f.png.as_ref()) {
        if let Some(name) = p.file_name() {
            outputs.push(name.to_string_lossy().into_owned());
        }
    }
}

/// Simulator-direct SMR per combination, beside the surrogate's three estimates.
fn simulator_combos(
    sim: &MaxSpeedSimulator,
    table: &terrain_field::tables::StatsTable,
    product: &SmrMapProduct,
    smr_pred: &reliability::smr::SmrMaps,
    smr_stage1: &reliability::smr::SmrMaps,
    sim_opts: SmrOptions,
) -> anyhow::Result<Vec<Combo>> {
    let sim_model = SimSpeedModel::new(sim, 0)?;
    let pb = bar(product.maps.combos.len() as u64, "SMR (simulator)");
    let mut combos = Vec::with_capacity(product.maps.combos.len());
    for ((&(s, g, cells, gp_cell), pred), st1) in product
        .maps
        .combos
        .iter()
        .zip(&smr_pred.combos)
        .zip(&smr_stage1.combos)
    {
        let sim_cell = smr_for_ids(&sim_model, table, s, g, &sim_opts)?;
        combos.push(Combo {
            slope_id: s,
            soil_id: g,
            cells,
            gp: gp_cell,
            gp_predictive: pred.3.smr,
            gp_stage1: st1.3.smr,
            sim: sim_cell,
        });
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(combos)
}

/// Runs the study into `dir`; returns the summary (also written to `summary.json`).
pub fn run(cfg: &Ch4Config, dir: &Path) -> anyhow::Result<Ch4Summary> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let t_all = Instant::now();
    let mut tm = Timings::default();
    let mut outputs = Vec::new();
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv()?, SpeedMethod::QuasiStatic)?;
    let raw_ls = SimulatorLimitState::new(&sim, 0, cfg.threshold)?;
    let ls = CoordLimitState::new(&raw_ls, cfg.schema()?)?;

    let s1 = stage_one(cfg, &ls, &mut tm)?;
    write_fig_4_16(cfg, &s1, dir, &mut outputs)?;
    let ms = map_stage(cfg, &ls, &sim, &s1, dir, &mut outputs, &mut tm)?;
    let t = Instant::now();
    let sp = spinner("planning on the R_t = 0.9 map (navmesh, Physarum, Dijkstra)");
    let case = crate::synth::CH4_CASE.at_cellsize(cfg.cellsize);
    let planning =
        planning::planning_stage(&ms.product.go_maps, 0.9, &case, cfg.planning_repeats, dir)?;
    sp.finish_and_clear();
    if let planning::PlanningOutcome::Ran(p) = &planning {
        outputs.extend(p.files.iter().cloned());
    }
    tm.planning_s = t.elapsed().as_secs_f64();
    tm.total_s = t_all.elapsed().as_secs_f64();

    let mut summary = summary(cfg, dir, &ls, &s1, &ms, &tm, &outputs);
    summary.planning = Some(planning);
    let mut outputs_all = outputs.clone();
    outputs_all.extend(["summary.json", "summary.txt", "README.md"].map(String::from));
    crate::write_manifest_with(
        dir,
        "ch4",
        cfg,
        &outputs_all,
        serde_json::to_value(ManifestExtra {
            timings: tm,
            options: OptionsUsed {
                simulator: SimulatorUsed {
                    vehicle: "hmmwv".into(),
                    method: "quasi_static".into(),
                },
                gp: cfg.gp_params(),
                akmcs_u: s1.opts_u.clone(),
                akmcs_variance: s1.opts_v.clone(),
                refine: RefineOptions {
                    akmcs: ms.refined.akmcs.clone(),
                    ..ms.refine_opts.clone()
                },
                smr_gp: ms.smr_opts,
                smr_sim: ms.sim_opts,
            },
        })?,
    )?;
    ormp_core::fsio::write_atomic(
        dir.join("summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    let mut text = summary::human_summary(cfg, &summary, &ms.combos);
    let planning_text = planning_text::outcome_text(summary.planning.as_ref());
    text.push_str(&planning_text);
    ormp_core::fsio::write_atomic(dir.join("summary.txt"), text.as_bytes())?;
    let mut readme = summary::readme(cfg, &summary);
    readme.push_str("\n## Second half: planning (Secs. 4.3.3-4.3.4)\n\n```\n");
    readme.push_str(&planning_text);
    readme.push_str("```\n");
    ormp_core::fsio::write_atomic(dir.join("README.md"), readme.as_bytes())?;
    eprintln!("{text}");
    Ok(summary)
}

fn summary(
    cfg: &Ch4Config,
    dir: &Path,
    ls: &CoordLimitState<'_, SimulatorLimitState<'_, MaxSpeedSimulator>>,
    s1: &StageOne,
    ms: &MapStage,
    tm: &Timings,
    outputs: &[String],
) -> Ch4Summary {
    let pf_true = s1.truth.pf;
    let combos = &ms.combos;
    let max_diff = |f: &dyn Fn(&Combo) -> f64, steep_only: bool| {
        combos
            .iter()
            .filter(|c| !steep_only || c.slope_id <= 4)
            .map(|c| (f(c) - c.sim.smr).abs())
            .fold(0.0, f64::max)
    };
    let max_abs_diff_stage1 = max_diff(&|c| c.gp_stage1, false);
    let max_abs_diff = max_diff(&|c| c.gp.smr, false);
    let steep_diff = max_diff(&|c| c.gp.smr, true);
    let lowest = cfg
        .reliability_targets
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let sim_go_combos: Vec<(i32, i32)> = combos
        .iter()
        .filter(|c| c.sim.smr >= lowest)
        .map(|c| (c.slope_id, c.soil_id))
        .collect();
    let go_cells: Vec<GoCells> = ms
        .product
        .go_maps
        .iter()
        .map(|g| GoCells {
            r_t: g.r_t,
            go_cells: g.go_cells,
        })
        .collect();
    let cells = ms.product.maps.smr.len();
    let diffs = (max_abs_diff_stage1, max_abs_diff, steep_diff);
    let finding = reading::finding(cfg, combos, &go_cells, cells, diffs);
    let slope_reading = reading::slope_reading(cfg, &ms.table);
    let case = crate::synth::CH4_CASE.at_cellsize(cfg.cellsize);
    let planning_case = PlanningCase {
        case,
        layout: crate::synth::CH4_LAYOUT,
        checks: ms
            .product
            .go_maps
            .iter()
            .map(|g| case::check_case(&g.grid, &case, g.r_t))
            .collect(),
    };
    let (res_u, res_r) = (&s1.res_u, &ms.refined.result);
    let method = |name: &str, r: &reliability::Estimate, calls: usize| MethodRow {
        method: name.into(),
        calls,
        pf: r.pf,
        cov: r.cov,
        rel_error: rel_err(r.pf, pf_true),
    };
    let schema = ls.schema();
    let names = schema.names();
    Ch4Summary {
        dir: dir.display().to_string(),
        smr_by_slope_id: reading::smr_by_slope_id(combos, &slope_reading),
        slope_reading,
        planning_case,
        planning: None,
        decisions: Decisions {
            inputs: names.clone(),
            gp_scales: schema.scales(),
            gp_box: schema.coord_marginals(),
            limit_state: format!(
                "g = V - {} m/s, V from MaxSpeedSimulator (HMMWV, quasi-static)",
                cfg.threshold
            ),
            deviation_n_upper: format!(
                "upper bound of n widened from Table 4.2's 2.0 to {} (Table 4.3 has n = 1.8-2.8; no extrapolation)",
                cfg.n_upper
            ),
            speed_model_of_maps: "the refined AK-MCS GP of g with offset e: a surrogate file of \
                max_speed (m/s), log10 k_phi and k_c (gp_map_refined.ron)"
                .into(),
        },
        akmcs_u: AkMcsSummary {
            calls: res_u.calls,
            added_points: res_u.calls - cfg.initial,
            stop: res_u.stop,
            first_calls_with_min_u_at_stop: res_u
                .history
                .iter()
                .find(|it| it.criterion >= cfg.u_stop)
                .map(|it| it.calls),
            dissertation_iterations: DISSERTATION_ITERATIONS,
            final_min_u: res_u.history.last().map(|it| it.criterion),
            gp: GpSummary::of(&res_u.model, &names),
        },
        map_refinement: RefinementSummary {
            population: ms.refined.population,
            samples_per_combination: cfg.refine_n_mcs,
            calls_total: res_r.calls,
            added_calls: res_r.calls.saturating_sub(res_u.calls),
            stop: res_r.stop,
            final_min_u: res_r.history.last().map(|it| it.criterion),
            pf_map_population_surrogate: res_r.estimate.pf,
            pf_map_population_simulator: ms.refined.reference.pf,
            gp: GpSummary::of(&res_r.model, &names),
        },
        pf_true: s1.truth,
        methods: vec![
            method("AK-MCS U", &res_u.estimate, res_u.calls),
            method("variance minimisation", &s1.res_v.estimate, s1.res_v.calls),
            method("global surrogate", &s1.glob.estimate, s1.glob.calls),
        ],
        smr: SmrSummary {
            combinations: combos.len(),
            max_abs_diff_gp_vs_sim: max_abs_diff,
            max_abs_diff_stage1_gp_vs_sim: max_abs_diff_stage1,
            max_abs_diff_gp_vs_sim_slope_ids_1_4: steep_diff,
            simulator_combos_at_lowest_target: sim_go_combos,
            extrapolated_samples_gp: ms.product.extrapolated_samples(),
            n_mcs_gp: cfg.smr_n_mcs,
            n_mcs_sim: cfg.sim_n_mcs,
        },
        go_cells,
        cells,
        finding,
        timings: tm.clone(),
        outputs: outputs.to_vec(),
    }
}
