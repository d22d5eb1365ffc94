//! `ormp sim ...`: the physics-based mobility simulator from the shell: maximum attainable
//! speed on a slope (Fig. 4.7) and Latin-hypercube sweeps of the Table 4.2 inputs, the
//! training data of the speed surrogates.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use clap::{Args, Subcommand, ValueEnum};
use mobility_sim::inputs::{sweep_design, table_4_2};
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use mobility_sim::speed::time_domain::TimeDomainOptions;
use mobility_sim::{Soil, Vehicle};
use ormp_core::schema::InputSchema;
use serde_json::json;

use super::args;
use crate::output::emit_json;

#[derive(Debug, Subcommand)]
pub enum SimCmd {
    /// Maximum attainable speed (m/s) on a constant slope in one soil (Fig. 4.7).
    ///
    /// Prints JSON: `max_speed`, `immobility` (why it is 0, or null), `gear` (1 = first, at
    /// the end of the run) and `settled` (false when a shift schedule hunts between two gears
    /// or the time-domain run never settled; `max_speed` is then the low end of the cycle or
    /// the last speed).
    Speed(SpeedArgs),
    /// Latin-hypercube sweep of the Table 4.2 inputs (log-uniform k_phi, k_c) with speeds, as CSV.
    Sweep(SweepArgs),
    /// Vertical ride dynamics along a path over a height map (Fig. 2.2), as CSV per step.
    Ride(RideArgs),
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("drive").args(["throttle", "speed"])))]
pub struct RideArgs {
    /// Vehicle: a built-in name (`hmmwv`, the default, or `gator`) or a vehicle RON file.
    #[arg(long, default_value = "hmmwv")]
    vehicle: String,
    /// Height map (.asc, m).
    #[arg(long)]
    height: PathBuf,
    /// Path (CSV with columns `x,y`, metres, world coordinates of the height map).
    #[arg(long)]
    path: PathBuf,
    /// Fixed throttle in [0, 1] (Ch. 2 drives at 1.0; the default when --speed is not given).
    #[arg(long, allow_negative_numbers = true)]
    throttle: Option<f64>,
    /// Track a constant target speed (m/s, finite and >= 0) instead of a fixed throttle.
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// Time step (s), in (0, 0.01].
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    dt: f64,
    /// Time limit (s), finite and >= 0, at most 1e8 steps of --dt; the run also ends at the
    /// end of the path.
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    t_end: f64,
    /// Write every k-th step (k at least 1).
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = args::positive_count)]
    record_every: usize,
    /// Ground height under each tyre: `envelope` (default), the rigid-circle envelope of the
    /// terrain along the wheel's heading, or `point`, the height under the wheel centre.
    #[arg(long, default_value = "envelope", value_parser = ["envelope", "point"])]
    contact: String,
    /// Output CSV: t, s, x, y, terrain height, vertical acceleration, speed, lateral error.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Accelerate from rest until the speed is steady.
    Time,
    /// Solve the steady force balance directly.
    Static,
}

#[derive(Debug, Args)]
struct VehicleArg {
    /// Vehicle: a built-in name (`hmmwv`, the default, or `gator`) or a vehicle RON file.
    #[arg(long, default_value = "hmmwv")]
    vehicle: String,
    /// Solver.
    #[arg(long, value_enum, default_value = "static")]
    method: MethodArg,
}

#[derive(Debug, Args)]
pub struct SpeedArgs {
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Slope (deg, uphill), in [0, 90).
    #[arg(long, allow_negative_numbers = true)]
    slope: f64,
    /// Soil RON file (e.g. fixtures/soils/lete_sand.ron); or give all six parameters below.
    #[arg(long, conflicts_with_all = ["kphi", "kc", "n", "c", "phi", "janosi"])]
    soil: Option<PathBuf>,
    /// Bekker k_phi (N/m^(n+2)), >= 0.
    #[arg(long, allow_negative_numbers = true)]
    kphi: Option<f64>,
    /// Bekker k_c (N/m^(n+1)), >= 0.
    #[arg(long, allow_negative_numbers = true)]
    kc: Option<f64>,
    /// Bekker sinkage exponent n, in (0, 5].
    #[arg(long, allow_negative_numbers = true)]
    n: Option<f64>,
    /// Cohesion c (Pa), >= 0.
    #[arg(long, allow_negative_numbers = true)]
    c: Option<f64>,
    /// Friction angle phi (deg), in [0, 90).
    #[arg(long, allow_negative_numbers = true)]
    phi: Option<f64>,
    /// Janosi shear modulus K (m), > 0.
    #[arg(long, allow_negative_numbers = true)]
    janosi: Option<f64>,
    /// Write the JSON here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Number of Latin-hypercube samples, at least 1 (e.g. 1000 or 1e6; rows are streamed
    /// to the CSV, so any number fits in memory).
    #[arg(long, allow_negative_numbers = true, value_parser = args::positive_count)]
    n: usize,
    /// Seed of the design, 0 to 2^64 - 1.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = args::seed)]
    seed: u64,
    /// Replace Table 4.2's bounds of some inputs, e.g. `n=0.8:3.0` (comma separated; the
    /// names of the CSV's columns; raw units, k_phi and k_c stay log-uniform). Widen the box
    /// to cover the soils a surrogate of this sweep will be asked about.
    #[arg(long, value_name = "NAME=LO:HI,...")]
    bounds: Option<String>,
    /// Output CSV: the seven inputs, `max_speed` and `immobility` (the reason the vehicle
    /// cannot move, e.g. `no_breakaway`; empty when mobile).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(cmd: SimCmd) -> anyhow::Result<()> {
    match cmd {
        SimCmd::Speed(a) => speed(a),
        SimCmd::Sweep(a) => sweep(a),
        SimCmd::Ride(a) => ride(a),
    }
}

/// The built-in vehicles of `--vehicle`.
const BUILT_IN_VEHICLES: [&str; 2] = ["hmmwv", "gator"];

/// `--vehicle`: a file of that name if there is one, else a built-in name.
pub(crate) fn load_vehicle(name: &str) -> anyhow::Result<Vehicle> {
    let path = Path::new(name);
    if path.exists() {
        return Ok(Vehicle::from_ron_file(path)?);
    }
    match name {
        "hmmwv" => Ok(Vehicle::hmmwv()?),
        "gator" => Ok(Vehicle::gator()?),
        _ => bail!(
            "unknown vehicle `{name}`: not a built-in ({}) and no such file",
            BUILT_IN_VEHICLES.join(", ")
        ),
    }
}

fn simulator(v: &VehicleArg) -> anyhow::Result<MaxSpeedSimulator> {
    let method = match v.method {
        MethodArg::Static => SpeedMethod::QuasiStatic,
        MethodArg::Time => SpeedMethod::TimeDomain(TimeDomainOptions::default()),
    };
    Ok(MaxSpeedSimulator::new(load_vehicle(&v.vehicle)?, method)?)
}

fn speed(a: SpeedArgs) -> anyhow::Result<()> {
    let sim = simulator(&a.vehicle)?;
    let soil = match &a.soil {
        Some(path) => Soil::from_ron_file(path)?,
        None => {
            let named = [
                ("--kphi", a.kphi),
                ("--kc", a.kc),
                ("--n", a.n),
                ("--c", a.c),
                ("--phi", a.phi),
                ("--janosi", a.janosi),
            ];
            let missing: Vec<&str> = named
                .iter()
                .filter(|(_, v)| v.is_none())
                .map(|(k, _)| *k)
                .collect();
            if !missing.is_empty() {
                bail!(
                    "give --soil FILE or all six soil parameters; missing {}",
                    missing.join(", ")
                );
            }
            let values: Vec<f64> = named.iter().filter_map(|(_, v)| *v).collect();
            Soil::from_inputs(&values, 1)?
        }
    };
    let report = sim.run(a.slope, &soil)?;
    let value = json!({
        "vehicle": sim.vehicle().name,
        "method": match a.vehicle.method { MethodArg::Static => "static", MethodArg::Time => "time" },
        "slope_deg": a.slope,
        "soil": soil,
        "max_speed": report.speed(),
        "immobility": report.immobility().map(|r| r.name()),
        "gear": report.gear(),
        "settled": report.settled(),
    });
    emit_json(&value, a.out.as_deref())
}

/// Table 4.2's schema with the `--bounds` overrides `NAME=LO:HI,...`.
fn sweep_schema(bounds: Option<&str>) -> anyhow::Result<InputSchema> {
    let mut schema = table_4_2();
    for item in bounds
        .unwrap_or("")
        .split(',')
        .filter(|t| !t.trim().is_empty())
    {
        let parsed = item.split_once('=').and_then(|(name, range)| {
            let (lo, hi) = range.split_once(':')?;
            Some((
                name.trim(),
                lo.trim().parse::<f64>().ok()?,
                hi.trim().parse::<f64>().ok()?,
            ))
        });
        let Some((name, lo, hi)) = parsed else {
            bail!("--bounds: cannot read `{item}`; expected NAME=LO:HI, e.g. n=0.8:3.0");
        };
        schema = schema
            .with_bounds(name, lo, hi)
            .with_context(|| format!("--bounds {item}"))?;
    }
    Ok(schema)
}

/// Rows simulated (in parallel) and written per step of a sweep.
const SWEEP_CHUNK: usize = 64;

fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    // `--n` is at least 1 (its value parser).
    let schema = sweep_schema(a.bounds.as_deref())?;
    let sim = simulator(&a.vehicle)?;
    // The design is streamed: each chunk of rows is computed on its own, simulated and
    // written, so memory does not grow with --n.
    let design = sweep_design(&schema, a.n, a.seed);
    let d = schema.dim();
    let mut w = crate::output::csv_out(&a.out)?;
    let mut header = schema.names();
    header.push("max_speed".into());
    header.push("immobility".into());
    w.write_record(&header)?;
    let bar = indicatif::ProgressBar::new(a.n as u64).with_message("simulations");
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} {bar:40} {pos}/{len} [{elapsed_precise}, eta {eta}]",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut immobile = 0usize;
    let mut rec: Vec<String> = Vec::with_capacity(d + 2);
    for start in (0..a.n).step_by(SWEEP_CHUNK) {
        let x = design.chunk(start, SWEEP_CHUNK);
        let rows = x.len() / d;
        let reports = sim
            .run_batch(&x)
            .with_context(|| format!("sweep rows {start}..{} (--seed {})", start + rows, a.seed))?;
        for (k, (row, r)) in x.chunks_exact(d).zip(reports).enumerate() {
            let v = r.speed();
            if !v.is_finite() {
                bail!(
                    "sweep row {}: non-finite speed {v} for input {row:?}",
                    start + k
                );
            }
            if v == 0.0 {
                immobile += 1;
            }
            rec.clear();
            rec.extend(row.iter().map(|v| format!("{v}")));
            rec.push(format!("{v}"));
            rec.push(r.immobility().map_or("", |i| i.name()).to_string());
            w.write_record(&rec)?;
        }
        bar.inc(rows as u64);
    }
    crate::output::finish_csv(w)?;
    bar.finish_and_clear();
    emit_json(
        &json!({
            "out": a.out.display().to_string(), "n": a.n, "seed": a.seed, "immobile": immobile,
            "vehicle": sim.vehicle().name, "inputs": schema.inputs,
        }),
        None,
    )
}

pub(crate) fn read_path_csv(path: &Path) -> anyhow::Result<Vec<[f64; 2]>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let headers = r
        .headers()
        .with_context(|| format!("{}: no header row", path.display()))?
        .clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .with_context(|| format!("{}: no `{name}` column in the header", path.display()))
    };
    let (cx, cy) = (col("x")?, col("y")?);
    let mut pts = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let line = k + 2;
        let rec = rec.with_context(|| format!("{}:{line}: malformed row", path.display()))?;
        let get = |c: usize, name: &str| -> anyhow::Result<f64> {
            let t = rec.get(c).unwrap_or("").trim();
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| {
                    format!(
                        "{}:{line}: `{name}` = `{t}` is not a finite number",
                        path.display()
                    )
                })
        };
        pts.push([get(cx, "x")?, get(cy, "y")?]);
    }
    Ok(pts)
}

fn ride(a: RideArgs) -> anyhow::Result<()> {
    use mobility_sim::ride::{Drive, Path as RidePath, RideOptions, simulate_ride};
    let vehicle = load_vehicle(&a.vehicle)?;
    let terrain = terrain_field::asc::read_asc(&a.height)?;
    let path = RidePath::new(&read_path_csv(&a.path)?)?;
    let drive = match (a.throttle, a.speed) {
        (_, Some(v)) => Drive::SpeedProfile {
            profile: vec![(0.0, v)],
            kp: 1.0,
            ki: 0.1,
        },
        (t, None) => Drive::FixedThrottle(t.unwrap_or(1.0)),
    };
    let mut opts = RideOptions::new(drive);
    opts.dt = a.dt;
    opts.t_end = a.t_end;
    opts.record_every = a.record_every;
    opts.contact = mobility_sim::ride::TyreContact::parse(&a.contact).ok_or_else(|| {
        anyhow::anyhow!("--contact must be envelope or point, got {:?}", a.contact)
    })?;
    let records = simulate_ride(&vehicle, &terrain, &path, opts)?;
    let mut w = crate::output::csv_out(&a.out)?;
    for r in &records {
        w.serialize(r)?;
    }
    crate::output::finish_csv(w)?;
    let (t_end, s_end) = records.last().map_or((0.0, 0.0), |r| (r.t, r.s));
    let rms = (records
        .iter()
        .map(|r| r.vertical_acceleration.powi(2))
        .sum::<f64>()
        / records.len().max(1) as f64)
        .sqrt();
    emit_json(
        &json!({ "out": a.out.display().to_string(), "records": records.len(), "t_end": t_end, "distance": s_end,
                 "path_length": path.length(), "rms_vertical_acceleration": rms }),
        None,
    )
}
