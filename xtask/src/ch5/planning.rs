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

use planners::GoMap;
use planners::rrt::{NodeReliability, Reliable};
use reliability::mc::Estimate;
use reliability::mmr::{MapSamples, MapSamplesOptions};
use serde::Serialize;

use super::Ch5Data;
use super::config::Ch5Config;
use super::setup::Setup;
pub use super::setup::{PLANNERS, PlanSettings, gonogo_map};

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

/// The MMR of a state with its Wilson interval, `(value, low, high)`.
fn mmr_ci(survivors: usize, n: usize) -> (f64, f64, f64) {
    let e = Estimate::from_counts((n - survivors) as u64, n as u64);
    (survivors as f64 / n as f64, 1.0 - e.ci95.1, 1.0 - e.ci95.0)
}

/// Runs the four planners and verifies their paths.
pub fn run_planning(cfg: &Ch5Config, data: &Ch5Data) -> anyhow::Result<Planning> {
    let setup = Setup::new(cfg, data)?;
    let map = &data.map;
    let (r_v, r_va) = setup.constraints(&setup.ms)?;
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
    let verify = Reliable::new(&fresh, Some(setup.speed()), Some(setup.accel()?))?;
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
    for (k, name) in PLANNERS.iter().enumerate() {
        let pb = crate::ch4::output::spinner(&format!("ch5: {name}"));
        let run = setup.plan(k, &r_v, &r_va)?;
        // The path shortcut under the planner's own workspace and constraint.
        let short = setup.shortcut(k, &r_v, &r_va, &run.path);
        let short_v = verify.drive_all(&short);
        pb.finish_and_clear();
        // Driven afresh on the planning samples with both checks (not read from the tree).
        let planned: Option<NodeReliability> = r_va.drive_all(&run.path);
        let planning_mmr = planned.map_or([f64::NAN; 2], |s| [s.mmr_v(), s.mmr_a()]);
        let v = verify.drive_all(&run.path);
        let nan = (f64::NAN, f64::NAN, f64::NAN);
        let (mmr_v, mmr_a) = v.map_or((nan, nan), |s| {
            (mmr_ci(s.survivors_v, s.n), mmr_ci(s.survivors_a, s.n))
        });
        rows.push(PlanRow {
            planner: name.to_string(),
            length: run.cost,
            planning_mmr,
            mmr_v,
            mmr_a,
            time_s: run.time_s,
            nodes: run.nodes,
            edges_driven: run.edges_driven,
            shortcut_length: polyline_length(&short),
            shortcut_mmr: short_v.map_or([f64::NAN; 2], |s| [s.mmr_v(), s.mmr_a()]),
            shortcut: short,
            path: run.path,
            history: run.history,
        });
    }
    let rrt_extremes = match rows.first() {
        Some(r) if r.path.len() >= 2 => {
            super::fig515::extremes(cfg, data, &fresh, &r.path, setup.settings.speed_spacing)?
        }
        _ => (Vec::new(), Vec::new()),
    };
    Ok(Planning {
        rrt_extremes,
        go_cells: (setup.gonogo.go_count(), setup.gonogo.mask().len()),
        gonogo_s: setup.gonogo_s,
        settings: setup.settings,
        rows,
        corridor,
        gonogo: Some(setup.gonogo),
    })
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
