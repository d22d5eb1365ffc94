//! The during-mission loop's two front-end calls: [`run_update`] (what the speeds observed
//! so far say about the rest of the planned path) and [`run_replan`] (a new path from the
//! current position on the posterior fields), both on a mission file as
//! [`crate::pipeline::run_mission`] runs it (same inputs, surrogate and cache, same seeds'
//! streams plus stream 4 of domain `mission` for the resampling). The method is in
//! [`crate::during`].

use std::time::Instant;

use ormp_core::streams::{Streams, domains};
use reliability::mmr::{MapSamples, MapSamplesOptions};

use crate::during::{
    Observation, RestForecast, UpdateSettings, log_likelihoods, systematic, update_mission,
    weighted_mmr, weights,
};
use crate::error::{MissionError, Result};
use crate::gonogo::{GoNoGoOptions, smr_gonogo};
use crate::inputs::Inputs;
use crate::pipeline::{Observer, Outcome, Resolved, RunOptions, accel_heights, prepare, workspace};
use crate::route::plan_route;
use crate::spec::Mission;

/// Refuses a slope-ID mission before any work (the update conditions map-wide samples of
/// the height field).
fn needs_heights(m: &Mission, what: &str) -> Result<()> {
    if m.spec.height.is_none() {
        return Err(MissionError::invalid(
            "slope_ids",
            "a slope-ID mission",
            format!(
                "{what} updates map-wide samples of the height and soil fields and needs a \
                 height map; along one path over ID maps, `ormp update --path P.csv \
                 --observations O.csv` updates the slope- and soil-ID fields (Eqs. 3.29-3.41)"
            ),
        ));
    }
    Ok(())
}

fn settings<'a>(
    m: &Mission,
    inputs: &'a Inputs,
    r: &Resolved,
    noise: f64,
) -> Result<UpdateSettings<'a>> {
    Ok(UpdateSettings {
        table: &inputs.table,
        height: inputs.heights("the during-mission update")?,
        soil_ids: &inputs.soil_ids,
        kl: MapSamplesOptions {
            n: m.spec.monte_carlo.planning,
            seed: 0,
            energy: m.spec.monte_carlo.energy,
            node_spacing: r.node_spacing,
        },
        threshold: m.spec.thresholds.speed,
        spacing: r.speed_spacing,
        slope_step: r.slope_step,
        noise,
    })
}

/// The rest of `path` given `observations` (module docs), on the mission's verification
/// samples.
pub fn run_update(
    m: &Mission,
    opts: &RunOptions,
    obs: &dyn Observer,
    path: &[[f64; 2]],
    observations: &[Observation],
    noise: f64,
) -> Result<RestForecast> {
    needs_heights(m, "`ormp update --mission`")?;
    let (inputs, r, speed, _) = prepare(m, opts, obs, &mut Vec::new())?;
    let t = Instant::now();
    obs.begin("updating on the observations", None);
    let streams = Streams::new(m.spec.seed).domain(domains::MISSION);
    let f = update_mission(
        &settings(m, &inputs, &r, noise)?,
        &speed.model,
        path,
        observations,
        m.spec.monte_carlo.verification,
        streams.seed_for(1),
    )?;
    obs.end("updating on the observations", t.elapsed().as_secs_f64());
    Ok(f)
}

/// A new path from the current position (module docs) and the update it rests on. The
/// outcome's mission has its start moved to the current position; it has no physics
/// re-check (the fresh terrains would not be conditioned on the observations).
pub fn run_replan(
    m: &Mission,
    opts: &RunOptions,
    obs: &dyn Observer,
    path: &[[f64; 2]],
    observations: &[Observation],
    noise: f64,
) -> Result<(Outcome, RestForecast)> {
    needs_heights(m, "`ormp replan`")?;
    let mut timings = Vec::new();
    let (inputs, resolved, speed, accel) = prepare(m, opts, obs, &mut timings)?;
    let spec = &m.spec;
    let streams = Streams::new(spec.seed).domain(domains::MISSION);
    let u = settings(m, &inputs, &resolved, noise)?;
    let t = Instant::now();
    obs.begin("updating on the observations", None);
    let forecast = update_mission(
        &u,
        &speed.model,
        path,
        observations,
        spec.monte_carlo.verification,
        streams.seed_for(1),
    )?;
    // The planning samples' posterior.
    let kl = MapSamplesOptions {
        seed: streams.seed_for(0),
        ..u.kl
    };
    let ms = MapSamples::new(&inputs.table, Some(u.height), &inputs.soil_ids, &kl)?;
    let (ll, _) = log_likelihoods(&ms, &speed.model, path, observations, u.slope_step, noise)?;
    let (w, _) = weights(&ll);
    let idx = systematic(&w, ms.samples(), &mut streams.stream(4));
    let post = ms.resampled(&idx)?;
    step(
        obs,
        "updating on the observations",
        "update",
        t,
        &mut timings,
    );

    let t = Instant::now();
    obs.begin("GO/NO-GO map (posterior)", None);
    let maps = smr_gonogo(
        &post,
        &speed.model,
        &GoNoGoOptions {
            cell: resolved.gonogo_cell,
            slope_step: resolved.slope_step,
            threshold: spec.thresholds.speed,
            target: spec.targets.speed,
        },
    )?;
    let mut moved = m.clone();
    moved.spec.start = forecast.position.0;
    obs.maps(&inputs, &maps, &moved);
    step(
        obs,
        "GO/NO-GO map (posterior)",
        "GO/NO-GO map",
        t,
        &mut timings,
    );

    let t = Instant::now();
    obs.begin(&format!("replanning ({})", spec.planner.kind.name()), None);
    let smooth = accel_heights(m, u.height, &post)?;
    let route = plan_route(
        &*workspace(m, &maps)?,
        Some(&post),
        &speed.model,
        accel
            .as_ref()
            .map(|a| (a, smooth.as_ref().unwrap_or(&post))),
        &spec.thresholds,
        &spec.targets,
        moved.spec.start,
        spec.goal,
        &resolved.route,
    )?;
    step(obs, "replanning", "planning", t, &mut timings);

    let t = Instant::now();
    obs.begin("verification: weighted MMR_v on fresh samples", None);
    let check = weighted_mmr(
        &u,
        &speed.model,
        path,
        observations,
        &route.path,
        spec.monte_carlo.verification,
        streams.seed_for(1),
    )?;
    step(
        obs,
        "verification: weighted MMR_v",
        "verification: MMR_v",
        t,
        &mut timings,
    );
    Ok((
        Outcome {
            mission: moved,
            kl_terms: post.expansion_terms(),
            resolved,
            speed,
            accel,
            maps,
            route,
            check,
            physics: None,
            timings,
            inputs,
            results_cached: false,
        },
        forecast,
    ))
}

/// Ends step `shown` begun at `t`: tells the observer, records the seconds under `key`.
fn step(obs: &dyn Observer, shown: &str, key: &str, t: Instant, timings: &mut Vec<(String, f64)>) {
    let s = t.elapsed().as_secs_f64();
    obs.end(shown, s);
    timings.push((key.to_string(), s));
}
