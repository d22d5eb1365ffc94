//! The mission's speed surrogate: AK-MCS with U learning (Eqs. 5.7-5.9) of the vehicle's
//! maximum attainable speed against the threshold `v_e`, on rows `[slope_deg, soil
//! parameters...]`, with a cache.
//!
//! *Box.* The slope runs from 0 to `surrogate.max_slope_deg`; each soil parameter from the
//! smallest `mean - 6 sd` to the largest `mean + 6 sd` over the table's soil IDs (widened to
//! 5 % either side of the mean where the spread is smaller), on Table 4.2's scales (the
//! sinkage moduli on log10) for the built-in simulator.
//!
//! *Population.* `population_per_soil` rows per soil ID of the table: the slope uniform over
//! the box, the six parameters normal with the ID's mean and sd, clamped to the box. The
//! surrogate so depends on the vehicle, the simulator, the threshold, the box, the soil table
//! and the AK-MCS settings, never on the map: one surrogate serves every mission on the same
//! soils (the map only decides where which soil lies).
//!
//! *Cache.* Those inputs, with [`MODEL_VERSION`], written as JSON, are the key
//! ([`SpeedKey`]); its 64-bit FNV-1a hash names the entry
//! `<cache>/speed-<hash>/{key.json, surrogate.ron, history.json}`. An entry is used only
//! when its `key.json` equals the key byte for byte, so a hash collision or a stale entry
//! retrains rather than misleads. Entries are written to a temporary folder and renamed
//! into place.

use std::path::{Path, PathBuf};
use std::time::Duration;

use mobility_sim::Vehicle;
use mobility_sim::simulator::external::{ExternalOptions, ExternalSimulator};
use mobility_sim::simulator::{MaxSpeedSimulator, Simulator, SpeedMethod};
use ormp_core::schema::{InputSchema, InputSpec, Scale};
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use reliability::smr::GpSpeedModel;
use reliability::{
    AkMcs, AkMcsOptions, CoordLimitState, Iteration, Learning, Population, Refit,
    SimulatorLimitState, StopReason,
};
use serde::{Deserialize, Serialize};
use surrogate_gp::{GpParams, Surrogate, Target, lhs};
use terrain_field::tables::StatsTable;

use crate::cache::write_err as io_err;
use crate::error::{MissionError, Result};
use crate::spec::{ExternalSpec, SurrogateSpec};

/// Version of the surrogate's recipe: part of the cache key, raised whenever the recipe or
/// the simulator changes what it would learn.
pub const MODEL_VERSION: &str = concat!("mission-speed/1 ormp ", env!("CARGO_PKG_VERSION"));

/// Everything the surrogate depends on (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct SpeedKey<'a> {
    /// [`MODEL_VERSION`].
    pub model_version: &'static str,
    /// The vehicle (built-in simulator) or `None` (external).
    pub vehicle: Option<&'a Vehicle>,
    /// The external simulator's command, if any.
    pub external: Option<&'a [String]>,
    /// `v_e` (m/s).
    pub threshold: f64,
    /// The input box.
    pub schema: &'a InputSchema,
    /// The table's soil section.
    pub soil: &'a terrain_field::tables::PropertyGroup,
    /// The table's water ID (excluded from the population).
    pub water_id: Option<i32>,
    /// AK-MCS settings.
    pub settings: &'a SurrogateSpec,
}

/// What a surrogate run learnt, as cached.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SpeedRecord {
    /// AK-MCS's history (calls, min U, Pf per iteration).
    pub history: Vec<Iteration>,
    /// Simulator calls.
    pub calls: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// Pf of the surrogate over the population (the share of rows below `v_e`).
    pub pf_population: f64,
    /// Population rows.
    pub population: usize,
}

/// The trained surrogate.
#[derive(Debug, Clone)]
pub struct SpeedStage {
    /// Model of `V` (m/s) on raw rows `[slope_deg, soil parameters...]`.
    pub model: GpSpeedModel,
    /// The input box.
    pub schema: InputSchema,
    /// Its record.
    pub record: SpeedRecord,
    /// Whether it came from the cache.
    pub cached: bool,
    /// The cache entry (when a cache is used).
    pub entry: Option<PathBuf>,
    /// The entry's name, `speed-<hash of the key>`, cache or not.
    pub key_name: String,
}

/// The input box (module docs).
pub fn schema(table: &StatsTable, spec: &SurrogateSpec, external: bool) -> Result<InputSchema> {
    let base = mobility_sim::inputs::table_4_2();
    let mut inputs = vec![InputSpec {
        name: "slope_deg".into(),
        unit: "deg".into(),
        lower: 0.0,
        upper: spec.max_slope_deg,
        scale: Scale::Linear,
    }];
    for (k, p) in table.soil.parameters.iter().enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for id in &table.soil.ids {
            let Some(v) = id.values.get(k) else {
                return Err(MissionError::invalid(
                    "table",
                    &table.table,
                    format!("soil ID {} lacks a value for {}", id.id, p.name),
                ));
            };
            let pad = (6.0 * v.std).max(0.05 * v.mean.abs());
            lo = lo.min(v.mean - pad);
            hi = hi.max(v.mean + pad);
        }
        let scale = base
            .get(&p.name)
            .filter(|_| !external)
            .map_or(Scale::Linear, |s| s.scale);
        if scale == Scale::Log10 {
            let least = table
                .soil
                .ids
                .iter()
                .filter_map(|i| i.values.get(k).map(|v| v.mean))
                .fold(f64::INFINITY, f64::min);
            lo = lo.max(0.5 * least);
        }
        if !(lo < hi && lo.is_finite() && hi.is_finite()) {
            return Err(MissionError::invalid(
                "table",
                &table.table,
                format!("{}: no usable range from its means and sds", p.name),
            ));
        }
        inputs.push(InputSpec {
            name: p.name.clone(),
            unit: p.unit.clone(),
            lower: lo,
            upper: hi,
            scale,
        });
    }
    let s = InputSchema {
        table: format!("mission box over {}", table.table),
        inputs,
    };
    s.check()?;
    Ok(s)
}

/// The population (module docs), raw rows.
fn population(table: &StatsTable, schema: &InputSchema, spec: &SurrogateSpec) -> Result<Vec<f64>> {
    let d = schema.dim();
    let streams = Streams::new(spec.seed).domain(domains::POPULATION);
    let mut rows = Vec::new();
    for id in table
        .soil
        .ids
        .iter()
        .filter(|i| Some(i.id) != table.water_id)
    {
        let mut rng = streams.stream2(id.id, 0);
        for _ in 0..spec.population_per_soil {
            rows.push(rng.random_range(0.0..=spec.max_slope_deg));
            for (k, v) in id.values.iter().enumerate() {
                let n = Normal::new(v.mean, v.std.max(0.0)).map_err(|e| {
                    MissionError::invalid("table", &table.table, format!("soil {}: {e}", id.id))
                })?;
                let b = &schema.inputs[1 + k];
                rows.push(n.sample(&mut rng).clamp(b.lower, b.upper));
            }
        }
    }
    debug_assert_eq!(rows.len() % d, 0);
    Ok(rows)
}

/// The speed simulator of a mission: built-in or external.
pub enum SpeedSim {
    /// The built-in quasi-static maximum-speed solver.
    BuiltIn(Box<MaxSpeedSimulator>),
    /// An external process.
    External(Box<ExternalSimulator>),
}

impl SpeedSim {
    /// Starts the mission's simulator.
    pub fn new(vehicle: &Vehicle, external: Option<&ExternalSpec>, dim: usize) -> Result<Self> {
        Ok(match external {
            None => SpeedSim::BuiltIn(Box::new(MaxSpeedSimulator::new(
                vehicle.clone(),
                SpeedMethod::QuasiStatic,
            )?)),
            Some(e) => {
                let args: Vec<&str> = e.command[1..].iter().map(String::as_str).collect();
                let o = ExternalOptions::new(e.command[0].clone(), &args, dim, 1)
                    .with_timeout(Duration::from_secs_f64(e.timeout_s));
                SpeedSim::External(Box::new(ExternalSimulator::spawn(o).map_err(|e| {
                    MissionError::Simulator(format!("cannot start the external simulator: {e}"))
                })?))
            }
        })
    }

    /// As a [`Simulator`].
    pub fn as_dyn(&self) -> &dyn Simulator {
        match self {
            SpeedSim::BuiltIn(s) => s.as_ref(),
            SpeedSim::External(s) => s.as_ref(),
        }
    }
}

/// Trains the surrogate, or loads it from `cache` (a folder; `None`: no cache). `on_call`
/// sees `(calls, max_calls, min U)` after every AK-MCS iteration.
#[allow(clippy::too_many_arguments)]
pub fn speed_stage(
    table: &StatsTable,
    vehicle: &Vehicle,
    external: Option<&ExternalSpec>,
    threshold: f64,
    spec: &SurrogateSpec,
    cache: Option<&Path>,
    on_call: &mut dyn FnMut(usize, usize, f64),
) -> Result<SpeedStage> {
    let schema = schema(table, spec, external.is_some())?;
    let key = SpeedKey {
        model_version: MODEL_VERSION,
        vehicle: external.is_none().then_some(vehicle),
        external: external.map(|e| e.command.as_slice()),
        threshold,
        schema: &schema,
        soil: &table.soil,
        water_id: table.water_id,
        settings: spec,
    };
    let key_text = serde_json::to_string_pretty(&key)
        .map_err(|e| MissionError::invalid("cache key", "-", e.to_string()))?;
    let key_name = format!("speed-{:016x}", crate::cache::fnv1a(key_text.as_bytes()));
    let entry = cache.map(|c| c.join(&key_name));
    if let Some(dir) = &entry
        && let Some(stage) = load_entry(dir, &key_text, &schema, &key_name)?
    {
        return Ok(stage);
    }
    let sim = SpeedSim::new(vehicle, external, schema.dim())?;
    let raw_ls = SimulatorLimitState::new(sim.as_dyn(), 0, threshold)?;
    let ls = CoordLimitState::new(&raw_ls, schema.clone())?;
    let raw = population(table, &schema, spec)?;
    let mut coords = Population::from_rows(schema.to_coords(&raw), schema.dim())?;
    let marg = schema.coord_marginals();
    let d = marg.len();
    let mut x0 = lhs(
        spec.initial,
        d,
        &mut Streams::new(spec.seed)
            .domain(domains::INITIAL_DESIGN)
            .stream(0),
    );
    for (k, v) in x0.iter_mut().enumerate() {
        *v = marg[k % d].from_unit(*v);
    }
    let opts = AkMcsOptions {
        learning: Learning::U,
        u_stop: spec.u_stop,
        max_calls: spec.max_calls,
        gp: GpParams {
            restarts: 2,
            seed: spec.seed,
            ..GpParams::default()
        },
        refit: Refit::Geometric { ratio: 1.1 },
        seed: spec.seed,
        ..AkMcsOptions::default()
    };
    let max = spec.max_calls;
    let mut obs = |it: &Iteration| on_call(it.calls, max, it.criterion);
    let res = AkMcs::new(opts)
        .run_with_design(&ls, &mut coords, &x0, &mut obs)
        .map_err(|e| match external {
            Some(_) => MissionError::Simulator(e.to_string()),
            None => e.into(),
        })?;
    let target = Target {
        name: mobility_sim::inputs::MAX_SPEED.into(),
        unit: mobility_sim::inputs::MAX_SPEED_UNIT.into(),
        offset: threshold,
    };
    let surrogate = Surrogate::new(res.model, &schema.inputs, target)?;
    let record = SpeedRecord {
        history: res.history,
        calls: res.calls,
        stop: res.stop,
        pf_population: res.estimate.pf,
        population: raw.len() / d,
    };
    if let Some(dir) = &entry {
        save_entry(dir, &key_text, &surrogate, &record)?;
    }
    Ok(SpeedStage {
        model: GpSpeedModel::new(surrogate, &schema)?,
        schema,
        record,
        cached: false,
        entry,
        key_name,
    })
}

/// The cached stage at `dir` when its key matches.
fn load_entry(
    dir: &Path,
    key: &str,
    schema: &InputSchema,
    key_name: &str,
) -> Result<Option<SpeedStage>> {
    let Ok(stored) = std::fs::read_to_string(dir.join("key.json")) else {
        return Ok(None);
    };
    if stored != key {
        return Ok(None);
    }
    let (Ok(surrogate), Ok(history)) = (
        Surrogate::load(&dir.join("surrogate.ron")),
        std::fs::read_to_string(dir.join("record.json")),
    ) else {
        return Ok(None);
    };
    let Ok(record) = serde_json::from_str::<SpeedRecord>(&history) else {
        return Ok(None);
    };
    Ok(Some(SpeedStage {
        model: GpSpeedModel::new(surrogate, schema)?,
        schema: schema.clone(),
        record,
        cached: true,
        entry: Some(dir.to_path_buf()),
        key_name: key_name.to_string(),
    }))
}

/// Writes an entry (`cache::commit_entry`).
fn save_entry(dir: &Path, key: &str, s: &Surrogate, record: &SpeedRecord) -> Result<()> {
    crate::cache::commit_entry(dir, key, |tmp| {
        s.save(&tmp.join("surrogate.ron"))?;
        let rec = serde_json::to_string_pretty(record).map_err(|e| io_err(tmp, e))?;
        std::fs::write(tmp.join("record.json"), rec).map_err(|e| io_err(tmp, e))
    })
}
