//! `ormp plan --planner rrtstar | r-rrtstar | mc-rrtstar | mc-rrtstar-2`: the RRT* family of
//! Ch. 5 (Sec. 5.1.3, Algs. 5.1-5.2). Plain RRT* plans among disc obstacles (`--obstacles`
//! with `--bounds`) or on a GO/NO-GO raster; the reliability planners check the path to every
//! new node against `MMR_v` (R-RRT*) or `MMR_v` and `MMR_a` (MC-RRT*; MC-RRT*-2 after the
//! GO/NO-GO check) on Monte Carlo samples of the map's fields (`--table`, `--height`,
//! `--soil`), with a speed surrogate (`--speed-model`, an `ormp gp fit` file of
//! `slope_deg` and the table's soil parameters) and a NARX model of the vertical acceleration
//! (`--accel-model`, an `ormp narx train` file with lead 0).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use narx_ensemble::ModelFile;
use ormp_viz::{Category, LegendKind, Overlay, RasterStyle, categorical_color, render_raster_with};
use planners::rrt::{AccelCheck, NodeReliability, Reliable, SpeedCheck};
use planners::{Disc, GoMap, Obstacles, RrtOptions, RrtResult, Workspace, rrt_star};
use reliability::mc::Estimate;
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::GpSpeedModel;
use surrogate_gp::Surrogate;
use terrain_field::asc::read_asc;
use terrain_field::tables::StatsTable;

use super::plan::{PlanArgs, Planner};
use crate::output::{csv_out, ensure_dir, finish_csv};

/// Reads `--bounds XMIN,YMIN,XMAX,YMAX`.
fn bounds(text: &str) -> anyhow::Result<[f64; 4]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--bounds `{text}`: expected XMIN,YMIN,XMAX,YMAX"))?;
    match v[..] {
        [a, b, c, d] if v.iter().all(|x| x.is_finite()) => Ok([a, b, c, d]),
        _ => bail!("--bounds `{text}`: expected four finite numbers XMIN,YMIN,XMAX,YMAX"),
    }
}

/// Reads discs from a CSV with the columns `cx,cy,r`.
fn discs(path: &Path) -> anyhow::Result<Vec<Disc>> {
    let t = ormp_core::table::NumTable::read(path)?;
    let v = t.select(&["cx", "cy", "r"]).with_context(|| {
        format!(
            "{}: obstacles are discs with the columns cx,cy,r",
            path.display()
        )
    })?;
    Ok(v.chunks_exact(3)
        .map(|r| Disc {
            c: [r[0], r[1]],
            r: r[2],
        })
        .collect())
}

/// The options of the tree search from the flags.
fn rrt_options(a: &PlanArgs) -> anyhow::Result<RrtOptions> {
    let o = RrtOptions {
        iterations: a.iterations,
        time_limit: a.time_limit,
        range: a.range,
        goal_bias: a.goal_bias,
        goal_radius: a.goal_radius,
        neighbours: a.neighbours.mode(),
        informed: a.informed,
        seed: a.seed,
        ..RrtOptions::default()
    };
    o.check()?;
    Ok(o)
}

/// The workspace: a GO/NO-GO raster, or discs in bounds.
enum Space {
    Raster(GoMap, terrain_field::Grid<f64>),
    Discs(Obstacles),
}

impl Space {
    fn ws(&self) -> &dyn Workspace {
        match self {
            Space::Raster(m, _) => m,
            Space::Discs(o) => o,
        }
    }
}

fn space(a: &PlanArgs, soil_extent: Option<[f64; 4]>) -> anyhow::Result<Space> {
    if let Some(g) = &a.gonogo {
        if a.obstacles.is_some() || a.bounds.is_some() {
            bail!("give a GO/NO-GO raster (--gonogo) or obstacles with --bounds, not both");
        }
        let show = || format!("--gonogo {}", g.display());
        let grid = read_asc(g).with_context(show)?;
        return Ok(Space::Raster(
            GoMap::from_grid(&grid).with_context(show)?,
            grid,
        ));
    }
    if matches!(a.planner(), Planner::McRrtstar2) {
        bail!("mc-rrtstar-2 checks the GO/NO-GO map first (Alg. 5.2): give --gonogo G.asc");
    }
    let b = match (&a.bounds, soil_extent) {
        (Some(t), _) => bounds(t)?,
        (None, Some(e)) => e,
        (None, None) => bail!(
            "rrtstar needs a workspace: --gonogo G.asc, or --bounds XMIN,YMIN,XMAX,YMAX (with \
             --obstacles O.csv for disc obstacles)"
        ),
    };
    let d = match &a.obstacles {
        Some(p) => discs(p)?,
        None => Vec::new(),
    };
    let what = a.obstacles.as_ref().map_or("--bounds".to_string(), |p| {
        format!("--obstacles {}", p.display())
    });
    Ok(Space::Discs(
        Obstacles::new(b, d, Vec::new()).with_context(|| what)?,
    ))
}

/// Runs an RRT* planner and writes its files; returns the report.
pub fn run(a: &PlanArgs, start: [f64; 2], goal: [f64; 2]) -> anyhow::Result<serde_json::Value> {
    let opts = rrt_options(a)?;
    if matches!(a.planner(), Planner::McRrtstar2) && a.gonogo.is_none() {
        bail!("mc-rrtstar-2 checks the GO/NO-GO map first (Alg. 5.2): give --gonogo G.asc");
    }
    for (flag, t) in [("--target-v", a.target_v), ("--target-a", a.target_a)] {
        if !(t > 0.0 && t < 1.0) {
            bail!("{flag} {t}: a reliability target lies in (0, 1)");
        }
    }
    if matches!(a.planner(), Planner::Rrtstar) {
        let sp = space(a, None)?;
        let mut res = rrt_star(sp.ws(), &planners::Unconstrained, start, goal, &opts)?;
        let raw = shorten(a, &mut res, |p| {
            planners::rrt::shortcut(sp.ws(), &planners::Unconstrained, p).0
        });
        return finish(a, &sp, start, goal, &res, None, raw);
    }
    let rel = ReliabilityInputs::load(a)?;
    let sp = space(a, Some(inset(rel.samples.soil_ids().extent())))?;
    let speed = SpeedCheck {
        model: &rel.speed,
        threshold: a.speed_threshold,
        target: a.target_v,
        spacing: a.speed_spacing,
        slope_step: a.slope_step,
    };
    let accel = match (&rel.accel, a.planner()) {
        (_, Planner::RRrtstar) => None,
        (Some(f), _) => Some(AccelCheck {
            model: &f.model,
            threshold: a.accel_threshold,
            target: a.target_a,
            ds: f.ds.unwrap_or(1.0),
            input: f.input,
            heights: None,
        }),
        (None, _) => bail!("mc-rrtstar and mc-rrtstar-2 check MMR_a too: give --accel-model A.ron"),
    };
    let c = Reliable::new(&rel.samples, Some(speed), accel)?.with_lower_bound(a.lower_bound);
    let mut res = rrt_star(sp.ws(), &c, start, goal, &opts)?;
    let raw = shorten(a, &mut res, |p| planners::rrt::shortcut(sp.ws(), &c, p).0);
    if let Some(e) = c.take_error() {
        bail!("a model failed while planning: {e}");
    }
    finish(a, &sp, start, goal, &res, Some(&c), raw)
}

/// With `--shortcut`, replaces the result's path by its shortcut and returns the planned
/// path's length.
fn shorten<S>(
    a: &PlanArgs,
    res: &mut RrtResult<S>,
    cut: impl Fn(&[[f64; 2]]) -> Vec<[f64; 2]>,
) -> Option<f64> {
    if !a.shortcut || !res.found() {
        return None;
    }
    let raw = res.cost;
    res.path = cut(&res.path);
    res.cost = res
        .path
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    Some(raw)
}

/// The soil map's extent less half a metre on each side (heights are read either side of a
/// speed point).
fn inset(e: [f64; 4]) -> [f64; 4] {
    [e[0] + 0.5, e[1] + 0.5, e[2] - 0.5, e[3] - 0.5]
}

/// The inputs of the reliability planners.
struct ReliabilityInputs {
    samples: MapSamples,
    speed: GpSpeedModel,
    accel: Option<ModelFile>,
}

impl ReliabilityInputs {
    fn load(a: &PlanArgs) -> anyhow::Result<Self> {
        let need = |v: &Option<PathBuf>, flag: &str| -> anyhow::Result<PathBuf> {
            v.clone().with_context(|| {
                format!(
                    "the reliability planners need {flag} (see --help: --table, --height, --soil, \
                     --speed-model, and --accel-model for mc-rrtstar)"
                )
            })
        };
        let table_path = need(&a.table, "--table T.ron")?;
        let table = StatsTable::load(&table_path)
            .with_context(|| format!("--table {}", table_path.display()))?;
        let soil_path = need(&a.soil, "--soil S.asc")?;
        let soil = terrain_field::asc::read_id_map(&soil_path)
            .with_context(|| format!("--soil {}", soil_path.display()))?;
        let height = match &a.height {
            Some(h) => Some(read_asc(h).with_context(|| format!("--height {}", h.display()))?),
            None => None,
        };
        let opts = MapSamplesOptions {
            n: a.samples,
            seed: a.seed,
            ..MapSamplesOptions::default()
        };
        let samples = MapSamples::new(&table, height.as_ref(), &soil, &opts)?;
        let sm = need(&a.speed_model, "--speed-model M.ron")?;
        let surrogate =
            Surrogate::load(&sm).with_context(|| format!("--speed-model {}", sm.display()))?;
        let mut names = vec!["slope_deg".to_string()];
        names.extend(table.soil.parameters.iter().map(|p| p.name.clone()));
        let speed = GpSpeedModel::for_inputs(surrogate, &names)
            .with_context(|| format!("--speed-model {}", sm.display()))?;
        let accel = match &a.accel_model {
            Some(p) => {
                let f =
                    ModelFile::load(p).with_context(|| format!("--accel-model {}", p.display()))?;
                f.model
                    .step_history()
                    .with_context(|| format!("--accel-model {}", p.display()))?;
                Some(f)
            }
            None => None,
        };
        Ok(ReliabilityInputs {
            samples,
            speed,
            accel,
        })
    }
}

fn estimate(survivors: usize, n: usize) -> serde_json::Value {
    let e = Estimate::from_counts((n - survivors) as u64, n as u64);
    serde_json::json!({
        "value": survivors as f64 / n as f64,
        "ci95": [1.0 - e.ci95.1, 1.0 - e.ci95.0],
        "samples": n,
    })
}

fn finish<S>(
    a: &PlanArgs,
    sp: &Space,
    start: [f64; 2],
    goal: [f64; 2],
    res: &RrtResult<S>,
    rel: Option<&Reliable<'_>>,
    planned_length: Option<f64>,
) -> anyhow::Result<serde_json::Value> {
    if !res.found() {
        bail!(
            "no path from ({}, {}) to ({}, {}) after {} iterations ({} nodes): raise --iterations \
             or --time-limit{}",
            start[0],
            start[1],
            goal[0],
            goal[1],
            res.iterations,
            res.nodes,
            if rel.is_some() {
                ", or the targets may be out of reach"
            } else {
                ""
            }
        );
    }
    ensure_dir(&a.out)?;
    let path_csv = a.out.join("path.csv");
    let mut w = csv_out(&path_csv)?;
    w.write_record(["x", "y"])?;
    for p in &res.path {
        w.write_record([p[0].to_string(), p[1].to_string()])?;
    }
    finish_csv(w)?;
    let mut files = vec![path_csv.display().to_string()];
    let png = a.out.join("path.png");
    if draw(sp, res, start, goal, &png, a)? {
        files.push(png.display().to_string());
    }
    // Before the path is driven again below (which the count would include).
    let edges_driven = rel.map(Reliable::edges_driven);
    let reliability = rel.and_then(|c| c.drive_all(&res.path)).map(|st: NodeReliability| {
        serde_json::json!({
            "edges_driven": edges_driven,
            "mmr_v": estimate(st.survivors_v, st.n),
            "mmr_a": a.planner_checks_accel().then(|| estimate(st.survivors_a, st.n)),
            "speed_threshold": a.speed_threshold,
            "accel_threshold": a.planner_checks_accel().then_some(a.accel_threshold),
            "targets": { "r_v": a.target_v, "r_a": a.planner_checks_accel().then_some(a.target_a) },
            "lower_bound": a.lower_bound,
            "note": "on the planning samples (seed --seed); verify on fresh samples for an independent estimate",
        })
    });
    Ok(serde_json::json!({
        "planner": a.planner().name(),
        "start": start,
        "goal": goal,
        "length": res.cost,
        "planned_length": planned_length.unwrap_or(res.cost),
        "shortcut": planned_length.is_some(),
        "points": res.path.len(),
        "iterations": res.iterations,
        "nodes": res.nodes,
        "rejected_samples": res.rejected_samples,
        "elapsed_s": res.elapsed_s,
        "best_cost_history": res.best_cost_history,
        "reliability": reliability,
        "options": {
            "range": a.range, "goal_bias": a.goal_bias, "goal_radius": a.goal_radius,
            "neighbours": a.neighbours.mode().name(),
            "informed": a.informed, "time_limit": a.time_limit, "iterations": a.iterations,
        },
        "seed": a.seed,
        "files": files,
    }))
}

/// Draws the tree and path on the raster, or on a grid of the bounds with the discs burnt in.
fn draw<S>(
    sp: &Space,
    res: &RrtResult<S>,
    start: [f64; 2],
    goal: [f64; 2],
    png: &Path,
    a: &PlanArgs,
) -> anyhow::Result<bool> {
    let grid = match sp {
        Space::Raster(_, g) => g.clone(),
        Space::Discs(o) => {
            let [x0, y0, x1, y1] = o.bounds();
            let cs = ((x1 - x0).max(y1 - y0) / 400.0).max(1e-9);
            let (nc, nr) = (
                ((x1 - x0) / cs).ceil() as usize,
                ((y1 - y0) / cs).ceil() as usize,
            );
            if nc == 0 || nr == 0 || nc * nr > 4_000_000 {
                return Ok(false);
            }
            let geo = terrain_field::GeoRef {
                xll: x0,
                yll: y0,
                cellsize: cs,
                nodata: -9999.0,
            };
            terrain_field::Grid::from_fn(nc, nr, geo, |c, r| {
                let p = [x0 + (c as f64 + 0.5) * cs, y0 + (r as f64 + 0.5) * cs];
                if o.point_free(p) { 1.0 } else { 0.0 }
            })?
        }
    };
    let mut labels = std::collections::BTreeMap::new();
    labels.insert(0, Category::colored("obstacle / NO-GO", (90, 90, 90)));
    labels.insert(1, Category::colored("free", (235, 235, 225)));
    let style = RasterStyle {
        title: format!("ormp plan: {} ({} nodes)", a.planner().name(), res.nodes),
        value_label: "map".into(),
        legend: LegendKind::Categorical { labels },
        max_side_px: 800,
    };
    let mut overlays = Vec::new();
    // The tree (its first 20,000 edges: beyond that the figure is a solid patch).
    for (i, n) in res.tree.iter().enumerate().take(20_001) {
        if let Some(p) = n.parent {
            let mut o = Overlay::path(vec![res.tree[p].p, n.p], (170, 190, 220), "tree");
            o.width = 1;
            if i > 1 {
                o.label = None;
            }
            overlays.push(o);
        }
    }
    overlays.push(Overlay::path(
        res.path.clone(),
        categorical_color(0),
        "path",
    ));
    overlays.push(Overlay::markers(vec![start], (0, 160, 0), 6, "start"));
    overlays.push(Overlay::markers(vec![goal], (200, 0, 0), 6, "goal"));
    render_raster_with(&grid, &style, &overlays, png)?;
    Ok(true)
}
