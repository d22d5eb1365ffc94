//! `cargo xtask`: ORMP's reproducible case studies (`cargo xtask case-study NAME`).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use terrain_field::tables::SlopeUnit;

#[derive(Debug, Parser)]
#[command(
    name = "xtask",
    about = "ORMP developer tasks: case studies and benchmarks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Runs a case study; outputs go to target/case-studies/NAME/.
    CaseStudy {
        /// Which study: `maps` (the synthetic maps of Chs. 3-5), `ch2` (Sec. 2.3: NARX ensembles
        /// against GP-NARX, NARX-Net and LSTM, Tables 2.1-2.2, Figs. 2.9-2.20), `ch3` (Sec. 3.3: MMR of a
        /// path, SILK against MCS, during-mission updating, Figs. 3.13-3.18), `ch4` (Sec. 4.3:
        /// AK-MCS, SMR and GO/NO-GO maps, Figs. 4.16-4.18), `ch5` (Sec. 5.3, data half: the map
        /// of Fig. 5.8, the adaptive speed GP of Fig. 5.9, DENA of Figs. 5.10-5.11).
        name: String,
        /// A small, fast version (CI).
        #[arg(long)]
        quick: bool,
        /// Seed of every random choice.
        #[arg(long, default_value_t = 2024)]
        seed: u64,
        /// Output root (default: target/case-studies).
        #[arg(long)]
        out: Option<PathBuf>,
        /// `ch4` only: how Table 4.3's slope column is read. `percent-grade` (the default:
        /// 17.5-39 % = 9.9-21.3 deg, the planning cases) or `as-printed` (17.5-39 deg, beyond
        /// any HMMWV on those soils; into ch4_as_printed/).
        #[arg(long, value_enum)]
        slopes: Option<Slopes>,
    },
    /// Validation tables and plots: `mobility` (single-wheel drawbar pull and torque against
    /// slip, sinkage against load, vehicle level speed and steepest slope on every fixture
    /// soil, the Table 4.3 speed matrix; SCM and Wong-Reece side by side).
    Validate {
        /// What to validate: `mobility`.
        name: String,
        /// A small, fast version.
        #[arg(long)]
        quick: bool,
        /// Output directory (default: target/validation/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Benchmarks printed and written to target/bench/NAME.json: `akmcs` (AK-MCS time
    /// outside the limit-state calls: per iteration on 10^6 rows, totals of growing runs),
    /// `physarum` (the Physarum solver against a SciPy implementation of the same update),
    /// `dpgmm` (the Dirichlet-process mixture against scikit-learn's BayesianGaussianMixture),
    /// `narx` (DENA-GP training on Ch. 2's Scenario 1, recursive prediction of 2000 steps),
    /// `mc-rrtstar` (the four Ch. 5 planners with 5000 samples; MC-RRT* target 60 s).
    Bench {
        /// What to measure: `akmcs`, `physarum`, `dpgmm`, `narx` or `mc-rrtstar`.
        name: String,
        /// A small smoke run (not the figures).
        #[arg(long)]
        quick: bool,
        /// Also the former configuration (a refit at every iteration; minutes).
        #[arg(long)]
        before: bool,
        /// Output directory (default: target/bench).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Opens an HTML report in headless Chromium: every image must load, and a 1280 x 2400
    /// screenshot must be a PNG of that size that is not blank. Skipped (exit 0) when no
    /// Chromium is found ($ORMP_CHROMIUM, /usr/bin/chromium, or chromium, chromium-browser,
    /// google-chrome on PATH).
    CheckHtml {
        /// The report (.html).
        report: PathBuf,
        /// Keep the screenshot here (PNG).
        #[arg(long)]
        screenshot: Option<PathBuf>,
    },
    /// Regenerates the figures in docs/figures/.
    Figures {
        /// Output directory (default: docs/figures).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// The readings of Table 4.3's slope column.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum Slopes {
    /// Percent grade: each sample s becomes atan(s / 100) deg.
    PercentGrade,
    /// Degrees, as printed.
    AsPrinted,
}

impl From<Slopes> for SlopeUnit {
    fn from(s: Slopes) -> Self {
        match s {
            Slopes::PercentGrade => SlopeUnit::PercentGrade,
            Slopes::AsPrinted => SlopeUnit::Degrees,
        }
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::CaseStudy {
            name,
            quick,
            seed,
            out,
            slopes,
        } => {
            let root = out.unwrap_or_else(xtask::case_studies_root);
            let report =
                xtask::run_case_study(&name, quick, seed, &root, slopes.map(SlopeUnit::from))?;
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
        Command::Validate { name, quick, out } => {
            if name != "mobility" {
                anyhow::bail!("unknown validation {name:?} (known: mobility)");
            }
            let dir = out.unwrap_or_else(xtask::validate::default_dir);
            let report = xtask::validate::run(&dir, quick)?;
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
        Command::Bench {
            name,
            quick,
            before,
            out,
        } => {
            let dir = out.unwrap_or_else(xtask::bench::default_dir);
            match name.as_str() {
                "akmcs" => {
                    let report = xtask::bench::run_akmcs(&dir, quick, before)?;
                    println!("written: {}", report.written.display());
                }
                "physarum" => {
                    let report = xtask::bench_physarum::run(&dir, quick)?;
                    println!("{}", serde_json::to_string_pretty(&report)?);
                }
                "dpgmm" => {
                    let report = xtask::bench_dpgmm::run(quick, &dir)?;
                    println!("{}", serde_json::to_string_pretty(&report)?);
                }
                "narx" => {
                    let report = xtask::bench_narx::run(&dir, quick)?;
                    println!("{}", serde_json::to_string_pretty(&report)?);
                }
                "mc-rrtstar" => {
                    let report = xtask::bench_rrt::run(&dir, quick)?;
                    println!("{}", serde_json::to_string_pretty(&report)?);
                }
                _ => anyhow::bail!(
                    "unknown benchmark {name:?} (known: akmcs, physarum, dpgmm, narx, mc-rrtstar)"
                ),
            }
        }
        Command::CheckHtml { report, screenshot } => {
            match xtask::check_html::run(&report, screenshot.as_deref())? {
                xtask::check_html::Outcome::Skipped(message) => println!("{message}"),
                xtask::check_html::Outcome::Checked(checked) => println!("{checked}"),
            }
        }
        Command::Figures { out } => {
            let dir = out.unwrap_or_else(xtask::figures::docs_figures_dir);
            let report = xtask::figures::run(&dir)?;
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
    }
    Ok(())
}
