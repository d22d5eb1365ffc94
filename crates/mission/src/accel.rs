//! The mission's model of the vertical acceleration along a path: a NARX model (Eq. 5.11)
//! that the MC-RRT* planners step along their edges (`planners::rrt::AccelCheck`), trained
//! on rides over the mission's own map ([`train_accel`], with a cache) or read from an
//! `ormp narx train` model file ([`load_accel_file`]).
//!
//! *The model* (Eq. 5.11, Sec. 5.2.3). The acceleration at path point `k` is a function of
//! the last `p` exogenous inputs and the last `q` accelerations, `p = q = lags` with lead 0
//! (the window ends at the current point, so a tree node can be stepped without the path
//! beyond it). The exogenous input is the height increment `u_k = h_k - h_{k-1}` (`u_0 = 0`,
//! [`Exogenous::Increments`]): the same information as the window's heights relative to its
//! oldest one, and invariant to a constant offset of the map (a DEM's mean height varies by
//! hundreds of metres, the ride does not). The default method is DENA (Sec. 5.2.3) with
//! NARX-Net base models, [`AccelMethod::DenaNet`]; DENA-GP (the dissertation's) and a
//! single GP-NARX are the others. Regularisation as in the Ch. 5 study (`xtask` `ch5::accel`):
//! the GP base models use the Matern 5/2 kernel with a noise ratio of at least 1e-2, the
//! networks two hidden layers of 32 and a weight decay of 1e-3 ([`train_options`]), because
//! the recursion feeds its own predictions back.
//!
//! *Output delay.* The heights are read under the vehicle's CoM, but its heave answers the
//! front axle's terrain ahead of it, which a lead-0 window does not hold. The model is
//! therefore trained to give, at point `k`, the acceleration at point `k - d` (`a'_k =
//! a_(k-d)`, 0 for `k < d`; [`delayed`]), `d = output_delay` steps of `ds`: a lead re-indexed
//! that keeps lead 0. A planner's step at point `k` returns the acceleration `d` points back.
//!
//! *Training rides* (Sec. 5.3.2: train on rides, test on a held-out one), deterministic from
//! [`AccelTrainSpec::seed`] (its own seed, so that missions with other seeds share a cached
//! model) and independent of the thread count:
//!
//! 1. *Terrains.* `rides` realizations of the table's height field (zero mean, its sd and
//!    squared-exponential correlation lengths, on the mean map's grid, as the physics
//!    re-check draws them in [`crate::verify`]), seeded by stream [`TERRAIN_STREAM`] of the
//!    [`domains::MISSION`] streams; each is added to the mean map and upsampled by
//!    [`upsample_cubic`] to at most [`RIDE_CELL`]. One terrain per ride.
//! 2. *Chords* ([`chords`]). Straight lines across the map from stream [`CHORD_STREAM`]: a
//!    uniform heading and a uniform point of the map inset by [`MARGIN_CELLS`] cells, the
//!    line through it clipped to that inset rectangle, redrawn until at least a third of the
//!    map's smaller side long.
//! 3. *Rides.* Each chord is driven as the verification drives a path: the cornering speed
//!    profile of the mission's `ride` settings followed by the speed controller
//!    (`kp = 4`, `ki = 0.4`), time limit `120 s + 3 L / top_speed`, sampled every `ds` m
//!    along the path (`narx_ensemble::ride::simulate_series_with`: `a_k` is the mean vertical
//!    acceleration over each `ds` interval), in parallel, collected in order.
//! 4. *Training and test.* The series (increments, delayed by `d`) of the first `rides - 1`
//!    rides train the model (`narx_ensemble::train`, seeded by the spec's seed); the last
//!    ride is the test ride. The score ([`AccelScore`]) is that of the recursion from rest
//!    (zero first accelerations, as a planner starts it) from step `w = first_step` on,
//!    against the "predict 0" error (the rms of the true accelerations).
//!
//! *Cache.* The key ([`AccelKey`]) holds [`ACCEL_VERSION`], the vehicle, the mean height
//! grid (size, georeference and a hash of its values), the table's height statistics, the
//! ride settings, `ds` and the training spec, written as JSON; its 64-bit FNV-1a hash names
//! the entry `<cache>/accel-<hash>/{key.json, model.ron, score.json}` (`model.ron` is a
//! [`ModelFile`]). As for the speed surrogate ([`crate::speed`]), an entry is used only when
//! its `key.json` equals the key byte for byte, and it is written to a temporary folder and
//! renamed into place.
//!
//! *Model files.* A file from `ormp narx train` must be steppable (lead 0, not an LSTM) and
//! record a `ds` equal to the mission's. A file records no output delay, so its model is
//! read with `d = 0` (what `ormp narx train` trains). It is scored on the test ride of a
//! default-sized training with the given seed, so its numbers compare with a trained
//! model's on the same map.

use std::path::{Path, PathBuf};
use std::time::Instant;

use mobility_sim::Vehicle;
use mobility_sim::ride::Path as RidePath;
use mobility_sim::ride::{CorneringLimit, Drive, PurePursuit, RideOptions, cornering_profile};
use narx_ensemble::net::MlpParams;
use narx_ensemble::ride::simulate_series_with;
use narx_ensemble::{
    Exogenous, GpNarxParams, Lags, Method, ModelFile, NarxError, NarxModel, Series, TrainOptions,
};
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use surrogate_gp::{GpParams, KernelKind, Noise};
use terrain_field::Grid;
use terrain_field::tables::{FieldStat, StatsTable};

use crate::cache::write_err as io_err;
use crate::error::{MissionError, Result};
use crate::spec::RideSpec;
use crate::verify::{RIDE_CELL, upsample_cubic};

/// Version of the recipe; part of the cache key.
pub const ACCEL_VERSION: &str = concat!("mission-accel/1 ormp ", env!("CARGO_PKG_VERSION"));

/// Stream (of the seed's [`domains::MISSION`] streams) of the training terrains.
pub const TERRAIN_STREAM: u64 = 6;
/// Stream of the chords.
pub const CHORD_STREAM: u64 = 7;
/// Inset of the chords from the map's edge, in cells of the mean map (bilinear reads and the
/// vehicle's wheels stay on the map).
pub const MARGIN_CELLS: f64 = 2.0;

/// The exogenous input of every trained model (module docs).
pub const INPUT: Exogenous = Exogenous::Increments;

/// The NARX method (RON-friendly names), mapping to [`Method`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AccelMethod {
    /// DENA with NARX-Net base models (Sec. 5.2.3 with the MLP base).
    #[default]
    DenaNet,
    /// DENA with GP-NARX base models (the dissertation's DENA).
    DenaGp,
    /// One GP-NARX model.
    GpNarx,
}

impl AccelMethod {
    /// The `narx_ensemble` method.
    pub fn method(self) -> Method {
        match self {
            AccelMethod::DenaNet => Method::DenaNet,
            AccelMethod::DenaGp => Method::DenaGp,
            AccelMethod::GpNarx => Method::GpNarx,
        }
    }
}

/// How to train a mission's acceleration model (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AccelTrainSpec {
    /// The method (default DENA-Net).
    pub method: AccelMethod,
    /// Ride paths (default 8); the last is held out as the test ride.
    pub rides: usize,
    /// Lags `p = q` (default 5), lead 0.
    pub lags: usize,
    /// Output delay `d` in steps of `ds` (default 1, module docs).
    pub output_delay: usize,
    /// Seed of the terrains, chords and training (default 1; its own, so that missions with
    /// other seeds share a cached model).
    pub seed: u64,
}

impl Default for AccelTrainSpec {
    fn default() -> Self {
        AccelTrainSpec {
            method: AccelMethod::DenaNet,
            rides: 8,
            lags: 5,
            output_delay: 1,
            seed: 1,
        }
    }
}

impl AccelTrainSpec {
    /// Checks the ranges; an error names the field (`accel.rides`, ...).
    pub fn check(&self) -> Result<()> {
        let range = |name: &str, v: usize, lo: usize, hi: usize| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(MissionError::invalid(
                    name,
                    v,
                    format!("must be in {lo}..={hi}"),
                ))
            }
        };
        range("accel.rides", self.rides, 2, 64)?;
        range("accel.lags", self.lags, 1, 20)?;
        range("accel.output_delay", self.output_delay, 0, 10)
    }
}

/// Where the model comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AccelSource {
    /// Trained on rides over the mission's map (module docs).
    Train(AccelTrainSpec),
    /// An `ormp narx train` model file.
    File(PathBuf),
}

impl Default for AccelSource {
    fn default() -> Self {
        AccelSource::Train(AccelTrainSpec::default())
    }
}

/// A model's numbers on the test ride (recursion from rest, from step `w = first_step` on).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelScore {
    /// The method's label (`DENA-Net`, ...).
    pub method: String,
    /// `trained on N rides`, or the model file.
    pub source: String,
    /// Training rides (the file's training series for a model file).
    pub training_rides: usize,
    /// Training rows (steps with a full window; 0 for a model file).
    pub training_rows: usize,
    /// Scored steps of the test ride.
    pub test_samples: usize,
    /// RMSE of the recursion from rest (zero first accelerations), as a planner runs it
    /// (m/s^2).
    pub test_rmse_from_rest: f64,
    /// Rms of the true test accelerations: the error of predicting 0 (m/s^2).
    pub test_rms_true: f64,
    /// Largest true `|a|` on the test ride.
    pub test_max_true: f64,
    /// Largest predicted `|a|` on it.
    pub test_max_predicted: f64,
    /// Rides (training and test) that reached the end of their chord.
    pub rides_completed: usize,
}

/// What the acceleration stage gives the planner and the report.
#[derive(Debug, Clone)]
pub struct AccelStage {
    /// The model, steppable (lead 0).
    pub model: NarxModel,
    /// What its input is (heights or their increments).
    pub input: Exogenous,
    /// Its sample spacing along a path (m).
    pub ds: f64,
    /// Its output delay `d` (steps of `ds`, module docs).
    pub output_delay: usize,
    /// Its numbers on the test ride.
    pub score: AccelScore,
    /// `accel-<hash>` when trained (cache or not), `None` for a model file.
    pub key_name: Option<String>,
    /// Whether it came from the cache.
    pub cached: bool,
    /// Seconds spent training and scoring in this call (0 on a cache hit; never part of
    /// anything that must be byte-identical between runs).
    pub train_s: f64,
}

/// The maps and settings the rides use.
pub struct AccelInputs<'a> {
    /// Mean height map.
    pub height: &'a Grid<f64>,
    /// Statistics table: its `height` gives the sd and the correlation lengths.
    pub table: &'a StatsTable,
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// How the rides drive.
    pub ride: RideSpec,
    /// Sample spacing along a path (m).
    pub ds: f64,
}

/// One ride over a chord.
#[derive(Debug, Clone)]
pub struct AccelRide {
    /// Start and end of the chord.
    pub chord: [[f64; 2]; 2],
    /// Heights under the path every `ds` (m).
    pub heights: Vec<f64>,
    /// The series, undelayed: `u` the height increments, `a` the interval-mean
    /// accelerations.
    pub series: Series,
    /// Whether the ride reached the end.
    pub completed: bool,
}

/// Everything a trained model depends on (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct AccelKey<'a> {
    /// [`ACCEL_VERSION`].
    pub version: &'static str,
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// Mean height grid: size, georeference `[xll, yll, cellsize, nodata]`, FNV-1a hash of
    /// its values' bytes.
    pub height: ((usize, usize), [f64; 4], String),
    /// The table's height statistics.
    pub height_stat: FieldStat,
    /// Ride settings.
    pub ride: RideSpec,
    /// Sample spacing (m).
    pub ds: f64,
    /// The training spec.
    pub train: &'a AccelTrainSpec,
}

/// The training options: `narx_ensemble`'s defaults with the Ch. 5 study's regularisation
/// (module docs) and lags `p = q = lags`, lead 0.
pub fn train_options(lags: usize) -> TrainOptions {
    let l = Lags::new(lags, lags);
    let gp = GpNarxParams::default();
    let mut t = TrainOptions {
        lags: l,
        gp: GpNarxParams {
            gp: GpParams {
                kernel: KernelKind::Matern52Ard,
                noise: Noise::Estimate {
                    lower: 1e-2,
                    upper: 1.0,
                },
                ..gp.gp
            },
            ..gp
        },
        net: MlpParams {
            hidden: vec![32, 32],
            weight_decay: 1e-3,
            ..MlpParams::default()
        },
        ..TrainOptions::default()
    };
    t.dena.lags = l;
    t.dena.added_lags = Vec::new();
    t
}

/// The series a model with an output delay of `d` steps is trained on: `u` as it is and
/// `a'_k = a_(k-d)`, 0 for `k < d` (at rest before the start); the last `d` accelerations
/// drop out.
pub fn delayed(s: &Series, d: usize) -> Series {
    let n = s.len();
    let mut a = vec![0.0; d.min(n)];
    a.extend_from_slice(&s.a[..n - d.min(n)]);
    Series { u: s.u.clone(), a }
}

fn height_stat(inp: &AccelInputs<'_>) -> Result<FieldStat> {
    inp.table.height.ok_or_else(|| {
        MissionError::invalid(
            "table",
            &inp.table.table,
            "no height statistics (the acceleration model's terrains need them)",
        )
    })
}

fn check_inputs(inp: &AccelInputs<'_>) -> Result<()> {
    if !(inp.ds > 0.0 && inp.ds.is_finite()) {
        return Err(MissionError::invalid(
            "accel ds",
            inp.ds,
            "must be positive",
        ));
    }
    if !(inp.ride.top_speed > 0.0 && inp.ride.top_speed.is_finite()) {
        return Err(MissionError::invalid(
            "ride.top_speed",
            inp.ride.top_speed,
            "must be positive",
        ));
    }
    Ok(())
}

/// `n` straight chords across `height`'s extent inset by [`MARGIN_CELLS`] cells, each at
/// least a third of the map's smaller side long, from `seed`'s [`CHORD_STREAM`] (module
/// docs).
pub fn chords(height: &Grid<f64>, n: usize, seed: u64) -> Result<Vec<[[f64; 2]; 2]>> {
    let cs = height.cellsize();
    let g = height.geo();
    let m = MARGIN_CELLS * cs;
    let (x0, y0) = (g.xll + m, g.yll + m);
    let (x1, y1) = (
        g.xll + height.ncols() as f64 * cs - m,
        g.yll + height.nrows() as f64 * cs - m,
    );
    let min_len = (height.ncols().min(height.nrows()) as f64 * cs) / 3.0;
    if !(x1 - x0 >= min_len && y1 - y0 >= min_len) {
        return Err(MissionError::invalid(
            "height",
            format!("{} x {} cells", height.ncols(), height.nrows()),
            "too small for the acceleration model's training chords",
        ));
    }
    let mut rng = Streams::new(seed)
        .domain(domains::MISSION)
        .stream(CHORD_STREAM);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let mut found = None;
        for _ in 0..10_000 {
            let theta = rng.random_range(0.0..std::f64::consts::TAU);
            let c = [rng.random_range(x0..=x1), rng.random_range(y0..=y1)];
            let d = [theta.cos(), theta.sin()];
            // The parameter range of the line c + t d inside the rectangle.
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for (ci, di, a, b) in [(c[0], d[0], x0, x1), (c[1], d[1], y0, y1)] {
                if di.abs() > 1e-12 {
                    let (t0, t1) = ((a - ci) / di, (b - ci) / di);
                    lo = lo.max(t0.min(t1));
                    hi = hi.min(t0.max(t1));
                }
            }
            if hi - lo >= min_len {
                let p = |t: f64| {
                    [
                        (c[0] + t * d[0]).clamp(x0, x1),
                        (c[1] + t * d[1]).clamp(y0, y1),
                    ]
                };
                found = Some([p(lo), p(hi)]);
                break;
            }
        }
        out.push(found.ok_or_else(|| {
            MissionError::invalid("height", "-", "no long enough chord found for a ride")
        })?);
    }
    Ok(out)
}

/// The `n` rides of the module docs (terrains, chords, rides), seeded by `seed`, in order.
pub fn rides(inp: &AccelInputs<'_>, n: usize, seed: u64) -> Result<Vec<AccelRide>> {
    check_inputs(inp)?;
    let stat = height_stat(inp)?;
    let h = inp.height;
    let (lx, ly) = stat.lengths.unwrap_or((h.cellsize(), h.cellsize()));
    let spec = crate::verify::height_uncertainty(h, stat.std, (lx, ly));
    let streams = Streams::new(seed).domain(domains::MISSION);
    let fields = spec.sample(n, streams.seed_for(TERRAIN_STREAM))?;
    let paths = chords(h, n, seed)?;
    let factor = (h.cellsize() / RIDE_CELL).ceil().max(1.0) as usize;
    let limit = CorneringLimit {
        lateral: inp.ride.lateral_accel,
        top: inp.ride.top_speed,
        ..CorneringLimit::default()
    };
    fields
        .par_iter()
        .zip(paths.par_iter())
        .enumerate()
        .map(|(i, (z, chord))| -> Result<AccelRide> {
            let d = h.data().iter().zip(z.data()).map(|(m, e)| m + e).collect();
            let terrain = upsample_cubic(&h.with_data(d)?, factor)?;
            let path = RidePath::new(chord)?;
            let profile = cornering_profile(&path, &PurePursuit::default(), &limit)?;
            let mut o = RideOptions::new(Drive::SpeedProfile {
                profile,
                kp: 4.0,
                ki: 0.4,
            });
            o.t_end = 120.0 + 3.0 * path.length() / inp.ride.top_speed;
            let (s, summary) = simulate_series_with(inp.vehicle, &terrain, &path, inp.ds, o)
                .map_err(|e| {
                    MissionError::Simulator(format!(
                        "acceleration model, training ride {} of {n}: {e}",
                        i + 1
                    ))
                })?;
            Ok(AccelRide {
                chord: *chord,
                series: Series {
                    u: INPUT.from_heights(&s.u),
                    a: s.a,
                },
                heights: s.u,
                completed: summary.completed,
            })
        })
        .collect()
}

/// Test-ride numbers of `model` on `test` (already delayed and in the model's input), from
/// step `first_step` on: `(samples, rmse from rest, rms true, max true, max predicted)`.
fn test_numbers(model: &NarxModel, test: &Series) -> Result<(usize, f64, f64, f64, f64)> {
    let w = model.first_step();
    if test.len() <= w {
        return Err(MissionError::invalid(
            "accel",
            format!("{} test samples", test.len()),
            format!("the test ride is shorter than the model's window of {w} steps"),
        ));
    }
    let pred = model
        .predict_mean(&test.u, &vec![0.0; w])
        .map_err(|e| narx_err("accel", "test ride", e))?;
    let t = &test.a[w..];
    let p = &pred[w..];
    let mx = |v: &[f64]| v.iter().map(|a| a.abs()).fold(0.0, f64::max);
    let rms = (t.iter().map(|a| a * a).sum::<f64>() / t.len() as f64).sqrt();
    Ok((t.len(), narx_ensemble::rmse(p, t), rms, mx(t), mx(p)))
}

fn narx_err(name: &str, value: impl std::fmt::Display, e: NarxError) -> MissionError {
    MissionError::invalid(name, value, e.to_string())
}

fn hash_f64(v: &[f64]) -> String {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    format!("{:016x}", crate::cache::fnv1a(&bytes))
}

/// The cache key of a training as JSON, and its entry name `accel-<hash>`.
pub fn accel_key(inp: &AccelInputs<'_>, spec: &AccelTrainSpec) -> Result<(String, String)> {
    let g = inp.height.geo();
    let key = AccelKey {
        version: ACCEL_VERSION,
        vehicle: inp.vehicle,
        height: (
            (inp.height.ncols(), inp.height.nrows()),
            [g.xll, g.yll, g.cellsize, g.nodata],
            hash_f64(inp.height.data()),
        ),
        height_stat: height_stat(inp)?,
        ride: inp.ride,
        ds: inp.ds,
        train: spec,
    };
    let text = serde_json::to_string_pretty(&key)
        .map_err(|e| MissionError::invalid("cache key", "-", e.to_string()))?;
    let name = format!("accel-{:016x}", crate::cache::fnv1a(text.as_bytes()));
    Ok((text, name))
}

/// Trains the model on rides over the mission's map (module docs), or loads it from
/// `cache` (a folder; `None`: no cache).
pub fn train_accel(
    inp: &AccelInputs<'_>,
    spec: &AccelTrainSpec,
    cache: Option<&Path>,
) -> Result<AccelStage> {
    spec.check()?;
    check_inputs(inp)?;
    let (key_text, key_name) = accel_key(inp, spec)?;
    let entry = cache.map(|c| c.join(&key_name));
    if let Some(dir) = &entry
        && let Some((file, score)) = load_entry(dir, &key_text)
    {
        return Ok(AccelStage {
            model: file.model,
            input: file.input,
            ds: inp.ds,
            output_delay: spec.output_delay,
            score,
            key_name: Some(key_name),
            cached: true,
            train_s: 0.0,
        });
    }
    let t0 = Instant::now();
    let all = rides(inp, spec.rides, spec.seed)?;
    let d = spec.output_delay;
    let (train, test) = all.split_at(all.len() - 1);
    let train_series: Vec<Series> = train.iter().map(|r| delayed(&r.series, d)).collect();
    let method = spec.method.method();
    let opts = train_options(spec.lags);
    let model = narx_ensemble::train(method, &train_series, &opts, spec.seed)
        .map_err(|e| narx_err("accel.method", method.label(), e))?;
    model
        .step_history()
        .map_err(|e| narx_err("accel.method", method.label(), e))?;
    let (n, rmse, rms, max_t, max_p) = test_numbers(&model, &delayed(&test[0].series, d))?;
    let w = opts.lags.first_step();
    let score = AccelScore {
        method: method.label().into(),
        source: format!("trained on {} rides", train.len()),
        training_rides: train.len(),
        training_rows: train_series.iter().map(|s| s.len().saturating_sub(w)).sum(),
        test_samples: n,
        test_rmse_from_rest: rmse,
        test_rms_true: rms,
        test_max_true: max_t,
        test_max_predicted: max_p,
        rides_completed: all.iter().filter(|r| r.completed).count(),
    };
    let file = ModelFile::new(
        method,
        opts.lags,
        Some(inp.ds),
        train_series.len(),
        model.clone(),
    )
    .with_input(INPUT);
    if let Some(dir) = &entry {
        save_entry(dir, &key_text, &file, &score)?;
    }
    Ok(AccelStage {
        model,
        input: INPUT,
        ds: inp.ds,
        output_delay: d,
        score,
        key_name: Some(key_name),
        cached: false,
        train_s: t0.elapsed().as_secs_f64(),
    })
}

/// Loads an `ormp narx train` model file (module docs): it must be steppable and record a
/// `ds` equal to `inp.ds` (within 1e-9 m). Its score is that of the test ride of a
/// default-sized training seeded by `seed`.
pub fn load_accel_file(inp: &AccelInputs<'_>, path: &Path, seed: u64) -> Result<AccelStage> {
    check_inputs(inp)?;
    let shown = path.display();
    let file = ModelFile::load(path).map_err(|e| narx_err("accel.model", &shown, e))?;
    file.model
        .step_history()
        .map_err(|e| narx_err("accel.model", &shown, e))?;
    let Some(fds) = file.ds else {
        return Err(MissionError::invalid(
            "accel.model",
            &shown,
            format!(
                "the file records no sample spacing ds; the mission samples every {} m",
                inp.ds
            ),
        ));
    };
    if (fds - inp.ds).abs() > 1e-9 {
        return Err(MissionError::invalid(
            "accel.model",
            &shown,
            format!(
                "the model was trained with ds = {fds} m, the mission samples every ds = {} m",
                inp.ds
            ),
        ));
    }
    let t0 = Instant::now();
    let n = AccelTrainSpec::default().rides;
    let all = rides(inp, n, seed)?;
    let test = &all[n - 1];
    let (samples, rmse, rms, max_t, max_p) = test_numbers(
        &file.model,
        &Series {
            u: file.input.from_heights(&test.heights),
            a: test.series.a.clone(),
        },
    )?;
    let score = AccelScore {
        method: file.method.label().into(),
        source: shown.to_string(),
        training_rides: file.training_series,
        training_rows: 0,
        test_samples: samples,
        test_rmse_from_rest: rmse,
        test_rms_true: rms,
        test_max_true: max_t,
        test_max_predicted: max_p,
        rides_completed: all.iter().filter(|r| r.completed).count(),
    };
    Ok(AccelStage {
        model: file.model,
        input: file.input,
        ds: fds,
        output_delay: 0,
        score,
        // The file's identity for the results cache: a hash of its bytes.
        key_name: std::fs::read(path)
            .ok()
            .map(|b| format!("file-{:016x}", crate::cache::fnv1a(&b))),
        cached: false,
        train_s: t0.elapsed().as_secs_f64(),
    })
}

/// The cached model and score at `dir` when its key matches (anything unreadable: a miss).
fn load_entry(dir: &Path, key: &str) -> Option<(ModelFile, AccelScore)> {
    let stored = std::fs::read_to_string(dir.join("key.json")).ok()?;
    if stored != key {
        return None;
    }
    let file = ModelFile::load(&dir.join("model.ron")).ok()?;
    let score = std::fs::read_to_string(dir.join("score.json")).ok()?;
    Some((file, serde_json::from_str(&score).ok()?))
}

/// Writes an entry (`cache::commit_entry`).
fn save_entry(dir: &Path, key: &str, file: &ModelFile, score: &AccelScore) -> Result<()> {
    crate::cache::commit_entry(dir, key, |tmp| {
        let model = tmp.join("model.ron");
        file.save(&model)
            .map_err(|e| io_err(&model, e.to_string()))?;
        let text = serde_json::to_string_pretty(score).map_err(|e| io_err(tmp, e))?;
        std::fs::write(tmp.join("score.json"), text).map_err(|e| io_err(tmp, e))
    })
}
