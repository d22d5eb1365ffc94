//! The human-readable summary of the `ch4` study.

use super::config::{Ch4Config, DISSERTATION_ITERATIONS};
use super::output::Combo;
use super::report::Ch4Summary;

pub(crate) fn human_summary(cfg: &Ch4Config, s: &Ch4Summary, combos: &[Combo]) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let a = &s.akmcs_u;
    let opt = |v: Option<usize>| v.map_or("never".to_string(), |c| format!("{c} calls"));
    let _ = writeln!(o, "== ch4 case study (seed {}) ==", cfg.seed);
    let _ = writeln!(o, "slope reading: {}", s.slope_reading.note);
    let _ = writeln!(
        o,
        "inputs: GP in [{}] (scales {:?}); n in [0.8, {}] (Table 4.2: 2.0; widened for Table 4.3's n = 1.8-2.8)",
        s.decisions.inputs.join(", "),
        s.decisions.gp_scales,
        cfg.n_upper
    );
    let _ = writeln!(
        o,
        "limit state: g = V - {} m/s, HMMWV quasi-static; population {}, initial LHS {}",
        cfg.threshold, cfg.population, cfg.initial
    );
    let _ = writeln!(
        o,
        "AK-MCS (U): {} calls ({} added points, stop {:?}); first min U >= {}: {}; dissertation: {} iterations",
        a.calls,
        a.added_points,
        a.stop,
        cfg.u_stop,
        opt(a.first_calls_with_min_u_at_stop),
        DISSERTATION_ITERATIONS
    );
    let _ = writeln!(
        o,
        "Pf true (simulator over the population): {:.6} (COV {:.4})",
        s.pf_true.pf, s.pf_true.cov
    );
    for m in &s.methods {
        let _ = writeln!(
            o,
            "  {:<22} calls {:>5}  Pf {:.6}  rel. error {:.4}",
            m.method, m.calls, m.pf, m.rel_error
        );
    }
    let gp = &a.gp;
    let lengths: Vec<String> = gp
        .length_scales_gp_units
        .iter()
        .map(|(k, v)| format!("{k} {v:.3}"))
        .collect();
    let _ = writeln!(
        o,
        "GP: {:?} on {} points; length scales {}; process variance {:.4}; noise ratio {:.3e}; trend {:?}",
        gp.kernel,
        gp.n_train,
        lengths.join(", "),
        gp.process_variance,
        gp.noise_ratio,
        gp.trend
    );
    let _ = writeln!(
        o,
        "SMR: {} ID combinations; max |SMR_gp - SMR_sim| = {:.4} (n_mcs {} / {})",
        combos.len(),
        s.smr.max_abs_diff_gp_vs_sim,
        cfg.smr_n_mcs,
        cfg.sim_n_mcs
    );
    for c in combos.iter().filter(|c| {
        c.gp.smr > 0.0 || c.gp_stage1 > 0.0 || c.sim.smr > 0.0 || c.gp_predictive > 0.01
    }) {
        let _ = writeln!(
            o,
            "  slope {} soil {} ({} cells): SMR gp {:.3} (first stage {:.3}, predictive {:.3}) sim {:.3} [{:.3}, {:.3}]; V(mean) gp {:.2} sim {:.2}",
            c.slope_id,
            c.soil_id,
            c.cells,
            c.gp.smr,
            c.gp_stage1,
            c.gp_predictive,
            c.sim.smr,
            c.sim.ci95.0,
            c.sim.ci95.1,
            c.gp.speed_at_mean,
            c.sim.speed_at_mean
        );
    }
    let r = &s.map_refinement;
    let _ = writeln!(
        o,
        "map refinement: AK-MCS on {} map samples ({} per ID combination) from the first stage's design: +{} calls, stop {:?}, final min U {:.3}; Pf on those samples: surrogate {:.5}, simulator {:.5}; max |SMR_gp - SMR_sim| first stage {:.4}, refined {:.4}",
        r.population,
        r.samples_per_combination,
        r.added_calls,
        r.stop,
        r.final_min_u.unwrap_or(f64::NAN),
        r.pf_map_population_surrogate,
        r.pf_map_population_simulator,
        s.smr.max_abs_diff_stage1_gp_vs_sim,
        s.smr.max_abs_diff_gp_vs_sim,
    );
    let go: Vec<String> = s
        .go_cells
        .iter()
        .map(|g| format!("R_t {}: {}", g.r_t, g.go_cells))
        .collect();
    let _ = writeln!(o, "GO cells of {}: {}", s.cells, go.join(", "));
    for b in &s.smr_by_slope_id {
        let _ = writeln!(
            o,
            "  slope ID {} ({:.1} deg, {} cells, {} soils): SMR gp {:.3}-{:.3}, sim {:.3}-{:.3}",
            b.slope_id,
            b.mean_deg,
            b.cells,
            b.soils,
            b.smr_gp.0,
            b.smr_gp.1,
            b.smr_sim.0,
            b.smr_sim.1
        );
    }
    write_case(&mut o, s);
    let _ = writeln!(o, "finding: {}", s.finding);
    let t = &s.timings;
    let _ = writeln!(
        o,
        "timings (s): setup {:.1}, AK-MCS U {:.1}, true Pf {:.1}, variance {:.1}, global {:.1}, refine {:.1}, SMR gp {:.1}, SMR sim {:.1}, total {:.1}",
        t.setup_s,
        t.akmcs_u_s,
        t.true_pf_s,
        t.variance_s,
        t.global_s,
        t.refine_s,
        t.smr_gp_s,
        t.smr_sim_s,
        t.total_s
    );
    o
}

/// The planning case and its checks, one line per target.
fn write_case(o: &mut String, s: &Ch4Summary) {
    use std::fmt::Write as _;
    let c = &s.planning_case.case;
    let r = &c.new_obstacle;
    let _ = writeln!(
        o,
        "planning case (m): S {:?}, T {:?}; starts {:?}; goals {:?}; new obstacle x {}-{}, y {}-{}",
        c.start, c.goal, c.starts, c.goals, r.xmin, r.xmax, r.ymin, r.ymax
    );
    let len = |l: Option<f64>| l.map_or("none".to_string(), |l| format!("{l:.1}"));
    for k in &s.planning_case.checks {
        let _ = writeln!(
            o,
            "  R_t {}: GO {:.1} %; endpoints not GO {:?}; S-T segment {} of {} cells NO-GO; S-T connected {} (with the obstacle {}, which closes {} GO cells); shortest S-T grid path {} m, with the obstacle {} m (cut: {}); all start-goal pairs connected {} (with the obstacle {}); a planning problem: {}",
            k.r_t,
            100.0 * k.go_share,
            k.endpoints_not_go,
            k.straight_line_no_go_cells,
            k.straight_line_cells,
            k.start_goal_connected,
            k.start_goal_connected_with_obstacle,
            k.obstacle_closes_go_cells,
            len(k.grid_path_length),
            len(k.grid_path_length_with_obstacle),
            k.obstacle_cuts_shortest_path,
            k.multi_connected.iter().flatten().all(|v| *v),
            k.multi_connected_with_obstacle.iter().flatten().all(|v| *v),
            k.is_planning_problem()
        );
    }
}

/// The output directory's README: what is here, the slope reading and the other one.
pub(crate) fn readme(cfg: &Ch4Config, s: &Ch4Summary) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(o, "# Ch. 4 case study (seed {})\n", cfg.seed);
    let _ = writeln!(
        o,
        "AK-MCS speed surrogate of the HMMWV (Fig. 4.16), SMR maps (Fig. 4.17) and GO/NO-GO \
         maps (Fig. 4.18) of the 60 x 60 ID maps (`ch4_slope_ids.asc`, `ch4_soil_ids.asc`; \
         ours: the dissertation's Fig. 4.14 is drawn by hand) with Table 4.3.\n"
    );
    let _ = writeln!(o, "**Slope reading.** {}\n", s.slope_reading.note);
    let _ = writeln!(o, "| slope ID | Table 4.3 | as read (deg) |\n|---|---|---|");
    for m in &s.slope_reading.means {
        let _ = writeln!(o, "| {} | {} | {:.1} |", m.slope_id, m.printed, m.degrees);
    }
    let go: Vec<String> = s
        .go_cells
        .iter()
        .map(|g| {
            format!(
                "{:.1} % at R_t = {}",
                100.0 * g.go_cells as f64 / s.cells as f64,
                g.r_t
            )
        })
        .collect();
    let _ = writeln!(o, "\nGO share: {}.\n", go.join(", "));
    let r = &s.planning_case.case.new_obstacle;
    let _ = writeln!(
        o,
        "**Planning case** (world coordinates in m, origin at the lower-left corner; \
         `summary.json` -> `planning_case`, `xtask::synth::CH4_CASE`): S {:?}, T {:?}, \
         starts {:?}, goals {:?}, new obstacle x {}-{}, y {}-{}.\n",
        s.planning_case.case.start,
        s.planning_case.case.goal,
        s.planning_case.case.starts,
        s.planning_case.case.goals,
        r.xmin,
        r.xmax,
        r.ymin,
        r.ymax
    );
    let _ = writeln!(o, "**Finding.** {}", s.finding);
    o
}
