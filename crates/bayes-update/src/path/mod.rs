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
//!    moves of each particle's whitened history of the current point's unobserved fields
//!    (a block of a Metropolis-within-Gibbs kernel: the other fields are held fixed, so
//!    only the observations at the moved fields' points enter the ratio),
//!    `z' = sqrt(1 - beta^2) z + beta xi` with `xi ~ N(0, I)`, accepted with probability
//!    `min(1, L(v | z') / L(v | z))` over those observations. The proposal keeps the prior `N(0, I)` of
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
//! domain [`domains::PATH_UPDATE`], one stream per draw: the resampling at step `c`, the
//! normals of move `m` for each moved field and each of its finished points, and the
//! move's acceptance uniforms (the layout is `stream_key`'s).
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

mod util;
use util::{Draw, normalise, permute, stream_key, weighted_ci95};

use crate::{
    Result, UpdateError, gaussian_log_likelihood, invalid, log_likelihood_at, systematic_indices,
};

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
    /// Per finished point `k`, every particle's log-likelihood of its observation there
    /// (emptied once no unobserved field of the point is open: no move reads it again).
    ll_hist: Vec<Vec<f64>>,
    /// The path points of each field, in the field's order.
    field_points: Vec<Vec<usize>>,
    /// The observed speeds of the finished points.
    seen: Vec<Vec<f64>>,
    /// Reused buffer of the resampling.
    scratch: Vec<f64>,
    /// Fields whose histories were dropped (every point finished).
    closed: Vec<bool>,
    /// Fields whose values are observed directly (the same in every particle).
    observed_field: Vec<bool>,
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
        if options.moves > 255 {
            return Err(invalid(
                "moves",
                options.moves,
                "at most 255 per resampling",
            ));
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
        // Histories: whitened values and log-likelihoods per point and particle.
        let dim = fields.dim();
        let bytes = ormp_core::budget::bytes_for::<f64>(&[path.len(), n, dim + 1]);
        ormp_core::budget::check(
            format!(
                "the filter's histories of {n} particles over {} points",
                path.len()
            ),
            bytes,
        )?;
        let n_fields = fields.field_count();
        let zp = (0..n_fields).map(|_| Vec::new()).collect();
        let mut field_points = vec![Vec::new(); fields.field_count()];
        let mut observed_field = vec![false; fields.field_count()];
        for k in 0..path.len() {
            for (col, fp) in fields.point_sources(k).iter().enumerate() {
                if field_points[fp.field].len() == fp.q {
                    field_points[fp.field].push(k);
                }
                observed_field[fp.field] |= options.observed.contains(&col);
            }
        }
        Ok(PathFilter {
            model,
            threshold,
            streams: Streams::new(options.seed).domain(domains::PATH_UPDATE),
            beta: options.move_beta,
            options,
            fields,
            zp,
            log_w: vec![0.0; n],
            ll_hist: Vec::with_capacity(path.len()),
            field_points,
            seen: Vec::new(),
            scratch: Vec::new(),
            closed: vec![false; n_fields],
            observed_field,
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

    /// Particle `j`'s inputs at finished point `k`; an error once a field of the point has
    /// no point ahead and a resampling has dropped its history.
    pub fn inputs_at(&self, j: usize, k: usize) -> Result<Vec<f64>> {
        let d = self.fields.dim();
        if k >= self.finished {
            return Err(invalid("point", k, "is not finished"));
        }
        if self
            .fields
            .point_sources(k)
            .iter()
            .any(|fp| self.closed[fp.field])
        {
            return Err(invalid(
                "point",
                k,
                "lies in a field whose history was dropped (no point of it is ahead)",
            ));
        }
        Ok(self.inputs_block(k, &[])?[j * d..(j + 1) * d].to_vec())
    }

    /// Every particle's inputs at finished point `k` (row-major, `N x d`) from the
    /// whitened histories; the columns of the fields in `skip` are left at zero.
    fn inputs_block(&self, k: usize, skip: &[usize]) -> Result<Vec<f64>> {
        let (n, d) = (self.options.particles, self.fields.dim());
        let mut x = vec![0.0; n * d];
        let mut y = vec![0.0; n];
        for (col, fp) in self.fields.point_sources(k).iter().enumerate() {
            if skip.contains(&fp.field) {
                continue;
            }
            self.fields
                .realize_with(fp.field, &self.zp[fp.field], n, (fp.q, fp.q + 1), &mut y)
                .map_err(upstream)?;
            for (row, v) in x.chunks_mut(d).zip(&y) {
                row[col] = *v;
            }
        }
        Ok(x)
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
        // 4. The point joins the history.
        self.record(c, &x);
        self.ll_hist.push(ll);
        self.seen.push(obs.speeds.clone());
        self.finished += 1;
        let w = self.weights();
        let ess = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
        // 5. Resampling of whole particles, then the resample-move remedy.
        let resampled = ess < self.options.ess_threshold * n as f64;
        if resampled {
            let u0: f64 = self
                .streams
                .stream(stream_key(c, Draw::Resample, 0, 0, 0))
                .random();
            let idx = systematic_indices(&w, u0);
            // Observed fields are the same in every particle: nothing to reorder there.
            // A field whose last point lies behind the current one is never read again (the prior,
            // the moves and the forecast use the fields of unfinished points): its history
            // is dropped rather than reordered.
            let mut scratch = std::mem::take(&mut self.scratch);
            for (f, zp) in self.zp.iter_mut().enumerate() {
                let closed = self.field_points[f].last().is_none_or(|&k| k < c);
                if closed {
                    self.closed[f] = true;
                    *zp = Vec::new();
                } else if !self.observed_field[f] {
                    permute(zp, &mut scratch, &idx);
                }
            }
            for (k, ll) in self.ll_hist.iter_mut().enumerate() {
                let open = self
                    .fields
                    .point_sources(k)
                    .iter()
                    .any(|fp| !self.observed_field[fp.field] && !self.closed[fp.field]);
                if !open {
                    *ll = Vec::new();
                } else {
                    permute(ll, &mut scratch, &idx);
                }
            }
            self.scratch = scratch;
            self.log_w = vec![0.0; n];
            if self.options.moves > 0 {
                let fixed = self.fixed_inputs(c)?;
                for m in 0..self.options.moves {
                    self.pcn_move(c, m, &fixed)?;
                }
            }
        }
        let w = self.weights();
        let x = &self.inputs_block(c, &[])?;
        Ok(PointPosterior {
            point: c,
            ess,
            resampled,
            mean: (0..d)
                .map(|k| x.chunks(d).zip(&w).map(|(r, wj)| wj * r[k]).sum())
                .collect(),
            ci95: (0..d).map(|k| weighted_ci95(x, d, k, &w)).collect(),
        })
    }

    /// The fields a move at point `c` acts on: those of its inputs that are not observed.
    fn moved_fields(&self, c: usize) -> Vec<(usize, usize)> {
        self.fields
            .point_sources(c)
            .iter()
            .enumerate()
            .filter(|(col, _)| !self.options.observed.contains(col))
            .map(|(col, fp)| (fp.field, col))
            .collect()
    }

    /// The finished points the fields of a move at point `c` reach, with every particle's
    /// inputs there (row-major, `N x d` each). A move changes only the moved fields'
    /// columns, so these rows serve every move after one resampling.
    fn fixed_inputs(&self, c: usize) -> Result<Vec<(usize, Vec<f64>)>> {
        // The moved columns are the proposal's in every move: left at zero here.
        let moved: Vec<usize> = self.moved_fields(c).iter().map(|&(f, _)| f).collect();
        let mut affected: Vec<usize> = moved
            .iter()
            .flat_map(|&f| self.field_points[f].iter().copied())
            .filter(|&k| k < self.finished)
            .collect();
        affected.sort_unstable();
        affected.dedup();
        affected
            .into_par_iter()
            .map(|k| Ok((k, self.inputs_block(k, &moved)?)))
            .collect()
    }

    /// One pCN move of every particle's whitened histories of the fields of point `c`'s
    /// unobserved inputs (module docs, step 5). The other fields are held fixed, a block
    /// of a Metropolis-within-Gibbs kernel, so the acceptance ratio needs the observations
    /// at the moved fields' points only: the points of `fixed` ([`PathFilter::fixed_inputs`]).
    fn pcn_move(&mut self, c: usize, m: usize, fixed: &[(usize, Vec<f64>)]) -> Result<()> {
        let (n, d) = (self.options.particles, self.fields.dim());
        let moved = self.moved_fields(c);
        if moved.is_empty() {
            return Ok(());
        }
        let (beta, rho) = (self.beta, (1.0 - self.beta * self.beta).sqrt());
        // Proposals, each finished point's row of normals from its own stream, and their
        // realizations at the moved fields' finished points, rows in parallel.
        let proposals: Vec<Vec<f64>> = moved
            .iter()
            .enumerate()
            .map(|(i, &(f, _))| {
                let mut z = vec![0.0; self.zp[f].len()];
                z.par_chunks_mut(n)
                    .zip(self.zp[f].par_chunks(n))
                    .enumerate()
                    .for_each(|(q, (zq, old))| {
                        let mut rng = self
                            .streams
                            .stream(stream_key(c, Draw::MoveNormal, m, i, q));
                        for (v, o) in zq.iter_mut().zip(old) {
                            let xi: f64 = rand_distr::StandardNormal.sample(&mut rng);
                            *v = rho * o + beta * xi;
                        }
                    });
                z
            })
            .collect();
        let values: Vec<Vec<f64>> = moved
            .iter()
            .zip(&proposals)
            .map(|(&(f, _), z)| {
                let q1 = z.len() / n;
                let mut y = vec![0.0; q1 * n];
                y.par_chunks_mut(n)
                    .enumerate()
                    .try_for_each(|(q, yq)| self.fields.realize_with(f, z, n, (q, q + 1), yq))
                    .map_err(upstream)?;
                Ok(y)
            })
            .collect::<Result<_>>()?;
        // Log-likelihoods of the proposals at the affected points, points in parallel:
        // each point's fixed rows with the moved columns from the proposal.
        let ll_new: Vec<Vec<f64>> = fixed
            .par_iter()
            .map(|(k, rows)| {
                let mut x = rows.clone();
                for (col, fp) in self.fields.point_sources(*k).iter().enumerate() {
                    if let Some(i) = moved.iter().position(|&(f, _)| f == fp.field) {
                        let v = &values[i][fp.q * n..(fp.q + 1) * n];
                        for (row, v) in x.chunks_mut(d).zip(v) {
                            row[col] = *v;
                        }
                    }
                }
                let mut ll = Vec::with_capacity(n);
                for rows in x.chunks(BATCH * d) {
                    ll.extend(self.log_likelihoods_seq(rows, &self.seen[*k])?);
                }
                Ok(ll)
            })
            .collect::<Result<_>>()?;
        let mut delta = vec![0.0; n];
        for ((k, _), ll) in fixed.iter().zip(&ll_new) {
            for ((dj, new), old) in delta.iter_mut().zip(ll).zip(&self.ll_hist[*k]) {
                *dj += new - old;
            }
        }
        let mut rng = self
            .streams
            .stream(stream_key(c, Draw::MoveUniform, m, 0, 0));
        let accept: Vec<bool> = delta
            .iter()
            .map(|dj| {
                let u: f64 = rng.random();
                dj.is_finite() && u.ln() < *dj
            })
            .collect();
        let accepted = accept.iter().filter(|a| **a).count();
        // The accepted particles' histories and log-likelihoods, row by row.
        let take = |dst: &mut [f64], src: &[f64]| {
            for ((d, s), a) in dst.iter_mut().zip(src).zip(&accept) {
                if *a {
                    *d = *s;
                }
            }
        };
        for (&(f, _), prop) in moved.iter().zip(&proposals) {
            self.zp[f]
                .par_chunks_mut(n)
                .zip(prop.par_chunks(n))
                .for_each(|(dst, src)| take(dst, src));
        }
        for ((k, _), ll) in fixed.iter().zip(&ll_new) {
            take(&mut self.ll_hist[*k], ll);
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

    /// Eq. 3.32 in logs at the rows `x` (one batch, sequentially).
    fn log_likelihoods_seq(&self, x: &[f64], speeds: &[f64]) -> Result<Vec<f64>> {
        let d = self.fields.dim();
        let eps = self.options.noise_std;
        let m = x.len() / d;
        let (mut mu, mut sd) = (vec![0.0; m], vec![0.0; m]);
        self.model
            .predict(x, &mut mu, Some(&mut sd))
            .map_err(upstream)?;
        let ln_eps = eps.ln();
        Ok(mu
            .iter()
            .zip(&sd)
            .map(|(&mu, &sd)| {
                if !(mu.is_finite() && (eps > 0.0 || sd > 0.0)) {
                    f64::NEG_INFINITY
                } else if sd == 0.0 {
                    // The bits of `gaussian_log_likelihood` (its `s` is `eps` exactly).
                    log_likelihood_at(speeds, mu, eps, ln_eps)
                } else {
                    gaussian_log_likelihood(speeds, mu, sd, eps)
                }
            })
            .collect())
    }

    /// Eq. 3.32 in logs at the rows `x`, batches of particles in parallel.
    fn log_likelihoods(&self, x: &[f64], speeds: &[f64]) -> Result<Vec<f64>> {
        let d = self.fields.dim();
        let parts: Vec<Vec<f64>> = x
            .par_chunks(BATCH * d)
            .map(|rows| self.log_likelihoods_seq(rows, speeds))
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
            if q0 == q1 || self.closed[f] {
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
