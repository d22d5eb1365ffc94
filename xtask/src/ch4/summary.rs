//! The human-readable summary of the `ch4` study.

use super::config::{Ch4Config, DISSERTATION_ITERATIONS};
use super::output::Combo;

pub(crate) fn human_summary(cfg: &Ch4Config, s: &serde_json::Value, combos: &[Combo]) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let a = &s["akmcs_u"];
    let _ = writeln!(o, "== ch4 case study (seed {}) ==", cfg.seed);
    let _ = writeln!(
        o,
        "inputs: GP in [slope, log10 k_phi, log10 k_c, n, c, phi, K]; n in [0.8, {}] (Table 4.2: 2.0; widened for Table 4.3's n = 1.8-2.8)",
        cfg.n_upper
    );
    let _ = writeln!(
        o,
        "limit state: g = V - {} m/s, HMMWV quasi-static; population {}, initial LHS {}",
        cfg.threshold, cfg.population, cfg.initial
    );
    let _ = writeln!(
        o,
        "AK-MCS (U): {} calls ({} added points, stop {}); first min U >= {} at {} calls; dissertation: {} iterations",
        a["calls"],
        a["added_points"],
        a["stop"].as_str().unwrap_or("?"),
        cfg.u_stop,
        a["first_calls_with_min_u_at_stop"],
        DISSERTATION_ITERATIONS
    );
    let t = &s["pf_true"];
    let _ = writeln!(
        o,
        "Pf true (simulator over the population): {:.6} (COV {:.4})",
        t["pf"].as_f64().unwrap_or(f64::NAN),
        t["cov"].as_f64().unwrap_or(f64::NAN)
    );
    if let Some(ms) = s["methods"].as_array() {
        for m in ms {
            let _ = writeln!(
                o,
                "  {:<22} calls {:>5}  Pf {:.6}  rel. error {:.4}",
                m["method"].as_str().unwrap_or("?"),
                m["calls"],
                m["pf"].as_f64().unwrap_or(f64::NAN),
                m["rel_error"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    let gp = &a["gp"];
    let _ = writeln!(
        o,
        "GP: {} on {} points; length scales {}; process variance {:.4}; noise ratio {:.3e}; trend {}",
        gp["kernel"].as_str().unwrap_or("?"),
        gp["n_train"],
        gp["length_scales_gp_units"],
        gp["process_variance"].as_f64().unwrap_or(f64::NAN),
        gp["noise_ratio"].as_f64().unwrap_or(f64::NAN),
        gp["trend"]
    );
    let _ = writeln!(
        o,
        "SMR: {} ID combinations; max |SMR_gp - SMR_sim| = {:.4} (n_mcs {} / {})",
        combos.len(),
        s["smr"]["max_abs_diff_gp_vs_sim"]
            .as_f64()
            .unwrap_or(f64::NAN),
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
    let r = &s["map_refinement"];
    let _ = writeln!(
        o,
        "map refinement: AK-MCS on {} map samples ({} per ID combination) from the first stage's design: +{} calls, stop {}, final min U {}; Pf on those samples: surrogate {:.5}, simulator {:.5}; max |SMR_gp - SMR_sim| first stage {:.4}, refined {:.4}",
        r["population"],
        r["samples_per_combination"],
        r["added_calls"],
        r["stop"].as_str().unwrap_or("?"),
        r["final_min_u"],
        r["pf_map_population_surrogate"]
            .as_f64()
            .unwrap_or(f64::NAN),
        r["pf_map_population_simulator"]
            .as_f64()
            .unwrap_or(f64::NAN),
        s["smr"]["max_abs_diff_stage1_gp_vs_sim"]
            .as_f64()
            .unwrap_or(f64::NAN),
        s["smr"]["max_abs_diff_gp_vs_sim"]
            .as_f64()
            .unwrap_or(f64::NAN),
    );
    let _ = writeln!(o, "GO cells of {}: {}", s["cells"], s["go_cells"]);
    let _ = writeln!(o, "finding: {}", s["finding"].as_str().unwrap_or(""));
    let _ = writeln!(o, "timings (s): {}", s["timings"]);
    o
}
