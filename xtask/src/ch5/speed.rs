//! The adaptive GP of the maximum attainable speed (Sec. 5.2.2, Eqs. 5.7-5.9; Sec. 5.3.2,
//! Fig. 5.9): AK-MCS with U learning on a population drawn from the map's own distribution.
//!
//! *Inputs* ([`schema`]), in the simulator's order and with Table 4.2's names: `slope_deg,
//! k_phi, k_c, n, cohesion, friction_angle, janosi_k`, the sinkage moduli on a log10 scale.
//! The bounds cover Table 5.1's soils with margin, so that the surrogate never extrapolates
//! on the map (the soil sds are tiny: at most 0.1 in `n`, 15 Pa, 2 deg, 0.003 m, i.e. the
//! population is five tight clusters in soil space times the map's grades):
//! - `slope_deg` 0-35: the map's mean grades reach 23-26 deg on the knoll and a few degrees
//!   more on its rough flank, plus the field's uncertainty; beyond 25 deg the HMMWV is
//!   immobile on every Table 5.1 soil, so 35 deg is ample;
//! - `k_phi` 1e5-1e11 and `k_c` 5e4-5e10 N/m^(n+·): Table 5.1's 1e7-1e9 and 5e6-5e8, two
//!   decades either side (log-uniform in the design);
//! - `n` 1.6-3.0 (Table 5.1: 2.0-2.8, sd up to 0.1), `cohesion` 300-1000 Pa (450-950, sd up
//!   to 15), `friction_angle` 20-45 deg (27.5-37.5, sd up to 2), `janosi_k` 0.02-0.06 m
//!   (0.029-0.048, sd up to 0.003): each four or more sds beyond the extreme soil.
//!
//! *Population.* `pop_points` points uniform on the map (2 m from its edge), each with a
//! uniform heading (stream 0 of the population domain), times `pop_samples` Monte Carlo
//! samples of Table 5.1's fields over the map ([`reliability::mmr::MapSamples`], whose seed
//! is drawn from stream 1 of the population domain, so the planners' samples from the study
//! seed are not these). Row `(i, s)`: the uphill grade along the heading by a central
//! difference over 2 m of sample `s`'s heights (downhill reads 0 deg), then sample `s`'s
//! soil parameters of the point's soil ID.
//!
//! *AK-MCS.* 100 initial Latin-hypercube points over the schema box (Sec. 5.3.2), limit state
//! `g = V - v_e` with `V` from the HMMWV's quasi-static maximum speed, U learning (Eq. 5.8),
//! the point of least U added per iteration (Eq. 5.9), stop at `min U >= 2`. The result is a
//! [`GpSpeedModel`] of `V` (the GP of `g` with offset `v_e`) for raw inputs in the order above.
//! The simulator on the first `sim_check_rows` population rows gives the reference Pf
//! (Fig. 5.9b's MCS).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context as _;
use mobility_sim::Vehicle;
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use ormp_core::schema::InputSchema;
use ormp_core::streams::{Domain, Streams, domains};
use ormp_viz::Series;
use rand::Rng;
use reliability::smr::GpSpeedModel;
use reliability::smr::model::SpeedModel;
use reliability::{
    AkMcs, AkMcsOptions, CoordLimitState, Estimate, Iteration, Learning, LimitState, Population,
    Refit, SimulatorLimitState, StopReason,
};
use serde::Serialize;
use surrogate_gp::{Gp, Surrogate, Target, lhs};

use super::config::{Ch5Config, DISSERTATION_ITERATIONS};
use super::figures::{self, push};
use super::map::Ch5Map;
use crate::ch4::output::{bar, spinner};

/// The Ch. 5 input schema (module docs): Table 4.2's names and scales with bounds covering
/// Table 5.1's soils.
pub fn schema() -> anyhow::Result<InputSchema> {
    let mut s = mobility_sim::inputs::table_4_2()
        .with_bounds("slope_deg", 0.0, 35.0)?
        .with_bounds("k_phi", 1e5, 1e11)?
        .with_bounds("k_c", 5e4, 5e10)?
        .with_bounds("n", 1.6, 3.0)?
        .with_bounds("cohesion", 300.0, 1000.0)?
        .with_bounds("friction_angle", 20.0, 45.0)?
        .with_bounds("janosi_k", 0.02, 0.06)?;
    s.table = "Ch. 5 (Table 4.2's inputs, bounds covering Table 5.1's soils)".into();
    s.check()?;
    Ok(s)
}

/// The AK-MCS population drawn from the map (module docs).
#[derive(Debug, Clone)]
pub struct MapPopulation {
    /// Rows in the schema's coordinates (log10 moduli), point-major.
    pub coords: Population,
    /// The same rows in raw units.
    pub raw: Vec<f64>,
    /// The points.
    pub points: Vec<[f64; 2]>,
    /// Their headings (rad, counter-clockwise from east).
    pub headings: Vec<f64>,
    /// Samples per point.
    pub samples: usize,
}

/// Draws the population (module docs).
pub fn draw_population(
    cfg: &Ch5Config,
    map: &Ch5Map,
    schema: &InputSchema,
) -> anyhow::Result<MapPopulation> {
    let streams = Streams::new(cfg.seed).domain(domains::POPULATION);
    let field_seed: u64 = streams.stream(1).random();
    let ms = map.map_samples(cfg, cfg.pop_samples, field_seed)?;
    let n_s = cfg.pop_samples;
    let d = schema.dim();
    anyhow::ensure!(
        d == 1 + ms.soil_parameters().len(),
        "schema of {d} inputs, map of {} soil parameters",
        ms.soil_parameters().len()
    );
    let mut rng = streams.stream(0);
    let [x0, y0, x1, y1] = map.soil_ids.extent();
    let m = 2.0;
    anyhow::ensure!(
        x1 - x0 > 2.0 * m && y1 - y0 > 2.0 * m,
        "a map of {} m x {} m is too small for the population",
        x1 - x0,
        y1 - y0
    );
    let mut t = ms.point_terms();
    let (mut h0, mut h1, mut v) = (vec![0.0; n_s], vec![0.0; n_s], vec![0.0; n_s]);
    let mut raw = vec![0.0; cfg.pop_points * n_s * d];
    let (mut points, mut headings) = (Vec::new(), Vec::new());
    let k = 0.5 * cfg.slope_step_m;
    for i in 0..cfg.pop_points {
        let p = [
            rng.random_range(x0 + m..x1 - m),
            rng.random_range(y0 + m..y1 - m),
        ];
        let th = rng.random_range(0.0..std::f64::consts::TAU);
        let dir = [th.cos(), th.sin()];
        let id = ms
            .soil_at(p)
            .with_context(|| format!("no soil at ({}, {})", p[0], p[1]))?;
        ms.load([p[0] + k * dir[0], p[1] + k * dir[1]], &mut t);
        ms.heights(&t, &mut h1)?;
        ms.load([p[0] - k * dir[0], p[1] - k * dir[1]], &mut t);
        ms.heights(&t, &mut h0)?;
        let rows = &mut raw[i * n_s * d..(i + 1) * n_s * d];
        for s in 0..n_s {
            let grade = (h1[s] - h0[s]) / cfg.slope_step_m;
            rows[s * d] = grade.max(0.0).atan().to_degrees();
        }
        ms.load(p, &mut t);
        for j in 0..d - 1 {
            ms.soil_values(id, j, &t, &mut v)?;
            for s in 0..n_s {
                rows[s * d + 1 + j] = v[s];
            }
        }
        points.push(p);
        headings.push(th);
    }
    let coords = Population::from_rows(schema.to_coords(&raw), d)?;
    Ok(MapPopulation {
        coords,
        raw,
        points,
        headings,
        samples: n_s,
    })
}

/// A Latin hypercube of `n` points over the schema's coordinate box (row-major), from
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

/// A fitted GP in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct GpInfo {
    /// Training points.
    pub n_train: usize,
    /// Length scales per input (GP units).
    pub length_scales: BTreeMap<String, f64>,
    /// Process variance.
    pub process_variance: f64,
    /// Noise variance.
    pub noise_variance: f64,
}

impl GpInfo {
    fn of(gp: &Gp, names: &[String]) -> GpInfo {
        GpInfo {
            n_train: gp.n_train(),
            length_scales: names.iter().cloned().zip(gp.length_scales()).collect(),
            process_variance: gp.process_variance(),
            noise_variance: gp.noise_variance(),
        }
    }
}

/// Population grades (deg).
#[derive(Debug, Clone, Serialize)]
pub struct GradeShares {
    /// Rows read as level (downhill or flat).
    pub level_share: f64,
    /// Rows at or above 15 deg.
    pub above_15_share: f64,
    /// Rows at or above 22 deg (the HMMWV's limit on Table 5.1's soils is 22.5-24.2 deg).
    pub above_22_share: f64,
    /// Steepest row.
    pub max_deg: f64,
    /// Rows outside the schema box.
    pub outside_box: usize,
}

/// The speed surrogate's numbers (Fig. 5.9).
#[derive(Debug, Clone, Serialize)]
pub struct SpeedSummary {
    /// Input names, bounds and scales of the schema.
    pub inputs: Vec<(String, f64, f64, String)>,
    /// Population rows (points x samples).
    pub population: (usize, usize, usize),
    /// The population's grades.
    pub grades: GradeShares,
    /// Initial LHS points.
    pub initial: usize,
    /// Simulator calls (initial design included).
    pub calls: usize,
    /// AK-MCS iterations (points added).
    pub iterations: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// First iteration with `min U >= u_stop`.
    pub iterations_to_u_stop: Option<usize>,
    /// Final `min U`.
    pub final_min_u: Option<f64>,
    /// The dissertation's iterations (Fig. 5.9a).
    pub dissertation_iterations: usize,
    /// Pf of the surrogate over the population.
    pub pf_surrogate_population: Estimate,
    /// Rows checked with the simulator.
    pub check_rows: usize,
    /// Pf of the simulator on them (the reference).
    pub pf_simulator_check: Estimate,
    /// Pf of the surrogate on them.
    pub pf_surrogate_check: Estimate,
    /// Rows of the check where the surrogate's sign differs from the simulator's.
    pub misclassified_check: usize,
    /// The final GP.
    pub gp: GpInfo,
}

/// The speed surrogate and its record: what the planning half uses.
#[derive(Debug, Clone)]
pub struct SpeedStage {
    /// Model of `V` (m/s) on raw rows `[slope_deg, k_phi, k_c, n, cohesion,
    /// friction_angle, janosi_k]`.
    pub model: GpSpeedModel,
    /// Its numbers.
    pub summary: SpeedSummary,
    /// AK-MCS's history.
    pub history: Vec<Iteration>,
}

/// Builds the speed surrogate (module docs), writes `speed_surrogate.ron` and Fig. 5.9's
/// CSV and charts into `dir`.
pub fn build_speed_model(
    cfg: &Ch5Config,
    map: &Ch5Map,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<SpeedStage> {
    let schema = schema()?;
    let sp = spinner("population (map samples)");
    let pop = draw_population(cfg, map, &schema)?;
    sp.finish_and_clear();
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv()?, SpeedMethod::QuasiStatic)?;
    let raw_ls = SimulatorLimitState::new(&sim, 0, cfg.v_e)?;
    let ls = CoordLimitState::new(&raw_ls, schema.clone())?;
    let x0 = lhs_design(&schema, cfg.initial, cfg.seed, domains::INITIAL_DESIGN);
    let opts = AkMcsOptions {
        learning: Learning::U,
        u_stop: cfg.u_stop,
        max_calls: cfg.max_calls,
        gp: cfg.gp_params(),
        refit: Refit::Geometric {
            ratio: cfg.refit_ratio,
        },
        seed: cfg.seed,
        ..AkMcsOptions::default()
    };
    let pb = bar(cfg.max_calls as u64, "AK-MCS (U), speed");
    let mut obs = |it: &Iteration| {
        pb.set_position(it.calls as u64);
        pb.set_message(format!("min U {:.3}  Pf {:.5}", it.criterion, it.pf));
    };
    let mut coords = pop.coords.clone();
    let res = AkMcs::new(opts).run_with_design(&ls, &mut coords, &x0, &mut obs)?;
    pb.finish_and_clear();
    let names = schema.names();
    let gp_info = GpInfo::of(&res.model, &names);
    let target = Target {
        name: mobility_sim::inputs::MAX_SPEED.into(),
        unit: mobility_sim::inputs::MAX_SPEED_UNIT.into(),
        offset: cfg.v_e,
    };
    let surrogate = Surrogate::new(res.model, &schema.inputs, target)?;
    surrogate.save(&dir.join("speed_surrogate.ron"))?;
    push(outputs, "speed_surrogate.ron");
    let model = GpSpeedModel::new(surrogate, &schema)?;

    let sp = spinner("Pf check (simulator)");
    let d = schema.dim();
    let m = cfg.sim_check_rows.min(pop.coords.len());
    let g_sim = ls.eval_batch(&pop.coords.as_slice()[..m * d])?;
    let mut v_gp = vec![0.0; m];
    model.predict(&pop.raw[..m * d], &mut v_gp, None)?;
    sp.finish_and_clear();
    let fail_sim: Vec<bool> = g_sim.iter().map(|g| *g < 0.0).collect();
    let fail_gp: Vec<bool> = v_gp.iter().map(|v| *v < cfg.v_e).collect();
    let count = |f: &[bool]| f.iter().filter(|x| **x).count() as u64;
    let misclassified = fail_sim
        .iter()
        .zip(&fail_gp)
        .filter(|(a, b)| a != b)
        .count();
    let first_u = res
        .history
        .iter()
        .find(|it| it.criterion >= cfg.u_stop)
        .map(|it| it.calls - cfg.initial);
    let summary = SpeedSummary {
        inputs: schema
            .inputs
            .iter()
            .map(|i| (i.name.clone(), i.lower, i.upper, i.scale.name().to_string()))
            .collect(),
        population: (pop.coords.len(), pop.points.len(), pop.samples),
        grades: grade_shares(&pop, &schema),
        initial: cfg.initial,
        calls: res.calls,
        iterations: res.calls.saturating_sub(cfg.initial),
        stop: res.stop,
        iterations_to_u_stop: first_u,
        final_min_u: res.history.last().map(|it| it.criterion),
        dissertation_iterations: DISSERTATION_ITERATIONS,
        pf_surrogate_population: res.estimate,
        check_rows: m,
        pf_simulator_check: Estimate::from_counts(count(&fail_sim), m as u64),
        pf_surrogate_check: Estimate::from_counts(count(&fail_gp), m as u64),
        misclassified_check: misclassified,
        gp: gp_info,
    };
    let stage = SpeedStage {
        model,
        summary,
        history: res.history,
    };
    write_fig_5_9(cfg, &stage, &sim, dir, outputs)?;
    Ok(stage)
}

fn grade_shares(pop: &MapPopulation, schema: &InputSchema) -> GradeShares {
    let d = schema.dim();
    let slopes: Vec<f64> = pop.raw.chunks(d).map(|r| r[0]).collect();
    let n = slopes.len().max(1) as f64;
    let share = |f: &dyn Fn(f64) -> bool| slopes.iter().filter(|s| f(**s)).count() as f64 / n;
    GradeShares {
        level_share: share(&|s| s == 0.0),
        above_15_share: share(&|s| s >= 15.0),
        above_22_share: share(&|s| s >= 22.0),
        max_deg: slopes.iter().copied().fold(0.0, f64::max),
        outside_box: schema.outside(&pop.raw).0,
    }
}

/// Fig. 5.9: the U history (a), Pf against iterations beside the simulator's (b), and the
/// surrogate against the simulator on every soil's mean against the slope (c).
fn write_fig_5_9(
    cfg: &Ch5Config,
    st: &SpeedStage,
    sim: &MaxSpeedSimulator,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let mut csv = String::from("iteration,calls,min_u,pf,cov,refit\n");
    for it in &st.history {
        csv.push_str(&format!(
            "{},{},{},{},{},{}\n",
            it.calls.saturating_sub(cfg.initial),
            it.calls,
            it.criterion,
            it.pf,
            it.cov,
            it.refit
        ));
    }
    ormp_core::fsio::write_atomic(dir.join("fig_5_9_akmcs_history.csv"), csv.as_bytes())?;
    push(outputs, "fig_5_9_akmcs_history.csv");
    let pts = |f: &dyn Fn(&Iteration) -> f64| -> Vec<(f64, f64)> {
        st.history
            .iter()
            .map(|it| (it.calls.saturating_sub(cfg.initial) as f64, f(it)))
            .collect()
    };
    let last = st.summary.iterations.max(DISSERTATION_ITERATIONS) as f64;
    let u_max = st
        .history
        .iter()
        .map(|it| it.criterion)
        .fold(cfg.u_stop, f64::max);
    figures::chart(
        &dir.join("fig_5_9a_min_u.png"),
        "AK-MCS, U learning: min U over the map population (cf. Fig. 5.9a)",
        "iteration (points added to the 100-point LHS)",
        "min U",
        vec![
            Series {
                name: "min U".into(),
                points: pts(&|it| it.criterion),
            },
            Series {
                name: format!("stop level U = {}", cfg.u_stop),
                points: vec![(0.0, cfg.u_stop), (last, cfg.u_stop)],
            },
            Series {
                name: format!("dissertation: {DISSERTATION_ITERATIONS} iterations"),
                points: vec![
                    (DISSERTATION_ITERATIONS as f64, 0.0),
                    (DISSERTATION_ITERATIONS as f64, u_max),
                ],
            },
        ],
    )?;
    let s = &st.summary;
    figures::chart(
        &dir.join("fig_5_9b_pf.png"),
        "Pf = Pr{V < v_e} of a random map point and heading (cf. Fig. 5.9b)",
        "iteration",
        "Pf",
        vec![
            Series {
                name: "AK-MCS surrogate (population)".into(),
                points: pts(&|it| it.pf),
            },
            Series {
                name: format!("simulator, MCS of {} rows", s.check_rows),
                points: vec![
                    (0.0, s.pf_simulator_check.pf),
                    (last, s.pf_simulator_check.pf),
                ],
            },
        ],
    )?;
    let table = terrain_field::tables::builtin::table_5_1();
    let mut series = Vec::new();
    let slopes: Vec<f64> = (0..=60).map(|k| 0.5 * k as f64).collect();
    for soil in &table.soil.ids {
        let means: Vec<f64> = soil.values.iter().map(|v| v.mean).collect();
        let rows: Vec<f64> = slopes
            .iter()
            .flat_map(|&sl| std::iter::once(sl).chain(means.iter().copied()))
            .collect();
        let mut gp = vec![0.0; slopes.len()];
        st.model.predict(&rows, &mut gp, None)?;
        let truth = sim_speeds(sim, &rows)?;
        let id = soil.id;
        series.push(Series {
            name: format!("soil {id} GP"),
            points: slopes.iter().copied().zip(gp).collect(),
        });
        series.push(Series {
            name: format!("soil {id} simulator"),
            points: slopes.iter().copied().zip(truth).collect(),
        });
    }
    series.push(Series {
        name: format!("v_e = {} m/s", cfg.v_e),
        points: vec![(0.0, cfg.v_e), (30.0, cfg.v_e)],
    });
    figures::chart(
        &dir.join("fig_5_9c_speed_vs_slope.png"),
        "Maximum attainable speed at each soil's mean: AK-MCS GP vs simulator",
        "uphill grade (deg)",
        "V (m/s)",
        series,
    )?;
    for f in [
        "fig_5_9a_min_u.png",
        "fig_5_9b_pf.png",
        "fig_5_9c_speed_vs_slope.png",
    ] {
        push(outputs, f);
    }
    Ok(())
}

/// The simulator's speed at raw rows.
fn sim_speeds(sim: &MaxSpeedSimulator, rows: &[f64]) -> anyhow::Result<Vec<f64>> {
    let ls = SimulatorLimitState::new(sim, 0, 0.0)?;
    Ok(ls.eval_batch(rows)?)
}
