//! Progress bars, figures and CSV tables of the `ch4` study.

use std::path::Path;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use reliability::Iteration;
use reliability::smr::SmrCell;

pub(crate) fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if let Ok(style) =
        ProgressStyle::with_template("{prefix:>22} [{elapsed_precise}] {bar:36} {pos}/{len} {msg}")
    {
        pb.set_style(style);
    }
    pb.set_prefix(what.to_string());
    pb
}

pub(crate) fn spinner(what: &str) -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    if let Ok(style) =
        ProgressStyle::with_template("{prefix:>22} [{elapsed_precise}] {spinner} {msg}")
    {
        pb.set_style(style);
    }
    pb.set_prefix(what.to_string());
    pb.enable_steady_tick(Duration::from_millis(200));
    pb
}

pub(crate) fn rel_err(pf: f64, truth: f64) -> f64 {
    if truth > 0.0 {
        (pf - truth).abs() / truth
    } else {
        f64::NAN
    }
}

pub(crate) fn write_history_csv(
    path: &Path,
    runs: &[(&str, &[Iteration])],
    pf_true: f64,
) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(ormp_core::fsio::AtomicFile::create(path)?);
    w.write_record([
        "method",
        "calls",
        "criterion",
        "pf",
        "cov",
        "rel_error",
        "refit",
        "full_pass",
    ])?;
    for (name, hist) in runs {
        for it in *hist {
            w.write_record([
                name.to_string(),
                it.calls.to_string(),
                it.criterion.to_string(),
                it.pf.to_string(),
                it.cov.to_string(),
                rel_err(it.pf, pf_true).to_string(),
                it.refit.to_string(),
                it.full_pass.to_string(),
            ])?;
        }
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.error()))?
        .commit()?;
    Ok(())
}

/// One ID combination: the surrogate's and the simulator's SMR.
#[derive(Debug, Clone, Copy)]
pub struct Combo {
    /// Slope ID.
    pub slope_id: i32,
    /// Soil ID.
    pub soil_id: i32,
    /// Cells of the map with it.
    pub cells: usize,
    /// From the surrogate (indicator of its mean).
    pub gp: SmrCell,
    /// From the surrogate's predictive probability ([`reliability::smr::SmrMode::Predictive`]).
    pub gp_predictive: f64,
    /// From the first-stage surrogate (before map refinement).
    pub gp_stage1: f64,
    /// From the simulator.
    pub sim: SmrCell,
}

pub(crate) fn write_combos_csv(path: &Path, combos: &[Combo]) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(ormp_core::fsio::AtomicFile::create(path)?);
    w.write_record([
        "slope_id",
        "soil_id",
        "cells",
        "smr_gp",
        "smr_sim",
        "ci_lo_sim",
        "ci_hi_sim",
        "speed_at_mean_gp",
        "speed_at_mean_sim",
        "smr_gp_predictive",
        "smr_gp_stage1",
    ])?;
    for c in combos {
        w.write_record([
            c.slope_id.to_string(),
            c.soil_id.to_string(),
            c.cells.to_string(),
            c.gp.smr.to_string(),
            c.sim.smr.to_string(),
            c.sim.ci95.0.to_string(),
            c.sim.ci95.1.to_string(),
            c.gp.speed_at_mean.to_string(),
            c.sim.speed_at_mean.to_string(),
            c.gp_predictive.to_string(),
            c.gp_stage1.to_string(),
        ])?;
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.error()))?
        .commit()?;
    Ok(())
}

pub(crate) fn write_relative_error_csv(
    path: &Path,
    u: &[Iteration],
    v: &[Iteration],
    global_calls: usize,
    global_pf: f64,
    pf_true: f64,
) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(ormp_core::fsio::AtomicFile::create(path)?);
    w.write_record(["method", "calls", "pf", "rel_error"])?;
    for (name, h) in [("U", u), ("variance", v)] {
        for it in h {
            w.write_record([
                name.to_string(),
                it.calls.to_string(),
                it.pf.to_string(),
                rel_err(it.pf, pf_true).to_string(),
            ])?;
        }
    }
    w.write_record([
        "global".to_string(),
        global_calls.to_string(),
        global_pf.to_string(),
        rel_err(global_pf, pf_true).to_string(),
    ])?;
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.error()))?
        .commit()?;
    Ok(())
}
