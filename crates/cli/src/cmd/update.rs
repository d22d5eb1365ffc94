//! `ormp update`: during-mission updating of a path's MMR (Eqs. 3.29-3.41) from the speeds
//! (and directly observed inputs) measured at the points visited so far.

use std::path::PathBuf;

use anyhow::Context as _;
use bayes_update::PathFilterOptions;
use clap::{Args, ValueEnum};
use mission::update::{UpdateOptions, read_observations, run_update, write_update};
use reliability::mmr::{PathFields, SilkOptions, input_names, silk};
use reliability::smr::SpeedModel;

use super::mmr::PathJobArgs;
use crate::output::emit_json;

const UPDATE_HELP: &str = "The observation file has a column `point` (the path's data row, from \
1), a column `speed` (m/s) and one column per directly observed input, named as the table's \
parameter (e.g. `slope`); rows cover the visited points 1, 2, .. in order, several rows for one \
point being several speed measurements. The mission form, `ormp update --mission M.ron --path \
P.csv --observations O.csv --out DIR`, updates a mission's path from x,y,speed observations \
(see `ormp replan --help`). Writes to --out: pf_history.csv and .png (Pf of the \
unfinished path after each forecast, Eq. 3.40), rmd_cdf.csv and .png (Pr{RMD <= N_e}, Eq. 3.41), \
posterior.csv (mean and 95 % interval of every input at each visited point); prints JSON \
{\"observed_points\", \"prior_pf\", \"pf\", \"ess_min\", \"resampled\", \"model\", \"files\"}.";

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Likelihood {
    /// The speed model itself (a deterministic model has sigma_V = 0 in Eq. 3.32).
    Model,
    /// A SILK Kriging surrogate of it, learned first on --samples planning realizations
    /// (its mean and standard deviation in Eq. 3.32, as in the dissertation).
    Silk,
}

#[derive(Debug, Args)]
#[command(after_help = UPDATE_HELP)]
pub struct UpdateArgs {
    #[command(flatten)]
    job: PathJobArgs,
    /// The mu_V and sigma_V of Eq. 3.32: from the speed model or from a SILK surrogate of it.
    #[arg(long, value_enum, default_value = "model")]
    likelihood: Likelihood,
    /// The observations (see below).
    #[arg(long, value_name = "O.csv")]
    observations: PathBuf,
    /// Mobility threshold e (m/s).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    threshold: f64,
    /// Particles.
    #[arg(long, default_value_t = 2000, value_parser = super::args::positive_count)]
    particles: usize,
    /// Standard deviation of a speed observation (m/s).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    noise: f64,
    /// Forecast the unfinished path after every this many points.
    #[arg(long, default_value_t = 1, value_parser = super::args::positive_count)]
    forecast_every: usize,
    /// SILK: planning realizations the surrogate is learned on.
    #[arg(long, default_value_t = 10_000, value_parser = super::args::positive_count)]
    samples: usize,
    /// Seed, 0 to 2^64 - 1.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Runs `ormp update`.
pub fn run(a: UpdateArgs) -> anyhow::Result<()> {
    let (table, points) = a.job.load()?;
    let exact = a.job.speed_model(&table)?;
    let exact = exact.as_ref();
    let obs = read_observations(&a.observations, &input_names(&table), points.len())?;
    let options = UpdateOptions {
        filter: PathFilterOptions {
            particles: a.particles,
            noise_std: a.noise,
            seed: a.seed,
            ..PathFilterOptions::default()
        },
        forecast_every: a.forecast_every,
    };
    let surrogate;
    let (model, model_name): (&dyn SpeedModel, String) = match a.likelihood {
        Likelihood::Model => (exact, "model".into()),
        Likelihood::Silk => {
            let mut fields = PathFields::new(&table, a.samples, a.seed)?;
            fields.push(&points)?;
            let silk_options = SilkOptions {
                seed: a.seed,
                ..SilkOptions::default()
            };
            let r = silk(&fields, a.threshold, exact, &silk_options)?;
            surrogate = r.model();
            (&surrogate, format!("silk ({} calls)", r.calls))
        }
    };
    let bar = indicatif::ProgressBar::new(obs.points.len() as u64).with_message("points");
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} [{elapsed_precise}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let report = run_update(
        model,
        &table,
        &points,
        a.threshold,
        &obs,
        &options,
        &mut |k| bar.set_position(k as u64),
    )
    .with_context(|| format!("observations {}", a.observations.display()))?;
    bar.finish_and_clear();
    let files = write_update(&report, &a.out)?;
    let last = report.forecasts.last().unwrap_or(&report.prior);
    let summary = serde_json::json!({
        "observed_points": report.posteriors.len(),
        "prior_pf": report.prior.pf,
        "pf": last.pf,
        "ess_min": report.posteriors.iter().map(|p| p.ess).fold(f64::INFINITY, f64::min),
        "resampled": report.posteriors.iter().filter(|p| p.resampled).count(),
        "model": model_name,
        "files": files,
    });
    emit_json(&summary, None)
}
