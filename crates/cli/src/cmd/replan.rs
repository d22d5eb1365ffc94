//! The during-mission loop on a mission file: `ormp update --mission M.ron --path P.csv
//! --observations O.csv --out DIR` (the failure probability and remaining-mobilable-distance
//! CDF of the rest of the path given the speeds observed so far) and `ormp replan` (the
//! same update, then a new path from the current position on the posterior fields, written
//! as `ormp plan --mission` writes one). Observations are a CSV with columns `x,y,speed`
//! (position in the map's frame, observed maximum attainable speed in m/s) in the order
//! visited, each within `--tolerance` of the path.

use std::path::{Path, PathBuf};

use clap::{Args, Parser};
use mission::during::{RestForecast, read_observations, read_path};
use mission::pipeline::RunOptions;
use mission::spec::Mission;
use ormp_viz::{LineChart, Series, line_chart};

use super::plan_mission::{Bars, MissionExit, default_cache};

/// Arguments of `ormp replan` and of `ormp update --mission`.
#[derive(Debug, Args)]
pub struct ReplanArgs {
    /// The mission file (as for `ormp plan --mission`).
    #[arg(long, value_name = "M.ron")]
    mission: PathBuf,
    /// The path being driven (`path.csv` of `ormp plan --mission`: columns x,y).
    #[arg(long, value_name = "P.csv")]
    path: PathBuf,
    /// Observations so far: columns x,y,speed, in the order visited.
    #[arg(long, value_name = "O.csv")]
    observations: PathBuf,
    /// Standard deviation of a speed observation (m/s).
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    noise: f64,
    /// Largest distance (m) of an observation from the path.
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
    tolerance: f64,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Retrain the speed surrogate even when the cache holds it.
    #[arg(long)]
    no_cache: bool,
    /// The cache folder (as for `ormp plan --mission`).
    #[arg(long, value_name = "DIR")]
    cache_dir: Option<PathBuf>,
    /// No progress bars or summary on stderr.
    #[arg(long)]
    quiet: bool,
    /// Print the report (update.json; with replan, report.json) on stdout.
    #[arg(long)]
    json: bool,
}

/// `ormp update --mission ...` parsed on its own (the ID-map form of `ormp update` has other
/// arguments).
#[derive(Debug, Parser)]
#[command(
    name = "ormp update",
    about = "During-mission update of a mission's path"
)]
pub struct MissionUpdateCli {
    #[command(flatten)]
    args: ReplanArgs,
}

impl MissionUpdateCli {
    /// Runs it.
    pub fn run(self) -> anyhow::Result<()> {
        coded(run(&self.args, false))
    }
}

/// `ormp replan`.
pub fn run_replan(a: ReplanArgs) -> anyhow::Result<()> {
    coded(run(&a, true))
}

fn coded(r: anyhow::Result<()>) -> anyhow::Result<()> {
    r.map_err(|e| {
        let code = e
            .chain()
            .find_map(|c| c.downcast_ref::<mission::MissionError>())
            .map_or(1, mission::MissionError::exit_code);
        e.context(MissionExit(code))
    })
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    ormp_core::fsio::write_atomic(path, text.as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

/// `update.json`, `rmd_cdf.csv` and `rmd_cdf.png` into `dir`; returns update.json's text.
fn write_forecast(f: &RestForecast, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_string_pretty(f)? + "\n";
    write(&dir.join("update.json"), &json)?;
    let mut csv = String::from("distance,prior,posterior\n");
    for (d, a, b) in &f.rmd_cdf {
        csv.push_str(&format!("{d},{a},{b}\n"));
    }
    write(&dir.join("rmd_cdf.csv"), &csv)?;
    let chart = LineChart {
        title: format!(
            "remaining mobilable distance after {} observations (ESS {:.0} of {})",
            f.observations, f.samples.1, f.samples.0
        ),
        x_label: "distance from the current position (m)".into(),
        y_label: "Pr{RMD <= d}".into(),
        series: vec![
            Series {
                name: "before the observations".into(),
                points: f.rmd_cdf.iter().map(|x| (x.0, x.1)).collect(),
            },
            Series {
                name: "after".into(),
                points: f.rmd_cdf.iter().map(|x| (x.0, x.2)).collect(),
            },
        ],
        size: (800, 500),
    };
    line_chart(&chart, &dir.join("rmd_cdf.png"))?;
    Ok(json)
}

fn run(a: &ReplanArgs, replan: bool) -> anyhow::Result<()> {
    if !(a.noise > 0.0 && a.noise.is_finite()) {
        return Err(mission::MissionError::invalid("--noise", a.noise, "must be positive").into());
    }
    if !(a.tolerance > 0.0 && a.tolerance.is_finite()) {
        return Err(
            mission::MissionError::invalid("--tolerance", a.tolerance, "must be positive").into(),
        );
    }
    let m = Mission::load(&a.mission)?;
    let path = read_path(&a.path)?;
    let obs = read_observations(&a.observations, &path, a.tolerance)?;
    let cache = (!a.no_cache).then(|| a.cache_dir.clone().unwrap_or_else(default_cache));
    let opts = RunOptions { cache };
    let bars = Bars::new(a.quiet, &a.out);
    let f;
    let mut printed = None;
    if replan {
        let (o, forecast) = mission::replan::run_replan(&m, &opts, &bars, &path, &obs, a.noise)?;
        printed = Some(mission::outputs::write_all(&o, &a.out)?);
        if !a.quiet {
            eprintln!(
                "new path {:.0} m from ({:.0}, {:.0}); weighted MMR_v {:.4} (target {})",
                o.route.length,
                o.mission.spec.start[0],
                o.mission.spec.start[1],
                o.check.mmr_v.value,
                m.spec.targets.speed
            );
        }
        f = forecast;
    } else {
        f = mission::replan::run_update(&m, &opts, &bars, &path, &obs, a.noise)?;
    }
    let json = write_forecast(&f, &a.out)?;
    if let Some(w) = &f.warning {
        eprintln!("warning: {w}");
    }
    if !a.quiet {
        eprintln!(
            "rest of the path ({:.0} m): Pf {:.4} before the observations, {:.4} after \
             (ESS {:.0} of {} samples); see {}",
            f.remaining,
            f.prior_pf,
            f.posterior_pf.value,
            f.samples.1,
            f.samples.0,
            a.out.join("update.json").display()
        );
    }
    if a.json {
        print!("{}", printed.unwrap_or(json));
    }
    Ok(())
}
