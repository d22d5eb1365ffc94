//! `ormp narx ...`: NARX surrogates of the vertical acceleration along a path (Ch. 2):
//! make ride series with the simulator, cluster rows with the Dirichlet-process mixture,
//! train any of the seven methods of Table 2.2, predict recursively along a new path.
//!
//! The commands compose: `narx data` writes the `path,s,u,a` table that `narx train` reads,
//! the model file records the sample spacing, and `narx predict` samples a path from a
//! height map at that spacing (or reads a `u` column made the same way).

use std::path::PathBuf;

use anyhow::{Context as _, bail};
use clap::{Args, Subcommand};
use mobility_sim::ride::Path as RidePath;
use narx_ensemble::dpgmm::{DpGmm, DpGmmParams};
use narx_ensemble::ride::{SeriesOptions, path_heights, simulate_series};
use narx_ensemble::{Lags, Method, ModelFile, Series, TrainOptions};
use ormp_core::table::NumTable;
use serde_json::json;

use crate::output::{csv_out, emit_json, finish_csv};

const DATA_HELP: &str = "A data table has the columns `path` (an integer per path; rows of one path are consecutive and in path order), `u` (terrain height, m) and `a` (vertical acceleration, m/s^2), and optionally `s` (distance along the path, m). `ormp narx data` writes one.";

#[derive(Debug, Subcommand)]
pub enum NarxCmd {
    /// Drives paths over a height map at a fixed throttle (the ride simulator) and writes
    /// the series `path,s,u,a`, sampled every --ds metres along each path.
    Data(DataArgs),
    /// Fits a Dirichlet-process Gaussian mixture (variational inference) to the numeric
    /// columns of a CSV table; prints the effective clusters, weights, means, lower bound.
    Cluster(ClusterArgs),
    /// Trains a NARX model (GP-NARX, NARX-Net, LSTM, DENA or DENA-DIFF) on a data table.
    #[command(after_help = DATA_HELP)]
    Train(TrainArgs),
    /// Predicts the acceleration along a path recursively (mean and standard deviation).
    Predict(PredictArgs),
}

#[derive(Debug, Args)]
pub struct DataArgs {
    /// Height map (`.asc`).
    #[arg(long)]
    height: PathBuf,
    /// Paths: CSV files with `x,y` columns, comma separated; one series each.
    #[arg(long, value_delimiter = ',', required = true)]
    paths: Vec<PathBuf>,
    /// Vehicle: a built-in name (hmmwv, gator) or a RON file.
    #[arg(long, default_value = "hmmwv")]
    vehicle: String,
    /// Sample spacing along the path (m).
    #[arg(long, default_value_t = 0.5)]
    ds: f64,
    /// Fixed throttle in (0, 1] (Ch. 2 drives at 1.0).
    #[arg(long, default_value_t = 1.0)]
    throttle: f64,
    /// Output CSV (`path,s,u,a`).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ClusterArgs {
    /// Data: CSV with a header row; every numeric column is an input.
    #[arg(long)]
    data: PathBuf,
    /// Mixture components K (the truncation of the Dirichlet process).
    #[arg(long, default_value_t = 10, value_parser = super::args::positive_count)]
    components: usize,
    /// Most variational iterations.
    #[arg(long, default_value_t = 500, value_parser = super::args::positive_count)]
    max_iter: usize,
    /// Seed of the k-means initialisation.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Writes the most probable component of each row (CSV `row,label`).
    #[arg(long)]
    labels: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Data table(s), comma separated (see below).
    #[arg(long, value_delimiter = ',', required = true)]
    data: Vec<PathBuf>,
    /// gp-narx, narx-net, lstm, dena-gp, dena-net, dena-diff-gp or dena-diff-net.
    #[arg(long)]
    method: String,
    /// Exogenous and output lags `P,Q` (DENA-DIFF: the smallest it tries).
    #[arg(long, default_value = "10,10")]
    lags: String,
    /// Steps of the height window ahead of the current step (reaches the front axle).
    #[arg(long, default_value_t = 0)]
    lead: usize,
    /// DENA-DIFF: lag counts added to P and Q that it tries, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0,5,10")]
    added_lags: Vec<usize>,
    /// DENA: mixture components K.
    #[arg(long, default_value_t = 10, value_parser = super::args::positive_count)]
    components: usize,
    /// GP-NARX: most training rows per GP (a seeded subset beyond).
    #[arg(long, default_value_t = 600, value_parser = super::args::positive_count)]
    max_train: usize,
    /// NARX-Net: hidden layer sizes, comma separated (default 32,32).
    #[arg(long, value_delimiter = ',')]
    hidden: Option<Vec<usize>>,
    /// NARX-Net and LSTM: most training epochs (defaults 200 and 50; early stopping on a
    /// validation share).
    #[arg(long, value_parser = super::args::positive_count)]
    epochs: Option<usize>,
    /// NARX-Net and LSTM: Adam's learning rate (default 1e-3).
    #[arg(long, allow_negative_numbers = true)]
    learning_rate: Option<f64>,
    /// LSTM: stacked layers (default 1).
    #[arg(long, value_parser = super::args::positive_count)]
    lstm_layers: Option<usize>,
    /// LSTM: cells per layer (default 32).
    #[arg(long, value_parser = super::args::positive_count)]
    lstm_hidden: Option<usize>,
    /// LSTM: dropout between layers and before the output, in [0, 1) (default 0).
    #[arg(long, allow_negative_numbers = true)]
    dropout: Option<f64>,
    /// Seed of every random choice (same seed and data: same model).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Model file to write (RON).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Model file written by `ormp narx train`.
    #[arg(long)]
    model: PathBuf,
    /// The path as a table with a `u` column (heights at the model's spacing) and
    /// optionally `a` (its first values start the recursion; all of them give the error)
    /// and `s`.
    #[arg(long, conflicts_with_all = ["height", "path"])]
    path_data: Option<PathBuf>,
    /// Height map (`.asc`) to sample the path from (with --path).
    #[arg(long, requires = "path")]
    height: Option<PathBuf>,
    /// The path: CSV with `x,y` columns (with --height).
    #[arg(long, requires = "height")]
    path: Option<PathBuf>,
    /// Output CSV: `s,u,mean,std` (and `a` when the input has it).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(cmd: NarxCmd) -> anyhow::Result<()> {
    match cmd {
        NarxCmd::Data(a) => data(a),
        NarxCmd::Cluster(a) => cluster(a),
        NarxCmd::Train(a) => train(a),
        NarxCmd::Predict(a) => predict(a),
    }
}

fn data(a: DataArgs) -> anyhow::Result<()> {
    if !(a.ds > 0.0 && a.ds.is_finite()) {
        bail!("--ds must be a positive spacing in metres, got {}", a.ds);
    }
    if !(a.throttle > 0.0 && a.throttle <= 1.0) {
        bail!("--throttle must be in (0, 1], got {}", a.throttle);
    }
    let vehicle = super::sim::load_vehicle(&a.vehicle)?;
    let terrain = terrain_field::asc::read_asc(&a.height)?;
    let opts = SeriesOptions {
        ds: a.ds,
        throttle: a.throttle,
        ..SeriesOptions::default()
    };
    let mut w = csv_out(&a.out)?;
    w.write_record(["path", "s", "u", "a"])?;
    let mut rides = Vec::new();
    for (i, p) in a.paths.iter().enumerate() {
        let path = RidePath::new(&super::sim::read_path_csv(p)?)
            .with_context(|| format!("{}: not a usable path", p.display()))?;
        let (s, ride) = simulate_series(&vehicle, &terrain, &path, &opts)
            .with_context(|| format!("riding {}", p.display()))?;
        for k in 0..s.len() {
            w.write_record([
                i.to_string(),
                format!("{}", k as f64 * a.ds),
                format!("{}", s.u[k]),
                format!("{}", s.a[k]),
            ])?;
        }
        rides.push(
            json!({"path": p.display().to_string(), "samples": s.len(), "distance": ride.distance,
            "time": ride.time, "completed": ride.completed, "max_speed": ride.max_speed}),
        );
    }
    finish_csv(w)?;
    emit_json(
        &json!({"out": a.out.display().to_string(), "ds": a.ds, "rides": rides}),
        None,
    )
}

fn cluster(a: ClusterArgs) -> anyhow::Result<()> {
    let t = NumTable::read(&a.data)?;
    let cols: Vec<usize> = (0..t.headers().len())
        .filter(|&c| !t.is_text_column(c))
        .collect();
    if cols.is_empty() {
        bail!("{}: no numeric column", a.data.display());
    }
    let x = t.numbers(&cols)?;
    let params = DpGmmParams {
        components: a.components,
        max_iter: a.max_iter,
        ..DpGmmParams::default()
    };
    let g = DpGmm::fit(&x, t.len(), cols.len(), &params, a.seed)
        .with_context(|| format!("clustering {}", a.data.display()))?;
    if let Some(path) = &a.labels {
        let mut w = csv_out(path)?;
        w.write_record(["row", "label"])?;
        for (i, l) in g.labels(&x, t.len()).iter().enumerate() {
            w.write_record([i.to_string(), l.to_string()])?;
        }
        finish_csv(w)?;
    }
    let d = cols.len();
    let means: Vec<&[f64]> = g.means().chunks(d).collect();
    emit_json(
        &json!({
            "effective_clusters": g.effective_clusters(0.01),
            "weights": g.weights(),
            "means": means,
            "lower_bound": g.lower_bound(),
            "iterations": g.trace().iterations,
            "converged": g.trace().converged,
            "columns": cols.iter().map(|&c| t.headers()[c].clone()).collect::<Vec<_>>(),
        }),
        None,
    )
}

/// Reads `path,u,a` tables into series (one per run of equal `path` values) and the
/// spacing of their `s` column, when present and regular.
fn read_series(files: &[PathBuf]) -> anyhow::Result<(Vec<Series>, Option<f64>)> {
    let mut out = Vec::new();
    let mut ds = None;
    for f in files {
        let t = NumTable::read(f)?;
        let cols = t.columns(&["path", "u", "a"])?;
        let v = t.numbers(&cols)?;
        let s_col = t.column("s").ok().map(|c| t.numbers(&[c])).transpose()?;
        let mut start = 0;
        for r in 0..=t.len() {
            let boundary = r == t.len() || (r > start && v[r * 3] != v[start * 3]);
            if !boundary {
                continue;
            }
            let rows = start..r;
            out.push(Series {
                u: rows.clone().map(|i| v[i * 3 + 1]).collect(),
                a: rows.clone().map(|i| v[i * 3 + 2]).collect(),
            });
            if let Some(s) = &s_col
                && r - start >= 2
            {
                let step = s[start + 1] - s[start];
                if ds.is_none() {
                    ds = Some(step);
                }
            }
            start = r;
        }
    }
    Ok((out, ds))
}

fn parse_lags(text: &str, lead: usize) -> anyhow::Result<Lags> {
    let msg =
        || format!("--lags must be two whole numbers P,Q of at least 1, e.g. 10,10 (got `{text}`)");
    let (p, q) = text.split_once(',').with_context(msg)?;
    let p: usize = p
        .trim()
        .parse()
        .ok()
        .filter(|v| *v >= 1)
        .with_context(msg)?;
    let q: usize = q
        .trim()
        .parse()
        .ok()
        .filter(|v| *v >= 1)
        .with_context(msg)?;
    Ok(Lags { p, q, lead })
}

fn train(a: TrainArgs) -> anyhow::Result<()> {
    let method: Method = a.method.parse()?;
    let lags = parse_lags(&a.lags, a.lead)?;
    let (series, ds) = read_series(&a.data)?;
    let longest = series.iter().map(Series::len).max().unwrap_or(0);
    if longest <= lags.first_step() + 1 {
        bail!(
            "the longest series has {longest} samples; lags {},{} need more than {}",
            lags.p,
            lags.q,
            lags.first_step() + 1
        );
    }
    let mut opts = TrainOptions {
        lags,
        ..TrainOptions::default()
    };
    opts.gp.max_train = a.max_train;
    opts.dena.gmm.components = a.components;
    opts.dena.added_lags = a.added_lags.clone();
    if let Some(h) = &a.hidden {
        opts.net.hidden = h.clone();
    }
    if let Some(e) = a.epochs {
        opts.net.epochs = e;
        opts.lstm.epochs = e;
    }
    if let Some(lr) = a.learning_rate {
        opts.net.learning_rate = lr;
        opts.lstm.learning_rate = lr;
    }
    if let Some(l) = a.lstm_layers {
        opts.lstm.layers = l;
    }
    if let Some(h) = a.lstm_hidden {
        opts.lstm.hidden = h;
    }
    if let Some(d) = a.dropout {
        opts.lstm.dropout = d;
    }
    let t = std::time::Instant::now();
    let model = narx_ensemble::train(method, &series, &opts, a.seed)
        .with_context(|| format!("training {}", method.label()))?;
    let secs = t.elapsed().as_secs_f64();
    let file = ModelFile::new(method, lags, ds, series.len(), model);
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::output::ensure_dir(dir)?;
    }
    file.save(&a.out)?;
    let extra = match &file.model {
        narx_ensemble::NarxModel::Dena(d) => json!({
            "clusters": d.clusters(),
            "cluster_sizes": d.report.cluster_sizes,
            "lags_per_cluster": d.report.lags.iter().map(|l| [l.p, l.q]).collect::<Vec<_>>(),
        }),
        _ => json!({}),
    };
    emit_json(
        &json!({"out": a.out.display().to_string(), "method": method.name(), "series": series.len(),
            "ds": ds, "lags": [lags.p, lags.q], "lead": lags.lead, "first_step": file.model.first_step(),
            "train_seconds": secs, "model": extra}),
        None,
    )
}

/// Heights (and, when given, true accelerations) of the path to predict along.
fn path_input(
    a: &PredictArgs,
    file: &ModelFile,
) -> anyhow::Result<(Vec<f64>, Option<Vec<f64>>, f64)> {
    match (&a.path_data, &a.height, &a.path) {
        (Some(p), _, _) => {
            let t = NumTable::read(p)?;
            if let Ok(c) = t.column("path") {
                let ids = t.numbers(&[c])?;
                let runs = 1 + ids.windows(2).filter(|w| w[0] != w[1]).count();
                if runs > 1 {
                    bail!(
                        "{}: the table holds {runs} paths (column `path`); predict one path at a time (keep the rows of one path)",
                        p.display()
                    );
                }
            }
            let u = t.select(&["u"])?;
            let acc = t.column("a").ok().map(|c| t.numbers(&[c])).transpose()?;
            if let (Ok(c), Some(ds)) = (t.column("s"), file.ds) {
                let s = t.numbers(&[c])?;
                if s.len() >= 2 && ((s[1] - s[0]) - ds).abs() > 1e-6 * ds {
                    bail!(
                        "{}: the path is sampled every {} m but the model was trained on samples every {ds} m",
                        p.display(),
                        s[1] - s[0]
                    );
                }
            }
            Ok((u, acc, file.ds.unwrap_or(1.0)))
        }
        (None, Some(h), Some(p)) => {
            let ds = file.ds.with_context(|| {
                format!(
                    "{}: the model does not record its sample spacing; give --path-data",
                    a.model.display()
                )
            })?;
            let terrain = terrain_field::asc::read_asc(h)?;
            let path = RidePath::new(&super::sim::read_path_csv(p)?)
                .with_context(|| format!("{}: not a usable path", p.display()))?;
            Ok((path_heights(&terrain, &path, ds, path.length())?, None, ds))
        }
        _ => bail!("give the path as --path-data P.csv, or as --height H.asc with --path P.csv"),
    }
}

fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let file = ModelFile::load(&a.model)?;
    let (heights, truth, ds) = path_input(&a, &file)?;
    // The model's input may be the increments of the heights (recorded in the file).
    let u = file.input.from_heights(&heights);
    if u.is_empty() {
        bail!("the path has no samples");
    }
    let w = file.model.first_step().min(u.len());
    let init: Vec<f64> = match &truth {
        Some(t) => t[..w.min(t.len())].to_vec(),
        None => vec![0.0; w],
    };
    let p = file.model.predict_path(&u, &init)?;
    let mut wr = csv_out(&a.out)?;
    let mut header = vec!["s", "u", "mean", "std"];
    if truth.is_some() {
        header.push("a");
    }
    wr.write_record(&header)?;
    for k in 0..u.len() {
        let mut row = vec![
            format!("{}", k as f64 * ds),
            format!("{}", heights[k]),
            format!("{}", p.mean[k]),
            format!("{}", p.std[k]),
        ];
        if let Some(t) = &truth {
            row.push(format!("{}", t[k]));
        }
        wr.write_record(&row)?;
    }
    finish_csv(wr)?;
    let score = truth.as_ref().map(|t| {
        json!({"rmse": narx_ensemble::rmse(&p.mean[w..], &t[w..]), "mae": narx_ensemble::mae(&p.mean[w..], &t[w..])})
    });
    emit_json(
        &json!({"out": a.out.display().to_string(), "method": file.method.name(), "steps": u.len(),
            "first_step": w, "initial_values": if truth.is_some() { "the path's a column" } else { "zeros (no a column)" },
            "error": score}),
        None,
    )
}
