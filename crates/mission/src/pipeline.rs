//! One mission from its file to a verified path ([`run_mission`]):
//!
//! 1. the inputs, read and cross-checked ([`crate::inputs`]);
//! 2. the speed surrogate, trained by AK-MCS on the vehicle's simulator or taken from the
//!    cache ([`crate::speed`]);
//! 3. map-wide Monte Carlo samples of the height and soil fields (KL, Eqs. 5.5-5.6), the
//!    SMR and GO/NO-GO maps (Eqs. 5.33-5.36, [`crate::gonogo`]);
//! 4. the path ([`crate::route`]);
//! 5. its verification on fresh samples and terrains ([`crate::verify`]).
//!
//! *Seeds.* The mission seed's [`domains::MISSION`] streams give the planning samples
//! (stream 0), the verification samples (1), the physics terrains (2) and the tree search
//! (3); the surrogate has its own seed ([`crate::spec::SurrogateSpec::seed`]). Every step
//! is deterministic whatever the thread count.
//!
//! *Cache.* With [`RunOptions::cache`], the surrogate is cached by what it depends on
//! ([`crate::speed`]), and steps 3-5 by everything they depend on ([`crate::cache`]): a
//! second run of an unchanged mission reads its results back.
//!
//! The pipeline prints nothing: an [`Observer`] sees each step begin, progress and end.

use std::borrow::Cow;
use std::path::PathBuf;
use std::time::Instant;

use ormp_core::streams::{Streams, domains};
use planners::{GoMap, RrtOptions};
use reliability::mmr::{MapSamples, MapSamplesOptions};
use serde::Serialize;

use crate::accel::{AccelInputs, AccelSource, AccelStage, load_accel_file, train_accel};
use crate::cache::{self, ResultEntry, ResultKey};
use crate::error::{MissionError, Result};
use crate::gonogo::{GoNoGoOptions, SmrGoNoGo, passable_map, smr_gonogo};
use crate::inputs::Inputs;
use crate::route::{Route, RouteOptions, plan_route};
use crate::spec::{Mission, PlannerKind};
use crate::speed::{SpeedSim, SpeedStage, speed_stage};
use crate::verify::{
    MmrCheck, PhysicsCheck, RIDE_CELL, VerifyInputs, mmr_check, physics_check, upsample_cubic,
};

/// Sees the pipeline's steps (all methods default to doing nothing).
pub trait Observer: Sync {
    /// A step begins; `total` units of work when known.
    fn begin(&self, _step: &str, _total: Option<u64>) {}
    /// Units done so far in the current step, with a short note.
    fn progress(&self, _done: u64, _note: &str) {}
    /// The step ended after `seconds`.
    fn end(&self, _step: &str, _seconds: f64) {}
    /// The SMR and GO/NO-GO maps are ready (before planning, so that a front end can show
    /// them even when no path exists).
    fn maps(&self, _inputs: &Inputs, _maps: &SmrGoNoGo, _mission: &Mission) {}
}

/// An observer that ignores everything.
pub struct Silent;

impl Observer for Silent {}

/// How to run a mission.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Cache folder of the speed surrogates; `None`: train afresh and keep nothing.
    pub cache: Option<PathBuf>,
}

/// The mission's lengths and sizes with their defaults resolved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Resolved {
    /// Cell of the height map (m).
    pub map_cell: f64,
    /// Cell of the GO/NO-GO map (m).
    pub gonogo_cell: f64,
    /// Arc length between speed points (m).
    pub speed_spacing: f64,
    /// Base of the grades' central differences (m).
    pub slope_step: f64,
    /// KL node spacing (m).
    pub node_spacing: f64,
    /// The route options.
    pub route: RouteOptions,
}

/// Everything a mission run produced.
pub struct Outcome {
    /// The mission.
    pub mission: Mission,
    /// Its inputs.
    pub inputs: Inputs,
    /// Resolved settings.
    pub resolved: Resolved,
    /// The speed surrogate.
    pub speed: SpeedStage,
    /// The acceleration model of MC-RRT* (`None` for the other planners).
    pub accel: Option<AccelStage>,
    /// KL terms of the map-wide expansions.
    pub kl_terms: Vec<usize>,
    /// SMR and GO/NO-GO maps.
    pub maps: SmrGoNoGo,
    /// The path.
    pub route: Route,
    /// MMR_v on fresh samples.
    pub check: MmrCheck,
    /// The physics re-check (`None` with `physics_terrains: 0`).
    pub physics: Option<PhysicsCheck>,
    /// Wall-clock seconds per step (not part of `report.json`: they vary run to run).
    pub timings: Vec<(String, f64)>,
    /// Whether the maps, path and verification came from the cache.
    pub results_cached: bool,
}

/// Resolves a mission's defaults against its height map's cell.
pub fn resolve(m: &Mission, cell: f64) -> Resolved {
    let p = &m.spec.planner;
    let gonogo_cell = p.gonogo_cell.unwrap_or(cell);
    let rrt = RrtOptions {
        iterations: p.iterations,
        range: p.range.unwrap_or(3.0 * gonogo_cell),
        goal_bias: p.goal_bias,
        neighbours: p.neighbours.mode(),
        seed: Streams::new(m.spec.seed)
            .domain(domains::MISSION)
            .seed_for(3),
        ..RrtOptions::default()
    };
    let speed_spacing = p.speed_spacing.unwrap_or(0.5 * cell);
    let slope_step = p.slope_step.unwrap_or(cell);
    Resolved {
        map_cell: cell,
        gonogo_cell,
        speed_spacing,
        slope_step,
        node_spacing: m.spec.monte_carlo.node_spacing.unwrap_or(0.5 * cell),
        route: RouteOptions {
            kind: p.kind,
            rrt,
            speed_spacing,
            slope_step,
            shortcut: p.shortcut,
        },
    }
}

/// Runs `mission` (module docs).
pub fn run_mission(mission: &Mission, opts: &RunOptions, obs: &dyn Observer) -> Result<Outcome> {
    let spec = &mission.spec;
    let mut timings = Vec::new();

    let (inputs, resolved, speed, accel) = prepare(mission, opts, obs, &mut timings)?;

    // The results after the surrogate, from the cache when they are there.
    let key = match &opts.cache {
        Some(c) => {
            let text = ResultKey::new(spec, &inputs, speed.key_name.clone())?
                .with_accel(accel.as_ref().and_then(|a| a.key_name.clone()))
                .text()?;
            Some((cache::entry_dir(c, &text), text))
        }
        None => None,
    };
    if let Some((dir, text)) = &key
        && let Some(hit) = cache::load(dir, text)
    {
        let t = Instant::now();
        obs.begin("results (from the cache)", None);
        let maps = hit.maps(spec.targets.speed)?;
        obs.maps(&inputs, &maps, mission);
        step(obs, "results (from the cache)", t, &mut timings);
        return Ok(Outcome {
            mission: mission.clone(),
            resolved,
            speed,
            accel,
            kl_terms: hit.kl_terms,
            maps,
            route: hit.route,
            check: hit.check,
            physics: hit.physics,
            timings,
            inputs,
            results_cached: true,
        });
    }

    let (ms_terms, maps, route, check, physics) = compute(
        mission,
        &inputs,
        &resolved,
        (&speed, accel.as_ref()),
        obs,
        &mut timings,
    )?;
    let kl_terms = ms_terms;
    if let Some((dir, text)) = &key {
        let entry = ResultEntry::of(&maps, &kl_terms, &route, &check, physics.as_ref());
        cache::save(dir, text, &entry)?;
    }
    Ok(Outcome {
        mission: mission.clone(),
        resolved,
        speed,
        accel,
        kl_terms,
        maps,
        route,
        check,
        physics,
        timings,
        inputs,
        results_cached: false,
    })
}

/// Steps 3-5: samples, maps, path, verification.
#[allow(clippy::type_complexity)]
fn compute(
    mission: &Mission,
    inputs: &Inputs,
    resolved: &Resolved,
    (speed, accel): (&SpeedStage, Option<&AccelStage>),
    obs: &dyn Observer,
    timings: &mut Vec<(String, f64)>,
) -> Result<(Vec<usize>, SmrGoNoGo, Route, MmrCheck, Option<PhysicsCheck>)> {
    let spec = &mission.spec;
    let streams = Streams::new(spec.seed).domain(domains::MISSION);
    if inputs.slope_ids.is_some() {
        return compute_by_id(mission, inputs, resolved, speed, obs, timings);
    }
    let height = inputs.heights("a height mission")?;
    let t = Instant::now();
    obs.begin("GO/NO-GO map", None);
    let kl = MapSamplesOptions {
        n: spec.monte_carlo.planning,
        seed: streams.seed_for(0),
        energy: spec.monte_carlo.energy,
        node_spacing: resolved.node_spacing,
    };
    let ms = MapSamples::new(&inputs.table, Some(height), &inputs.soil_ids, &kl)?;
    let maps = smr_gonogo(
        &ms,
        &speed.model,
        &GoNoGoOptions {
            cell: resolved.gonogo_cell,
            slope_step: resolved.slope_step,
            threshold: spec.thresholds.speed,
            target: spec.targets.speed,
        },
    )?;
    step(obs, "GO/NO-GO map", t, timings);
    obs.maps(inputs, &maps, mission);

    let t = Instant::now();
    obs.begin(&format!("planning ({})", spec.planner.kind.name()), None);
    let smooth = accel_heights(mission, height, &ms)?;
    let route = plan_route(
        &*workspace(mission, &maps)?,
        Some(&ms),
        &speed.model,
        accel.map(|a| (a, smooth.as_ref().unwrap_or(&ms))),
        &spec.thresholds,
        &spec.targets,
        spec.start,
        spec.goal,
        &resolved.route,
    )?;
    step(obs, "planning", t, timings);

    let vin = VerifyInputs {
        table: &inputs.table,
        height,
        soil_ids: &inputs.soil_ids,
        kl,
        speed_threshold: spec.thresholds.speed,
        accel_threshold: spec.thresholds.accel,
        spacing: resolved.speed_spacing,
        slope_step: resolved.slope_step,
        ride: spec.ride,
    };
    let t = Instant::now();
    let nv = spec.monte_carlo.verification;
    obs.begin("verification: MMR_v on fresh samples", Some(nv as u64));
    let check = mmr_check(
        &vin,
        &speed.model,
        &route.path,
        nv,
        streams.seed_for(1),
        |d| obs.progress(d as u64, ""),
    )?;
    step(obs, "verification: MMR_v", t, timings);

    let k = spec.monte_carlo.physics_terrains;
    let physics = if k > 0 {
        let t = Instant::now();
        obs.begin("verification: physics rides", None);
        let sim = SpeedSim::new(&inputs.vehicle, spec.simulator.as_ref(), speed.schema.dim())?;
        let p = physics_check(
            &vin,
            &speed.model,
            &sim,
            &inputs.vehicle,
            &route.path,
            k,
            streams.seed_for(2),
        )
        .map_err(|e| match (&spec.simulator, e) {
            // The external simulator's failure is a simulator failure here too.
            (Some(_), MissionError::Reliability(r)) => MissionError::Simulator(r.to_string()),
            (_, e) => e,
        })?;
        step(obs, "verification: physics", t, timings);
        Some(p)
    } else {
        None
    };
    Ok((ms.expansion_terms(), maps, route, check, physics))
}

/// The heights the MC planners' acceleration steps read: the planning samples `ms` with the
/// mean map upsampled by Catmull-Rom to [`RIDE_CELL`] (`MapSamples::with_height_mean`),
/// the terrain the accel model's training rides drove on (a bilinear read of a coarse DEM
/// puts a grade kink at every cell edge, which the model would read as a jolt). The grades
/// of the speed checks stay on the planning samples themselves, as the verification reads
/// them. `None` for the other planners.
pub(crate) fn accel_heights(
    m: &Mission,
    height: &terrain_field::Grid<f64>,
    ms: &MapSamples,
) -> Result<Option<MapSamples>> {
    if !m.spec.planner.kind.checks_accel() {
        return Ok(None);
    }
    let factor = (height.cellsize() / RIDE_CELL).ceil().max(1.0) as usize;
    Ok(Some(ms.with_height_mean(upsample_cubic(height, factor)?)?))
}

/// The planner's workspace: the GO/NO-GO map, or every passable cell for MC-RRT*.
pub(crate) fn workspace<'a>(m: &Mission, maps: &'a SmrGoNoGo) -> Result<Cow<'a, GoMap>> {
    if m.spec.planner.kind == PlannerKind::McRrtStar {
        Ok(Cow::Owned(passable_map(maps)?))
    } else {
        Ok(Cow::Borrowed(&maps.gonogo))
    }
}

/// Steps 3-5 of a slope-ID mission ([`crate::by_id`]).
#[allow(clippy::type_complexity)]
fn compute_by_id(
    mission: &Mission,
    inputs: &Inputs,
    resolved: &Resolved,
    speed: &SpeedStage,
    obs: &dyn Observer,
    timings: &mut Vec<(String, f64)>,
) -> Result<(Vec<usize>, SmrGoNoGo, Route, MmrCheck, Option<PhysicsCheck>)> {
    let spec = &mission.spec;
    let (plan_seed, verify_seed) = crate::by_id::seeds(mission);
    let t = Instant::now();
    obs.begin("GO/NO-GO map (by ID)", None);
    let maps = crate::by_id::id_gonogo(
        inputs,
        &speed.model,
        spec.thresholds.speed,
        spec.targets.speed,
        (spec.monte_carlo.planning, plan_seed),
    )?;
    step(obs, "GO/NO-GO map", t, timings);
    obs.maps(inputs, &maps, mission);
    let t = Instant::now();
    obs.begin(&format!("planning ({})", spec.planner.kind.name()), None);
    let route = plan_route(
        &maps.gonogo,
        None,
        &speed.model,
        None,
        &spec.thresholds,
        &spec.targets,
        spec.start,
        spec.goal,
        &resolved.route,
    )?;
    step(obs, "planning", t, timings);
    let t = Instant::now();
    let nv = spec.monte_carlo.verification;
    obs.begin("verification: MMR_v on fresh samples", None);
    let check = crate::by_id::id_mmr_check(
        inputs,
        &speed.model,
        &route.path,
        (spec.thresholds.speed, resolved.speed_spacing),
        (nv, verify_seed),
    )?;
    step(obs, "verification: MMR_v", t, timings);
    Ok((Vec::new(), maps, route, check, None))
}

/// Steps 1-2: the inputs (with the endpoints inside the grade margin), the resolved
/// settings and the speed surrogate; each step's seconds go to `timings`.
#[allow(clippy::type_complexity)]
pub(crate) fn prepare(
    mission: &Mission,
    opts: &RunOptions,
    obs: &dyn Observer,
    timings: &mut Vec<(String, f64)>,
) -> Result<(Inputs, Resolved, SpeedStage, Option<AccelStage>)> {
    let spec = &mission.spec;
    let t = Instant::now();
    obs.begin("inputs", None);
    let inputs = Inputs::load(mission)?;
    let resolved = resolve(mission, inputs.cellsize());
    if inputs.slope_ids.is_some() {
        // The maps of a slope-ID mission are on the ID grid; no grade is read.
        if (resolved.gonogo_cell - resolved.map_cell).abs() > 1e-9 * resolved.map_cell {
            return Err(MissionError::invalid(
                "planner.gonogo_cell",
                resolved.gonogo_cell,
                format!(
                    "a slope-ID mission's GO/NO-GO map is its ID grid of {} m cells: leave \
                     gonogo_cell out",
                    resolved.map_cell
                ),
            ));
        }
    } else {
        for (name, p) in [("start", spec.start), ("goal", spec.goal)] {
            inputs.check_endpoint(name, p, resolved.slope_step)?;
        }
    }
    step(obs, "inputs", t, timings);
    let t = Instant::now();
    obs.begin(
        "speed surrogate (AK-MCS)",
        Some(spec.surrogate.max_calls as u64),
    );
    let speed = speed_stage(
        &inputs.table,
        &inputs.vehicle,
        spec.simulator.as_ref(),
        spec.thresholds.speed,
        &spec.surrogate,
        opts.cache.as_deref(),
        &mut |calls, _, u| obs.progress(calls as u64, &format!("min U {u:.2}")),
    )?;
    step(obs, "speed surrogate (AK-MCS)", t, timings);
    let accel = if spec.planner.kind.checks_accel() {
        let t = Instant::now();
        let name = match &spec.accel {
            AccelSource::Train(a) => format!(
                "acceleration model ({} on {} rides)",
                a.method.method().label(),
                a.rides
            ),
            AccelSource::File(p) => format!("acceleration model ({})", p.display()),
        };
        obs.begin(&name, None);
        let inp = AccelInputs {
            height: inputs.heights("MC-RRT*")?,
            table: &inputs.table,
            vehicle: &inputs.vehicle,
            ride: spec.ride,
            ds: spec.ride.ds,
        };
        let a = match &spec.accel {
            AccelSource::Train(a) => train_accel(&inp, a, opts.cache.as_deref())?,
            AccelSource::File(p) => load_accel_file(&inp, &mission.resolve(p), spec.seed)?,
        };
        step(obs, "acceleration model", t, timings);
        Some(a)
    } else {
        None
    };
    Ok((inputs, resolved, speed, accel))
}

/// Ends step `name` begun at `t`: tells the observer, records its seconds.
fn step(obs: &dyn Observer, name: &str, t: Instant, timings: &mut Vec<(String, f64)>) {
    let s = t.elapsed().as_secs_f64();
    obs.end(name, s);
    timings.push((name.to_string(), s));
}
