//! The second half of the Ch. 4 case study (Secs. 4.3.3-4.3.4): the navigation mesh of the
//! R_t = 0.9 GO/NO-GO map (Fig. 4.19); Case 1, one vehicle from S to T, then a new obstacle
//! that cuts that path, re-planned from the path's middle M and from S with the Physarum
//! state warm-started (Figs. 4.20-4.21, Table 4.4); Case 2, three vehicles and their goals,
//! then a second obstacle (Figs. 4.22-4.23, Table 4.5). Physarum against Dijkstra (and, for
//! three vehicles, all nine pairs by Dijkstra with the Hungarian method), with the
//! dissertation's numbers beside ours.
//!
//! Dynamic re-planning follows the dissertation: the mesh is kept and the edges the new
//! obstacle cuts get `L = inf` (closed), so the planners see the same network.

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use ormp_viz::{Category, LegendKind, Overlay, RasterStyle, categorical_color, render_raster_with};
use planners::assign::optimal_assignment;
use planners::navmesh::DEFAULT_STEINER_SPACING;
use planners::navmesh::{NavMesh, polyline_length};
use planners::physarum::{
    Physarum, PhysarumOptions, PhysarumPath, plan_multi, plan_multi_eq430, plan_single,
};
use planners::plan::{MeshKind, blocked_edges, build_map_graph};
use planners::search::{ShortestPath, dijkstra};
use planners::{GoMap, Graph};
use serde::Serialize;
use terrain_field::Grid;

/// Where the vehicles go and where the obstacles appear (world coordinates, m).
#[derive(Debug, Clone, Serialize)]
pub struct PlanningSetup {
    /// Case 1: start S.
    pub s: [f64; 2],
    /// Case 1: target T.
    pub t: [f64; 2],
    /// Case 1: the new obstacle `[xmin, ymin, xmax, ymax]`.
    pub obstacle_1: [f64; 4],
    /// Case 2: the three starts.
    pub starts: [[f64; 2]; 3],
    /// Case 2: the three goals.
    pub goals: [[f64; 2]; 3],
    /// Case 2: the new obstacle.
    pub obstacle_2: [f64; 4],
    /// Timed repetitions of each solve (the median is reported).
    pub repeats: usize,
}

/// One row of Table 4.4 or 4.5.
#[derive(Debug, Clone, Serialize)]
pub struct PlanRow {
    /// Physarum, Physarum (Eq. 4.30 read-out), Dijkstra, Dijkstra + Hungarian.
    pub method: String,
    /// Original, Dynamic-middle, Dynamic-all, Dynamic.
    pub situation: String,
    /// Length (sum over vehicles), on the network.
    pub length: f64,
    /// The same after funnel smoothing inside each path's channel of triangles.
    pub smoothed_length: f64,
    /// Physarum iterations (warm start where dynamic).
    pub iterations: Option<usize>,
    /// Physarum iterations of a cold start on the same problem.
    pub cold_iterations: Option<usize>,
    /// Physarum: whether the conductivities settled within the iteration limit (the path
    /// read off an unsettled state is still reported).
    pub converged: Option<bool>,
    /// Median solve time (s).
    pub time_s: f64,
    /// Graph-building time (s) (Table 4.5's column).
    pub build_s: f64,
    /// Assignment (goal of each start, 1-based).
    pub assignment: Option<Vec<usize>>,
    /// The dissertation's length.
    pub paper_length: f64,
    /// The dissertation's time (s).
    pub paper_time_s: f64,
}

/// What the second half found.
#[derive(Debug, Clone, Serialize)]
pub struct PlanningSummary {
    /// Triangles, network nodes and edges of the mesh (Fig. 4.19).
    pub mesh: MeshSize,
    /// Table 4.4.
    pub table_4_4: Vec<PlanRow>,
    /// Table 4.5.
    pub table_4_5: Vec<PlanRow>,
    /// Case 1: the middle point M (world coordinates) and how it was chosen.
    pub m: [f64; 2],
    /// Edges the obstacles closed.
    pub closed_edges: [usize; 2],
    /// Whether each obstacle cuts the path it was placed against.
    pub obstacle_cuts_path: [bool; 2],
    /// The Hungarian optimum of Case 2 (original, dynamic).
    pub hungarian_optimum: [f64; 2],
    /// Files written.
    pub files: Vec<String>,
}

/// Size of the navigation mesh.
#[derive(Debug, Clone, Serialize)]
pub struct MeshSize {
    /// GO triangles.
    pub triangles: usize,
    /// Network nodes (centres and shared-edge midpoints).
    pub nodes: usize,
    /// Network edges.
    pub edges: usize,
    /// Build time (s).
    pub build_s: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed<T>(repeats: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(T, f64)> {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        last = Some(f()?);
        times.push(t.elapsed().as_secs_f64());
    }
    Ok((last.expect("one run"), median(times)))
}

fn rect_ring(r: [f64; 4]) -> Vec<[f64; 2]> {
    vec![[r[0], r[1]], [r[2], r[1]], [r[2], r[3]], [r[0], r[3]]]
}

fn nodes_line(g: &Graph, nodes: &[usize]) -> Vec<[f64; 2]> {
    let p = g.points().unwrap_or_default();
    nodes.iter().map(|&v| p[v]).collect()
}

struct Figure<'a> {
    grid: &'a Grid<f64>,
    dir: &'a Path,
    files: &'a mut Vec<String>,
}

impl Figure<'_> {
    fn draw(&mut self, name: &str, title: &str, overlays: &[Overlay]) -> anyhow::Result<()> {
        let mut labels = std::collections::BTreeMap::new();
        labels.insert(0, Category::colored("NO-GO", (90, 90, 90)));
        labels.insert(1, Category::colored("GO", (235, 235, 225)));
        let style = RasterStyle {
            title: title.into(),
            value_label: "R_t = 0.9".into(),
            legend: LegendKind::Categorical { labels },
            max_side_px: 640,
        };
        let path = self.dir.join(format!("{name}.png"));
        render_raster_with(self.grid, &style, overlays, &path)?;
        self.files.push(format!("{name}.png"));
        Ok(())
    }
}

fn obstacle_overlay(r: [f64; 4], label: &str) -> Overlay {
    let mut o = Overlay::path(rect_ring(r), (200, 0, 0), label);
    o.closed = true;
    o.width = 2;
    o
}

/// Runs the second half on the R_t = 0.9 GO/NO-GO raster `go`.
pub fn run_planning(
    go: &Grid<f64>,
    setup: &PlanningSetup,
    dir: &Path,
) -> anyhow::Result<PlanningSummary> {
    let map = GoMap::from_grid(go).context("the R_t = 0.9 GO/NO-GO map")?;
    let mut files = Vec::new();
    let (nm, build_s) = timed(setup.repeats, || Ok(NavMesh::build(&map)?))?;
    let mesh = MeshSize {
        triangles: nm.triangles().len(),
        nodes: nm.graph().node_count(),
        edges: nm.graph().edge_count(),
        build_s,
    };
    let mut fig = Figure {
        grid: go,
        dir,
        files: &mut files,
    };
    let mut tri_edges = Vec::new();
    for t in nm.triangles() {
        for k in 0..3 {
            tri_edges.push(t[k]);
            tri_edges.push(t[(k + 1) % 3]);
        }
    }
    let mut tri = Overlay::path(tri_edges, (120, 140, 200), "triangles");
    tri.width = 1;
    tri.segments = true;
    let mut net_edges = Vec::new();
    let np = nm.graph().points().unwrap_or_default();
    for e in nm.graph().edges() {
        net_edges.push(np[e.a as usize]);
        net_edges.push(np[e.b as usize]);
    }
    let mut net = Overlay::path(net_edges, (230, 120, 0), "network");
    net.width = 1;
    net.segments = true;
    fig.draw(
        "fig_4_19_navmesh",
        "Fig. 4.19: navigation mesh of the R_t = 0.9 map",
        &[tri, net],
    )?;

    let opts = PhysarumOptions::default();
    let (t44, m, cut1, closed1) = case_1(&map, setup, &opts, &mut fig)?;
    let (t45, optimum, cut2, closed2) = case_2(&map, setup, &opts, &mut fig)?;
    super::planning_text::write_table(&dir.join("table_4_4.csv"), &t44)?;
    super::planning_text::write_table(&dir.join("table_4_5.csv"), &t45)?;
    files.push("table_4_4.csv".into());
    files.push("table_4_5.csv".into());
    Ok(PlanningSummary {
        mesh,
        table_4_4: t44,
        table_4_5: t45,
        m,
        closed_edges: [closed1, closed2],
        obstacle_cuts_path: [cut1, cut2],
        hungarian_optimum: optimum,
        files,
    })
}

#[allow(clippy::too_many_arguments)]
fn row(
    method: &str,
    situation: &str,
    length: f64,
    smoothed: Option<f64>,
    iterations: Option<(usize, usize)>,
    time_s: f64,
    build_s: f64,
    paper: (f64, f64),
) -> PlanRow {
    PlanRow {
        method: method.into(),
        situation: situation.into(),
        length,
        smoothed_length: smoothed.unwrap_or(f64::NAN),
        iterations: iterations.map(|i| i.0),
        cold_iterations: iterations.map(|i| i.1),
        converged: None,
        time_s,
        build_s,
        assignment: None,
        paper_length: paper.0,
        paper_time_s: paper.1,
    }
}

/// Funnel-smoothed length of a node path, `None` when the smoothed line would cross NO-GO
/// of `map` (the mesh is not rebuilt for a new obstacle, so its channel may overlap it).
fn smoothed(nm: &NavMesh, nodes: &[usize], points: &[[f64; 2]], map: &GoMap) -> Option<f64> {
    let line = nm.smooth(nodes, points).ok()?;
    let clear = line
        .windows(2)
        .all(|w| !map.segment_blocked(w[0], w[1], false));
    clear.then(|| polyline_length(&line))
}

fn path_cut(g: &Graph, nodes: &[usize], closed: &[usize]) -> Option<usize> {
    nodes.windows(2).position(|w| {
        g.edge_between(w[0], w[1])
            .is_some_and(|k| closed.contains(&k))
    })
}

/// What re-planning after the new obstacle needs.
struct Replan<'a, 'g> {
    g: &'g Graph,
    reduced: &'a Graph,
    closed: &'a [usize],
    t: usize,
    rep: usize,
    opts: PhysarumOptions,
}

type Replanned<'g> = (
    PhysarumPath,
    Physarum<'g>,
    f64,
    PhysarumPath,
    ShortestPath,
    f64,
);

impl<'g> Replan<'_, 'g> {
    /// From `from` to T: Physarum warm-started from `base` (its state after, its median
    /// time), cold, and Dijkstra on the reduced network (its median time).
    fn warm_from(&self, base: &Physarum<'g>, from: usize) -> anyhow::Result<Replanned<'g>> {
        let ((w, after), tw) = timed(self.rep, || {
            let mut p = base.clone();
            p.warm();
            let r = plan_single(&mut p, from, self.t)?;
            Ok((r, p))
        })?;
        let mut cold = Physarum::new(self.g, self.opts)?;
        cold.set_open(self.closed, false);
        let cold = plan_single(&mut cold, from, self.t)?;
        let (d, td) = timed(self.rep, || {
            dijkstra(self.reduced, from, self.t)?.context("no path around the new obstacle")
        })?;
        Ok((w, after, tw, cold, d, td))
    }
}

type Case1 = (Vec<PlanRow>, [f64; 2], bool, usize);

fn case_1(
    map: &GoMap,
    setup: &PlanningSetup,
    opts: &PhysarumOptions,
    fig: &mut Figure<'_>,
) -> anyhow::Result<Case1> {
    let rep = setup.repeats;
    let mg = build_map_graph(
        map,
        MeshKind::NavMesh {
            steiner_spacing: DEFAULT_STEINER_SPACING,
        },
        &[setup.s],
        &[setup.t],
    )?;
    let (g, nm) = (&mg.graph, mg.navmesh.as_ref().context("a navigation mesh")?);
    let pts = [setup.s, setup.t];
    let (s, t) = (mg.start_nodes[0], mg.goal_nodes[0]);
    let ((orig, state), tp) = timed(rep, || {
        let mut p = Physarum::new(g, *opts)?;
        let r = plan_single(&mut p, s, t)?;
        Ok((r, p))
    })?;
    let (dj, td) = timed(rep, || {
        dijkstra(g, s, t)?.context("S and T are not joined on the mesh")
    })?;
    let map2 = map.with_obstacle(setup.obstacle_1);
    let closed = blocked_edges(g, &map2, false);
    let first_cut = path_cut(g, &orig.nodes, &closed);
    // M: the path node at half its length, or the last node before the obstacle if it cuts
    // the path earlier.
    let mut acc = 0.0;
    let mut mi = orig.nodes.len() - 1;
    for (i, w) in orig.nodes.windows(2).enumerate() {
        acc += g.path_length(w)?;
        if acc >= 0.5 * orig.length {
            mi = i + 1;
            break;
        }
    }
    if let Some(c) = first_cut {
        mi = mi.min(c);
    }
    let m = orig.nodes[mi];
    let reduced = g.without(&closed);
    // Dynamic-middle warm-starts from the original's settled state with the cut edges
    // closed; dynamic-all from the dynamic-middle's (the latest knowledge of the map).
    let mut closed_state = state.clone();
    closed_state.set_open(&closed, false);
    let ctx = Replan {
        g,
        reduced: &reduced,
        closed: &closed,
        t,
        rep,
        opts: *opts,
    };
    let (wm, mid_state, twm, cm, dm, tdm) = ctx.warm_from(&closed_state, m)?;
    let (wa, _, twa, ca, da, tda) = ctx.warm_from(&mid_state, s)?;
    let sm = |nodes: &[usize], map: &GoMap| smoothed(nm, nodes, &pts, map);
    let b = mg.build_s;
    let mut rows = vec![
        row(
            "Physarum",
            "Original",
            orig.length,
            sm(&orig.nodes, map),
            Some((orig.run.iterations, orig.run.iterations)),
            tp,
            b,
            (48.19, 0.66),
        ),
        row(
            "Physarum",
            "Dynamic-middle",
            wm.length,
            sm(&wm.nodes, &map2),
            Some((wm.run.iterations, cm.run.iterations)),
            twm,
            b,
            (98.21, 0.94),
        ),
        row(
            "Physarum",
            "Dynamic-all",
            wa.length,
            sm(&wa.nodes, &map2),
            Some((wa.run.iterations, ca.run.iterations)),
            twa,
            b,
            (91.48, 0.31),
        ),
        row(
            "Dijkstra",
            "Original",
            dj.length,
            sm(&dj.nodes, map),
            None,
            td,
            b,
            (48.19, 0.14),
        ),
        row(
            "Dijkstra",
            "Dynamic-middle",
            dm.length,
            sm(&dm.nodes, &map2),
            None,
            tdm,
            b,
            (98.21, 0.12),
        ),
        row(
            "Dijkstra",
            "Dynamic-all",
            da.length,
            sm(&da.nodes, &map2),
            None,
            tda,
            b,
            (91.48, 0.12),
        ),
    ];
    for (r, run) in rows.iter_mut().zip([&orig.run, &wm.run, &wa.run]) {
        r.converged = Some(run.converged);
    }
    let mp = g.points().unwrap_or_default()[m];
    case_1_figures(fig, g, setup, mp, [&orig.nodes, &wm.nodes, &wa.nodes])?;
    Ok((rows, mp, first_cut.is_some(), closed.len()))
}

/// Figs. 4.20-4.21: S, T, M, the obstacle and the three paths.
fn case_1_figures(
    fig: &mut Figure<'_>,
    g: &Graph,
    setup: &PlanningSetup,
    mp: [f64; 2],
    nodes: [&[usize]; 3],
) -> anyhow::Result<()> {
    let marks = |extra: Option<[f64; 2]>| {
        let mut v = vec![
            Overlay::markers(vec![setup.s], (0, 160, 0), 6, "S"),
            Overlay::markers(vec![setup.t], (200, 0, 0), 6, "T"),
        ];
        if let Some(p) = extra {
            v.push(Overlay::markers(vec![p], (240, 200, 0), 6, "M"));
        }
        v
    };
    fig.draw(
        "fig_4_20a_original_map",
        "Fig. 4.20(a): S and T",
        &marks(None),
    )?;
    let mut o = marks(Some(mp));
    o.push(obstacle_overlay(setup.obstacle_1, "new obstacle"));
    fig.draw(
        "fig_4_20b_dynamic_obstacle",
        "Fig. 4.20(b): a new obstacle, M the middle of the path",
        &o,
    )?;
    let paths: [(&str, &str, &[usize], bool); 3] = [
        (
            "fig_4_21a_shortest_path",
            "Fig. 4.21(a): shortest path (Physarum)",
            nodes[0],
            false,
        ),
        (
            "fig_4_21b_dynamic_middle",
            "Fig. 4.21(b): re-planned from M",
            nodes[1],
            true,
        ),
        (
            "fig_4_21c_dynamic_all",
            "Fig. 4.21(c): re-planned from S",
            nodes[2],
            true,
        ),
    ];
    for (name, title, nodes, obstacle) in paths {
        let mut o = vec![Overlay::path(
            nodes_line(g, nodes),
            categorical_color(0),
            "Physarum path",
        )];
        o.extend(marks(obstacle.then_some(mp)));
        if obstacle {
            o.push(obstacle_overlay(setup.obstacle_1, "new obstacle"));
        }
        fig.draw(name, title, &o)?;
    }
    Ok(())
}

type Case2 = (Vec<PlanRow>, [f64; 2], bool, usize);

fn case_2(
    map: &GoMap,
    setup: &PlanningSetup,
    opts: &PhysarumOptions,
    fig: &mut Figure<'_>,
) -> anyhow::Result<Case2> {
    let rep = setup.repeats;
    let mg = build_map_graph(
        map,
        MeshKind::NavMesh {
            steiner_spacing: DEFAULT_STEINER_SPACING,
        },
        &setup.starts,
        &setup.goals,
    )?;
    let (g, nm) = (&mg.graph, mg.navmesh.as_ref().context("a navigation mesh")?);
    let pts: Vec<[f64; 2]> = setup.starts.iter().chain(&setup.goals).copied().collect();
    let (s, t) = (&mg.start_nodes, &mg.goal_nodes);
    let ((orig, state), tp) = timed(rep, || {
        let mut p = Physarum::new(g, *opts)?;
        let r = plan_multi(&mut p, s, t)?;
        Ok((r, p))
    })?;
    let (greedy, tg) = timed(rep, || {
        Ok(plan_multi_eq430(&mut Physarum::new(g, *opts)?, s, t)?)
    })?;
    let (exact, te) = timed(rep, || Ok(optimal_assignment(g, s, t)?))?;
    let map2 = map.with_obstacle(setup.obstacle_2);
    let closed = blocked_edges(g, &map2, false);
    let cut = orig.paths.iter().any(|p| path_cut(g, p, &closed).is_some());
    let reduced = g.without(&closed);
    let ((warm, _), tw) = timed(rep, || {
        let mut p = state.clone();
        p.set_open(&closed, false);
        p.warm();
        Ok((plan_multi(&mut p, s, t)?, ()))
    })?;
    let mut cold = Physarum::new(g, *opts)?;
    cold.set_open(&closed, false);
    let cold = plan_multi(&mut cold, s, t)?;
    let (exact2, te2) = timed(rep, || Ok(optimal_assignment(&reduced, s, t)?))?;
    let sm = |paths: &[Vec<usize>], map: &GoMap| -> Option<f64> {
        paths.iter().map(|p| smoothed(nm, p, &pts, map)).sum()
    };
    let b = mg.build_s;
    let with_assignment = |mut r: PlanRow, a: &[usize]| {
        r.assignment = Some(a.iter().map(|j| j + 1).collect());
        r
    };
    let exact_paths: Vec<Vec<usize>> = exact.paths.iter().map(|p| p.nodes.clone()).collect();
    let exact2_paths: Vec<Vec<usize>> = exact2.paths.iter().map(|p| p.nodes.clone()).collect();
    let it = |r: &planners::physarum::MultiPlan, c: usize| Some((r.run.iterations, c));
    let mut rows = vec![
        with_assignment(
            row(
                "Physarum",
                "Original",
                orig.total,
                sm(&orig.paths, map),
                it(&orig, orig.run.iterations),
                tp,
                b,
                (134.39, 0.69),
            ),
            &orig.goal_of_start,
        ),
        with_assignment(
            row(
                "Physarum",
                "Dynamic",
                warm.total,
                sm(&warm.paths, &map2),
                it(&warm, cold.run.iterations),
                tw,
                b,
                (173.85, 0.59),
            ),
            &warm.goal_of_start,
        ),
        with_assignment(
            row(
                "Physarum (Eq. 4.30 read-out)",
                "Original",
                greedy.total,
                sm(&greedy.paths, map),
                it(&greedy, greedy.run.iterations),
                tg,
                b,
                (134.39, 0.69),
            ),
            &greedy.goal_of_start,
        ),
        with_assignment(
            row(
                "Dijkstra + Hungarian",
                "Original",
                exact.total,
                sm(&exact_paths, map),
                None,
                te,
                b,
                (134.39, 1.06),
            ),
            &exact.goal_of_start,
        ),
        with_assignment(
            row(
                "Dijkstra + Hungarian",
                "Dynamic",
                exact2.total,
                sm(&exact2_paths, &map2),
                None,
                te2,
                b,
                (173.85, 1.24),
            ),
            &exact2.goal_of_start,
        ),
    ];
    for (r, run) in rows.iter_mut().zip([&orig.run, &warm.run, &greedy.run]) {
        r.converged = Some(run.converged);
    }
    case_2_figures(fig, g, setup, &orig.paths, &warm.paths)?;
    Ok((rows, [exact.total, exact2.total], cut, closed.len()))
}

/// Figs. 4.22-4.23: the endpoints, the obstacle and the vehicles' paths.
fn case_2_figures(
    fig: &mut Figure<'_>,
    g: &Graph,
    setup: &PlanningSetup,
    orig: &[Vec<usize>],
    warm: &[Vec<usize>],
) -> anyhow::Result<()> {
    let marks = || {
        vec![
            Overlay::markers(setup.starts.to_vec(), (0, 160, 0), 6, "starts"),
            Overlay::markers(setup.goals.to_vec(), (200, 0, 0), 6, "goals"),
        ]
    };
    let draw_paths = |paths: &[Vec<usize>]| -> Vec<Overlay> {
        paths
            .iter()
            .enumerate()
            .map(|(k, p)| {
                Overlay::path(
                    nodes_line(g, p),
                    categorical_color(k),
                    format!("vehicle {}", k + 1),
                )
            })
            .collect()
    };
    let mut o = marks();
    fig.draw(
        "fig_4_22a_original_map",
        "Fig. 4.22(a): three starts and goals",
        &o,
    )?;
    o.push(obstacle_overlay(setup.obstacle_2, "new obstacle"));
    fig.draw(
        "fig_4_22b_dynamic_obstacle",
        "Fig. 4.22(b): a new obstacle",
        &o,
    )?;
    let mut a = draw_paths(orig);
    a.extend(marks());
    fig.draw(
        "fig_4_23a_assignment",
        "Fig. 4.23(a): Physarum assignment and paths",
        &a,
    )?;
    let mut d = draw_paths(warm);
    d.extend(marks());
    d.push(obstacle_overlay(setup.obstacle_2, "new obstacle"));
    fig.draw(
        "fig_4_23b_dynamic_assignment",
        "Fig. 4.23(b): after the new obstacle",
        &d,
    )?;
    Ok(())
}

/// The GO/NO-GO raster of a [`mission::smr_maps::GoNoGoMap`] as the values `ormp plan`
/// reads (1 GO, 0 NO-GO, NODATA).
pub fn go_grid(m: &Grid<u8>) -> anyhow::Result<Grid<f64>> {
    let nodata = m.geo().nodata;
    let data = m
        .data()
        .iter()
        .map(|&v| match v {
            reliability::smr::GO => 1.0,
            reliability::smr::NO_GO => 0.0,
            _ => nodata,
        })
        .collect();
    Ok(m.with_data(data)?)
}

/// Why the second half was not run, or its findings.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum PlanningOutcome {
    /// The planning cases and tables.
    Ran(Box<PlanningSummary>),
    /// Not a planning problem on this map (e.g. the as-printed slope reading).
    Skipped {
        /// Why.
        reason: String,
    },
}

/// The second half on the `r_t` map of `go_maps`, the case `case` (already at the map's cell
/// size); skipped with the reason when an endpoint is NO-GO or a start cannot reach a goal.
pub fn planning_stage(
    go_maps: &[mission::smr_maps::GoNoGoMap],
    r_t: f64,
    case: &crate::synth::ch4::Ch4Case,
    repeats: usize,
    dir: &Path,
) -> anyhow::Result<PlanningOutcome> {
    let Some(m) = go_maps.iter().find(|m| (m.r_t - r_t).abs() < 1e-12) else {
        return Ok(PlanningOutcome::Skipped {
            reason: format!("no GO/NO-GO map at R_t = {r_t}"),
        });
    };
    let grid = go_grid(&m.grid)?;
    let r = |o: &crate::synth::ch4::Rect| [o.xmin, o.ymin, o.xmax, o.ymax];
    let setup = PlanningSetup {
        s: case.start,
        t: case.goal,
        obstacle_1: r(&case.new_obstacle),
        starts: case.starts,
        goals: case.goals,
        obstacle_2: r(&case.new_obstacle),
        repeats,
    };
    let map = GoMap::from_grid(&grid)?;
    let all = [setup.s, setup.t]
        .into_iter()
        .chain(setup.starts)
        .chain(setup.goals);
    for p in all {
        if let Some(why) = map.endpoint_problem(p) {
            return Ok(PlanningOutcome::Skipped {
                reason: format!("at R_t = {r_t} an endpoint is not usable: {why}"),
            });
        }
    }
    match run_planning(&grid, &setup, dir) {
        Ok(s) => Ok(PlanningOutcome::Ran(Box::new(s))),
        Err(e)
            if e.downcast_ref::<planners::PlanError>()
                .is_some_and(|p| matches!(p, planners::PlanError::NoPath { .. })) =>
        {
            Ok(PlanningOutcome::Skipped {
                reason: format!("at R_t = {r_t}: {e}"),
            })
        }
        Err(e) => Err(e),
    }
}
