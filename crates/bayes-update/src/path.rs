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
//! 4. The point's whitened values are computed from the inputs and appended to the history.
//! 5. When the effective sample size falls below a fraction of `N`: systematic resampling
//!    of whole particles (histories and their log-likelihoods), then the degeneracy remedy,
//!    a *resample-move* step (Gilks and Berzuini 2001): a few preconditioned Crank-Nicolson
//!    moves of each particle's whitened history of the unobserved fields,
//!    `z' = sqrt(1 - beta^2) z + beta xi` with `xi ~ N(0, I)`, accepted with probability
//!    `min(1, L(v_{1:c} | z') / L(v_{1:c} | z))`. The proposal keeps the prior `N(0, I)` of
//!    `z`, so the move leaves the posterior invariant; `beta` adapts between moves to an
//!    acceptance rate between 0.2 and 0.5. A move changes a particle's field values at every
//!    finished point consistently. (A Liu-West kernel on the current point's values alone,
//!    as [`crate::ParticleSet`] uses for static parameters, does not do here: with the
//!    squared-exponential kernel a point is almost determined by the points before it, its
//!    whitened value divides a jitter by `L[q,q]`, as small as `1e-4`, and the next
//!    prior explodes.)
//!
//! *Forecast* (Eqs. 3.38-3.41): every particle realizes the unfinished points of every
//! field as above, the model's mean speed is evaluated there, and the particle's first
//! failing point (`mu_V < e`) is kept. `Pf` of the rest of the path (Eq. 3.40) is the
//! weighted fraction of particles that fail, and the CDF of the remaining mobilable
//! distance (Eq. 3.41), `Pr{RMD <= N_e}`, the weighted fraction whose first failure lies
//! within the next `N_e` points.
//!
//! *Randomness.* The fresh normals are the [`PathFields`] normals of each field point, one
//! per particle column (domain `mmr-path` of the filter's seed); resampling and the moves use
//! domain [`domains::PATH_UPDATE`] (resampling at step `c` on stream `c << 20`, move `m`'s
//! normals of field `f` on `(c << 20) | (1 + 2 (m F + f))` and its uniforms on the next).
//! Model calls run in parallel over fixed batches; the result does not depend on the thread
//! count.

use ormp_core::streams::{DomainStreams, Streams, domains};
use rand::Rng;
use rand_distr::Distribution;
use rayon::prelude::*;
use reliability::mmr::{PathFields, PathPoint};
use reliability::smr::SpeedModel;
use serde::{Deserialize, Serialize};
use terrain_field::tables::StatsTable;

use crate::{Result, UpdateError, gaussian_log_likelihood, invalid, systematic_indices};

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
    /// Resample-move steps after each resampling (default 3; 0 disables the remedy).
    pub moves: usize,
    /// Initial pCN step `beta` in `(0, 1]` (default 0.2; adapted between moves).
    pub move_beta: f64,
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
            moves: 3,
            move_beta: 0.2,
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
    /// Log weights.
    log_w: Vec<f64>,
    /// Per particle, the log-likelihood of every observation so far under its history.
    total_ll: Vec<f64>,
    /// The observed speeds of the finished points.
    seen: Vec<Vec<f64>>,
    /// Current pCN step.
    beta: f64,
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
        if !(options.move_beta > 0.0 && options.move_beta <= 1.0) {
            return Err(invalid(
                "move_beta",
                options.move_beta,
                "must lie in (0, 1]",
            ));
        }
        if !threshold.is_finite() {
            return Err(invalid("threshold", threshold, "must be finite"));
        }
        if path.is_empty() {
            return Err(invalid("path", "no points", "needs at least one point"));
        }
        // The full factor: column q is point q (the histories are per point).
        let mut fields =
            PathFields::with_truncation(table, n, options.seed, 0.0).map_err(upstream)?;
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
            beta: options.move_beta,
            options,
            fields,
            zp,
            log_w: vec![0.0; n],
            total_ll: vec![0.0; n],
            seen: Vec::new(),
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
        for (t, l) in self.total_ll.iter_mut().zip(&ll) {
            *t += l;
        }
        // 4. The point joins the history.
        self.record(c, &x);
        self.seen.push(obs.speeds.clone());
        self.finished += 1;
        let w = self.weights();
        let ess = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
        // 5. Resampling of whole particles, then the resample-move remedy.
        let resampled = ess < self.options.ess_threshold * n as f64;
        if resampled {
            let u0: f64 = self.streams.stream((c as u64) << 20).random();
            let idx = systematic_indices(&w, u0);
            for zp in &mut self.zp {
                let old = zp.clone();
                for (q, col) in zp.chunks_mut(n).enumerate() {
                    for (j, v) in col.iter_mut().enumerate() {
                        *v = old[q * n + idx[j]];
                    }
                }
            }
            self.total_ll = idx.iter().map(|&j| self.total_ll[j]).collect();
            self.log_w = vec![0.0; n];
            for m in 0..self.options.moves {
                self.pcn_move(c, m)?;
            }
        }
        let w = self.weights();
        let x: Vec<f64> = (0..n).flat_map(|j| self.inputs_at(j, c)).collect();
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

    /// Fields that are not observed directly (their histories differ between particles).
    fn free_fields(&self) -> Vec<bool> {
        let mut free = vec![true; self.fields.field_count()];
        for k in 0..self.finished {
            for (col, fp) in self.fields.point_sources(k).iter().enumerate() {
                if self.options.observed.contains(&col) {
                    free[fp.field] = false;
                }
            }
        }
        free
    }

    /// Log-likelihood of every finished observation for every particle under the whitened
    /// histories `zp` (per field, point-major).
    fn history_log_likelihood(&self, zp: &[Vec<f64>]) -> Result<Vec<f64>> {
        let (n, d) = (self.options.particles, self.fields.dim());
        let mut ys: Vec<Vec<f64>> = Vec::with_capacity(zp.len());
        for (f, z) in zp.iter().enumerate() {
            let q1 = z.len() / n;
            let mut out = vec![0.0; q1 * n];
            if q1 > 0 {
                self.fields
                    .realize_with(f, z, n, (0, q1), &mut out)
                    .map_err(upstream)?;
            }
            ys.push(out);
        }
        let eps = self.options.noise_std;
        let parts: Vec<Vec<f64>> = (0..n.div_ceil(BATCH))
            .into_par_iter()
            .map(|b| {
                let (j0, len) = (b * BATCH, BATCH.min(n - b * BATCH));
                let mut total = vec![0.0; len];
                let (mut rows, mut mu, mut sd) =
                    (vec![0.0; len * d], vec![0.0; len], vec![0.0; len]);
                for (k, speeds) in self.seen.iter().enumerate() {
                    for (col, fp) in self.fields.point_sources(k).iter().enumerate() {
                        let y = &ys[fp.field][fp.q * n + j0..fp.q * n + j0 + len];
                        for (s, v) in y.iter().enumerate() {
                            rows[s * d + col] = *v;
                        }
                    }
                    self.model
                        .predict(&rows, &mut mu, Some(&mut sd))
                        .map_err(upstream)?;
                    for s in 0..len {
                        total[s] += if mu[s].is_finite() && (eps > 0.0 || sd[s] > 0.0) {
                            gaussian_log_likelihood(speeds, mu[s], sd[s], eps)
                        } else {
                            f64::NEG_INFINITY
                        };
                    }
                }
                Ok(total)
            })
            .collect::<Result<_>>()?;
        Ok(parts.into_iter().flatten().collect())
    }

    /// One pCN move of every particle's free histories (module docs, step 5).
    fn pcn_move(&mut self, c: usize, m: usize) -> Result<()> {
        let n = self.options.particles;
        let free = self.free_fields();
        let nf = free.len() as u64;
        let (beta, rho) = (self.beta, (1.0 - self.beta * self.beta).sqrt());
        let mut proposal = self.zp.clone();
        for (f, z) in proposal.iter_mut().enumerate() {
            if !free[f] {
                continue;
            }
            let key = ((c as u64) << 20) | (1 + 2 * (m as u64 * nf + f as u64));
            let mut rng = self.streams.stream(key);
            for v in z.iter_mut() {
                let xi: f64 = rand_distr::StandardNormal.sample(&mut rng);
                *v = rho * *v + beta * xi;
            }
        }
        let ll = self.history_log_likelihood(&proposal)?;
        let key = ((c as u64) << 20) | (2 + 2 * (m as u64 * nf + (nf - 1)));
        let mut rng = self.streams.stream(key);
        let mut accepted = 0usize;
        for j in 0..n {
            let u: f64 = rng.random();
            if ll[j].is_finite() && u.ln() < ll[j] - self.total_ll[j] {
                accepted += 1;
                self.total_ll[j] = ll[j];
                for (f, z) in self.zp.iter_mut().enumerate() {
                    if free[f] {
                        for q in 0..z.len() / n {
                            z[q * n + j] = proposal[f][q * n + j];
                        }
                    }
                }
            }
        }
        let rate = accepted as f64 / n as f64;
        if rate < 0.2 {
            self.beta *= 0.6;
        } else if rate > 0.5 {
            self.beta = (self.beta * 1.5).min(1.0);
        }
        Ok(())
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
