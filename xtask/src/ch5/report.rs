//! The `ch5` study's record: `summary.json` ([`DataSummary`]), the human-readable
//! `summary.txt`, `README.md` and `manifest.json`. The planning half appends its own section
//! through [`write_reports`]'s `extra` text and the summary's `planning` field.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::Timings;
use super::accel::AccelSummary;
use super::config::Ch5Config;
use super::map::MapSummary;
use super::speed::SpeedSummary;

/// The planning half's settings, recorded until it exists.
#[derive(Debug, Clone, Serialize)]
pub struct PlanningSettings {
    /// `v_e` (m/s).
    pub v_e: f64,
    /// `a_th` (m/s^2).
    pub a_th: f64,
    /// `R_v`.
    pub r_v: f64,
    /// `R_a`.
    pub r_a: f64,
    /// Monte Carlo samples of the planners' MMR.
    pub samples: usize,
    /// Monte Carlo samples of the verification.
    pub verification_samples: usize,
}

/// `summary.json` of the data half.
#[derive(Debug, Clone, Serialize)]
pub struct DataSummary {
    /// `ch5`.
    pub study: String,
    /// `full`, `quick` or `tiny`.
    pub size: String,
    /// The seed.
    pub seed: u64,
    /// Output directory.
    pub dir: String,
    /// The readings and choices this study makes, in words.
    pub decisions: Vec<String>,
    /// The map (Fig. 5.8).
    pub map: MapSummary,
    /// The speed surrogate (Fig. 5.9).
    pub speed: SpeedSummary,
    /// The acceleration models (Figs. 5.10-5.11).
    pub accel: AccelSummary,
    /// The planning half's settings.
    pub planning: PlanningSettings,
    /// Phase timings.
    pub timings: Timings,
    /// Files written.
    pub outputs: Vec<String>,
}

/// The study's readings (for the summary and the README).
pub(crate) fn decisions(cfg: &Ch5Config) -> Vec<String> {
    vec![
        format!(
            "Map: Fig. 5.8 is not published as data; ours is a smooth Table 5.1 field (mean 1.3 m, \
             sd 0.45 m, 30 m) on {} m cells plus a knoll {} m south-east of the START-GOAL line \
             (sigma {} m along, {} m across; amplitude calibrated to a {} deg uphill grade on the \
             straight line) and a rough patch (sd {} m, {} m correlation) covering the knoll's \
             north-west flank and the area north-west of it, so that the straight line climbs \
             the knoll, the shorter north-west detour crosses the patch and the south-east \
             detour is smooth and longer.",
            cfg.cellsize,
            cfg.knoll.offset_m,
            cfg.knoll.sigma_along_m,
            cfg.knoll.sigma_across_m,
            cfg.knoll.line_grade_deg,
            cfg.rough.sd_m,
            cfg.rough.length_m
        ),
        format!(
            "Speed inputs: slope_deg, k_phi, k_c, n, cohesion, friction_angle, janosi_k \
             (Table 4.2's names, log10 moduli); the slope is the uphill grade along the heading \
             by a central difference over {} m, downhill read as level (0 deg).",
            cfg.slope_step_m
        ),
        "Speed population: random map points and headings times Monte Carlo samples of Table \
         5.1's map-wide fields (reliability::mmr::MapSamples), not uniform over the box; the \
         100-point initial LHS is over the box (Sec. 5.3.2)."
            .into(),
        "Acceleration input: height increments u_k = h_k - h_(k-1) (u_0 = 0) instead of \
         absolute heights, so the models are invariant to a constant height offset; a planner \
         stepping a model must pass increments and start the windows at 0."
            .into(),
        format!(
            "Acceleration output delay: the models give at path point k the acceleration at \
             point k - {} (a lead of {} steps re-indexed as lead 0, so that the window reaches \
             the front axle; ch5::accel docs); 0 is the literal reading.",
            cfg.output_delay, cfg.output_delay
        ),
        format!(
            "Acceleration models: lags p = q = {}, lead 0 (steppable on a tree); full-throttle \
             HMMWV rides sampled every {} m; failure when |a| > a_th = {} m/s^2 (Eq. 5.28 with \
             the magnitude: a jolt is a jolt, up or down).",
            cfg.train.lags.p, cfg.ds, cfg.a_th
        ),
    ]
}

/// The human-readable summary.
pub(crate) fn summary_text(cfg: &Ch5Config, s: &DataSummary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "== ch5 case study, data half ({} run, seed {}) ==",
        cfg.size, cfg.seed
    );
    let m = &s.map;
    let _ = writeln!(
        o,
        "map: {} x {} cells of {} m (soil {} m); mean height {:.2} m (sd {:.2}, {:.2} to {:.2})",
        m.height_cells.0,
        m.height_cells.1,
        m.height_cells.2,
        m.soil_cells.2,
        m.height_stats[0],
        m.height_stats[1],
        m.height_stats[2],
        m.height_stats[3]
    );
    let k = &m.knoll;
    let _ = writeln!(
        o,
        "knoll: centre ({:.1}, {:.1}), amplitude {:.2} m, sigma {} x {} m; steepest grade {:.1} deg; \
         straight-line uphill grade {:.1} deg at ({:.1}, {:.1})",
        k.centre[0],
        k.centre[1],
        k.amplitude_m,
        k.sigma_along_m,
        k.sigma_across_m,
        k.max_grade_deg,
        k.line_grade_deg,
        k.line_grade_at[0],
        k.line_grade_at[1]
    );
    let _ = writeln!(
        o,
        "rough patch: sd {} m (measured rms {:.3} m), {} m correlation; grades: smooth max {:.1} deg \
         (p99 {:.1}), rough max {:.1} deg, map max {:.1} deg; straight line {:.1} m",
        m.rough.sd_m,
        m.rough.rms_m,
        m.rough.length_m,
        m.grades.smooth_max_deg,
        m.grades.smooth_p99_deg,
        m.grades.rough_max_deg,
        m.grades.map_max_deg,
        m.straight_length_m
    );
    speed_text(&mut o, cfg, &s.speed);
    accel_text(&mut o, &s.accel);
    let t = &s.timings;
    let _ = writeln!(
        o,
        "time: map {:.1} s, speed {:.1} s, acceleration {:.1} s, total {:.1} s",
        t.map_s, t.speed_s, t.accel_s, t.total_s
    );
    o
}

fn speed_text(o: &mut String, cfg: &Ch5Config, sp: &SpeedSummary) {
    let opt = |v: Option<usize>| v.map_or("never".to_string(), |c| c.to_string());
    let _ = writeln!(
        o,
        "speed population: {} rows ({} points x {} samples); level {:.3}, >= 15 deg {:.4}, >= 22 deg \
         {:.4}, steepest {:.1} deg; outside the box {}",
        sp.population.0,
        sp.population.1,
        sp.population.2,
        sp.grades.level_share,
        sp.grades.above_15_share,
        sp.grades.above_22_share,
        sp.grades.max_deg,
        sp.grades.outside_box
    );
    let _ = writeln!(
        o,
        "AK-MCS (U): {} calls = {} LHS + {} iterations ({:?}); first min U >= {}: iteration {} \
         (dissertation: {}); final min U {:.3}",
        sp.calls,
        sp.initial,
        sp.iterations,
        sp.stop,
        cfg.u_stop,
        opt(sp.iterations_to_u_stop),
        sp.dissertation_iterations,
        sp.final_min_u.unwrap_or(f64::NAN)
    );
    let _ = writeln!(
        o,
        "Pf = Pr{{V < {} m/s}}: surrogate on the population {:.5}; on the {} check rows surrogate \
         {:.5}, simulator {:.5} [{:.5}, {:.5}]; misclassified rows {}",
        cfg.v_e,
        sp.pf_surrogate_population.pf,
        sp.check_rows,
        sp.pf_surrogate_check.pf,
        sp.pf_simulator_check.pf,
        sp.pf_simulator_check.ci95.0,
        sp.pf_simulator_check.ci95.1,
        sp.misclassified_check
    );
}

fn accel_text(o: &mut String, a: &AccelSummary) {
    let _ = writeln!(
        o,
        "rides (full throttle, ds {} m): {} training samples, {} test samples",
        a.ds, a.training_samples, a.test_samples
    );
    for r in &a.regions {
        let _ = writeln!(
            o,
            "  {:<7} {:>5} samples: rms {:.2} m/s^2, max |a| {:.2}, share |a| > a_th {:.3}; \
             {} of {} crossing rides exceed a_th",
            r.region.name(),
            r.samples,
            r.rms,
            r.max_abs,
            r.share_above_a_th,
            r.crossings_above_a_th,
            r.crossings
        );
    }
    for r in &a.rides {
        let by: Vec<String> = r
            .max_abs_by_region
            .iter()
            .map(|(g, v)| format!("{} {:.1}", g.name(), v))
            .collect();
        let _ = writeln!(
            o,
            "  path {:<32} {:>5.1} m, {:.1} s, v max {:>4.1} m/s, peak (1 kHz) {:>5.1}; max |a| by \
             feature: {}{}",
            r.path,
            r.length_m,
            r.time_s,
            r.max_speed,
            r.peak_raw,
            by.join(", "),
            if r.completed { "" } else { " (NOT COMPLETED)" }
        );
    }
    let _ = writeln!(
        o,
        "acceleration models (input: height increments, lags {:?}, output delay {} steps); test \
         max |a| {:.2}; dissertation Q = {}",
        a.lags, a.output_delay, a.test_max_abs, a.dissertation_clusters
    );
    for m in &a.models {
        let _ = writeln!(
            o,
            "  {:<9} RMSE {:.3} (from rest {:.3}) m/s^2, max |a_pred| {:.2}, Q {}, train {:.1} s, \
             step_batch({}) {:.2} ms",
            m.method,
            m.rmse,
            m.rmse_from_rest,
            m.max_abs_predicted,
            m.clusters.map_or("-".to_string(), |q| q.to_string()),
            m.train_s,
            a.step_samples,
            m.step_batch_ms
        );
        let by: Vec<String> = m
            .by_region
            .iter()
            .map(|r| {
                format!(
                    "{} {:.2} (max |a| {:.1} vs {:.1})",
                    r.region.name(),
                    r.rmse,
                    r.max_abs_predicted,
                    r.max_abs_true
                )
            })
            .collect();
        let _ = writeln!(o, "            RMSE by feature: {}", by.join(", "));
        let rides: Vec<String> = m
            .rides
            .iter()
            .map(|r| {
                format!(
                    "{} {:.1}/{:.1} ({:.1}/{:.1})",
                    r.path.split(' ').next().unwrap_or(""),
                    r.smooth_predicted,
                    r.smooth_true,
                    r.all_predicted,
                    r.all_true
                )
            })
            .collect();
        let _ = writeln!(
            o,
            "            max |a| from rest, predicted/true on smooth (all): {}",
            rides.join(", ")
        );
    }
}

/// Writes `summary.json`, `summary.txt`, `README.md` (with `extra`, e.g. the planning
/// half's text, appended) and `manifest.json`; prints the text.
pub fn write_reports(
    cfg: &Ch5Config,
    dir: &Path,
    summary: &DataSummary,
    extra: &str,
) -> anyhow::Result<()> {
    ormp_core::fsio::write_atomic(
        dir.join("summary.json"),
        (serde_json::to_string_pretty(summary)? + "\n").as_bytes(),
    )?;
    let mut text = summary_text(cfg, summary);
    text.push_str(extra);
    ormp_core::fsio::write_atomic(dir.join("summary.txt"), text.as_bytes())?;
    let mut readme = format!(
        "# Case study ch5 (dissertation Sec. 5.3), data half\n\nRegenerate with `cargo xtask \
         case-study ch5{}`.\n\n## Readings\n\n",
        if cfg.size == "quick" { " --quick" } else { "" }
    );
    for d in &summary.decisions {
        let _ = writeln!(readme, "- {d}");
    }
    let _ = write!(readme, "\n## Numbers\n\n```text\n{text}```\n\n## Files\n\n");
    for f in &summary.outputs {
        let _ = writeln!(readme, "- `{f}`");
    }
    ormp_core::fsio::write_atomic(dir.join("README.md"), readme.as_bytes())?;
    let mut outputs = summary.outputs.clone();
    outputs.extend(["summary.json", "summary.txt", "README.md"].map(String::from));
    crate::write_manifest_with(
        dir,
        "ch5",
        cfg,
        &outputs,
        serde_json::json!({ "timings": summary.timings }),
    )?;
    eprintln!("{text}");
    Ok(())
}
