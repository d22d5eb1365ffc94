//! `cargo xtask bench mc-rrtstar`: the planning targets of issue #14 on the Ch. 5 case
//! (Sec. 5.3.3), medians of repeated runs:
//!
//! - MC-RRT* (Alg. 5.1) with 5000 planning samples <= 60 s (the dissertation: 3.37 h);
//! - MC-RRT*-2 (Alg. 5.2) faster than MC-RRT* (the dissertation: 2.5 h);
//! - RRT* and R-RRT* on the same map and settings, for the record.
//!
//! The map, the speed surrogate and DENA-Net are built first by the study's data half
//! (`ch5::run_data`, the full sizes: 5000 planning samples; `--quick`: the quick sizes, 1000
//! samples, one seed), into `target/bench/mc_rrtstar_data/`; the planners then run
//! exactly as in `cargo xtask case-study ch5` ([`crate::ch5::setup`]). A planner's time
//! depends on the tree its seed grows, so the MC planners run with three RRT* seeds (the
//! study's and the next two) and the medians over the seeds are the figures; the first seed
//! runs once more, which must give the same path (and shows the timing noise). Written to
//! `target/bench/mc_rrtstar.json`.

use std::path::Path;

use serde::Serialize;

use crate::ch5::setup::{PLANNERS, Setup};
use crate::ch5::{Ch5Config, run_data};

/// One run.
#[derive(Debug, Serialize)]
pub struct RunBench {
    /// RRT* seed.
    pub seed: u64,
    /// Search time (s).
    pub time_s: f64,
    /// Edges the reliability check drove.
    pub edges_driven: usize,
    /// Milliseconds per driven edge.
    pub ms_per_edge: f64,
    /// Nodes of the tree.
    pub nodes: usize,
    /// Whether the tree reached the goal within the iterations.
    pub found: bool,
    /// Path length (m; `null` without a path).
    pub length: f64,
    /// `MMR_v` and `MMR_a` of the path on the planning samples, driven afresh.
    pub planning_mmr: [f64; 2],
}

/// One planner's figures.
#[derive(Debug, Serialize)]
pub struct PlannerBench {
    /// Planner.
    pub planner: String,
    /// One run per seed.
    pub runs: Vec<RunBench>,
    /// Median time over the seeds (s; a seed whose tree does not reach the goal counts
    /// too, with the time its iterations took).
    pub median_s: f64,
    /// The first seed run again: its time (s).
    pub repeat_s: Option<f64>,
    /// And whether it gave the same path and edge count.
    pub same_on_repeat: Option<bool>,
}

/// The report.
#[derive(Debug, Serialize)]
pub struct RrtBench {
    /// `full` or `quick`.
    pub size: String,
    /// Planning samples.
    pub samples: usize,
    /// RRT* iterations.
    pub iterations: usize,
    /// RRT* seeds of the MC planners (RRT* and R-RRT* run the first only).
    pub seeds: Vec<u64>,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// KL terms of the planning samples' expansions.
    pub kl_terms: Vec<usize>,
    /// Seconds to build the GO/NO-GO map (MC-RRT*-2's and RRT*'s workspace; not in their
    /// times).
    pub gonogo_s: f64,
    /// GO cells and all cells.
    pub go_cells: (usize, usize),
    /// The planners, in Table 5.2's order.
    pub planners: Vec<PlannerBench>,
    /// MC-RRT*'s median within 60 s.
    pub mc_rrtstar_within_60_s: bool,
    /// MC-RRT*-2's median below MC-RRT*'s.
    pub mc_rrtstar_2_faster: bool,
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the benchmark into `dir`.
pub fn run(dir: &Path, quick: bool) -> anyhow::Result<RrtBench> {
    let seed = 2024;
    let (cfg, seeds) = if quick {
        (Ch5Config::quick(seed), vec![seed])
    } else {
        (Ch5Config::full(seed), vec![seed, seed + 1, seed + 2])
    };
    let data = run_data(&cfg, &dir.join("mc_rrtstar_data"))?;
    let setup = Setup::new(&cfg, &data)?;
    let (r_v, r_va) = setup.constraints(&setup.ms)?;
    let mut planners = Vec::new();
    for (k, name) in PLANNERS.iter().enumerate() {
        // The MC planners are the figures; RRT* and R-RRT* run once, for the record.
        let these = if k >= 2 { &seeds[..] } else { &seeds[..1] };
        let mut runs = Vec::new();
        let mut first = None;
        for &s in these {
            let run = setup.plan_seeded(k, &r_v, &r_va, s)?;
            eprintln!(
                "{name} seed {s}: {:.2} s, {} edges, {:.1} m",
                run.time_s, run.edges_driven, run.cost
            );
            let planning_mmr = r_va
                .drive_all(&run.path)
                .map_or([f64::NAN; 2], |st| [st.mmr_v(), st.mmr_a()]);
            runs.push(RunBench {
                seed: s,
                time_s: run.time_s,
                edges_driven: run.edges_driven,
                ms_per_edge: 1e3 * run.time_s / run.edges_driven.max(1) as f64,
                nodes: run.nodes,
                found: run.cost.is_finite(),
                length: run.cost,
                planning_mmr,
            });
            first.get_or_insert(run);
        }
        let (repeat_s, same_on_repeat) = match (&first, k >= 2 && !quick) {
            (Some(f), true) => {
                let again = setup.plan_seeded(k, &r_v, &r_va, seeds[0])?;
                eprintln!("{name} seed {} again: {:.2} s", seeds[0], again.time_s);
                (
                    Some(again.time_s),
                    Some(again.path == f.path && again.edges_driven == f.edges_driven),
                )
            }
            _ => (None, None),
        };
        let times: Vec<f64> = runs.iter().map(|r| r.time_s).collect();
        planners.push(PlannerBench {
            planner: name.to_string(),
            median_s: median(&times),
            runs,
            repeat_s,
            same_on_repeat,
        });
    }
    let (mc, mc2) = (planners[2].median_s, planners[3].median_s);
    let report = RrtBench {
        size: cfg.size.clone(),
        samples: cfg.planning_samples,
        iterations: setup.settings.iterations,
        seeds,
        threads: rayon::current_num_threads(),
        kl_terms: setup.ms.expansion_terms(),
        gonogo_s: setup.gonogo_s,
        go_cells: (setup.gonogo.go_count(), setup.gonogo.mask().len()),
        planners,
        mc_rrtstar_within_60_s: mc <= 60.0,
        mc_rrtstar_2_faster: mc2 < mc,
    };
    std::fs::create_dir_all(dir)?;
    std::fs::write(
        dir.join("mc_rrtstar.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    Ok(report)
}
