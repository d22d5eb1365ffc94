//! During-mission updating of a path's MMR (dissertation Sec. 3.2.3, Eqs. 3.29-3.41):
//! [`PathFilter`].
//!
//! *State.* The path's per-ID fields are those of [`reliability::mmr::PathFields`]: each
//! field's points in path order with the Cholesky factor `L` of their correlation. Particle
//! `j` holds, for every finished point of every field, its whitened value
//! `z_q = ((y_q - mu) / sigma - sum_{k<q} L[q,k] z_k) / L[q,q]`, so that its realization of
//! the field's finished points is `mu + sigma L z`. Conditioning a Gaussian field on its
//! finished points (Eqs. 3.36-3.37) is then the same factor with the particle's own `z` for
//! the finished rows and fresh normals for the unfinished ones: the conditional mean is
//! `mu + sigma L_uf z_f` and the conditional covariance `sigma^2 L_uu L_uu^T`, which is
//! Eqs. 3.36-3.37 written with the factor of the joint covariance.
//!
//! *One step* (a newly reached point `d_c`, Eqs. 3.30-3.33):
//! 1. Prior (Eq. 3.31): each particle draws the point's inputs from its fields conditioned
//!    on its finished points, `y = mu + sigma (sum_{k<q} L[q,k] z_k + L[q,q] z_fresh)`.
//! 2. Directly observed inputs (the configurable observables; Ch. 3: the slope) are set to
//!    their observed values. Their fields are observed at every point, so every particle
//!    shares the same history of them and the same prior density of the observation: it
//!    adds no weight.
//! 3. Reweighting by the observed speeds (Eqs. 3.32-3.33): `N(v | mu_V(y), sigma_eps^2 +
//!    sigma_V^2(y))` with the model's mean and standard deviation at the particle's inputs.
//! 4. When the effective sample size falls below a fraction of `N`: systematic resampling
//!    of whole particles (inputs and history), then the Liu-West move of the current point's
//!    unobserved inputs (mean and covariance kept; the remedy for the copies resampling
//!    makes). The whitened values of the point are then computed from the final inputs.
//!
//! *Forecast* (Eqs. 3.38-3.41): every particle realizes the unfinished points of every
//! field as above, the model's mean speed is evaluated there, and the particle's first
//! failing point (`mu_V < e`) is kept. `Pf` of the rest of the path (Eq. 3.40) is the
//! weighted fraction of particles that fail, and the CDF of the remaining mobilable
//! distance (Eq. 3.41), `Pr{RMD <= N_e}`, the weighted fraction whose first failure lies
//! within the next `N_e` points.
//!
//! *Randomness.* The fresh normals are the [`PathFields`] normals of each field point, one
//! per particle column (domain `mmr-path` of the filter's seed); resampling and the Liu-West
//! move use domain [`domains::PATH_UPDATE`], stream `2c` and `2c + 1` at step `c`. Model
//! calls run in parallel; the result does not depend on the thread count.

use ormp_core::streams::{DomainStreams, Streams, domains};
use rand::Rng;
use rayon::prelude::*;
use reliability::mmr::{PathFields, PathPoint};
use reliability::smr::SpeedModel;
use serde::{Deserialize, Serialize};
use terrain_field::tables::StatsTable;

use crate::{Result, UpdateError, gaussian_log_likelihood, invalid, liu_west, systematic_indices};

/// Particles per model call batch.
const BATCH: usize = 1024;

/// Options of a [`PathFilter`]; every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PathFilterOptions {
    /// Particles `N_PF` (default 2000).
    pub particles: usize,
    /// Standard deviation `sigma_eps` of the speed observations (m/s, default 0.1).
    pub noise_std: f64,
    /// Input columns observed directly at each point (default `[0]`: the slope of Table
    /// 3.1, observed in Ch. 3; the soil is not).
    pub observed: Vec<usize>,
    /// Resample when the effective sample size falls below this fraction of `N` (default
    /// 0.5).
    pub ess_threshold: f64,
    /// Liu-West shrinkage `a` in `(0, 1]` (default 0.98; 1 disables the move).
    pub shrinkage: f64,
    /// Seed (default 0).
    pub seed: u64,
}

impl Default for PathFilterOptions {
    fn default() -> Self {
        PathFilterOptions {
            particles: 2000,
            noise_std: 0.1,
            observed: vec![0],
            ess_threshold: 0.5,
            shrinkage: 0.98,
            seed: 0,
        }
    }
}

/// What the vehicle measured at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointObservation {
    /// The observed speeds `v_c1 .. v_cNc` (m/s; at least one).
    pub speeds: Vec<f64>,
    /// The values of [`PathFilterOptions::observed`], in that order.
    pub inputs: Vec<f64>,
}

/// What one [`PathFilter::step`] did and the posterior at the point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointPosterior {
    /// Index of the point on the path.
    pub point: usize,
    /// Effective sample size after reweighting.
    pub ess: f64,
    /// Whether the particles were resampled.
    pub resampled: bool,
    /// Weighted mean of each input at the point.
    pub mean: Vec<f64>,
    /// Weighted 2.5 % and 97.5 % quantiles of each input at the point.
    pub ci95: Vec<(f64, f64)>,
}

/// The forecast of the unfinished path after `finished` points (Eqs. 3.39-3.41).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Forecast {
    /// Points finished.
    pub finished: usize,
    /// `Pf` of the unfinished part (Eq. 3.40).
    pub pf: f64,
    /// `Pr{RMD <= N_e}` for `N_e = 1 ..` the unfinished points (Eq. 3.41); its last entry is
    /// `pf`.
    pub rmd_cdf: Vec<f64>,
}

/// Particle filter over a path's per-ID fields (module docs).
#[derive(Debug, Clone)]
pub struct PathFilter<'m, M: SpeedModel + ?Sized> {
    model: &'m M,
    threshold: f64,
    options: PathFilterOptions,
    fields: PathFields,
    /// Whitened values of the finished points, per field point-major: `zp[f][q * N + j]`.
    zp: Vec<Vec<f64>>,
    /// Normalised log weights.
    log_w: Vec<f64>,
    finished: usize,
    streams: DomainStreams,
}

impl<'m, M: SpeedModel + ?Sized> PathFilter<'m, M> {
    /// A filter for `path` over `table`'s fields, failure below `threshold` with `model`.
    pub fn new(
        table: &StatsTable,
        path: &[PathPoint],
        model: &'m M,
        threshold: f64,
        options: PathFilterOptions,
    ) -> Result<Self> {
        let n = options.particles;
        if n < 2 {
            return Err(invalid("particles", n, "need at least 2"));
        }
        if !(options.noise_std >= 0.0 && options.noise_std.is_finite()) {
            return Err(invalid(
                "noise_std",
                options.noise_std,
                "must be finite and >= 0",
            ));
        }
        if !(0.0..=1.0).contains(&options.ess_threshold) {
            return Err(invalid(
                "ESS threshold",
                options.ess_threshold,
                "must lie in [0, 1]",
            ));
        }
        if !(options.shrinkage > 0.0 && options.shrinkage <= 1.0) {
            return Err(invalid(
                "shrinkage a",
                options.shrinkage,
                "must lie in (0, 1]",
            ));
        }
        if !threshold.is_finite() {
            return Err(invalid("threshold", threshold, "must be finite"));
        }
        if path.is_empty() {
            return Err(invalid("path", "no points", "needs at least one point"));
        }
        let mut fields = PathFields::new(table, n, options.seed).map_err(upstream)?;
        fields.push(path).map_err(upstream)?;
        if model.dim() != fields.dim() {
            return Err(invalid(
                "speed model inputs",
                model.dim(),
                "must equal the table's parameters",
            ));
        }
        let mut seen = vec![false; fields.dim()];
        for &c in &options.observed {
            if c >= fields.dim() || std::mem::replace(&mut seen[c], true) {
                return Err(invalid(
                    "observed input column",
                    c,
                    "must be a distinct column of the table's parameters",
                ));
            }
        }
        let zp = (0..fields.field_count()).map(|_| Vec::new()).collect();
        Ok(PathFilter {
            model,
            threshold,
            streams: Streams::new(options.seed).domain(domains::PATH_UPDATE),
            options,
            fields,
            zp,
            log_w: vec![0.0; n],
            finished: 0,
        })
    }

    /// Points finished so far.
    pub fn finished(&self) -> usize {
        self.finished
    }

    /// The path's fields (points, input names).
    pub fn fields(&self) -> &PathFields {
        &self.fields
    }

    /// Normalised weights of the particles.
    pub fn weights(&self) -> Vec<f64> {
        normalise(&self.log_w)
    }

    /// Particle `j`'s inputs at finished point `k`.
    pub fn inputs_at(&self, j: usize, k: usize) -> Vec<f64> {
        self.fields
            .point_sources(k)
            .iter()
            .map(|fp| {
                let info = self.fields.field_info(fp.field);
                let row = self.fields.factor_row(fp.field, fp.q);
                let zp = &self.zp[fp.field];
                let n = self.options.particles;
                let s: f64 = row.iter().enumerate().map(|(k, l)| l * zp[k * n + j]).sum();
                info.mean + info.std * s
            })
            .collect()
    }

    /// Updates on the observation at the next point (module docs, steps 1-4).
    pub fn step(&mut self, obs: &PointObservation) -> Result<PointPosterior> {
        let c = self.finished;
        let points = self.fields.points().len();
        if c >= points {
            return Err(invalid("step", c, "the path is finished"));
        }
        if obs.speeds.is_empty() || obs.inputs.len() != self.options.observed.len() {
            return Err(invalid(
                "observation",
                format!("{} speeds, {} inputs", obs.speeds.len(), obs.inputs.len()),
                "needs at least one speed and one value per observed input",
            ));
        }
        if let Some(v) = obs
            .speeds
            .iter()
            .chain(&obs.inputs)
            .find(|v| !v.is_finite())
        {
            return Err(invalid("observed value", v, "must be finite"));
        }
        let (n, d) = (self.options.particles, self.fields.dim());
        // 1-2. Prior inputs of every particle, observed columns set.
        let mut x = self.prior(c);
        for (&col, &v) in self.options.observed.iter().zip(&obs.inputs) {
            for row in x.chunks_mut(d) {
                row[col] = v;
            }
        }
        // 3. Eqs. 3.32-3.33.
        let ll = self.log_likelihoods(&x, &obs.speeds)?;
        let new: Vec<f64> = self.log_w.iter().zip(&ll).map(|(w, l)| w + l).collect();
        if !new.iter().any(|v| v.is_finite()) {
            return Err(UpdateError::Degenerate { first: ll[0] });
        }
        self.log_w = new;
        let w = self.weights();
        let ess = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
        // 4. Resampling of whole particles and the Liu-West move of the free inputs.
        let resampled = ess < self.options.ess_threshold * n as f64;
        if resampled {
            let free: Vec<usize> = (0..d)
                .filter(|k| !self.options.observed.contains(k))
                .collect();
            let (m, cov) = moments(&x, d, &w, &free);
            let u0: f64 = self.streams.stream(2 * c as u64).random();
            let idx = systematic_indices(&w, u0);
            let mut xr = Vec::with_capacity(n * d);
            for &j in &idx {
                xr.extend_from_slice(&x[j * d..(j + 1) * d]);
            }
            for zp in &mut self.zp {
                let old = zp.clone();
                for (q, col) in zp.chunks_mut(n).enumerate() {
                    for (j, v) in col.iter_mut().enumerate() {
                        *v = old[q * n + idx[j]];
                    }
                }
            }
            if self.options.shrinkage < 1.0 && !free.is_empty() {
                let mut sub: Vec<f64> = xr
                    .chunks(d)
                    .flat_map(|r| free.iter().map(|&k| r[k]))
                    .collect();
                let mut rng = self.streams.stream(2 * c as u64 + 1);
                let a = self.options.shrinkage;
                liu_west(&mut sub, free.len(), &m, &cov, a, &mut rng);
                for (r, s) in xr.chunks_mut(d).zip(sub.chunks(free.len())) {
                    for (&k, v) in free.iter().zip(s) {
                        r[k] = *v;
                    }
                }
            }
            x = xr;
            self.log_w = vec![0.0; n];
        }
        self.record(c, &x);
        self.finished += 1;
        let w = self.weights();
        Ok(PointPosterior {
            point: c,
            ess,
            resampled,
            mean: (0..d)
                .map(|k| x.chunks(d).zip(&w).map(|(r, wj)| wj * r[k]).sum())
                .collect(),
            ci95: (0..d).map(|k| weighted_ci95(&x, d, k, &w)).collect(),
        })
    }

    /// Prior inputs at point `c` for every particle, row-major (step 1).
    fn prior(&self, c: usize) -> Vec<f64> {
        let (n, d) = (self.options.particles, self.fields.dim());
        let mut x = vec![0.0; n * d];
        for (col, fp) in self.fields.point_sources(c).iter().enumerate() {
            let info = self.fields.field_info(fp.field);
            let row = self.fields.factor_row(fp.field, fp.q);
            let fresh = self.fields.normals(fp.field, fp.q);
            let zp = &self.zp[fp.field];
            for j in 0..n {
                let mut s = row[fp.q] * fresh[j];
                for (k, l) in row[..fp.q].iter().enumerate() {
                    s += l * zp[k * n + j];
                }
                x[j * d + col] = info.mean + info.std * s;
            }
        }
        x
    }

    /// Whitened values of point `c` from the particles' final inputs `x`.
    fn record(&mut self, c: usize, x: &[f64]) {
        let (n, d) = (self.options.particles, self.fields.dim());
        for (col, fp) in self
            .fields
            .point_sources(c)
            .to_vec()
            .into_iter()
            .enumerate()
        {
            let info = self.fields.field_info(fp.field);
            let row = self.fields.factor_row(fp.field, fp.q).to_vec();
            let zp = &mut self.zp[fp.field];
            debug_assert_eq!(zp.len(), fp.q * n);
            let mut new = vec![0.0; n];
            for (j, v) in new.iter_mut().enumerate() {
                let mut s = (x[j * d + col] - info.mean) / info.std;
                for (k, l) in row[..fp.q].iter().enumerate() {
                    s -= l * zp[k * n + j];
                }
                *v = s / row[fp.q];
            }
            zp.extend(new);
        }
    }

    fn log_likelihoods(&self, x: &[f64], speeds: &[f64]) -> Result<Vec<f64>> {
        let d = self.fields.dim();
        let eps = self.options.noise_std;
        let parts: Vec<Vec<f64>> = x
            .par_chunks(BATCH * d)
            .map(|rows| {
                let m = rows.len() / d;
                let (mut mu, mut sd) = (vec![0.0; m], vec![0.0; m]);
                self.model
                    .predict(rows, &mut mu, Some(&mut sd))
                    .map_err(upstream)?;
                Ok(mu
                    .iter()
                    .zip(&sd)
                    .map(|(&mu, &sd)| {
                        if mu.is_finite() && (eps > 0.0 || sd > 0.0) {
                            gaussian_log_likelihood(speeds, mu, sd, eps)
                        } else {
                            f64::NEG_INFINITY
                        }
                    })
                    .collect())
            })
            .collect::<Result<_>>()?;
        Ok(parts.into_iter().flatten().collect())
    }

    /// Forecast of the unfinished points (Eqs. 3.39-3.41, module docs).
    pub fn forecast(&self) -> Result<Forecast> {
        let (n, d) = (self.options.particles, self.fields.dim());
        let (c, points) = (self.finished, self.fields.points().len());
        let rest = points - c;
        // Per field, the realizations of its unfinished points for every particle.
        let mut ys: Vec<(usize, Vec<f64>)> = Vec::with_capacity(self.fields.field_count());
        for f in 0..self.fields.field_count() {
            let (q0, q1) = (self.zp[f].len() / n, self.fields.field_info(f).points);
            if q0 == q1 {
                ys.push((q0, Vec::new()));
                continue;
            }
            let mut z = self.zp[f].clone();
            for q in q0..q1 {
                z.extend_from_slice(self.fields.normals(f, q));
            }
            let mut out = vec![0.0; (q1 - q0) * n];
            self.fields
                .realize_with(f, &z, n, (q0, q1), &mut out)
                .map_err(upstream)?;
            ys.push((q0, out));
        }
        // First failure per particle, batches in parallel.
        let first: Vec<Vec<usize>> = (0..n.div_ceil(BATCH))
            .into_par_iter()
            .map(|b| {
                let (j0, len) = (b * BATCH, BATCH.min(n - b * BATCH));
                let mut first = vec![usize::MAX; len];
                let (mut rows, mut mu) = (vec![0.0; len * d], vec![0.0; len]);
                for k in c..points {
                    for (col, fp) in self.fields.point_sources(k).iter().enumerate() {
                        let (q0, y) = &ys[fp.field];
                        let y = &y[(fp.q - q0) * n..];
                        for s in 0..len {
                            rows[s * d + col] = y[j0 + s];
                        }
                    }
                    self.model.predict(&rows, &mut mu, None).map_err(upstream)?;
                    for (s, v) in mu.iter().enumerate() {
                        if !(*v >= self.threshold) && first[s] == usize::MAX {
                            first[s] = k - c;
                        }
                    }
                }
                Ok(first)
            })
            .collect::<Result<_>>()?;
        let w = self.weights();
        let mut mass = vec![0.0; rest];
        for (j, k) in first.into_iter().flatten().enumerate() {
            if k != usize::MAX {
                mass[k] += w[j];
            }
        }
        let mut cum = 0.0;
        let rmd_cdf: Vec<f64> = mass
            .iter()
            .map(|m| {
                cum += m;
                cum.min(1.0)
            })
            .collect();
        Ok(Forecast {
            finished: c,
            pf: rmd_cdf.last().copied().unwrap_or(0.0),
            rmd_cdf,
        })
    }
}

fn upstream(e: reliability::ReliabilityError) -> UpdateError {
    UpdateError::Model {
        message: e.to_string(),
    }
}

fn normalise(log_w: &[f64]) -> Vec<f64> {
    let m = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log_w.iter().map(|l| (l - m).exp()).collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|v| v / s).collect()
}

/// Weighted mean and covariance of the columns `cols` of `x` (row-major, `d` per row).
fn moments(x: &[f64], d: usize, w: &[f64], cols: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let p = cols.len();
    let mut m = vec![0.0; p];
    for (r, wj) in x.chunks(d).zip(w) {
        for (mk, &k) in m.iter_mut().zip(cols) {
            *mk += wj * r[k];
        }
    }
    let mut c = vec![0.0; p * p];
    for (r, wj) in x.chunks(d).zip(w) {
        for a in 0..p {
            for b in 0..p {
                c[a * p + b] += wj * (r[cols[a]] - m[a]) * (r[cols[b]] - m[b]);
            }
        }
    }
    (m, c)
}

/// Weighted 2.5 % and 97.5 % quantiles of column `k`.
fn weighted_ci95(x: &[f64], d: usize, k: usize, w: &[f64]) -> (f64, f64) {
    let mut v: Vec<(f64, f64)> = x.chunks(d).map(|r| r[k]).zip(w.iter().copied()).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let q = |p: f64| {
        let mut cum = 0.0;
        for &(val, wj) in &v {
            cum += wj;
            if cum >= p {
                return val;
            }
        }
        v.last().map_or(f64::NAN, |t| t.0)
    };
    (q(0.025), q(0.975))
}
