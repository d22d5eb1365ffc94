//! The planning half of the Ch. 5 study (Sec. 5.3.3, Table 5.2, Figs. 5.12-5.15): the four
//! planners on the map of [`super::map`], with the surrogates of [`super::speed`] and
//! [`super::accel`], each path's `MMR_v` and `MMR_a` re-estimated on fresh samples.
//!
//! - **RRT\*** plans on the GO/NO-GO map of Eqs. 5.33-5.36 (worst-case slope: the
//!   steepest grade of the sample's heights at the cell, `SMR_v >= R_v`), no reliability
//!   check;
//! - **R-RRT\*** checks `MMR_v >= R_v` (Eq. 5.10) of the path to every new node;
//! - **MC-RRT\*** (Alg. 5.1) checks `MMR_v` and `MMR_a` (Eq. 5.29) on the whole map;
//! - **MC-RRT\*-2** (Alg. 5.2) does the same on the GO/NO-GO map, so an edge into NO-GO is
//!   refused before any reliability is computed.
//!
//! All four use the same iterations, step, goal bias and seed. The reliability planners'
//! samples are map-wide realizations ([`reliability::mmr::MapSamples`], seed = the study
//! seed), so each node keeps every sample's survival and an edge costs its own points. A
//! path meets a target when the Wilson 95 % lower bound of its MMR on the planning samples
//! does (`Reliable::with_lower_bound`): a search that keeps the best of many paths
//! otherwise exploits the planning samples' error (a first run planned MC-RRT*-2 to 0.950
//! on them and measured 0.943 on fresh ones). MC-RRT*'s rewires re-drive no descendant
//! (`with_rewire_cap(Some(0))`: only leaves are rewired), since each re-driven edge costs a
//! NARX recursion of every sample.
//!
//! *Verification.* Each path is driven again on `verification_samples` fresh realizations
//! (another seed; the KL at 99.9 % energy on 0.5 m nodes, as the planning samples) with the
//! same surrogates; the
//! table reports these `MMR_v` and `MMR_a` with Wilson 95 % intervals beside the planning
//! samples' values.

use std::time::Instant;

use anyhow::Context as _;
use planners::rrt::{AccelCheck, NodeReliability, Reliable, SpeedCheck};
use planners::{GoMap, Obstacles, RrtOptions, RrtResult, Unconstrained, rrt_star};
use reliability::mc::Estimate;
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::model::SpeedModel;
use serde::Serialize;
use terrain_field::GeoRef;

use super::Ch5Data;
use super::config::Ch5Config;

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

/// One row of Table 5.2.
#[derive(Debug, Clone, Serialize)]
pub struct PlanRow {
    /// Planner.
    pub planner: String,
    /// Path length (m); infinite when no path was found.
    pub length: f64,
    /// `MMR_v` and `MMR_a` on the planning samples.
    pub planning_mmr: [f64; 2],
    /// `MMR_v` on the verification samples, with its Wilson 95 % interval.
    pub mmr_v: (f64, f64, f64),
    /// `MMR_a` likewise.
    pub mmr_a: (f64, f64, f64),
    /// Planning time (s).
    pub time_s: f64,
    /// Nodes of the tree.
    pub nodes: usize,
    /// Edges the reliability check drove (0 for RRT*).
    pub edges_driven: usize,
    /// The path.
    pub path: Vec<[f64; 2]>,
    /// The path shortcut under the same workspace and constraint
    /// ([`planners::rrt::shortcut`]), its length and verification `MMR_v`, `MMR_a`.
    pub shortcut: Vec<[f64; 2]>,
    /// Length of the shortcut path (m).
    pub shortcut_length: f64,
    /// Its `MMR_v` and `MMR_a` on the verification samples.
    pub shortcut_mmr: [f64; 2],
    /// `(iteration, best cost)` history.
    pub history: Vec<(usize, f64)>,
}

/// What the planning half produced.
#[derive(Debug, Clone, Serialize)]
pub struct Planning {
    /// Its settings.
    pub settings: PlanSettings,
    /// GO cells of the GO/NO-GO map, and all cells.
    pub go_cells: (usize, usize),
    /// Seconds to build the GO/NO-GO map.
    pub gonogo_s: f64,
    /// The rows, in the order RRT*, R-RRT*, MC-RRT*, MC-RRT*-2.
    pub rows: Vec<PlanRow>,
    /// Two-leg paths bent `offset` m south-east of the straight line at its middle:
    /// `(offset, length, MMR_v, MMR_a)` on the verification samples.
    pub corridor: Vec<(f64, f64, f64, f64)>,
    /// Per verification sample, RRT*'s lowest speed and largest `|a|` along its path (Fig.
    /// 5.15; not serialized).
    #[serde(skip)]
    pub rrt_extremes: (Vec<f64>, Vec<f64>),
    /// The GO/NO-GO map (not serialized).
    #[serde(skip)]
    pub gonogo: Option<GoMap>,
}

/// Length of a polyline.
fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The GO/NO-GO map of Eqs. 5.33-5.36: a cell is GO when at least `R_v` of the samples are
/// mobile at its centre on its steepest grade (central differences over `slope_step` along
/// x and y of the sample's heights).
pub fn gonogo_map(
    cfg: &Ch5Config,
    ms: &MapSamples,
    model: &dyn SpeedModel,
    cell: f64,
    n: usize,
) -> anyhow::Result<GoMap> {
    let [x0, y0, x1, y1] = ms.soil_ids().extent();
    let (nc, nr) = (
        ((x1 - x0) / cell).floor() as usize,
        ((y1 - y0) / cell).floor() as usize,
    );
    let n = n.min(ms.samples());
    let h = 0.5 * cfg.slope_step_m;
    let dim = model.dim();
    let mut go = Vec::with_capacity(nc * nr);
    let (mut t, mut v) = (ms.point_terms(), vec![0.0; ms.samples()]);
    let mut read =
        |p: [f64; 2], t: &mut reliability::mmr::PointTerms| -> anyhow::Result<Vec<f64>> {
            ms.load(p, t);
            ms.heights(t, &mut v)?;
            Ok(v[..n].to_vec())
        };
    let mut rows = vec![0.0; n * dim];
    let mut mean = vec![0.0; n];
    for r in 0..nr {
        for c in 0..nc {
            let p = [x0 + (c as f64 + 0.5) * cell, y0 + (r as f64 + 0.5) * cell];
            // The border ring is NO-GO: a grade needs heights on both sides of a point.
            let border = r == 0 || c == 0 || r + 1 == nr || c + 1 == nc;
            let Some(id) = ms.soil_at(p).filter(|_| !border) else {
                go.push(false);
                continue;
            };
            let ex = read([p[0] + h, p[1]], &mut t)?;
            let wx = read([p[0] - h, p[1]], &mut t)?;
            let ny = read([p[0], p[1] + h], &mut t)?;
            let sy = read([p[0], p[1] - h], &mut t)?;
            for s in 0..n {
                let g =
                    ((ex[s] - wx[s]) / cfg.slope_step_m).hypot((ny[s] - sy[s]) / cfg.slope_step_m);
                rows[s * dim] = g.atan().to_degrees();
            }
            ms.load(p, &mut t);
            let mut vals = vec![0.0; ms.samples()];
            for k in 0..dim - 1 {
                ms.soil_values(id, k, &t, &mut vals)?;
                for s in 0..n {
                    rows[s * dim + 1 + k] = vals[s];
                }
            }
            model.predict(&rows, &mut mean, None)?;
            let mobile = mean.iter().filter(|&&m| m >= cfg.v_e).count();
            go.push(mobile as f64 >= cfg.r_v * n as f64);
        }
    }
    let geo = GeoRef {
        xll: x0,
        yll: y0,
        cellsize: cell,
        nodata: -9999.0,
    };
    Ok(GoMap::from_mask(nc, nr, geo, go)?)
}

/// The MMR of a state with its Wilson interval, `(value, low, high)`.
fn mmr_ci(survivors: usize, n: usize) -> (f64, f64, f64) {
    let e = Estimate::from_counts((n - survivors) as u64, n as u64);
    (survivors as f64 / n as f64, 1.0 - e.ci95.1, 1.0 - e.ci95.0)
}

/// Runs the four planners and verifies their paths.
pub fn run_planning(cfg: &Ch5Config, data: &Ch5Data) -> anyhow::Result<Planning> {
    let set = PlanSettings::for_config(cfg);
    let map = &data.map;
    let sp = crate::ch4::output::spinner("ch5: planning samples");
    let ms = map.map_samples(cfg, cfg.planning_samples, cfg.seed)?;
    sp.finish_and_clear();
    let speed_model = &data.speed.model;
    let accel_model = data
        .accel
        .model(narx_ensemble::Method::DenaNet)
        .context("the DENA-Net acceleration model")?;
    let t = Instant::now();
    let sp = crate::ch4::output::spinner("ch5: GO/NO-GO map (Eqs. 5.33-5.36)");
    let gonogo = gonogo_map(cfg, &ms, speed_model, set.gonogo_cell, set.gonogo_samples)?;
    sp.finish_and_clear();
    let gonogo_s = t.elapsed().as_secs_f64();
    let [x0, y0, x1, y1] = map.soil_ids.extent();
    let open = Obstacles::new([x0 + 1.0, y0 + 1.0, x1 - 1.0, y1 - 1.0], vec![], vec![])?;
    let opts = RrtOptions {
        iterations: set.iterations,
        range: set.range,
        goal_bias: set.goal_bias,
        seed: cfg.seed,
        ..RrtOptions::default()
    };
    let speed = || SpeedCheck {
        model: speed_model,
        threshold: cfg.v_e,
        target: cfg.r_v,
        spacing: set.speed_spacing,
        slope_step: cfg.slope_step_m,
    };
    let accel = || AccelCheck {
        model: accel_model,
        threshold: cfg.a_th,
        target: cfg.r_a,
        ds: cfg.ds,
        input: data.accel.input,
    };
    let r_v = Reliable::new(&ms, Some(speed()), None)?.with_lower_bound(true);
    let r_va = Reliable::new(&ms, Some(speed()), Some(accel()))?
        .with_rewire_cap(Some(0))
        .with_lower_bound(true);
    // The verification samples: a fresh seed, a finer expansion.
    let sp = crate::ch4::output::spinner("ch5: verification samples");
    let fresh = MapSamples::new(
        &map.table(),
        Some(&map.height_mean),
        &map.soil_ids,
        &MapSamplesOptions {
            n: cfg.verification_samples,
            seed: cfg.seed ^ 0x5eed_f00d,
            energy: 0.999,
            node_spacing: 0.5,
        },
    )?;
    sp.finish_and_clear();
    let verify = Reliable::new(&fresh, Some(speed()), Some(accel()))?;
    // Context for the table: two-leg paths bent south-east of the straight line.
    let corridor = [0.0, 20.0, 40.0, 60.0, 80.0]
        .iter()
        .filter_map(|&off| {
            let c = [
                0.5 * (map.start[0] + map.goal[0]) + off / 2f64.sqrt(),
                0.5 * (map.start[1] + map.goal[1]) - off / 2f64.sqrt(),
            ];
            let path = [map.start, c, map.goal];
            let st = verify.drive_all(&path)?;
            let len = (c[0] - map.start[0]).hypot(c[1] - map.start[1])
                + (map.goal[0] - c[0]).hypot(map.goal[1] - c[1]);
            Some((off, len, st.mmr_v(), st.mmr_a()))
        })
        .collect();
    let mut rows = Vec::new();
    let names = ["RRT*", "R-RRT*", "MC-RRT*", "MC-RRT*-2"];
    for (k, name) in names.iter().enumerate() {
        let pb = crate::ch4::output::spinner(&format!("ch5: {name}"));
        let t = Instant::now();
        let before = r_v.edges_driven() + r_va.edges_driven();
        let (path, cost, nodes, history) = match k {
            0 => summarize(rrt_star(
                &gonogo,
                &Unconstrained,
                map.start,
                map.goal,
                &opts,
            )?),
            1 => summarize(rrt_star(&open, &r_v, map.start, map.goal, &opts)?),
            2 => summarize(rrt_star(&open, &r_va, map.start, map.goal, &opts)?),
            _ => summarize(rrt_star(&gonogo, &r_va, map.start, map.goal, &opts)?),
        };
        let time_s = t.elapsed().as_secs_f64();
        let edges_driven = r_v.edges_driven() + r_va.edges_driven() - before;
        // The path shortcut under the planner's own workspace and constraint.
        let short = match k {
            0 => planners::rrt::shortcut(&gonogo, &Unconstrained, &path).0,
            1 => planners::rrt::shortcut(&open, &r_v, &path).0,
            2 => planners::rrt::shortcut(&open, &r_va, &path).0,
            _ => planners::rrt::shortcut(&gonogo, &r_va, &path).0,
        };
        let short_v = verify.drive_all(&short);
        pb.finish_and_clear();
        for c in [&r_v, &r_va] {
            if let Some(e) = c.take_error() {
                anyhow::bail!("{name}: a model failed while planning: {e}");
            }
        }
        // Driven afresh on the planning samples with both checks (not read from the tree).
        let planned: Option<NodeReliability> = r_va.drive_all(&path);
        let planning_mmr = planned.map_or([f64::NAN; 2], |s| [s.mmr_v(), s.mmr_a()]);
        let v = verify.drive_all(&path);
        let nan = (f64::NAN, f64::NAN, f64::NAN);
        let (mmr_v, mmr_a) = v.map_or((nan, nan), |s| {
            (mmr_ci(s.survivors_v, s.n), mmr_ci(s.survivors_a, s.n))
        });
        rows.push(PlanRow {
            planner: name.to_string(),
            length: cost,
            planning_mmr,
            mmr_v,
            mmr_a,
            time_s,
            nodes,
            edges_driven,
            shortcut_length: polyline_length(&short),
            shortcut_mmr: short_v.map_or([f64::NAN; 2], |s| [s.mmr_v(), s.mmr_a()]),
            shortcut: short,
            path,
            history,
        });
    }
    let rrt_extremes = match rows.first() {
        Some(r) if r.path.len() >= 2 => {
            super::fig515::extremes(cfg, data, &fresh, &r.path, set.speed_spacing)?
        }
        _ => (Vec::new(), Vec::new()),
    };
    Ok(Planning {
        rrt_extremes,
        settings: set,
        go_cells: (gonogo.go_count(), gonogo.mask().len()),
        gonogo_s,
        rows,
        corridor,
        gonogo: Some(gonogo),
    })
}

type Summary = (Vec<[f64; 2]>, f64, usize, Vec<(usize, f64)>);

/// The path, cost, nodes and history of a run.
fn summarize<S>(r: RrtResult<S>) -> Summary {
    (r.path, r.cost, r.nodes, r.best_cost_history)
}

/// The dissertation's Table 5.2: length (m), `MMR_v`, `MMR_a`, time (h).
pub const DISSERTATION_TABLE_5_2: [(&str, f64, f64, f64, f64); 4] = [
    ("RRT*", 146.56, 0.84, 0.0, 0.15),
    ("R-RRT*", 225.24, 0.96, 0.58, 1.12),
    ("MC-RRT*", 246.71, 0.99, 0.98, 3.37),
    ("MC-RRT*-2", 248.31, 0.99, 0.97, 2.5),
];

/// Table 5.2 as text, ours beside the dissertation's.
pub fn table_text(p: &Planning) -> String {
    let mut s = String::from(
        "Table 5.2 (ours: MMR on fresh verification samples with 95 % Wilson intervals; \
         dissertation in brackets)\n",
    );
    s.push_str(&format!(
        "{:<10} {:>16} {:>26} {:>26} {:>16} {:>7}\n",
        "method", "length m", "MMR_v", "MMR_a", "time", "nodes"
    ));
    for (r, d) in p.rows.iter().zip(DISSERTATION_TABLE_5_2) {
        s.push_str(&format!(
            "{:<10} {:>7.2} [{:>6.2}] {:>6.4} ({:.3}-{:.3}) [{:.2}] {:>6.4} ({:.3}-{:.3}) [{:.2}] {:>7.2} s [{} h] {:>7}\n",
            r.planner, r.length, d.1, r.mmr_v.0, r.mmr_v.1, r.mmr_v.2, d.2, r.mmr_a.0, r.mmr_a.1,
            r.mmr_a.2, d.3, r.time_s, d.4, r.nodes
        ));
    }
    s.push_str(&format!(
        "settings: {} iterations, step {} m, goal bias {}, speed checks every <= {} m, \
         GO/NO-GO cells {} m ({} of {} GO, {:.1} s); edges driven: {}\n",
        p.settings.iterations,
        p.settings.range,
        p.settings.goal_bias,
        p.settings.speed_spacing,
        p.settings.gonogo_cell,
        p.go_cells.0,
        p.go_cells.1,
        p.gonogo_s,
        p.rows
            .iter()
            .map(|r| format!("{} {}", r.planner, r.edges_driven))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    s.push_str("after shortcutting (same workspace and constraint; fresh-sample MMR):\n");
    for r in &p.rows {
        s.push_str(&format!(
            "  {:<10} {:>7.2} m ({} vertices), MMR_v {:.4}, MMR_a {:.4}\n",
            r.planner,
            r.shortcut_length,
            r.shortcut.len(),
            r.shortcut_mmr[0],
            r.shortcut_mmr[1]
        ));
    }
    s.push_str("two-leg paths bent south-east of the straight line (verification samples):\n");
    for (off, len, v, a) in &p.corridor {
        s.push_str(&format!(
            "  offset {off:>4.0} m: length {len:6.1} m, MMR_v {v:.4}, MMR_a {a:.4}\n"
        ));
    }
    s
}

/// Fig. 5.12: the four paths on the mean height, with the GO/NO-GO map's NO-GO cells.
pub fn draw_fig_5_12(
    data: &Ch5Data,
    p: &Planning,
    dir: &std::path::Path,
) -> anyhow::Result<String> {
    use ormp_viz::{LegendKind, Overlay, categorical_color};
    let h = &data.map.height_mean;
    let mut overlays = Vec::new();
    if let Some(g) = &p.gonogo {
        let cs = g.geo().cellsize;
        let mut pts = Vec::new();
        for r in 0..g.nrows() {
            for c in 0..g.ncols() {
                if !g.mask()[r * g.ncols() + c] {
                    pts.push(g.cell_center(c, r));
                }
            }
        }
        let mut o = Overlay::markers(pts, (120, 120, 120), 1, "NO-GO (Eq. 5.35)");
        o.marker = (cs / h.cellsize() / 4.0).clamp(1.0, 3.0) as u32;
        overlays.push(o);
    }
    for (k, r) in p.rows.iter().enumerate() {
        if !r.path.is_empty() {
            let mut o = Overlay::path(
                r.path.clone(),
                categorical_color(k),
                format!("{} ({:.0} m)", r.planner, r.length),
            );
            o.width = 3;
            overlays.push(o);
        }
    }
    overlays.push(super::figures::endpoints(data.map.start, data.map.goal));
    let name = "fig_5_12_paths.png";
    super::figures::raster(
        h,
        "Paths of the four planners on the mean height (cf. Fig. 5.12)",
        "height (m)",
        LegendKind::Continuous {
            min: None,
            max: None,
        },
        &overlays,
        &dir.join(name),
    )?;
    Ok(name.to_string())
}

/// Writes `table_5_2.csv` and the paths; returns the text for the summary.
pub fn write_planning(
    p: &Planning,
    dir: &std::path::Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_path(dir.join("table_5_2.csv"))?;
    w.write_record([
        "method",
        "length_m",
        "mmr_v",
        "mmr_v_lo",
        "mmr_v_hi",
        "mmr_a",
        "mmr_a_lo",
        "mmr_a_hi",
        "planning_mmr_v",
        "planning_mmr_a",
        "time_s",
        "nodes",
    ])?;
    for r in &p.rows {
        w.write_record([
            r.planner.clone(),
            format!("{:.3}", r.length),
            format!("{:.5}", r.mmr_v.0),
            format!("{:.5}", r.mmr_v.1),
            format!("{:.5}", r.mmr_v.2),
            format!("{:.5}", r.mmr_a.0),
            format!("{:.5}", r.mmr_a.1),
            format!("{:.5}", r.mmr_a.2),
            format!("{:.5}", r.planning_mmr[0]),
            format!("{:.5}", r.planning_mmr[1]),
            format!("{:.3}", r.time_s),
            r.nodes.to_string(),
        ])?;
    }
    w.flush()?;
    outputs.push("table_5_2.csv".into());
    for r in &p.rows {
        let name = format!("path_{}.csv", r.planner.to_lowercase().replace('*', "star"));
        let mut w = csv::Writer::from_path(dir.join(&name))?;
        w.write_record(["x", "y"])?;
        for q in &r.path {
            w.write_record([q[0].to_string(), q[1].to_string()])?;
        }
        w.flush()?;
        outputs.push(name);
    }
    Ok(table_text(p))
}
