//! `ormp smr-map`: state mobility reliability (SMR, Eq. 4.8) per cell from slope and soil
//! maps, with a speed surrogate written by `ormp gp fit` or the simulator itself; writes the
//! SMR map, the speed maps, one GO/NO-GO map per reliability target (Eqs. 4.15-4.16) and,
//! for ID maps, a table of the slope/soil combinations.

use std::path::Path;

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};
use mission::report::{SmrMapReport, SpeedModelInfo};
use mission::smr_maps::{SlopeInput, SmrMapJob, run_smr_maps};
use mission::write::{Stems, write_smr_product};
use mobility_sim::Vehicle;
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use reliability::smr::{GpSpeedModel, SimSpeedModel, SmrMode, SmrOptions, SpeedModel};
use std::path::PathBuf;
use terrain_field::asc::{read_asc, read_id_map};
use terrain_field::tables::StatsTable;

use crate::output::{emit_json, ensure_dir};

const SMR_HELP: &str = "Outputs in --out DIR: smr.asc, speed_at_mean.asc, expected_speed.asc, \
go_nogo_rt{R}.asc per --rt target (1 = GO, 0 = NO-GO, the grid's NODATA where there is no \
data), a PNG of each, and combos.csv (one row per slope/soil ID combination) for ID maps. \
A --model file (from `ormp gp fit`, e.g. on an `ormp sim sweep` table) must have the seven \
Table 4.2 inputs slope_deg,k_phi,k_c,n,cohesion,friction_angle,janosi_k in this order; its \
stored scales (e.g. log10 k_phi, k_c) are applied, and samples outside its training range \
are counted and warned about (extrapolated_samples in the report and combos.csv).";

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum SimArg {
    /// The HMMWV of Sec. 4.3 (quasi-static).
    Hmmwv,
    /// The John Deere Gator (quasi-static).
    Gator,
}

impl SimArg {
    /// The built-in vehicle and its name.
    pub(crate) fn vehicle(self) -> anyhow::Result<(Vehicle, &'static str)> {
        Ok(match self {
            SimArg::Hmmwv => (Vehicle::hmmwv()?, "hmmwv"),
            SimArg::Gator => (Vehicle::gator()?, "gator"),
        })
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ModeArg {
    /// Indicator of the surrogate's mean, I(mu >= e).
    Mean,
    /// Pr{V >= e} under the surrogate's predictive normal (the indicator for the simulator).
    Predictive,
}

#[derive(Debug, Args)]
#[command(after_help = SMR_HELP)]
#[command(group(clap::ArgGroup::new("speed").required(true).args(["model", "simulator"])))]
#[command(group(clap::ArgGroup::new("slope_map").required(true).args(["slope_ids", "slope", "height"])))]
pub struct SmrMapArgs {
    /// Speed surrogate written by `ormp gp fit` (RON), inputs in Table 4.2 order.
    #[arg(long, value_name = "M.ron")]
    model: Option<PathBuf>,
    /// Use the physics-based simulator directly (exact, slow) instead of a surrogate.
    #[arg(long, value_enum)]
    simulator: Option<SimArg>,
    /// Slope-ID map (.asc, integer IDs of --table).
    #[arg(long, value_name = "S.asc")]
    slope_ids: Option<PathBuf>,
    /// Continuous slope map (.asc, degrees).
    #[arg(long, value_name = "S.asc")]
    slope: Option<PathBuf>,
    /// Height map (.asc, metres): the worst-case (maximum) slope of every cell (Eqs.
    /// 5.33-5.36).
    #[arg(long, value_name = "H.asc")]
    height: Option<PathBuf>,
    /// Soil-ID map (.asc, integer IDs of --table).
    #[arg(long, value_name = "G.asc")]
    soil_ids: PathBuf,
    /// Slope/soil statistics table (RON; default: the built-in Table 4.3).
    #[arg(long, value_name = "T.ron")]
    table: Option<PathBuf>,
    /// Mobility threshold e (m/s), any finite number: mobile when V >= e.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    threshold: f64,
    /// Monte Carlo samples per ID combination (or per cell for --slope/--height), at least 1
    /// (e.g. 10000 or 1e4).
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true, value_parser = super::args::positive_count)]
    n_mcs: usize,
    /// How a speed sample counts towards SMR.
    #[arg(long, value_enum, default_value = "mean")]
    mode: ModeArg,
    /// Seed of the Monte Carlo samples, 0 to 2^64 - 1.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Reliability targets of the GO/NO-GO maps, comma separated, each in [0, 1].
    #[arg(
        long,
        default_value = "0.8,0.9,0.95",
        value_name = "R,...",
        allow_hyphen_values = true
    )]
    rt: String,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// The parsed `--rt` list (order kept, duplicates refused).
fn parse_targets(text: &str) -> anyhow::Result<Vec<f64>> {
    let mut out: Vec<f64> = Vec::new();
    for item in text.split(',') {
        let t = item.trim();
        let v: f64 = t
            .parse()
            .map_err(|_| anyhow::anyhow!("--rt `{text}`: `{t}` is not a number"))?;
        if !(0.0..=1.0).contains(&v) {
            bail!("--rt `{text}`: {v} is not in [0, 1]");
        }
        if out.contains(&v) {
            bail!("--rt `{text}`: {v} appears twice");
        }
        out.push(v);
    }
    Ok(out)
}

/// The slope source of the job and its description.
fn slope_input(a: &SmrMapArgs) -> anyhow::Result<(SlopeInput, String)> {
    let show = |flag: &str, p: &Path| format!("{flag} {}", p.display());
    if let Some(p) = &a.slope_ids {
        let g = read_id_map(p).with_context(|| show("--slope-ids", p))?;
        return Ok((SlopeInput::Ids(g), show("slope_ids", p)));
    }
    if let Some(p) = &a.slope {
        let g = read_asc(p).with_context(|| show("--slope", p))?;
        return Ok((SlopeInput::Degrees(g), show("slope", p)));
    }
    if let Some(p) = &a.height {
        let g = read_asc(p).with_context(|| show("--height", p))?;
        return Ok((
            SlopeInput::WorstCaseOfHeight(g),
            show("worst-case slope of height", p),
        ));
    }
    bail!("give --slope-ids, --slope or --height")
}

pub fn run(a: SmrMapArgs) -> anyhow::Result<()> {
    let targets = parse_targets(&a.rt)?;
    let table = match &a.table {
        Some(p) => StatsTable::load(p).with_context(|| format!("--table {}", p.display()))?,
        None => terrain_field::tables::builtin::table_4_3(),
    };
    let table_name = a
        .table
        .as_ref()
        .map_or_else(|| table.table.clone(), |p| p.display().to_string());
    let options = SmrOptions {
        threshold: a.threshold,
        n_mcs: a.n_mcs,
        seed: a.seed,
        mode: match a.mode {
            ModeArg::Mean => SmrMode::Mean,
            ModeArg::Predictive => SmrMode::Predictive,
        },
    };
    let (slope, slope_source) = slope_input(&a)?;
    let soil_ids =
        read_id_map(&a.soil_ids).with_context(|| format!("--soil-ids {}", a.soil_ids.display()))?;
    let job = SmrMapJob {
        slope,
        soil_ids,
        table,
        options,
        targets,
    }
    .check()
    .with_context(|| format!("{slope_source} and --soil-ids {}", a.soil_ids.display()))?;
    // Load the model before creating the output directory, so a bad model leaves nothing.
    let schema = mobility_sim::inputs::table_4_2();
    let sim;
    let sim_model;
    let gp_model;
    let (model, info): (&dyn SpeedModel, SpeedModelInfo) = match (&a.model, a.simulator) {
        (Some(path), _) => {
            let s = crate::cmd::gp::load_model(path).context("--model")?;
            let info = SpeedModelInfo::surrogate(&path.display().to_string(), &s);
            gp_model = GpSpeedModel::new(s, &schema)
                .with_context(|| format!("--model {}", path.display()))?;
            (&gp_model, info)
        }
        (None, Some(s)) => {
            let (vehicle, name) = s.vehicle()?;
            sim = MaxSpeedSimulator::new(vehicle, SpeedMethod::QuasiStatic)?;
            let info = SpeedModelInfo::Simulator {
                vehicle: name.into(),
                method: "quasi-static".into(),
            };
            sim_model = SimSpeedModel::new(&sim, 0)?;
            (&sim_model, info)
        }
        (None, None) => bail!("give --model M.ron or --simulator hmmwv|gator"),
    };
    // Refuse a sample count beyond the memory budget before anything is written.
    reliability::smr::check_sample_budget(a.n_mcs, model.dim())?;
    ensure_dir(&a.out)?;
    let spinner = indicatif::ProgressBar::new_spinner().with_message(format!(
        "SMR: {} Monte Carlo samples per combination",
        a.n_mcs
    ));
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    let product = run_smr_maps(model, &job);
    spinner.finish_and_clear();
    let product = product?;
    let files = write_smr_product(&product, &a.out, &Stems::standard())?;
    let report = SmrMapReport::new(
        info,
        table_name,
        slope_source,
        a.soil_ids.display().to_string(),
        options,
        &product,
        files,
    );
    if report.extrapolated_samples > 0 {
        let combos = combo_list(&report.extrapolated_combos);
        eprintln!(
            "warning: the speed model extrapolates: {} Monte Carlo samples lie outside its \
             training range{}; SMR there is not trustworthy (see extrapolated_samples in \
             combos.csv)",
            report.extrapolated_samples,
            if combos.is_empty() {
                String::new()
            } else {
                format!(" (combinations: {combos})")
            }
        );
    }
    if !report.doubtful_combos.is_empty() {
        eprintln!(
            "warning: the speed model is unsure which side of e = {} m/s {} Monte Carlo \
             samples lie on (|mean - e| < 2 sd); its SMR may be off by more than the sampling \
             error in combinations {} (see uncertain_samples in combos.csv; more training \
             points near V = e help)",
            report.options.threshold,
            report.uncertain_samples,
            combo_list(&report.doubtful_combos)
        );
    }
    emit_json(&serde_json::to_value(&report)?, None)
}

/// `slope S / soil G, ...` for warnings.
fn combo_list(combos: &[(i32, i32)]) -> String {
    let names: Vec<String> = combos
        .iter()
        .map(|(s, g)| format!("slope {s} / soil {g}"))
        .collect();
    names.join(", ")
}
