//! `ormp reliability ...`: failure probability `Pf = Pr{g(X) < 0}` of a limit state by crude
//! Monte Carlo (`mcs`) or by AK-MCS active learning (`akmcs`).
//!
//! The limit state is a built-in benchmark (`--model four-branch|four-branch-k7|oscillator`)
//! or an external simulator (`--model-cmd "PROGRAM ARGS"`, the JSON-lines protocol of
//! `mobility_sim::simulator::external`) whose output `--output K` minus `--threshold E` is
//! `g`. The Monte Carlo population is drawn (`--population N`, `--seed S`) or read from a CSV
//! file (`--population-file F.csv`); without either, `akmcs` starts from 10^4 drawn points
//! and enlarges them until COV(Pf) <= --cov-target (default 0.05). `akmcs --batch K` adds K
//! points per iteration, evaluated as one batch (one JSON-lines batch for `--model-cmd`).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use clap::{Args, Subcommand, ValueEnum};
use mobility_sim::Simulator as _;
use mobility_sim::simulator::external::{ExternalOptions, ExternalSimulator};
use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{FourBranch, Oscillator};
use reliability::limit_state::checked;
use reliability::mc::{monte_carlo, monte_carlo_population, monte_carlo_until_cov};
use reliability::population::CHUNK;
use reliability::{
    AkMcs, AkMcsOptions, Estimate, Iteration, Learning, LimitState, Population, Refit,
    ReliabilityError, StopReason,
};
use serde_json::json;
use surrogate_gp::{GpParams, Marginal};

use crate::output::emit_json;

const PROTOCOL_HELP: &str = "External model (--model-cmd): the command is split on whitespace \
(no quoting), started once, and sent one JSON line `{\"id\": N, \"x\": [..]}` per point on its \
stdin; it answers each with one line `{\"id\": N, \"y\": [..]}` on stdout (--n-outputs values, \
or as many as its first reply, every time) or `{\"id\": N, \"error\": \"..\"}` for a point it \
cannot evaluate; it may log to stderr. g = y[--output] - --threshold; failure is g < 0. \
Example: examples/my_model.py. The run stops with an error naming the cause when the model \
reports an error, sends a bad reply or the wrong number of outputs, exits or closes stdout \
(its exit status and last stderr lines are shown), or gives no reply within --timeout \
seconds (default 60; the model is then killed).";

#[derive(Debug, Subcommand)]
pub enum ReliabilityCmd {
    /// Crude Monte Carlo: every population point evaluated with the true model.
    #[command(after_help = PROTOCOL_HELP)]
    Mcs(McsArgs),
    /// AK-MCS: active-learning Kriging over the Monte Carlo population (Echard et al. 2011).
    #[command(after_help = PROTOCOL_HELP)]
    Akmcs(AkmcsArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ModelArg {
    /// Four-branch series system, k = 6 (2 standard normal inputs; published Pf 4.416e-3).
    FourBranch,
    /// Four-branch series system, k = 7 (published Pf 2.233e-3).
    FourBranchK7,
    /// Non-linear oscillator (6 normal inputs; published Pf 2.834e-2).
    Oscillator,
}

impl ModelArg {
    fn name(self) -> &'static str {
        match self {
            ModelArg::FourBranch => "four-branch",
            ModelArg::FourBranchK7 => "four-branch-k7",
            ModelArg::Oscillator => "oscillator",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DistArg {
    /// Independent standard normal inputs.
    StdNormal,
    /// The built-in model's published marginals (the default for built-in models).
    Native,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum LearningArg {
    /// U = |mu| / sigma, minimised; stop at min U >= 2.
    U,
    /// Expected feasibility, maximised; stop at max EFF <= 0.001.
    Eff,
    /// Kriging standard deviation, maximised; runs to --max-calls.
    Variance,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("limit_state").required(true).args(["model_cmd", "model"])))]
#[command(group(clap::ArgGroup::new("pop").required(false).args(["population", "population_file"])))]
struct CommonArgs {
    /// External simulator command, e.g. "./my-sim --fast" (split on whitespace).
    #[arg(long, value_name = "CMD ARGS")]
    model_cmd: Option<String>,
    /// A built-in limit state.
    #[arg(long, value_enum, value_name = "NAME")]
    model: Option<ModelArg>,
    /// Number of inputs, at least 1 (required with --model-cmd; checked against a built-in
    /// model).
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = super::args::count)]
    dim: Option<usize>,
    /// Input distribution (default: std-normal for --model-cmd, native for built-ins).
    #[arg(long, value_enum)]
    dist: Option<DistArg>,
    /// Output of the external model that g is made of (0-based, below the number of outputs).
    #[arg(long, value_name = "K", default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::count)]
    output: usize,
    /// Number of outputs the external model answers with, at least 1 (default: as many as its
    /// first reply; every reply must have the same number).
    #[arg(long, value_name = "M", allow_negative_numbers = true, value_parser = super::args::count)]
    n_outputs: Option<usize>,
    /// Threshold E of the external model, any finite number: g = y_K - E, y_K the output
    /// picked by --output (default 0: g = y_K).
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    threshold: Option<f64>,
    /// Longest wait for one reply of the external model, in seconds (`inf`: no limit; 60
    /// when not given); the model is killed and the run stops when it passes. Positive; for
    /// --model-cmd only.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    timeout: Option<f64>,
    /// Draw a population of N points from --dist (N at least 1, e.g. 100000 or 1e5). For
    /// `akmcs` a fixed population; without it (and without --population-file) `akmcs` starts
    /// from 10^4 points and grows them to --cov-target.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = super::args::count)]
    population: Option<usize>,
    /// Read the population from a CSV file (header row, D numeric columns).
    #[arg(long, value_name = "F.csv")]
    population_file: Option<PathBuf>,
    /// Seed of the population draw (and of AK-MCS's initial design), 0 to 2^64 - 1.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Write the JSON here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct McsArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Sample in batches of 4096 until the coefficient of variation of Pf is at most this,
    /// positive and finite (drawn populations only; --population is then the most samples).
    #[arg(long, allow_negative_numbers = true)]
    cov_target: Option<f64>,
}

#[derive(Debug, Args)]
pub struct AkmcsArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Size of the initial design (random population points), from 2 to the population size.
    /// The design also gets, per input, the population rows with its smallest and largest
    /// value (up to 2 x dim more calls) unless --no-axial is given.
    #[arg(long, value_name = "N0", default_value_t = 12, allow_negative_numbers = true, value_parser = super::args::count)]
    initial: usize,
    /// Leave the axial rows (per input the population's smallest and largest value) out of
    /// the initial design. Without them a series system with many branches can lose a
    /// branch the random rows never came near.
    #[arg(long)]
    no_axial: bool,
    /// Learning function.
    #[arg(long, value_enum, default_value = "u")]
    learning: LearningArg,
    /// Most calls of the true model, initial design included (at least its size).
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = super::args::count)]
    max_calls: usize,
    /// Also require COV(Pf) <= this to stop, positive and finite. Default 0.05 with the
    /// growing population (no --population / --population-file), which is enlarged until it
    /// holds (Echard et al. 2011); a fixed population stops with CovTargetUnmet if it does not.
    #[arg(long, allow_negative_numbers = true)]
    cov_target: Option<f64>,
    /// Largest size the growing population may reach (at least 10^4).
    #[arg(long, value_name = "N", default_value_t = 10_000_000, allow_negative_numbers = true, value_parser = super::args::count)]
    max_population: usize,
    /// Re-fit the GP hyperparameters only when the design has grown by this factor (> 1),
    /// with one-row updates and the bounded prediction screen in between. Default 1.1 with
    /// the growing population; with a fixed population the default is a re-fit at every
    /// iteration (as before).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    refit_ratio: Option<f64>,
    /// Points added per iteration, at least 1: K > 1 picks K points that are both critical
    /// and spread (kriging believer) and sends them to the model as one batch, for
    /// simulators that run in parallel; calls count one per point.
    #[arg(long, value_name = "K", default_value_t = 1, allow_negative_numbers = true, value_parser = super::args::positive_count)]
    batch: usize,
}

pub fn run(cmd: ReliabilityCmd) -> anyhow::Result<()> {
    match cmd {
        ReliabilityCmd::Mcs(a) => mcs(a),
        ReliabilityCmd::Akmcs(a) => akmcs(a),
    }
}

/// The limit state of the command line, with the marginals of a drawn population.
struct Setup {
    /// Keeps the external process alive while `ls` borrows it.
    external: Option<ExternalSimulator>,
    builtin: Option<ModelArg>,
    marginals: Vec<Marginal>,
    dim: usize,
    name: String,
    dist: DistArg,
}

/// The reply timeout of an external model when `--timeout` is not given (s).
const DEFAULT_TIMEOUT_SECS: f64 = 60.0;

impl Setup {
    fn new(c: &CommonArgs) -> anyhow::Result<Setup> {
        match (&c.model_cmd, c.model) {
            (Some(cmd), _) => {
                let Some(dim) = c.dim else {
                    bail!("--model-cmd needs --dim D, the number of inputs of the model");
                };
                if dim == 0 {
                    bail!("--dim must be at least 1");
                }
                let dist = c.dist.unwrap_or(DistArg::StdNormal);
                if dist == DistArg::Native {
                    bail!("--dist native is only for built-in --model; use std-normal");
                }
                let words: Vec<&str> = cmd.split_whitespace().collect();
                let Some((program, args)) = words.split_first() else {
                    bail!("--model-cmd is empty");
                };
                // 0: as many as the first reply (`ExternalLs` checks --output against it).
                let n_outputs = c.n_outputs.unwrap_or(0);
                if c.n_outputs == Some(0) {
                    bail!("--n-outputs must be at least 1");
                }
                if c.n_outputs.is_some() && c.output >= n_outputs {
                    bail!(
                        "--output {} is not an output of a model with --n-outputs {n_outputs} \
                         (outputs are numbered from 0: --output 0..{})",
                        c.output,
                        n_outputs - 1
                    );
                }
                let secs = c.timeout.unwrap_or(DEFAULT_TIMEOUT_SECS);
                if !(secs > 0.0) {
                    bail!("--timeout {secs} is not a positive number of seconds");
                }
                // Beyond what a Duration holds (`inf` included): no timeout.
                let timeout = std::time::Duration::try_from_secs_f64(secs)
                    .unwrap_or(std::time::Duration::MAX);
                if let Some(e) = c.threshold.filter(|e| !e.is_finite()) {
                    bail!("--threshold {e} is not a finite number");
                }
                let opts =
                    ExternalOptions::new(*program, args, dim, n_outputs).with_timeout(timeout);
                let sim = ExternalSimulator::spawn(opts)
                    .with_context(|| format!("cannot start the model command `{cmd}`"))?;
                Ok(Setup {
                    external: Some(sim),
                    builtin: None,
                    marginals: vec![Marginal::STANDARD_NORMAL; dim],
                    dim,
                    name: cmd.clone(),
                    dist,
                })
            }
            (None, Some(m)) => {
                if c.threshold.is_some()
                    || c.output != 0
                    || c.n_outputs.is_some()
                    || c.timeout.is_some()
                {
                    bail!(
                        "--threshold, --output, --n-outputs and --timeout are for --model-cmd only"
                    );
                }
                let (dim, native) = match m {
                    ModelArg::FourBranch | ModelArg::FourBranchK7 => (2, FourBranch::marginals()),
                    ModelArg::Oscillator => (6, Oscillator::marginals()),
                };
                if let Some(d) = c.dim {
                    if d != dim {
                        bail!(
                            "--dim {d} does not match --model {}, which has {dim} inputs",
                            m.name()
                        );
                    }
                }
                let dist = c.dist.unwrap_or(DistArg::Native);
                let marginals = match dist {
                    DistArg::Native => native,
                    DistArg::StdNormal => vec![Marginal::STANDARD_NORMAL; dim],
                };
                Ok(Setup {
                    external: None,
                    builtin: Some(m),
                    marginals,
                    dim,
                    name: m.name().to_string(),
                    dist,
                })
            }
            (None, None) => bail!("give --model NAME or --model-cmd \"CMD ARGS\""),
        }
    }

    /// Runs `f` with the limit state.
    fn with_ls<T>(
        &self,
        c: &CommonArgs,
        f: impl FnOnce(&dyn LimitState) -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        if let Some(sim) = &self.external {
            let ls = ExternalLs {
                sim,
                output: c.output,
                threshold: c.threshold.unwrap_or(0.0),
                outputs_seen: std::sync::OnceLock::new(),
            };
            let result = f(&ls);
            if let (Err(_), Some(&m)) = (&result, ls.outputs_seen.get()) {
                // The method's error wraps this; say it plainly.
                bail!(
                    "--output {} does not exist: `{}` answers with {m} output{} (numbered \
                     from 0: --output 0..{})",
                    c.output,
                    sim.command(),
                    if m == 1 { "" } else { "s" },
                    m.saturating_sub(1)
                );
            }
            return result;
        }
        match self.builtin {
            Some(ModelArg::FourBranch) => f(&FourBranch::K6),
            Some(ModelArg::FourBranchK7) => f(&FourBranch::K7),
            Some(ModelArg::Oscillator) => f(&Oscillator),
            None => bail!("no limit state"),
        }
    }

    /// The population of `--population N` or `--population-file`.
    fn population(&self, c: &CommonArgs) -> anyhow::Result<Population> {
        match (&c.population_file, c.population) {
            (Some(path), _) => read_population(path, self.dim),
            (None, Some(n)) => {
                if n == 0 {
                    bail!("--population must be at least 1");
                }
                Ok(Population::sample(&self.marginals, n, c.seed)?)
            }
            (None, None) => bail!("give --population N or --population-file F.csv"),
        }
    }
}

/// `g = y[output] - threshold` of the external model. Unlike the library's
/// `SimulatorLimitState`, a failed batch is not re-run point by point to find the culprit:
/// the adapter's error already names the request and its input, and after a failed batch
/// the process is stopped (re-running would only repeat that error at another point).
struct ExternalLs<'a> {
    sim: &'a ExternalSimulator,
    output: usize,
    threshold: f64,
    /// The number of outputs of the model, once its replies showed `output` is not one.
    outputs_seen: std::sync::OnceLock<usize>,
}

impl ExternalLs<'_> {
    /// `g` of the rows `x` (row-major) from their outputs `ys`.
    fn g(&self, ys: &[f64], x: &[f64]) -> reliability::Result<Vec<f64>> {
        let d = self.sim.n_inputs().max(1);
        let n = x.len() / d;
        let m = self.sim.n_outputs();
        if n == 0 {
            return Ok(Vec::new());
        }
        if self.output >= m {
            let _ = self.outputs_seen.set(m);
            return Err(ReliabilityError::Model {
                point: x[..d.min(x.len())].to_vec(),
                message: format!(
                    "--output {} does not exist: `{}` answers with {m} output{} \
                     (numbered from 0: --output 0..{})",
                    self.output,
                    self.sim.command(),
                    if m == 1 { "" } else { "s" },
                    m.saturating_sub(1)
                ),
            });
        }
        if ys.len() != n * m {
            return Err(ReliabilityError::DimensionMismatch {
                what: "external model outputs",
                expected: n * m,
                got: ys.len(),
            });
        }
        let name = self.name();
        ys.chunks(m)
            .zip(x.chunks(d))
            .map(|(y, row)| checked(&name, y[self.output] - self.threshold, row))
            .collect()
    }
}

impl LimitState for ExternalLs<'_> {
    fn dim(&self) -> usize {
        self.sim.n_inputs()
    }
    fn name(&self) -> String {
        format!(
            "g = y{} - {} of `{}`",
            self.output,
            self.threshold,
            self.sim.command()
        )
    }
    fn eval(&self, x: &[f64]) -> reliability::Result<f64> {
        let y = self.sim.eval(x)?;
        let g = self.g(&y, x)?;
        g.first()
            .copied()
            .ok_or_else(|| ReliabilityError::DimensionMismatch {
                what: "external model inputs",
                expected: self.sim.n_inputs(),
                got: x.len(),
            })
    }
    /// One pipelined batch to the process.
    fn eval_batch(&self, x: &[f64]) -> reliability::Result<Vec<f64>> {
        let ys = self.sim.eval_batch(x)?;
        self.g(&ys, x)
    }
}

/// Reads a population CSV: a header row and `dim` numeric columns; a bad cell is named by
/// file, line and column.
fn read_population(path: &Path, dim: usize) -> anyhow::Result<Population> {
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let headers = r
        .headers()
        .with_context(|| format!("{}: cannot read the header row", path.display()))?
        .clone();
    if headers.iter().all(str::is_empty) {
        bail!("{}: no header row (the file is empty)", path.display());
    }
    if headers.len() != dim {
        bail!(
            "{}:1: the header has {} columns, expected {dim} (one per model input)",
            path.display(),
            headers.len()
        );
    }
    let mut x = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: malformed row", path.display()))?;
        let line = rec.position().map_or(k as u64 + 2, csv::Position::line);
        for (j, t) in rec.iter().enumerate() {
            let v: f64 = t.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line}:{}: `{t}` is not a number (column `{}`)",
                    path.display(),
                    j + 1,
                    &headers[j]
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}:{line}:{}: `{t}` is not a finite number (column `{}`)",
                    path.display(),
                    j + 1,
                    &headers[j]
                );
            }
            x.push(v);
        }
    }
    if x.is_empty() {
        bail!("{}: no data rows below the header", path.display());
    }
    Ok(Population::from_rows(x, dim)?)
}

fn dist_name(d: DistArg) -> &'static str {
    match d {
        DistArg::StdNormal => "std-normal",
        DistArg::Native => "native",
    }
}

/// The stop reason as its variant name (`Converged`, `MaxCalls`, ...): the Debug form of a
/// fieldless enum, so that new reasons of the library need no change here.
fn stop_name(s: StopReason) -> String {
    format!("{s:?}")
}

/// What a method produced.
struct Outcome<'a> {
    method: &'static str,
    est: Estimate,
    calls: usize,
    population: usize,
    stop: String,
    history: &'a [Iteration],
}

/// The JSON report of both methods.
fn report(setup: &Setup, c: &CommonArgs, o: &Outcome<'_>) -> serde_json::Value {
    let est = &o.est;
    let history: Vec<serde_json::Value> = o
        .history
        .iter()
        .map(|h| {
            json!({
                "calls": h.calls,
                "criterion": h.criterion,
                "pf": h.pf,
                "cov": h.cov,
                "refit": h.refit,
                "full_pass": h.full_pass,
                "predicted": h.predicted,
                "population": h.population,
            })
        })
        .collect();
    json!({
        "method": o.method,
        "model": setup.name,
        "dim": setup.dim,
        "dist": if c.population_file.is_some() { "file" } else { dist_name(setup.dist) },
        "population_file": c.population_file.as_ref().map(|p| p.display().to_string()),
        "seed": c.seed,
        "pf": est.pf,
        "cov": est.cov,
        "ci95": [est.ci95.0, est.ci95.1],
        "failures": est.failures,
        "calls": o.calls,
        "population": o.population,
        "stop": o.stop,
        "history": history,
    })
}

/// `--cov-target`, when given, must be positive and finite.
fn check_cov_target(target: Option<f64>) -> anyhow::Result<()> {
    match target {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            bail!("--cov-target {t}: the coefficient of variation must be positive and finite")
        }
        _ => Ok(()),
    }
}

fn mcs(a: McsArgs) -> anyhow::Result<()> {
    let c = &a.common;
    check_cov_target(a.cov_target)?;
    if c.population.is_none() && c.population_file.is_none() {
        bail!("give --population N or --population-file F.csv");
    }
    let setup = Setup::new(c)?;
    let (est, stop) = setup.with_ls(c, |ls| {
        if let Some(target) = a.cov_target {
            let Some(n) = c.population else {
                bail!("--cov-target needs a drawn population (--population N, the most samples)");
            };
            let batch = CHUNK;
            let est = monte_carlo_until_cov(ls, &setup.marginals, target, batch, n.max(1), c.seed)?;
            let stop = if est.cov <= target {
                "Converged"
            } else {
                "MaxSamples"
            };
            let stop = stop.to_string();
            return Ok((est, stop));
        }
        let est = match (setup.external.is_some(), &c.population_file, c.population) {
            // A built-in model on a drawn population: generated chunk by chunk, nothing held.
            (false, None, Some(n)) if n > 0 => monte_carlo(ls, &setup.marginals, n, c.seed)?,
            // The external model gets whole batches (pipelined requests).
            _ => monte_carlo_population(ls, &setup.population(c)?)?,
        };
        Ok((est, "Complete".to_string()))
    })?;
    let n = est.n as usize;
    let outcome = Outcome {
        method: "mcs",
        est,
        calls: n,
        population: n,
        stop,
        history: &[],
    };
    emit_json(&report(&setup, c, &outcome), c.out.as_deref())
}

fn akmcs(a: AkmcsArgs) -> anyhow::Result<()> {
    let c = &a.common;
    check_cov_target(a.cov_target)?;
    let setup = Setup::new(c)?;
    // No population given: a modest one, grown to the COV target.
    let growing = c.population.is_none() && c.population_file.is_none();
    let mut pop = if growing {
        if a.max_population < START_POPULATION {
            bail!("--max-population must be at least {START_POPULATION}");
        }
        Population::sample(&setup.marginals, START_POPULATION, c.seed)?
    } else {
        setup.population(c)?
    };
    let refit = match a.refit_ratio {
        Some(r) if !(r.is_finite() && r > 1.0) => {
            bail!("--refit-ratio {r}: the growth factor must be finite and greater than 1")
        }
        Some(ratio) => Refit::Geometric { ratio },
        None if growing => Refit::Geometric { ratio: 1.1 },
        None => Refit::Every,
    };
    let options = AkMcsOptions {
        learning: match a.learning {
            LearningArg::U => Learning::U,
            LearningArg::Eff => Learning::Eff,
            LearningArg::Variance => Learning::Variance,
        },
        initial: a.initial,
        axial: !a.no_axial,
        cov_target: a.cov_target.or(growing.then_some(0.05)),
        // A given population is fixed.
        max_population: if growing { a.max_population } else { pop.len() },
        max_calls: a.max_calls,
        refit,
        batch: a.batch,
        gp: GpParams {
            seed: c.seed,
            ..GpParams::default()
        },
        seed: c.seed,
        ..AkMcsOptions::default()
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} AK-MCS {msg} [{elapsed_precise}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let result = setup.with_ls(c, |ls| {
        let mut observe = |it: &Iteration| {
            bar.set_message(format!(
                "calls {} criterion {:.4} pf {:.4e}",
                it.calls, it.criterion, it.pf
            ));
            bar.tick();
        };
        AkMcs::new(options.clone())
            .run(ls, &mut pop, &mut observe)
            .with_context(|| format!("AK-MCS on {}", setup.name))
    });
    bar.finish_and_clear();
    let r = result?;
    let outcome = Outcome {
        method: "akmcs",
        est: r.estimate,
        calls: r.calls,
        population: r.population,
        stop: stop_name(r.stop),
        history: &r.history,
    };
    let mut v = report(&setup, c, &outcome);
    // The options the run used (batch, axial rows, refit schedule, COV target, ...).
    v["options"] = serde_json::to_value(&options).context("AK-MCS options as JSON")?;
    emit_json(&v, c.out.as_deref())
}
