//! A during-mission update job (dissertation Sec. 3.2.3, Eqs. 3.29-3.41;
//! [`bayes_update::PathFilter`]): the path, the IDs' statistics table, a speed model, a
//! threshold and the observations of the points visited so far; the posterior at each
//! visited point and, after each, the failure probability of the rest of the path and the
//! CDF of the remaining mobilable distance.
//!
//! *Observation files* (CSV): a column `point` (the path's data row, from 1), a column
//! `speed` (m/s), and one column per directly observed input named as the table's parameter
//! (e.g. `slope`; none for speed-only observations). Rows cover the visited points
//! `1, 2, .., c` in order; several rows for one point are several speed measurements there
//! (`N_c` of Eq. 3.32) and must agree on the observed inputs.

use std::path::{Path, PathBuf};

use bayes_update::{Forecast, PathFilter, PathFilterOptions, PointObservation, PointPosterior};
use ormp_core::table::NumTable;
use ormp_viz::{LineChart, Series, line_chart};
use reliability::mmr::PathPoint;
use reliability::smr::SpeedModel;
use serde::{Deserialize, Serialize};
use terrain_field::tables::StatsTable;

use crate::error::{MissionError, Result};

/// The observations of a file: the observed input columns and one observation per visited
/// point.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    /// Input columns observed directly (indices into the table's parameters).
    pub observed: Vec<usize>,
    /// Per visited point, in path order.
    pub points: Vec<PointObservation>,
}

/// Reads an observation file (module docs) for a path of `path_points` points whose inputs
/// are `input_names`.
pub fn read_observations(
    path: &Path,
    input_names: &[String],
    path_points: usize,
) -> Result<Observations> {
    let t = NumTable::read(path)?;
    let bad = |why: String| MissionError::invalid("observations", path.display(), why);
    let mut observed = Vec::new();
    let mut observed_cols = Vec::new();
    for (c, h) in t.headers().iter().enumerate() {
        if h == "point" || h == "speed" {
            continue;
        }
        match input_names.iter().position(|n| n == h) {
            Some(k) => {
                observed.push(k);
                observed_cols.push(c);
            }
            None => {
                return Err(bad(format!(
                    "column `{h}` is neither `point`, `speed` nor an input of the table ({})",
                    input_names.join(", ")
                )));
            }
        }
    }
    let base = t.columns(&["point", "speed"])?;
    let cols: Vec<usize> = base.iter().copied().chain(observed_cols).collect();
    let values = t.numbers(&cols)?;
    if values.is_empty() {
        return Err(bad("no observation rows".into()));
    }
    let mut points: Vec<PointObservation> = Vec::new();
    for (r, row) in values.chunks(cols.len()).enumerate() {
        let (p, speed, inputs) = (row[0], row[1], &row[2..]);
        let row_no = r + 1;
        if p.fract() != 0.0 || p < 1.0 || p > path_points as f64 {
            return Err(bad(format!(
                "data row {row_no}: point {p} is not a path row in 1..={path_points}"
            )));
        }
        let k = p as usize;
        if k == points.len() + 1 {
            points.push(PointObservation {
                speeds: vec![speed],
                inputs: inputs.to_vec(),
            });
        } else if k == points.len() {
            let last = points.last_mut().ok_or_else(|| bad("empty".into()))?;
            if last.inputs != inputs {
                return Err(bad(format!(
                    "data row {row_no}: point {k} observed twice with different inputs \
                     ({:?} and {inputs:?})",
                    last.inputs
                )));
            }
            last.speeds.push(speed);
        } else {
            return Err(bad(format!(
                "data row {row_no}: point {k} out of order (the vehicle visits the points \
                 1, 2, .. in turn; expected {} or {})",
                points.len(),
                points.len() + 1
            )));
        }
    }
    Ok(Observations { observed, points })
}

/// Options of [`run_update`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdateOptions {
    /// The particle filter's options (its `observed` is replaced by the file's columns).
    pub filter: PathFilterOptions,
    /// Forecast the unfinished path after every this many points (and after the last).
    pub forecast_every: usize,
}

/// What an update run found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdateReport {
    /// The inputs' names.
    pub inputs: Vec<String>,
    /// Failure threshold (m/s).
    pub threshold: f64,
    /// The forecast before any observation (the planning-phase MMR on the particles).
    pub prior: Forecast,
    /// Per visited point, the posterior there.
    pub posteriors: Vec<PointPosterior>,
    /// The forecasts made along the way.
    pub forecasts: Vec<Forecast>,
}

/// Runs the filter over `obs` on the path `points` (every point checked when the filter is
/// built); `on_point` is called after each visited point.
pub fn run_update<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    points: &[PathPoint],
    threshold: f64,
    obs: &Observations,
    options: &UpdateOptions,
    on_point: &mut dyn FnMut(usize),
) -> Result<UpdateReport> {
    if options.forecast_every == 0 {
        return Err(MissionError::invalid(
            "forecast_every",
            0,
            "must be at least 1",
        ));
    }
    let filter_options = PathFilterOptions {
        observed: obs.observed.clone(),
        ..options.filter.clone()
    };
    let mut pf =
        PathFilter::new(table, points, model, threshold, filter_options).map_err(filter_error)?;
    let prior = pf.forecast().map_err(filter_error)?;
    let (mut posteriors, mut forecasts) = (Vec::new(), Vec::new());
    let last = obs.points.len();
    for (k, o) in obs.points.iter().enumerate() {
        posteriors.push(pf.step(o).map_err(|e| {
            MissionError::invalid("observation", format!("point {}", k + 1), e.to_string())
        })?);
        if (k + 1) % options.forecast_every == 0 || k + 1 == last {
            forecasts.push(pf.forecast().map_err(filter_error)?);
        }
        on_point(k + 1);
    }
    Ok(UpdateReport {
        inputs: pf.fields().input_names(),
        threshold,
        prior,
        posteriors,
        forecasts,
    })
}

fn filter_error(e: bayes_update::UpdateError) -> MissionError {
    MissionError::invalid("particle filter", "", e.to_string())
}

/// Files [`write_update`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdateFiles {
    /// `pf_history.csv`: points finished, `Pf` of the rest (Eq. 3.40).
    pub pf_history: PathBuf,
    /// `rmd_cdf.csv`: points finished, `N_e`, `Pr{RMD <= N_e}` (Eq. 3.41).
    pub rmd_cdf: PathBuf,
    /// `posterior.csv`: point, input, mean, 2.5 % and 97.5 % quantiles, ESS, resampled.
    pub posterior: PathBuf,
    /// The figures: `pf_history.png`, and `rmd_cdf.png` unless the path is finished.
    pub figures: Vec<PathBuf>,
}

/// Writes the report's CSVs and figures into `dir` (created if needed).
pub fn write_update(report: &UpdateReport, dir: &Path) -> Result<UpdateFiles> {
    std::fs::create_dir_all(dir).map_err(|e| MissionError::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let all: Vec<&Forecast> = std::iter::once(&report.prior)
        .chain(&report.forecasts)
        .collect();
    let mut files = UpdateFiles {
        pf_history: dir.join("pf_history.csv"),
        rmd_cdf: dir.join("rmd_cdf.csv"),
        posterior: dir.join("posterior.csv"),
        figures: vec![dir.join("pf_history.png")],
    };
    let mut pf = String::from("finished,pf\n");
    let mut rmd = String::from("finished,distance_points,cdf\n");
    for f in &all {
        pf.push_str(&format!("{},{}\n", f.finished, f.pf));
        for (k, c) in f.rmd_cdf.iter().enumerate() {
            rmd.push_str(&format!("{},{},{c}\n", f.finished, k + 1));
        }
    }
    let mut post = String::from("point,input,mean,ci_lo,ci_hi,ess,resampled\n");
    for p in &report.posteriors {
        for (k, name) in report.inputs.iter().enumerate() {
            post.push_str(&format!(
                "{},{name},{},{},{},{},{}\n",
                p.point + 1,
                p.mean[k],
                p.ci95[k].0,
                p.ci95[k].1,
                p.ess,
                p.resampled
            ));
        }
    }
    for (path, text) in [
        (&files.pf_history, pf),
        (&files.rmd_cdf, rmd),
        (&files.posterior, post),
    ] {
        ormp_core::fsio::write_atomic(path, text.as_bytes())?;
    }
    let history = LineChart {
        title: "Failure probability of the rest of the path (Eq. 3.40)".into(),
        x_label: "points finished".into(),
        y_label: "Pf of the unfinished path".into(),
        series: vec![Series {
            name: "Pf | observations".into(),
            points: all.iter().map(|f| (f.finished as f64, f.pf)).collect(),
        }],
        size: (900, 500),
    };
    draw(&history, &files.figures[0])?;
    // Up to six CDFs spread over the forecasts.
    let pick: Vec<&Forecast> = if all.len() <= 6 {
        all.clone()
    } else {
        (0..6).map(|i| all[i * (all.len() - 1) / 5]).collect()
    };
    let cdf = LineChart {
        title: "Remaining mobilable distance (Eq. 3.41)".into(),
        x_label: "points ahead N_e".into(),
        y_label: "Pr{RMD <= N_e}".into(),
        series: pick
            .iter()
            .filter(|f| !f.rmd_cdf.is_empty())
            .map(|f| Series {
                name: format!("after {} points", f.finished),
                points: f
                    .rmd_cdf
                    .iter()
                    .enumerate()
                    .map(|(k, c)| ((k + 1) as f64, *c))
                    .collect(),
            })
            .collect(),
        size: (900, 500),
    };
    if !cdf.series.is_empty() {
        let p = dir.join("rmd_cdf.png");
        draw(&cdf, &p)?;
        files.figures.push(p);
    }
    Ok(files)
}

fn draw(chart: &LineChart, path: &Path) -> Result<()> {
    line_chart(chart, path).map_err(|source| MissionError::Figure {
        path: path.to_path_buf(),
        source,
    })
}
