//! `ormp plan`: shortest paths on a GO/NO-GO map (grid graph or navigation mesh) or on a
//! plain edge list, by Dijkstra, A* or the Physarum solver (Alg. 4.1), for one vehicle or
//! several (the assignment of goals to starts is part of the answer).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};
use ormp_viz::{Category, LegendKind, Overlay, RasterStyle, categorical_color, render_raster_with};
use planners::edgelist::parse_edge_list;
use planners::physarum::PhysarumOptions;
use planners::plan::{MapPlanOptions, MeshKind, PlannerKind, plan_on_graph, plan_on_map};
use planners::{Connectivity, GoMap};
use terrain_field::asc::read_asc;

use crate::output::{csv_out, emit_json, ensure_dir, finish_csv};

const PLAN_HELP: &str = "GO/NO-GO rasters are those `ormp smr-map` writes (1 = GO, 0 = NO-GO, \
NODATA = NO-GO); --start and --goal are X,Y in map units there, and node ids with --graph (an \
edge list with the header u,v,length). Give one --goal per --start; with several vehicles the \
planner also chooses which goal each start takes (Dijkstra and A*: the exact optimum by \
all-pairs search and the Hungarian method; Physarum: Eqs. 4.29-4.30). Writes to --out: path.csv \
(path_1.csv, path_2.csv, .. for several vehicles; x,y or node), on a navigation mesh also \
path_smoothed*.csv (the funnel-shortened path), report.json and, for maps, path.png; prints \
the report.";

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum Planner {
    /// Dijkstra's algorithm.
    Dijkstra,
    /// A* with the straight-line heuristic.
    Astar,
    /// The Physarum solver (Alg. 4.1).
    Physarum,
    /// RRT* (Sec. 5.1.3) among --obstacles in --bounds, or on a --gonogo raster.
    Rrtstar,
    /// RRT* with the MMR_v constraint (R-RRT*, Sec. 5.3.3).
    #[value(name = "r-rrtstar")]
    RRrtstar,
    /// RRT* with MMR_v and MMR_a (MC-RRT*, Alg. 5.1).
    #[value(name = "mc-rrtstar")]
    McRrtstar,
    /// MC-RRT* after a GO/NO-GO check of every edge (MC-RRT*-2, Alg. 5.2).
    #[value(name = "mc-rrtstar-2")]
    McRrtstar2,
}

impl Planner {
    /// The name the flag takes.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Planner::Dijkstra => "dijkstra",
            Planner::Astar => "astar",
            Planner::Physarum => "physarum",
            Planner::Rrtstar => "rrtstar",
            Planner::RRrtstar => "r-rrtstar",
            Planner::McRrtstar => "mc-rrtstar",
            Planner::McRrtstar2 => "mc-rrtstar-2",
        }
    }

    fn is_rrt(self) -> bool {
        matches!(
            self,
            Planner::Rrtstar | Planner::RRrtstar | Planner::McRrtstar | Planner::McRrtstar2
        )
    }
}

/// The RRT* neighbour set (`--neighbours`).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum NeighboursArg {
    /// The nodes within the shrinking radius of Eq. 5.2, capped at --range.
    Radius,
    /// The ceil(k_rrt ln n) nearest nodes, k_rrt = 1.1 e (1 + 1/2), at any distance
    /// (k-nearest RRT*, Karaman & Frazzoli 2011).
    #[value(name = "k-nearest")]
    KNearest,
}

impl NeighboursArg {
    /// The planner's option.
    pub(crate) fn mode(self) -> planners::Neighbours {
        match self {
            NeighboursArg::Radius => planners::Neighbours::Radius,
            NeighboursArg::KNearest => planners::Neighbours::KNearest,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Mesh {
    /// A uniform grid graph on the GO cells.
    Grid,
    /// A navigation mesh (constrained Delaunay triangulation of the GO region, Fig. 4.10).
    Navmesh,
}

/// Arguments of `ormp plan`.
#[derive(Debug, Args)]
#[command(after_help = PLAN_HELP)]
pub struct PlanArgs {
    /// GO/NO-GO raster (.asc).
    #[arg(long, value_name = "G.asc", conflicts_with = "graph")]
    pub(crate) gonogo: Option<PathBuf>,
    /// Edge list (CSV with header u,v,length).
    #[arg(long, value_name = "E.csv")]
    graph: Option<PathBuf>,
    /// A mission file (RON): maps, table, vehicle, start, goal, thresholds, targets,
    /// planner. Runs the whole pipeline (surrogate, GO/NO-GO, planning, verification) and
    /// writes path.csv, report.json, report.md, report.html and figures into --out.
    #[arg(long, value_name = "M.ron", conflicts_with_all = ["gonogo", "graph", "planner", "start", "goal", "obstacles", "table", "height", "soil", "speed_model", "accel_model"], help_heading = "Mission")]
    pub(crate) mission: Option<PathBuf>,
    /// Mission: retrain the speed surrogate even when the cache holds it.
    #[arg(long, requires = "mission", help_heading = "Mission")]
    pub(crate) no_cache: bool,
    /// Mission: the cache folder (default: $ORMP_CACHE, else $XDG_CACHE_HOME/ormp, else
    /// ~/.cache/ormp).
    #[arg(
        long,
        value_name = "DIR",
        requires = "mission",
        help_heading = "Mission"
    )]
    pub(crate) cache_dir: Option<PathBuf>,
    /// Mission: no progress bars or summary on stderr.
    #[arg(long, requires = "mission", help_heading = "Mission")]
    pub(crate) quiet: bool,
    /// Mission: print report.json on stdout.
    #[arg(long, requires = "mission", help_heading = "Mission")]
    pub(crate) json: bool,
    /// Planning algorithm.
    #[arg(long, value_enum, required_unless_present = "mission")]
    planner: Option<Planner>,
    /// A start: X,Y on a map, a node id on a graph (repeat for several vehicles).
    #[arg(
        long,
        required_unless_present = "mission",
        allow_negative_numbers = true
    )]
    start: Vec<String>,
    /// A goal, as --start (one per start).
    #[arg(
        long,
        required_unless_present = "mission",
        allow_negative_numbers = true
    )]
    goal: Vec<String>,
    /// Network on a map.
    #[arg(long, value_enum, default_value = "grid")]
    mesh: Mesh,
    /// Neighbours of a grid cell: 4, 8 or 16.
    #[arg(long, default_value_t = 8)]
    connectivity: u32,
    /// Allow diagonal grid moves past the corner of a NO-GO cell.
    #[arg(long)]
    corner_cutting: bool,
    /// Navigation mesh: a Steiner vertex at every N-th interior grid vertex (0: none), so
    /// that open ground is not crossed by long thin triangles.
    #[arg(long, default_value_t = planners::navmesh::DEFAULT_STEINER_SPACING, value_parser = super::args::count)]
    steiner_spacing: usize,
    /// Physarum: stop when the summed conductivity change of an iteration is at most this.
    #[arg(long, default_value_t = PhysarumOptions::default().threshold)]
    threshold: f64,
    /// Physarum: most iterations.
    #[arg(long, default_value_t = PhysarumOptions::default().max_iterations, value_parser = super::args::positive_count)]
    max_iterations: usize,
    /// Seed: of the RRT* samples and of the reliability planners' Monte Carlo samples
    /// (the graph planners are deterministic and only record it).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    pub(crate) seed: u64,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// RRT*: disc obstacles, a CSV with the columns cx,cy,r (needs --bounds).
    #[arg(long, value_name = "O.csv", help_heading = "RRT*")]
    pub(crate) obstacles: Option<PathBuf>,
    /// RRT*: the sampling domain XMIN,YMIN,XMAX,YMAX (reliability planners: the soil map's
    /// extent by default).
    #[arg(long, allow_negative_numbers = true, help_heading = "RRT*")]
    pub(crate) bounds: Option<String>,
    /// RRT*: iterations (samples drawn).
    #[arg(long, default_value_t = 20_000, value_parser = super::args::positive_count, help_heading = "RRT*")]
    pub(crate) iterations: usize,
    /// RRT*: stop after this many seconds (results then depend on the machine's speed).
    #[arg(long, help_heading = "RRT*")]
    pub(crate) time_limit: Option<f64>,
    /// RRT*: longest edge (steering step, map units).
    #[arg(long, default_value_t = 5.0, help_heading = "RRT*")]
    pub(crate) range: f64,
    /// RRT*: probability of sampling the goal itself.
    #[arg(long, default_value_t = 0.05, help_heading = "RRT*")]
    pub(crate) goal_bias: f64,
    /// RRT*: a node this close to the goal ends a path (0: only the goal itself).
    #[arg(long, default_value_t = 0.0, help_heading = "RRT*")]
    pub(crate) goal_radius: f64,
    /// RRT*: the neighbours a new node may take as its parent and may rewire: `radius`, those
    /// within the shrinking radius of Eq. 5.2 (capped at --range), or `k-nearest`, the
    /// ceil(1.1 e (1 + 1/2) ln n) nearest of the n nodes at any distance (k-nearest RRT*).
    #[arg(long, value_enum, default_value = "radius", help_heading = "RRT*")]
    pub(crate) neighbours: NeighboursArg,
    /// RRT*: once a path is found, sample only where it could still be shortened (informed
    /// RRT*, beyond the dissertation).
    #[arg(long, help_heading = "RRT*")]
    pub(crate) informed: bool,
    /// RRT*: shortcut the planned path (the farthest accepted jump from each vertex, under the
    /// same workspace and constraint); report.json keeps the planned length.
    #[arg(long, help_heading = "RRT*")]
    pub(crate) shortcut: bool,
    /// Reliability planners: a path meets a target only when the Wilson 95 % lower bound of
    /// its MMR on the samples does (a margin for the samples' error).
    #[arg(long, help_heading = "Reliability planners")]
    pub(crate) lower_bound: bool,
    /// Reliability planners: the statistics table of the map's fields (RON, e.g.
    /// fixtures/tables/table_5_1.ron).
    #[arg(long, value_name = "T.ron", help_heading = "Reliability planners")]
    pub(crate) table: Option<PathBuf>,
    /// Reliability planners: the height map, the mean of the table's height field (.asc).
    #[arg(long, value_name = "H.asc", help_heading = "Reliability planners")]
    pub(crate) height: Option<PathBuf>,
    /// Reliability planners: the soil-ID map (.asc).
    #[arg(long, value_name = "S.asc", help_heading = "Reliability planners")]
    pub(crate) soil: Option<PathBuf>,
    /// Reliability planners: speed surrogate (`ormp gp fit` file) of slope_deg and the
    /// table's soil parameters, in m/s.
    #[arg(long, value_name = "M.ron", help_heading = "Reliability planners")]
    pub(crate) speed_model: Option<PathBuf>,
    /// MC-RRT*: NARX model of the vertical acceleration (`ormp narx train` file, lead 0).
    #[arg(long, value_name = "A.ron", help_heading = "Reliability planners")]
    pub(crate) accel_model: Option<PathBuf>,
    /// Reliability planners: speed threshold v_e (m/s, Eq. 5.4).
    #[arg(long, default_value_t = 2.0, help_heading = "Reliability planners")]
    pub(crate) speed_threshold: f64,
    /// MC-RRT*: acceleration threshold a_th (m/s^2, Eq. 5.28).
    #[arg(long, default_value_t = 5.0, help_heading = "Reliability planners")]
    pub(crate) accel_threshold: f64,
    /// Reliability planners: target R_v of MMR_v.
    #[arg(long, default_value_t = 0.95, help_heading = "Reliability planners")]
    pub(crate) target_v: f64,
    /// MC-RRT*: target R_a of MMR_a.
    #[arg(long, default_value_t = 0.95, help_heading = "Reliability planners")]
    pub(crate) target_a: f64,
    /// Reliability planners: Monte Carlo samples of the fields.
    #[arg(long, default_value_t = 5000, value_parser = super::args::positive_count, help_heading = "Reliability planners")]
    pub(crate) samples: usize,
    /// Reliability planners: arc length between speed checks (m).
    #[arg(long, default_value_t = 2.0, help_heading = "Reliability planners")]
    pub(crate) speed_spacing: f64,
    /// Reliability planners: base of the grade's central difference (m).
    #[arg(long, default_value_t = 1.0, help_heading = "Reliability planners")]
    pub(crate) slope_step: f64,
}

impl PlanArgs {
    /// Whether the planner checks MMR_a.
    /// The planner (`--planner`; required unless `--mission`, whose file names its own).
    pub(crate) fn planner(&self) -> Planner {
        self.planner.unwrap_or(Planner::Astar)
    }

    pub(crate) fn planner_checks_accel(&self) -> bool {
        matches!(self.planner(), Planner::McRrtstar | Planner::McRrtstar2)
    }
}

fn point(text: &str, flag: &str, k: usize) -> anyhow::Result<[f64; 2]> {
    let parse = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match text.split_once(',') {
        Some((a, b)) => match (parse(a), parse(b)) {
            (Some(x), Some(y)) => Ok([x, y]),
            _ => bail!("{flag} {k} `{text}`: expected X,Y (two finite numbers in map units)"),
        },
        None => bail!("{flag} {k} `{text}`: expected X,Y (two numbers in map units)"),
    }
}

/// Every `--start` and `--goal` read by `parse(text, flag, k)` (k counted from 1).
fn endpoints<T>(
    a: &PlanArgs,
    parse: impl Fn(&str, &str, usize) -> anyhow::Result<T>,
) -> anyhow::Result<(Vec<T>, Vec<T>)> {
    let all = |texts: &[String], flag: &str| -> anyhow::Result<Vec<T>> {
        texts
            .iter()
            .enumerate()
            .map(|(k, s)| parse(s, flag, k + 1))
            .collect()
    };
    Ok((all(&a.start, "--start")?, all(&a.goal, "--goal")?))
}

fn planner_kind(p: Planner) -> PlannerKind {
    match p {
        Planner::Dijkstra => PlannerKind::Dijkstra,
        Planner::Astar => PlannerKind::Astar,
        // Graph code is never reached with an RRT* planner (run() branches first).
        Planner::Physarum
        | Planner::Rrtstar
        | Planner::RRrtstar
        | Planner::McRrtstar
        | Planner::McRrtstar2 => PlannerKind::Physarum,
    }
}

/// Runs `ormp plan`.
pub fn run(a: PlanArgs) -> anyhow::Result<()> {
    if let Some(m) = &a.mission {
        return super::plan_mission::run(m, &a);
    }
    if a.start.len() != a.goal.len() {
        bail!(
            "{} --start and {} --goal: give one --goal per --start",
            a.start.len(),
            a.goal.len()
        );
    }
    if !(a.threshold > 0.0) || !a.threshold.is_finite() {
        bail!("--threshold {} must be a positive number", a.threshold);
    }
    let physarum = PhysarumOptions {
        threshold: a.threshold,
        max_iterations: a.max_iterations,
        ..PhysarumOptions::default()
    };
    let report = if a.planner().is_rrt() {
        if a.graph.is_some() {
            bail!(
                "{} plans in the plane: give --gonogo or --bounds, not --graph",
                a.planner().name()
            );
        }
        let (starts, goals) = endpoints(&a, point)?;
        if starts.len() != 1 {
            bail!(
                "{} plans for one vehicle: give one --start and one --goal",
                a.planner().name()
            );
        }
        super::plan_rrt::run(&a, starts[0], goals[0])?
    } else {
        match (&a.gonogo, &a.graph) {
            (Some(g), _) => run_map(&a, g, physarum)?,
            (None, Some(e)) => run_graph(&a, e, physarum)?,
            (None, None) => bail!("give --gonogo G.asc or --graph E.csv"),
        }
    };
    ormp_core::fsio::write_atomic(
        a.out.join("report.json"),
        (serde_json::to_string_pretty(&report)? + "\n").as_bytes(),
    )
    .with_context(|| format!("cannot write {}", a.out.join("report.json").display()))?;
    emit_json(&report, None)
}

fn path_file(out: &Path, stem: &str, k: usize, n: usize) -> PathBuf {
    if n == 1 {
        out.join(format!("{stem}.csv"))
    } else {
        out.join(format!("{stem}_{}.csv", k + 1))
    }
}

fn write_points(path: &Path, pts: &[[f64; 2]]) -> anyhow::Result<()> {
    let mut w = csv_out(path)?;
    w.write_record(["x", "y"])?;
    for p in pts {
        w.write_record([p[0].to_string(), p[1].to_string()])?;
    }
    finish_csv(w)
}

fn run_map(
    a: &PlanArgs,
    file: &Path,
    physarum: PhysarumOptions,
) -> anyhow::Result<serde_json::Value> {
    let show = || format!("--gonogo {}", file.display());
    let grid = read_asc(file).with_context(show)?;
    let map = GoMap::from_grid(&grid).with_context(show)?;
    let (starts, goals) = endpoints(a, point)?;
    let mesh = match a.mesh {
        Mesh::Grid => MeshKind::Grid {
            connectivity: Connectivity::from_count(a.connectivity)?,
            corner_cutting: a.corner_cutting,
        },
        Mesh::Navmesh => MeshKind::NavMesh {
            steiner_spacing: a.steiner_spacing,
        },
    };
    let opts = MapPlanOptions {
        planner: planner_kind(a.planner()),
        mesh,
        physarum,
    };
    let plan = plan_on_map(&map, &starts, &goals, &opts).with_context(show)?;
    ensure_dir(&a.out)?;
    let n = starts.len();
    let mut files = Vec::new();
    for (k, line) in plan.polylines.iter().enumerate() {
        let p = path_file(&a.out, "path", k, n);
        write_points(&p, line)?;
        files.push(p.display().to_string());
    }
    if let Some(sm) = &plan.smoothed {
        for (k, line) in sm.iter().enumerate() {
            let p = path_file(&a.out, "path_smoothed", k, n);
            write_points(&p, line)?;
            files.push(p.display().to_string());
        }
    }
    let png = a.out.join("path.png");
    draw_plan(&grid, &plan, &starts, &goals, &png, a)?;
    files.push(png.display().to_string());
    let vehicles: Vec<serde_json::Value> = (0..n)
        .map(|k| {
            let j = plan.plan.goal_of_start[k];
            serde_json::json!({
                "start": starts[k],
                "goal": goals[j],
                "goal_index": j + 1,
                "length": plan.polyline_lengths[k],
                "network_length": plan.plan.lengths[k],
                "smoothed_length": plan.smoothed_lengths.as_ref().map(|l| l[k]),
                "nodes": plan.plan.paths[k].len(),
            })
        })
        .collect();
    Ok(serde_json::json!({
        "planner": planner_kind(a.planner()).name(),
        "mesh": match a.mesh { Mesh::Grid => "grid", Mesh::Navmesh => "navmesh" },
        "connectivity": matches!(a.mesh, Mesh::Grid).then_some(a.connectivity),
        "corner_cutting": a.corner_cutting,
        "steiner_spacing": matches!(a.mesh, Mesh::Navmesh).then_some(a.steiner_spacing),
        "map": file.display().to_string(),
        "total_length": plan.polyline_lengths.iter().sum::<f64>(),
        "total_smoothed_length": plan.smoothed_lengths.as_ref().map(|l| l.iter().sum::<f64>()),
        "vehicles": vehicles,
        "assignment": plan.plan.goal_of_start.iter().map(|j| j + 1).collect::<Vec<_>>(),
        "iterations": plan.plan.iterations,
        "settled": plan.plan.settled,
        "graph": { "nodes": plan.graph_nodes, "edges": plan.graph_edges },
        "build_s": plan.build_s,
        "solve_s": plan.solve_s,
        "seed": a.seed,
        "files": files,
    }))
}

fn draw_plan(
    grid: &terrain_field::Grid<f64>,
    plan: &planners::plan::MapPlan,
    starts: &[[f64; 2]],
    goals: &[[f64; 2]],
    png: &Path,
    a: &PlanArgs,
) -> anyhow::Result<()> {
    let mut labels = std::collections::BTreeMap::new();
    labels.insert(0, Category::colored("NO-GO", (90, 90, 90)));
    labels.insert(1, Category::colored("GO", (235, 235, 225)));
    let style = RasterStyle {
        title: format!("ormp plan: {}", planner_kind(a.planner()).name()),
        value_label: "map".into(),
        legend: LegendKind::Categorical { labels },
        max_side_px: 800,
    };
    let mut overlays = Vec::new();
    for (k, line) in plan.polylines.iter().enumerate() {
        let label = if plan.smoothed.is_some() {
            "network path"
        } else {
            "path"
        };
        let name = if starts.len() > 1 {
            format!("{label} {}", k + 1)
        } else {
            label.to_string()
        };
        overlays.push(Overlay::path(line.clone(), categorical_color(k), name));
    }
    if let Some(sm) = &plan.smoothed {
        for (k, line) in sm.iter().enumerate() {
            let mut o = Overlay::path(line.clone(), categorical_color(k), "smoothed");
            o.width = 1;
            if k > 0 {
                o.label = None;
            }
            overlays.push(o);
        }
    }
    overlays.push(Overlay::markers(starts.to_vec(), (0, 160, 0), 6, "start"));
    overlays.push(Overlay::markers(goals.to_vec(), (200, 0, 0), 6, "goal"));
    render_raster_with(grid, &style, &overlays, png)?;
    Ok(())
}

fn run_graph(
    a: &PlanArgs,
    file: &Path,
    physarum: PhysarumOptions,
) -> anyhow::Result<serde_json::Value> {
    let show = || format!("--graph {}", file.display());
    let text = std::fs::read_to_string(file).with_context(|| format!("cannot read {}", show()))?;
    let lg = parse_edge_list(&text, &file.display().to_string())?;
    let node = |s: &str, flag: &str, k: usize| -> anyhow::Result<usize> {
        let id: u64 = s.trim().parse().map_err(|_| {
            anyhow::anyhow!("{flag} {k} `{s}`: with --graph, a node id (a non-negative integer)")
        })?;
        lg.node(id)
            .ok_or_else(|| anyhow::anyhow!("{flag} {k}: node {id} is not in {}", show()))
    };
    let (starts, goals) = endpoints(a, node)?;
    let t = std::time::Instant::now();
    let plan = plan_on_graph(
        &lg.graph,
        &starts,
        &goals,
        planner_kind(a.planner()),
        &physarum,
    )
    .with_context(show)?;
    let solve_s = t.elapsed().as_secs_f64();
    ensure_dir(&a.out)?;
    let n = starts.len();
    let mut files = Vec::new();
    for (k, nodes) in plan.paths.iter().enumerate() {
        let p = path_file(&a.out, "path", k, n);
        let mut w = csv_out(&p)?;
        w.write_record(["node"])?;
        for &v in nodes {
            w.write_record([lg.labels[v].to_string()])?;
        }
        finish_csv(w)?;
        files.push(p.display().to_string());
    }
    let vehicles: Vec<serde_json::Value> = (0..n)
        .map(|k| {
            let j = plan.goal_of_start[k];
            serde_json::json!({
                "start": lg.labels[starts[k]],
                "goal": lg.labels[goals[j]],
                "goal_index": j + 1,
                "length": plan.lengths[k],
                "nodes": plan.paths[k].iter().map(|&v| lg.labels[v]).collect::<Vec<_>>(),
            })
        })
        .collect();
    Ok(serde_json::json!({
        "planner": planner_kind(a.planner()).name(),
        "graph_file": file.display().to_string(),
        "total_length": plan.total,
        "vehicles": vehicles,
        "assignment": plan.goal_of_start.iter().map(|j| j + 1).collect::<Vec<_>>(),
        "iterations": plan.iterations,
        "settled": plan.settled,
        "graph": { "nodes": lg.graph.node_count(), "edges": lg.graph.edge_count() },
        "build_s": 0.0,
        "solve_s": solve_s,
        "seed": a.seed,
        "files": files,
        "figure": "none: an edge list has no coordinates",
    }))
}
