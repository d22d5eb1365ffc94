//! `ormp mmr`: mission mobility reliability of a path (Eqs. 3.8, 3.28) over slope- and
//! soil-ID maps, by Monte Carlo on the per-ID random fields at the path's points.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, ValueEnum};
use mission::mmr::{FieldBasis, path_points, run_mmr, run_mmr_silk};
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use ormp_core::table::NumTable;
use reliability::mmr::{Eq342, PathPoint, SilkOptions, TableInputs, input_names};
use reliability::smr::{GpSpeedModel, SimSpeedModel, SpeedModel};
use surrogate_gp::Surrogate;
use terrain_field::asc::read_id_map;
use terrain_field::tables::StatsTable;

use crate::output::emit_json;

const MMR_HELP: &str = "Prints JSON {\"mmr\", \"pf\", \"cov\", \"ci95\", \"calls\", \"samples\", \
\"points\", \"smr_min\"} (cov is null when no sample failed); with --method silk, smr_min \
gives way to \"converged\" and \"history\" (calls, pf, eps_max, uncertain per iteration). The path file has columns x,y in map units (the ID maps' \
georeference), one row per point, used as given; a point off the maps, on NODATA or on \
water is an error naming its row. Each parameter of each ID is a stationary Gaussian field \
with the table's mean, standard deviation and squared-exponential correlation lengths, \
sampled exactly at the path's points; a sample fails when the speed falls below the \
threshold at any point.";

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum BuiltinModel {
    /// The analytic speed of the Ch. 3 case study (Eq. 3.42; Table 3.1's four parameters).
    Ch3,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Method {
    /// Monte Carlo: the model at every point of every sample.
    Mcs,
    /// SILK (Eqs. 3.21-3.27): a Kriging surrogate of the model learned on the samples'
    /// realizations until eps_r^max < 0.05; calls counts the model evaluations.
    Silk,
}

/// The maps, table, speed model and path of an MMR or update job (shared by `ormp mmr` and
/// `ormp update`).
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("speed_source").args(["model", "simulator"])))]
pub(crate) struct PathJobArgs {
    /// Slope-ID map (.asc, integer IDs of --table); needed when the table has slope
    /// statistics.
    #[arg(long, value_name = "S.asc")]
    slope_ids: Option<PathBuf>,
    /// Soil-ID map (.asc, integer IDs of --table).
    #[arg(long, value_name = "G.asc")]
    soil_ids: PathBuf,
    /// Slope/soil statistics table (RON; default: the built-in Table 3.1).
    #[arg(long, value_name = "T.ron")]
    table: Option<PathBuf>,
    /// Built-in speed model (when no --model is given).
    #[arg(long, value_enum, default_value = "ch3")]
    model_builtin: BuiltinModel,
    /// A speed surrogate file (`ormp gp fit`) whose inputs are the table's parameters in
    /// order (slope parameters, then soil parameters), in place of the built-in model.
    #[arg(long, value_name = "M.ron")]
    model: Option<PathBuf>,
    /// The physics-based simulator (quasi-static maximum speed; about 0.2 ms a call, so
    /// 400 points x 10^4 samples take about 7 CPU minutes: prefer --method silk) on a
    /// table with its inputs: one slope parameter in deg and the soil parameters k_phi,
    /// k_c, n, cohesion, friction_angle, janosi_k (e.g. Table 4.3).
    #[arg(long, value_enum)]
    simulator: Option<super::smr::SimArg>,
    /// Correlation lengths L1,L2 (the table's length unit) of the table's parameters that
    /// have none (Table 4.3 lists random variables); without, such a parameter on the path
    /// is an error.
    #[arg(long, value_name = "L1,L2", value_parser = super::args::length_pair)]
    default_lengths: Option<(f64, f64)>,
    /// The path: CSV with columns x,y in map units.
    #[arg(long, value_name = "P.csv")]
    pub(crate) path: PathBuf,
}

impl PathJobArgs {
    /// The table (default Table 3.1) and the path's points with their IDs from the maps.
    pub(crate) fn load(&self) -> anyhow::Result<(StatsTable, Vec<PathPoint>)> {
        let mut table = match &self.table {
            Some(p) => StatsTable::load(p)?,
            None => terrain_field::tables::builtin::table_3_1(),
        };
        if let Some(lengths) = self.default_lengths {
            table = table.with_default_lengths(lengths)?;
        }
        let soil = read_id_map(&self.soil_ids)?;
        let slope = self.slope_ids.as_ref().map(read_id_map).transpose()?;
        let t = NumTable::read(&self.path)?;
        let xy: Vec<[f64; 2]> = t
            .select(&["x", "y"])?
            .chunks_exact(2)
            .map(|c| [c[0], c[1]])
            .collect();
        let points = path_points(&xy, slope.as_ref(), &soil, &table)
            .with_context(|| format!("path {}", self.path.display()))?;
        if self.default_lengths.is_none() {
            missing_lengths(&table, &points)?;
        }
        Ok((table, points))
    }

    /// The speed model: the surrogate file checked against the table's input names, the
    /// simulator on the table's columns of its inputs, or the built-in model.
    pub(crate) fn speed_model(&self, table: &StatsTable) -> anyhow::Result<Box<dyn SpeedModel>> {
        if let Some(s) = self.simulator {
            let (vehicle, _) = s.vehicle()?;
            let sim = Simulator(MaxSpeedSimulator::new(vehicle, SpeedMethod::QuasiStatic)?);
            let model = TableInputs::new(sim, table).context("--simulator")?;
            return Ok(Box::new(model));
        }
        let Some(file) = &self.model else {
            return Ok(match self.model_builtin {
                BuiltinModel::Ch3 => Box::new(Eq342),
            });
        };
        let surrogate = Surrogate::load(file)?;
        let model = GpSpeedModel::for_inputs(surrogate, &input_names(table))
            .with_context(|| format!("speed model {}", file.display()))?;
        Ok(Box::new(model))
    }
}

/// Refuses a path through an ID whose statistics lack correlation lengths, naming the flag
/// that supplies them.
fn missing_lengths(table: &StatsTable, points: &[PathPoint]) -> anyhow::Result<()> {
    for (row, p) in points.iter().enumerate() {
        let groups = [
            (table.slope.as_ref(), p.slope_id),
            (Some(&table.soil), Some(p.soil_id)),
        ];
        for (group, id) in groups {
            let (Some(g), Some(id)) = (group, id) else {
                continue;
            };
            let Some(stats) = g.id(id) else { continue };
            if let Some(k) = stats.values.iter().position(|v| v.lengths.is_none()) {
                anyhow::bail!(
                    "{}: {} of ID {id} (path row {}) has no correlation lengths (the table lists \
                     random variables, an MMR needs fields): give --default-lengths L1,L2 in the \
                     table's length unit",
                    table.table,
                    g.parameters[k].name,
                    row + 1
                );
            }
        }
    }
    Ok(())
}

/// The simulator, owned, as a speed model of its seven inputs (sd 0).
struct Simulator(MaxSpeedSimulator);

impl SpeedModel for Simulator {
    fn dim(&self) -> usize {
        reliability::smr::SPEED_INPUTS.len()
    }

    fn predict(
        &self,
        x: &[f64],
        mean: &mut [f64],
        std: Option<&mut [f64]>,
    ) -> reliability::Result<()> {
        SimSpeedModel::new(&self.0, 0)?.predict(x, mean, std)
    }
}

#[derive(Debug, Args)]
#[command(after_help = MMR_HELP)]
pub struct MmrArgs {
    #[command(flatten)]
    job: PathJobArgs,
    /// Mobility threshold e (m/s): a point fails when V < e.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    threshold: f64,
    /// Monte Carlo samples, at least 1 (e.g. 10000 or 1e4).
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true, value_parser = super::args::positive_count)]
    samples: usize,
    /// Estimator.
    #[arg(long, value_enum, default_value = "mcs")]
    method: Method,
    /// SILK: initial training points (Eqs. 3.17-3.18).
    #[arg(long, default_value_t = 15, value_parser = super::args::positive_count)]
    initial: usize,
    /// SILK: largest number of model calls, initial points included.
    #[arg(long, default_value_t = 200, value_parser = super::args::positive_count)]
    max_calls: usize,
    /// Fields by the Cholesky factor of the path's points, truncated: a point whose
    /// conditional variance given the earlier points is at most this share of sigma^2 adds
    /// no normal (0: the full factor).
    #[arg(long, default_value_t = reliability::mmr::DEFAULT_TRUNCATION, allow_negative_numbers = true)]
    truncation: f64,
    /// Fields by a KL expansion of each field's path points keeping this energy share
    /// (the dissertation's option: 0.95), in place of the Cholesky factor.
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    kl_energy: Option<f64>,
    /// Seed of the samples, 0 to 2^64 - 1.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Write the JSON here instead of stdout.
    #[arg(long, value_name = "R.json")]
    out: Option<PathBuf>,
}

/// Runs `ormp mmr`.
pub fn run(a: MmrArgs) -> anyhow::Result<()> {
    let (table, points) = a.job.load()?;
    let model = a.job.speed_model(&table)?;
    let model = model.as_ref();
    let basis = match a.kl_energy {
        Some(energy) => FieldBasis::Kl { energy },
        None => FieldBasis::Cholesky {
            truncation: a.truncation,
        },
    };
    let ns = (a.samples, a.seed);
    let report = match a.method {
        Method::Mcs => run_mmr(model, &table, &points, a.threshold, ns, basis)?,
        Method::Silk => {
            let options = SilkOptions {
                initial: a.initial,
                max_calls: a.max_calls,
                seed: a.seed,
                ..SilkOptions::default()
            };
            run_mmr_silk(model, &table, &points, a.threshold, ns, basis, &options)?
        }
    };
    emit_json(&serde_json::to_value(report)?, a.out.as_deref())
}
