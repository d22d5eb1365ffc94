//! The text and CSV of the Ch. 4 planning half: Tables 4.4-4.5 beside the dissertation's
//! numbers.

use std::path::Path;

use anyhow::Context as _;

use super::planning::{PlanRow, PlanningOutcome, PlanningSummary};

pub(crate) fn write_table(path: &Path, rows: &[PlanRow]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record([
        "method",
        "situation",
        "length",
        "smoothed_length",
        "iterations",
        "cold_iterations",
        "time_s",
        "build_s",
        "assignment",
        "paper_length",
        "paper_time_s",
    ])?;
    for r in rows {
        let opt = |v: Option<usize>| v.map_or(String::new(), |x| x.to_string());
        w.write_record([
            r.method.clone(),
            r.situation.clone(),
            format!("{:.3}", r.length),
            format!("{:.3}", r.smoothed_length),
            opt(r.iterations),
            opt(r.cold_iterations),
            format!("{:.6}", r.time_s),
            format!("{:.6}", r.build_s),
            r.assignment
                .as_ref()
                .map_or(String::new(), |a| format!("{a:?}")),
            format!("{}", r.paper_length),
            format!("{}", r.paper_time_s),
        ])?;
    }
    w.flush()?;
    Ok(())
}

fn star(settled: Option<bool>) -> &'static str {
    if settled == Some(false) { "*" } else { "" }
}

/// The two tables as text, ours beside the dissertation's.
pub fn tables_text(s: &PlanningSummary) -> String {
    let mut t = String::new();
    let line = |t: &mut String, r: &PlanRow| {
        t.push_str(&format!(
            "  {:<30} {:<15} {:>9.2} {:>9.2} {:>11} {:>9.4} {:>8.4} | {:>7.2} {:>5.2}\n",
            r.method,
            r.situation,
            r.length,
            r.smoothed_length,
            match (r.iterations, r.cold_iterations, r.converged) {
                (Some(w), Some(c), s) if w != c => format!("{w}{} ({c})", star(s)),
                (Some(w), _, s) => format!("{w}{}", star(s)),
                _ => "-".into(),
            },
            r.time_s,
            r.build_s,
            r.paper_length,
            r.paper_time_s
        ));
    };
    let head = "  method                         situation          length  smoothed  iter (cold)    time s  build s |   paper  time\n";
    t.push_str(&format!(
        "Navigation mesh: {} triangles, network {} nodes / {} edges, built in {:.4} s\n",
        s.mesh.triangles, s.mesh.nodes, s.mesh.edges, s.mesh.build_s
    ));
    t.push_str("Table 4.4 (single vehicle; lengths in m on the network; times are medians)\n");
    t.push_str(head);
    for r in &s.table_4_4 {
        line(&mut t, r);
    }
    t.push_str("Table 4.5 (three vehicles; overall length)\n");
    t.push_str(head);
    for r in &s.table_4_5 {
        line(&mut t, r);
    }
    t
}

/// The planning part of the study's text summary.
pub fn outcome_text(o: Option<&PlanningOutcome>) -> String {
    match o {
        None => "planning: not run\n".into(),
        Some(PlanningOutcome::Skipped { reason }) => {
            format!("planning (second half) not run: {reason}\n")
        }
        Some(PlanningOutcome::Ran(s)) => {
            let mut t = String::from("== planning on the R_t = 0.9 map (second half) ==\n");
            t.push_str(&format!(
                "M = ({:.1}, {:.1}); the new obstacle closes {} network edges (Case 1, cuts the \
                 first path: {}) and {} (Case 2, cuts a first path: {}); Hungarian optimum of \
                 Case 2: {:.2} m, {:.2} m with the obstacle\n",
                s.m[0],
                s.m[1],
                s.closed_edges[0],
                s.obstacle_cuts_path[0],
                s.closed_edges[1],
                s.obstacle_cuts_path[1],
                s.hungarian_optimum[0],
                s.hungarian_optimum[1]
            ));
            t.push_str(&tables_text(s));
            t.push_str(
                "(lengths on the centre/midpoint network, which Physarum and Dijkstra solve; \
                 'smoothed' is the funnel-shortened path in the same channel, NaN where it would \
                 cross the new obstacle; iterations of a warm start with the cold start's in \
                 brackets, * where the conductivities had not settled at the iteration limit \
                 (two routes of nearly equal length separate slowly); the dissertation's map is drawn by hand, so its lengths are for \
                 scale only)\n",
            );
            t
        }
    }
}
