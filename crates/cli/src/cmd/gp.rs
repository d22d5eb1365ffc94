//! `ormp gp ...`: Gaussian-process (Kriging) surrogates from CSV tables: fit a model by
//! maximum likelihood and save it, predict the mean and standard deviation at new points.
//!
//! *Model file.* A `surrogate_gp::Surrogate` as RON: format and version, per input its name,
//! unit, scale (`linear` or `log10`, the GP sees `log10` of a log10 input) and training
//! range, the target's name and unit, and the GP. `gp predict` and `smr-map` pick their input
//! columns by these names, apply the stored scales and warn when a query leaves the training
//! range.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use clap::{Args, Subcommand, ValueEnum};
use ormp_core::schema::{InputSpec, Scale};
use ormp_core::table::NumTable;
use serde_json::json;
use surrogate_gp::{Gp, GpParams, KernelKind, Surrogate, Target, Trend};

use crate::output::emit_json;

const MODEL_FILE_HELP: &str = "The model file (RON) records, per input, its name, unit, scale (linear or log10) and training range, the target's name and unit, and the GP. By default an input named as in Table 4.2 (slope_deg, k_phi, k_c, n, cohesion, friction_angle, janosi_k) takes that table's unit and scale (k_phi and k_c log10); --transform overrides. `gp predict` and `smr-map` select their input columns by name, apply the stored scales, and warn when query points leave the training range (a GP extrapolates badly).";

#[derive(Debug, Subcommand)]
pub enum GpCmd {
    /// Fits a Gaussian process (maximum likelihood, multi-start L-BFGS) to a CSV table and
    /// saves it as RON.
    #[command(after_help = MODEL_FILE_HELP)]
    Fit(FitArgs),
    /// Predicts mean and standard deviation at the rows of a CSV table with a saved model.
    #[command(after_help = MODEL_FILE_HELP)]
    Predict(PredictArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum KernelArg {
    /// Anisotropic squared exponential (one length scale per input).
    RbfArd,
    /// Anisotropic Matern 5/2.
    Matern52,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum TrendArg {
    /// Constant mean (ordinary Kriging).
    Constant,
    /// Linear in the inputs (universal Kriging).
    Linear,
}

impl KernelArg {
    fn name(self) -> &'static str {
        match self {
            KernelArg::RbfArd => "rbf-ard",
            KernelArg::Matern52 => "matern52",
        }
    }
}

impl TrendArg {
    fn name(self) -> &'static str {
        match self {
            TrendArg::Constant => "constant",
            TrendArg::Linear => "linear",
        }
    }
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Training table: CSV with a header row, one training point per row.
    #[arg(long)]
    train: PathBuf,
    /// Name of the target (response) column.
    #[arg(long)]
    target: String,
    /// Input columns, comma separated, in model order (default: every column but the target
    /// and text-only columns such as a sweep's `immobility`, in file order).
    #[arg(long, value_name = "A,B,...")]
    inputs: Option<String>,
    /// Per-input scales `NAME=log10|linear,...` (the GP sees log10 of a log10 input), or
    /// `none` for every input linear. Inputs not listed keep their default: the Table 4.2
    /// scale for its seven inputs (k_phi and k_c log10), linear otherwise.
    #[arg(long, value_name = "A=log10,...|none")]
    transform: Option<String>,
    /// Unit of the target (default: m/s for `max_speed`, else none).
    #[arg(long, value_name = "UNIT")]
    target_unit: Option<String>,
    /// Correlation kernel.
    #[arg(long, value_enum, default_value = "rbf-ard")]
    kernel: KernelArg,
    /// Trend (regression part of the model).
    #[arg(long, value_enum, default_value = "constant")]
    trend: TrendArg,
    /// Optimiser starts (at least 1).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = super::args::count)]
    restarts: usize,
    /// Seed of the start design, 0 to 2^64 - 1 (same seed and data: same model).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Model file to write (RON).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Model file written by `ormp gp fit`.
    #[arg(long)]
    model: PathBuf,
    /// Query points: CSV with a header row containing the model's input columns (others are
    /// ignored).
    #[arg(long)]
    x: PathBuf,
    /// Output CSV with columns `mean,std`, one row per query row.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(cmd: GpCmd) -> anyhow::Result<()> {
    match cmd {
        GpCmd::Fit(a) => fit(a),
        GpCmd::Predict(a) => predict(a),
    }
}

/// Number of rows of `x` (`d` wide) that repeat an earlier row exactly.
fn duplicate_rows(x: &[f64], d: usize) -> usize {
    let mut seen = HashSet::new();
    x.chunks(d)
        .filter(|row| {
            let bits: Vec<u64> = row.iter().map(|v| (v + 0.0).to_bits()).collect();
            !seen.insert(bits)
        })
        .count()
}

/// The input specs (name, unit, scale) of the columns `names`: Table 4.2's unit and scale
/// for its inputs, linear otherwise, then the `--transform` overrides.
fn input_specs(names: &[String], transform: Option<&str>) -> anyhow::Result<Vec<InputSpec>> {
    let schema = mobility_sim::inputs::table_4_2();
    let mut specs: Vec<InputSpec> = names
        .iter()
        .map(|n| {
            let known = schema.get(n);
            InputSpec {
                name: n.clone(),
                unit: known.map_or_else(String::new, |k| k.unit.clone()),
                lower: 0.0,
                upper: 0.0,
                scale: known.map_or(Scale::Linear, |k| k.scale),
            }
        })
        .collect();
    let Some(text) = transform else {
        return Ok(specs);
    };
    if text.trim().eq_ignore_ascii_case("none") {
        specs.iter_mut().for_each(|s| s.scale = Scale::Linear);
        return Ok(specs);
    }
    let mut seen = HashSet::new();
    for item in text.split(',') {
        let Some((name, scale)) = item.split_once('=') else {
            bail!("--transform `{text}`: `{item}` is not NAME=log10 or NAME=linear");
        };
        let (name, scale_text) = (name.trim(), scale.trim());
        let Some(scale) = Scale::parse(scale_text) else {
            bail!("--transform `{text}`: `{scale_text}` is not log10 or linear");
        };
        if !seen.insert(name) {
            bail!("--transform `{text}`: `{name}` appears twice");
        }
        let Some(spec) = specs.iter_mut().find(|s| s.name == name) else {
            bail!(
                "--transform `{text}`: `{name}` is not an input of the model (inputs: {})",
                names.join(",")
            );
        };
        spec.scale = scale;
    }
    Ok(specs)
}

/// Warns (once, on stderr) when rows of `x` leave the model's training range.
pub(crate) fn warn_outside(model: &Surrogate, x: &[f64], what: &str) -> usize {
    let out = model.outside_training(x);
    if let Some((row, k)) = out.first {
        let d = model.dim();
        let inp = &model.inputs()[k];
        eprintln!(
            "warning: {} of {} {what} lie outside the model's training range (first: row {}, \
             `{}` = {} outside [{}, {}]); a Gaussian process extrapolates badly there",
            out.rows,
            x.len() / d.max(1),
            row + 1,
            inp.name,
            x[row * d + k],
            inp.train_lower,
            inp.train_upper
        );
    }
    out.rows
}

fn fit(a: FitArgs) -> anyhow::Result<()> {
    let table = NumTable::read(&a.train)?;
    let target_col = table.column(&a.target)?;
    let input_cols: Vec<usize> = match &a.inputs {
        Some(list) => {
            let names: Vec<&str> = list.split(',').map(str::trim).collect();
            if names.iter().any(|n| n.is_empty()) {
                bail!("--inputs `{list}`: expected column names separated by commas");
            }
            let mut seen = HashSet::new();
            let mut cols = Vec::with_capacity(names.len());
            for n in names {
                if n == a.target {
                    bail!("--inputs lists the target column `{n}`");
                }
                if !seen.insert(n) {
                    bail!("--inputs lists `{n}` twice");
                }
                cols.push(table.column(n)?);
            }
            cols
        }
        None => (0..table.headers().len())
            .filter(|&c| c != target_col && !table.is_text_column(c))
            .collect(),
    };
    if input_cols.is_empty() {
        bail!(
            "{}: no input columns besides the target `{}`",
            a.train.display(),
            a.target
        );
    }
    let inputs: Vec<String> = input_cols
        .iter()
        .map(|&c| table.headers()[c].clone())
        .collect();
    let specs = input_specs(&inputs, a.transform.as_deref())?;
    let (n, d) = (table.len(), inputs.len());
    let x = table.numbers(&input_cols)?;
    let y = table.numbers(&[target_col])?;
    for (k, v) in x.iter().enumerate() {
        let s = &specs[k % d];
        if s.scale == Scale::Log10 && !(*v > 0.0) {
            bail!(
                "{}: row {}: `{}` = {v} is not positive, so it has no log10 (use --transform {}=linear)",
                a.train.display(),
                k / d + 1,
                s.name,
                s.name
            );
        }
    }
    let z = ormp_core::schema::InputSchema {
        table: a.train.display().to_string(),
        inputs: specs.clone(),
    }
    .to_coords(&x);
    let params = GpParams {
        kernel: match a.kernel {
            KernelArg::RbfArd => KernelKind::SquaredExponentialArd,
            KernelArg::Matern52 => KernelKind::Matern52Ard,
        },
        trend: match a.trend {
            TrendArg::Constant => Trend::Constant,
            TrendArg::Linear => Trend::Linear,
        },
        restarts: a.restarts,
        seed: a.seed,
        ..GpParams::default()
    };
    let valid = params.check()?;
    let gp = Gp::fit(&z, n, d, &y, &valid).with_context(|| {
        format!(
            "cannot fit a Gaussian process to {} (target `{}`)",
            a.train.display(),
            a.target
        )
    })?;
    let unit = a.target_unit.clone().unwrap_or_else(|| {
        if a.target == mobility_sim::inputs::MAX_SPEED {
            mobility_sim::inputs::MAX_SPEED_UNIT.to_string()
        } else {
            String::new()
        }
    });
    let target = Target {
        name: a.target.clone(),
        unit,
        offset: 0.0,
    };
    let model = Surrogate::new(gp, &specs, target)?;
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    model.save(&a.out)?;
    let gp = model.gp();
    let lengths: serde_json::Map<String, serde_json::Value> = inputs
        .iter()
        .cloned()
        .zip(gp.length_scales().into_iter().map(serde_json::Value::from))
        .collect();
    let scales: serde_json::Map<String, serde_json::Value> = specs
        .iter()
        .map(|s| (s.name.clone(), json!(s.scale.name())))
        .collect();
    let optimizer = gp.fit_report().map(|r| {
        json!({
            "best_start": r.best,
            "converged_starts": r.restarts.iter().filter(|s| s.converged).count(),
            "iterations": r.restarts.iter().map(|s| s.iterations).sum::<usize>(),
            "evaluations": r.restarts.iter().map(|s| s.evaluations).sum::<usize>(),
        })
    });
    emit_json(
        &json!({
            "train": a.train.display().to_string(),
            "model": a.out.display().to_string(),
            "n": n,
            "d": d,
            "inputs": inputs,
            "scales": scales,
            "target": model.target(),
            "training_range": model.inputs(),
            "duplicate_input_rows": duplicate_rows(&x, d),
            "kernel": a.kernel.name(),
            "trend": a.trend.name(),
            "restarts": a.restarts,
            "seed": a.seed,
            "log_marginal_likelihood": gp.log_likelihood(),
            "length_scales_in_gp_coordinates": lengths,
            "process_variance": gp.process_variance(),
            "noise_variance": gp.noise_variance(),
            "trend_coefficients": gp.trend_coefficients(),
            "jitter": gp.jitter(),
            "optimizer": optimizer,
        }),
        None,
    )
}

/// Reads a model file written by `gp fit`.
pub(crate) fn load_model(path: &Path) -> anyhow::Result<Surrogate> {
    Ok(Surrogate::load(path)?)
}

fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let m = load_model(&a.model)?;
    let table = NumTable::read(&a.x)?;
    let names = m.input_names();
    let cols = names
        .iter()
        .map(|name| {
            table.column(name).with_context(|| {
                format!(
                    "the model {} needs input columns {}",
                    a.model.display(),
                    names.join(",")
                )
            })
        })
        .collect::<anyhow::Result<Vec<usize>>>()?;
    let x = table.numbers(&cols)?;
    let outside = warn_outside(&m, &x, "query rows");
    let (mean, var) = m
        .predict(&x)
        .with_context(|| format!("cannot predict at the rows of {}", a.x.display()))?;
    let mut w = crate::output::csv_out(&a.out)?;
    w.write_record(["mean", "std"])?;
    for (mu, v) in mean.iter().zip(&var) {
        w.write_record([format!("{mu}"), format!("{}", v.max(0.0).sqrt())])?;
    }
    crate::output::finish_csv(w)?;
    emit_json(
        &json!({
            "n": mean.len(),
            "model": a.model.display().to_string(),
            "x": a.x.display().to_string(),
            "out": a.out.display().to_string(),
            "inputs": names,
            "target": m.target(),
            "rows_outside_training_range": outside,
        }),
        None,
    )
}
