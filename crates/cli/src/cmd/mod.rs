//! The command tree of `ormp` and its dispatch.

mod args;
mod field;
mod gp;
mod map;
mod mmr;
mod narx;
mod plan;
pub mod plan_mission;
mod plan_rrt;
mod reliability;
pub mod replan;
mod sim;
mod smr;
mod update;

use clap::{Parser, Subcommand};

pub use plan_mission::MissionExit;

/// ORMP: reliability-based mission planning for off-road autonomous ground vehicles.
#[derive(Debug, Parser)]
#[command(name = "ormp", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Gaussian random fields: KL spectra and realizations.
    #[command(subcommand)]
    Field(field::FieldCmd),
    /// Raster maps: slope from height, PNG rendering.
    #[command(subcommand)]
    Map(map::MapCmd),
    /// The physics-based mobility simulator: maximum attainable speed, sweeps.
    #[command(subcommand)]
    Sim(sim::SimCmd),
    /// Gaussian-process (Kriging) surrogates: fit to a CSV table, predict at new points.
    #[command(subcommand)]
    Gp(gp::GpCmd),
    /// Failure probability of a limit state: crude Monte Carlo or AK-MCS active learning.
    #[command(subcommand)]
    Reliability(reliability::ReliabilityCmd),
    /// State mobility reliability (SMR), speed and GO/NO-GO maps from slope/soil maps.
    SmrMap(smr::SmrMapArgs),
    /// Mission mobility reliability (MMR) of a path over slope/soil-ID maps.
    Mmr(mmr::MmrArgs),
    /// During-mission updating of a path's MMR from observed speeds (particle filter):
    /// Pf of the rest of the path and the remaining-mobilable-distance CDF.
    Update(update::UpdateArgs),
    /// Shortest paths on a GO/NO-GO map (grid or navigation mesh) or an edge list: Dijkstra,
    /// A* or Physarum, one vehicle or several (with the assignment of goals to starts).
    Plan(Box<plan::PlanArgs>),
    /// During a mission: update the rest of the path on the speeds observed so far, then
    /// plan anew from the current position (the same output as `plan --mission`). The
    /// update alone is `ormp update --mission M.ron --path P.csv --observations O.csv`.
    Replan(Box<replan::ReplanArgs>),
    /// NARX surrogates of the vertical acceleration along a path (Ch. 2): ride series,
    /// Dirichlet-process clustering, GP-NARX / NARX-Net / LSTM / DENA / DENA-DIFF training
    /// and recursive prediction.
    #[command(subcommand)]
    Narx(narx::NarxCmd),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Field(c) => field::run(c),
        Command::Map(c) => map::run(c),
        Command::Sim(c) => sim::run(c),
        Command::Gp(c) => gp::run(c),
        Command::Reliability(c) => reliability::run(c),
        Command::SmrMap(a) => smr::run(a),
        Command::Mmr(a) => mmr::run(a),
        Command::Update(a) => update::run(a),
        Command::Plan(a) => plan::run(*a),
        Command::Narx(c) => narx::run(c),
        Command::Replan(a) => replan::run_replan(*a),
    }
}
