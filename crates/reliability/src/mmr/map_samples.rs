//! Monte Carlo samples of a whole map's random fields, evaluable at any point (Eqs. 5.5-5.6),
//! for planners that grow a tree of paths (Ch. 5, Algs. 5.1-5.2).
//!
//! A tree search asks for the fields at points it invents, and every branch must see the
//! same realizations: sample `s` is one terrain, everywhere. [`super::PathFields`] samples
//! the points of one path (a factor in path order), so two branches would get different
//! terrains. Here every field is a truncated KL expansion over the map's rectangle
//! ([`terrain_field::kl::PointKl`], the separable shortcut), and sample `s` of field `f` is
//! the coefficient vector `xi_{f,s}`: its value at `x` is
//! `mu_f(x) + sigma_f sum_k sqrt(lambda_k) eta_k(x) xi_{f,s,k}`.
//!
//! The fields are those of a statistics table: the height (Table 5.1) with a mean function
//! `mu(x)` given as a raster (the map: Eq. 5.6's `mu(x)`), and one field per soil ID and
//! parameter, independent across IDs and parameters, each read where the soil map holds its
//! ID. Fields with equal correlation lengths share one expansion, so the terms at a point
//! are computed once for all of them ([`PointTerms`]).
//!
//! The coefficients of field `f` come from stream `f` of domain
//! [`ormp_core::streams::domains::MAP_SAMPLES`], drawn sample after sample, so the first `n`
//! samples are the same whatever `n` and whatever the thread count.

use std::collections::BTreeMap;

use ormp_core::budget;
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use terrain_field::Grid;
use terrain_field::kernel::Kernel;
use terrain_field::kl::{KlOptions, PointKl};
use terrain_field::tables::{FieldStat, StatsTable};

use crate::error::{ReliabilityError, Result};

/// Settings of [`MapSamples`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSamplesOptions {
    /// Number of Monte Carlo samples.
    pub n: usize,
    /// Seed of the coefficients.
    pub seed: u64,
    /// Retained KL energy of every expansion (the dissertation's 95 % is `0.95`).
    pub energy: f64,
    /// Spacing of the expansion's nodes (map units); between nodes the 1-D eigenvectors are
    /// interpolated linearly (see `PointKl` for the variance this loses).
    pub node_spacing: f64,
}

impl Default for MapSamplesOptions {
    fn default() -> Self {
        MapSamplesOptions {
            n: 5000,
            seed: 0,
            energy: 0.99,
            node_spacing: 0.5,
        }
    }
}

/// One field's statistics and samples.
#[derive(Debug, Clone)]
struct Field {
    mean: f64,
    sd: f64,
    /// Index of its expansion.
    kl: usize,
    /// `n x m` coefficients, sample-major.
    xi: Vec<f64>,
}

/// Every sample's height and soil fields over a map (module docs).
#[derive(Debug, Clone)]
pub struct MapSamples {
    n: usize,
    kls: Vec<PointKl>,
    height_mean: Option<Grid<f64>>,
    height: Option<Field>,
    soil_ids: Grid<i32>,
    /// Per soil ID, its fields in the order of the table's soil parameters.
    soil: BTreeMap<i32, Vec<Field>>,
    names: Vec<String>,
}

/// The KL terms of every expansion at one point, and scratch for computing them.
#[derive(Debug, Clone, Default)]
pub struct PointTerms {
    terms: Vec<Vec<f64>>,
    scratch: Vec<f64>,
    p: [f64; 2],
}

impl MapSamples {
    /// Samples of `table`'s fields over the extent of `soil_ids` (the soil map), with the
    /// height's mean function `height_mean` (a raster on any layout covering the map; read
    /// bilinearly) when the table has height statistics. Errors when a soil ID of the map has
    /// no statistics, a field has no correlation lengths, or the coefficients would not fit
    /// in the memory budget.
    pub fn new(
        table: &StatsTable,
        height_mean: Option<&Grid<f64>>,
        soil_ids: &Grid<i32>,
        opts: &MapSamplesOptions,
    ) -> Result<Self> {
        if opts.n == 0 {
            return Err(ReliabilityError::invalid(
                "n",
                0,
                "need at least one sample",
            ));
        }
        if !(opts.node_spacing > 0.0 && opts.node_spacing.is_finite()) {
            return Err(ReliabilityError::invalid(
                "node_spacing",
                opts.node_spacing,
                "must be positive and finite",
            ));
        }
        if table.height.is_some() != height_mean.is_some() {
            return Err(ReliabilityError::invalid(
                "height_mean",
                if height_mean.is_some() {
                    "given"
                } else {
                    "missing"
                },
                "a table with height statistics needs the height map as its mean, and only then",
            ));
        }
        let [x0, y0, x1, y1] = soil_ids.extent();
        let sp = opts.node_spacing;
        let nodes = |len: f64| (len / sp).ceil() as usize + 1;
        let (nx, ny) = (nodes(x1 - x0), nodes(y1 - y0));
        let mut kls: Vec<PointKl> = Vec::new();
        let mut lengths: Vec<(f64, f64)> = Vec::new();
        let mut kl_of = |stat: &FieldStat, what: &str| -> Result<usize> {
            let Some(l) = stat.lengths else {
                return Err(ReliabilityError::Path {
                    point: 0,
                    message: format!(
                        "{what} has no correlation lengths: a map-wide field needs them"
                    ),
                });
            };
            if let Some(i) = lengths.iter().position(|&m| m == l) {
                return Ok(i);
            }
            let kernel = Kernel::SquaredExponential { lx: l.0, ly: l.1 };
            let kl = PointKl::new(
                [x0, y0],
                nx,
                ny,
                sp,
                &kernel,
                &KlOptions::with_energy(opts.energy),
            )?;
            kls.push(kl);
            lengths.push(l);
            Ok(kls.len() - 1)
        };
        let mut specs: Vec<(FieldStat, usize)> = Vec::new();
        if let Some(h) = &table.height {
            specs.push((*h, kl_of(h, "the height field")?));
        }
        let present: std::collections::BTreeSet<i32> = soil_ids.data().iter().copied().collect();
        let mut soil_specs: BTreeMap<i32, Vec<usize>> = BTreeMap::new();
        let nodata = soil_ids.geo().nodata;
        for &id in &present {
            // Water and NODATA cells have no fields (a point there has no soil).
            if Some(id) == table.water_id || id as f64 == nodata {
                continue;
            }
            let Some(stats) = table.soil.ids.iter().find(|s| s.id == id) else {
                return Err(ReliabilityError::Path {
                    point: 0,
                    message: format!(
                        "soil ID {id} of the soil map has no statistics in {}",
                        table.table
                    ),
                });
            };
            let mut idx = Vec::new();
            for (k, v) in stats.values.iter().enumerate() {
                let name = &table.soil.parameters[k].name;
                idx.push(specs.len());
                specs.push((*v, kl_of(v, &format!("soil {id} {name}"))?));
            }
            soil_specs.insert(id, idx);
        }
        let total_terms: usize = specs.iter().map(|(_, k)| kls[*k].n_terms()).sum();
        budget::check(
            format!(
                "KL coefficients of {} samples for {} fields ({} terms in all)",
                opts.n,
                specs.len(),
                total_terms
            ),
            budget::bytes_for::<f64>(&[opts.n, total_terms.max(1)]),
        )?;
        let streams = Streams::new(opts.seed);
        let fields: Vec<Field> = specs
            .par_iter()
            .enumerate()
            .map(|(f, (stat, kl))| {
                let m = kls[*kl].n_terms();
                let mut rng = streams.domain(domains::MAP_SAMPLES).stream(f as u64);
                let xi = (0..opts.n * m)
                    .map(|_| rng.sample::<f64, _>(StandardNormal))
                    .collect();
                Field {
                    mean: stat.mean,
                    sd: stat.std,
                    kl: *kl,
                    xi,
                }
            })
            .collect();
        let height = table.height.map(|_| fields[0].clone());
        let soil = soil_specs
            .into_iter()
            .map(|(id, idx)| (id, idx.iter().map(|&i| fields[i].clone()).collect()))
            .collect();
        Ok(MapSamples {
            n: opts.n,
            kls,
            height_mean: height_mean.cloned(),
            height,
            soil_ids: soil_ids.clone(),
            soil,
            names: table
                .soil
                .parameters
                .iter()
                .map(|p| p.name.clone())
                .collect(),
        })
    }

    /// The samples `idx` (in that order, repeats allowed): e.g. a posterior drawn from
    /// weighted samples by resampling. Sample `k` of the result is sample `idx[k]` of
    /// `self`, bit for bit. Errors on an empty list or an index out of range.
    pub fn resampled(&self, idx: &[usize]) -> Result<MapSamples> {
        if idx.is_empty() {
            return Err(ReliabilityError::invalid(
                "idx",
                0,
                "need at least one sample",
            ));
        }
        if idx.iter().any(|&i| i >= self.n) {
            return Err(ReliabilityError::invalid(
                "idx",
                idx.len(),
                "an index beyond the samples",
            ));
        }
        let pick = |f: &Field| {
            let m = f.xi.len() / self.n.max(1);
            let mut xi = Vec::with_capacity(idx.len() * m);
            for &i in idx {
                xi.extend_from_slice(&f.xi[i * m..(i + 1) * m]);
            }
            Field { xi, ..f.clone() }
        };
        Ok(MapSamples {
            n: idx.len(),
            kls: self.kls.clone(),
            height_mean: self.height_mean.clone(),
            height: self.height.as_ref().map(pick),
            soil_ids: self.soil_ids.clone(),
            soil: self
                .soil
                .iter()
                .map(|(id, fs)| (*id, fs.iter().map(pick).collect()))
                .collect(),
            names: self.names.clone(),
        })
    }

    /// The same samples (coefficients, expansions, soils) with another mean function of the
    /// height: sample `s` of the result differs from sample `s` of `self` by the change of
    /// mean alone, e.g. a smoother interpolant of the same DEM. Errors without a height
    /// field, or when `mean` does not cover the soil map.
    pub fn with_height_mean(&self, mean: Grid<f64>) -> Result<MapSamples> {
        if self.height.is_none() {
            return Err(ReliabilityError::invalid(
                "height_mean",
                "given",
                "these samples have no height field",
            ));
        }
        let [x0, y0, x1, y1] = self.soil_ids.extent();
        let [a0, b0, a1, b1] = mean.extent();
        let tol = 1e-9 * mean.cellsize().max(1.0);
        if a0 > x0 + tol || b0 > y0 + tol || a1 < x1 - tol || b1 < y1 - tol {
            return Err(ReliabilityError::invalid(
                "height_mean",
                format!("[{a0}, {b0}, {a1}, {b1}] against the soil map's [{x0}, {y0}, {x1}, {y1}]"),
                "the mean must cover the soil map",
            ));
        }
        Ok(MapSamples {
            height_mean: Some(mean),
            ..self.clone()
        })
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Retained terms of each distinct expansion (fields with equal correlation lengths
    /// share one), in the order they were built: the height's first when there is one.
    pub fn expansion_terms(&self) -> Vec<usize> {
        self.kls.iter().map(PointKl::n_terms).collect()
    }

    /// Names of the soil parameters, in table order.
    pub fn soil_parameters(&self) -> &[String] {
        &self.names
    }

    /// The soil map.
    pub fn soil_ids(&self) -> &Grid<i32> {
        &self.soil_ids
    }

    /// Soil ID at a world point (`None` off the map, or on an ID without fields, e.g.
    /// water).
    pub fn soil_at(&self, p: [f64; 2]) -> Option<i32> {
        let (c, r) = self.soil_ids.world_to_cell(p[0], p[1])?;
        let id = *self.soil_ids.get(c, r)?;
        self.soil.contains_key(&id).then_some(id)
    }

    /// The mean height at `p` (`None` without a height field or off its raster).
    pub fn height_mean_at(&self, p: [f64; 2]) -> Option<f64> {
        self.height_mean.as_ref()?.sample_bilinear(p[0], p[1])
    }

    /// Scratch for [`MapSamples::load`].
    pub fn point_terms(&self) -> PointTerms {
        PointTerms {
            terms: self.kls.iter().map(|k| vec![0.0; k.n_terms()]).collect(),
            scratch: Vec::new(),
            p: [f64::NAN; 2],
        }
    }

    /// Computes every expansion's terms at `p` into `t`.
    pub fn load(&self, p: [f64; 2], t: &mut PointTerms) {
        if t.p == p {
            return;
        }
        for (kl, out) in self.kls.iter().zip(t.terms.iter_mut()) {
            kl.terms_at(p, out, &mut t.scratch);
        }
        t.p = p;
    }

    /// Every sample's height at the point `t` was loaded at (into `out`, length
    /// [`MapSamples::samples`]). Errors without a height field or off the mean raster.
    pub fn heights(&self, t: &PointTerms, out: &mut [f64]) -> Result<()> {
        let (Some(f), Some(mean)) = (&self.height, self.height_mean_at(t.p)) else {
            return Err(ReliabilityError::Path {
                point: 0,
                message: format!(
                    "no height at ({}, {}): no height field, or off the height map",
                    t.p[0], t.p[1]
                ),
            });
        };
        self.realize(f, mean, t, out);
        Ok(())
    }

    /// The field of soil parameter `param` of soil `id`.
    fn soil_field(&self, id: i32, param: usize) -> Result<&Field> {
        self.soil
            .get(&id)
            .and_then(|v| v.get(param))
            .ok_or_else(|| ReliabilityError::Path {
                point: 0,
                message: format!("no field for soil {id} parameter {param}"),
            })
    }

    /// Every sample's value of soil parameter `param` of soil `id` at the point `t` was
    /// loaded at. Errors for an ID without fields or a parameter index out of range.
    pub fn soil_values(
        &self,
        id: i32,
        param: usize,
        t: &PointTerms,
        out: &mut [f64],
    ) -> Result<()> {
        let f = self.soil_field(id, param)?;
        self.realize(f, f.mean, t, out);
        Ok(())
    }

    /// `out[s] = mean + sd * terms . xi_s`, in fixed chunks (thread-count independent).
    fn realize(&self, f: &Field, mean: f64, t: &PointTerms, out: &mut [f64]) {
        let terms = &t.terms[f.kl];
        let m = terms.len();
        out[..self.n]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, o)| {
                let lo = c * CHUNK;
                faer::traits::pulp::Arch::new().dispatch(Reads {
                    xi: &f.xi[lo * m..(lo + o.len()) * m],
                    m,
                    terms,
                    which: &[0],
                    means: &[mean],
                    sd: f.sd,
                    out: o,
                });
            });
    }

    /// Scratch for [`MapSamples::load_batch`].
    pub fn batch_terms(&self) -> BatchTerms {
        BatchTerms {
            terms: vec![Vec::new(); self.kls.len()],
            scratch: Vec::new(),
            points: Vec::new(),
        }
    }

    /// Computes every expansion's terms at each of `points` into `t` (for the batch reads,
    /// which pass over each sample's coefficients once for all the points).
    pub fn load_batch(&self, points: &[[f64; 2]], t: &mut BatchTerms) {
        for (kl, out) in self.kls.iter().zip(t.terms.iter_mut()) {
            let m = kl.n_terms();
            out.resize(points.len() * m, 0.0);
            for (p, o) in points.iter().zip(out.chunks_exact_mut(m.max(1))) {
                kl.terms_at(*p, &mut o[..m], &mut t.scratch);
            }
        }
        t.points.clear();
        t.points.extend_from_slice(points);
    }

    /// Every sample's height at every point `t` was loaded at, point-major (`out[j n + s]`
    /// for point `j` and sample `s`; `out` holds `points x samples`). The same values as
    /// [`MapSamples::heights`] point by point, bit for bit.
    pub fn heights_batch(&self, t: &BatchTerms, out: &mut [f64]) -> Result<()> {
        let Some(f) = &self.height else {
            return Err(ReliabilityError::Path {
                point: 0,
                message: "no height field".into(),
            });
        };
        let mut means = Vec::with_capacity(t.points.len());
        for (j, p) in t.points.iter().enumerate() {
            let Some(m) = self.height_mean_at(*p) else {
                return Err(ReliabilityError::Path {
                    point: j,
                    message: format!("no height at ({}, {}): off the height map", p[0], p[1]),
                });
            };
            means.push(m);
        }
        let which: Vec<usize> = (0..t.points.len()).collect();
        self.realize_batch(f, &means, t, &which, out);
        Ok(())
    }

    /// Every sample's value of soil parameter `param` of soil `id` at the loaded points
    /// `which` (indices into the points of [`MapSamples::load_batch`]), point-major into
    /// `out` (`which.len() x samples`). The same values as [`MapSamples::soil_values`].
    pub fn soil_values_batch(
        &self,
        id: i32,
        param: usize,
        t: &BatchTerms,
        which: &[usize],
        out: &mut [f64],
    ) -> Result<()> {
        let f = self.soil_field(id, param)?;
        if let Some(&j) = which.iter().find(|&&j| j >= t.points.len()) {
            return Err(ReliabilityError::Path {
                point: j,
                message: format!("only {} points are loaded", t.points.len()),
            });
        }
        let means = vec![f.mean; which.len()];
        self.realize_batch(f, &means, t, which, out);
        Ok(())
    }

    /// `out[i n + s] = means[i] + sd * terms(which[i]) . xi_s`: each sample's coefficients
    /// are read once for all the points, in the fixed chunks of [`MapSamples::realize`].
    fn realize_batch(
        &self,
        f: &Field,
        means: &[f64],
        t: &BatchTerms,
        which: &[usize],
        out: &mut [f64],
    ) {
        let terms = &t.terms[f.kl];
        let m = self.kls[f.kl].n_terms();
        let n = self.n;
        let chunks: Vec<Vec<f64>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (lo, hi) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
                let mut o = vec![0.0; which.len() * (hi - lo)];
                faer::traits::pulp::Arch::new().dispatch(Reads {
                    xi: &f.xi[lo * m..hi * m],
                    m,
                    terms,
                    which,
                    means,
                    sd: f.sd,
                    out: &mut o,
                });
                o
            })
            .collect();
        for (c, o) in chunks.iter().enumerate() {
            let (lo, w) = (c * CHUNK, o.len() / which.len().max(1));
            for i in 0..which.len() {
                out[i * n + lo..i * n + lo + w].copy_from_slice(&o[i * w..(i + 1) * w]);
            }
        }
    }
}

/// Samples per parallel chunk of a read.
const CHUNK: usize = 512;

/// One chunk of samples read at some points: `out[i k + s] = means[i] + sd * terms(which[i])
/// . xi_s` for the chunk's `k` samples, compiled for the machine's SIMD width by `pulp`'s
/// runtime dispatch (the arithmetic, and so the bits, are the same on every width).
struct Reads<'a> {
    /// The chunk's coefficients, `k x m`.
    xi: &'a [f64],
    m: usize,
    /// `points x m` terms.
    terms: &'a [f64],
    which: &'a [usize],
    means: &'a [f64],
    sd: f64,
    out: &'a mut [f64],
}

impl faer::traits::pulp::WithSimd for Reads<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _: S) {
        let Reads {
            xi,
            m,
            terms,
            which,
            means,
            sd,
            out,
        } = self;
        let k = xi.len() / m.max(1);
        // Blocks of ROWS samples: their dot products with one point's terms run
        // interleaved (independent sums, so the processor overlaps them), each in the order
        // of `dot`; the samples left over go one at a time.
        let full = k / ROWS * ROWS;
        for s0 in (0..full).step_by(ROWS) {
            let rows: [&[f64]; ROWS] = std::array::from_fn(|r| &xi[(s0 + r) * m..(s0 + r + 1) * m]);
            for (i, (&j, &mu)) in which.iter().zip(means).enumerate() {
                let d = dots(rows, &terms[j * m..(j + 1) * m]);
                for (o, d) in out[i * k + s0..i * k + s0 + ROWS].iter_mut().zip(d) {
                    *o = mu + sd * d;
                }
            }
        }
        for s in full..k {
            let row = &xi[s * m..(s + 1) * m];
            for (i, (&j, &mu)) in which.iter().zip(means).enumerate() {
                out[i * k + s] = mu + sd * dot(row, &terms[j * m..(j + 1) * m]);
            }
        }
    }
}

/// Samples whose dot products [`Reads`] interleaves.
const ROWS: usize = 4;

/// `[dot(rows[0], b), ..., dot(rows[R - 1], b)]`, each with the partial sums and additions
/// of [`dot`] in its order (so bit for bit `dot`), computed side by side.
#[inline(always)]
fn dots<const R: usize>(rows: [&[f64]; R], b: &[f64]) -> [f64; R] {
    let whole = b.len() / 8 * 8;
    let mut acc = [[0.0f64; 8]; R];
    for (c, y) in b[..whole].chunks_exact(8).enumerate() {
        for (a, row) in acc.iter_mut().zip(&rows) {
            let x = &row[c * 8..c * 8 + 8];
            for i in 0..8 {
                a[i] = x[i].mul_add(y[i], a[i]);
            }
        }
    }
    for (a, row) in acc.iter_mut().zip(&rows) {
        for (i, (x, y)) in row[whole..].iter().zip(&b[whole..]).enumerate() {
            a[i] = x.mul_add(*y, a[i]);
        }
    }
    acc.map(|a| sum8(&a))
}

/// `a . b` in eight partial sums of fused multiply-adds, partial sum `i` taking the terms
/// `i mod 8` (the last, short chunk too), added as [`sum8`] adds them: vectorised, and
/// exactly rounded whatever the instruction set; one order for single and batch reads.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] = x[i].mul_add(y[i], acc[i]);
        }
    }
    for (i, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[i] = x.mul_add(*y, acc[i]);
    }
    sum8(&acc)
}

/// The eight partial sums of [`dot`] added pairwise in a fixed order.
#[inline(always)]
fn sum8(a: &[f64; 8]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// The KL terms of every expansion at many points ([`MapSamples::load_batch`]).
#[derive(Debug, Clone, Default)]
pub struct BatchTerms {
    /// Per expansion, `points x terms`.
    terms: Vec<Vec<f64>>,
    scratch: Vec<f64>,
    points: Vec<[f64; 2]>,
}

impl BatchTerms {
    /// The loaded points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;
    use terrain_field::tables::builtin::table_5_1;

    fn maps() -> (Grid<f64>, Grid<i32>) {
        let geo = GeoRef::with_cellsize(2.0);
        let h = Grid::from_fn(50, 50, geo, |c, r| 0.01 * c as f64 + 0.02 * r as f64).expect("h");
        let ids = Grid::from_fn(50, 50, geo, |c, _| if c < 25 { 1 } else { 5 }).expect("ids");
        (h, ids)
    }

    /// `n` samples of Table 5.1 over [`maps`] at 99.9 % energy on 1 m nodes.
    fn table_5_1_samples(n: usize, seed: u64) -> (MapSamples, Grid<f64>) {
        let (h, ids) = maps();
        let opts = MapSamplesOptions {
            n,
            seed,
            energy: 0.999,
            node_spacing: 1.0,
        };
        let ms = MapSamples::new(&table_5_1(), Some(&h), &ids, &opts).expect("samples");
        (ms, h)
    }

    #[test]
    fn sample_statistics_match_table_5_1() {
        let (ms, h) = table_5_1_samples(4000, 3);
        let mut t = ms.point_terms();
        let (a, b) = ([20.0, 30.0], [35.0, 50.0]);
        let (mut ha, mut hb) = (vec![0.0; 4000], vec![0.0; 4000]);
        ms.load(a, &mut t);
        ms.heights(&t, &mut ha).expect("h");
        ms.load(b, &mut t);
        ms.heights(&t, &mut hb).expect("h");
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (ma, mb) = (mean(&ha), mean(&hb));
        let want_a = h.sample_bilinear(a[0], a[1]).expect("in");
        // Mean within 4 standard errors (0.45 / sqrt(4000) = 0.0071).
        assert!((ma - want_a).abs() < 0.029, "mean {ma} vs {want_a}");
        let cov: f64 = ha
            .iter()
            .zip(&hb)
            .map(|(x, y)| (x - ma) * (y - mb))
            .sum::<f64>()
            / 3999.0;
        let var: f64 = ha.iter().map(|x| (x - ma).powi(2)).sum::<f64>() / 3999.0;
        let rho = (-(15.0f64 / 30.0).powi(2) - (20.0f64 / 30.0).powi(2)).exp();
        // sd of a sample variance ~ sigma^2 sqrt(2/n) = 4.5e-3; of the covariance ~ 5e-3.
        assert!((var - 0.2025).abs() < 0.02, "variance {var}");
        assert!(
            (cov - 0.2025 * rho).abs() < 0.02,
            "covariance {cov} vs {}",
            0.2025 * rho
        );
        // Soil 5's friction angle: mean 27.5, sd 2.
        ms.load([80.0, 10.0], &mut t);
        assert_eq!(ms.soil_at([80.0, 10.0]), Some(5));
        let mut phi = vec![0.0; 4000];
        ms.soil_values(5, 4, &t, &mut phi).expect("phi");
        let (m, v) = (
            mean(&phi),
            phi.iter().map(|x| (x - 27.5).powi(2)).sum::<f64>() / 4000.0,
        );
        assert!(
            (m - 27.5).abs() < 0.13 && (v.sqrt() - 2.0).abs() < 0.1,
            "{m} {}",
            v.sqrt()
        );
    }

    #[test]
    fn batch_reads_equal_point_reads_bit_for_bit() {
        let (ms, _) = table_5_1_samples(1100, 5);
        let pts = [
            [3.3, 7.1],
            [60.2, 40.9],
            [48.0, 99.5],
            [75.5, 12.25],
            [3.3, 7.1],
        ];
        let mut bt = ms.batch_terms();
        ms.load_batch(&pts, &mut bt);
        assert_eq!(bt.points(), &pts);
        let n = ms.samples();
        let mut hb = vec![0.0; pts.len() * n];
        ms.heights_batch(&bt, &mut hb).expect("heights");
        let mut t = ms.point_terms();
        let mut one = vec![0.0; n];
        for (j, p) in pts.iter().enumerate() {
            ms.load(*p, &mut t);
            ms.heights(&t, &mut one).expect("h");
            assert_eq!(&hb[j * n..(j + 1) * n], &one[..], "height at point {j}");
        }
        // Soil 5 (x >= 50) at points 1 and 3, in that order.
        let which = [3, 1];
        let mut sb = vec![0.0; which.len() * n];
        ms.soil_values_batch(5, 2, &bt, &which, &mut sb)
            .expect("soil");
        for (i, &j) in which.iter().enumerate() {
            ms.load(pts[j], &mut t);
            ms.soil_values(5, 2, &t, &mut one).expect("soil");
            assert_eq!(&sb[i * n..(i + 1) * n], &one[..], "soil at point {j}");
        }
        assert!(ms.soil_values_batch(5, 2, &bt, &[5], &mut sb).is_err());
        assert!(ms.soil_values_batch(4, 0, &bt, &[0], &mut sb).is_err());
    }

    #[test]
    fn samples_do_not_depend_on_their_count_and_ids_are_checked() {
        let (h, ids) = maps();
        let mk = |n| MapSamplesOptions {
            n,
            seed: 9,
            ..MapSamplesOptions::default()
        };
        let a = MapSamples::new(&table_5_1(), Some(&h), &ids, &mk(50)).expect("a");
        let b = MapSamples::new(&table_5_1(), Some(&h), &ids, &mk(80)).expect("b");
        let (mut ta, mut tb) = (a.point_terms(), b.point_terms());
        a.load([33.3, 71.9], &mut ta);
        b.load([33.3, 71.9], &mut tb);
        let (mut va, mut vb) = (vec![0.0; 50], vec![0.0; 80]);
        a.heights(&ta, &mut va).expect("a");
        b.heights(&tb, &mut vb).expect("b");
        assert_eq!(va[..], vb[..50]);
        let bad = Grid::from_fn(50, 50, *ids.geo(), |_, _| 7).expect("ids");
        let e = MapSamples::new(&table_5_1(), Some(&h), &bad, &mk(10)).expect_err("unknown ID");
        assert!(e.to_string().contains("soil ID 7"), "{e}");
        let e = MapSamples::new(&table_5_1(), None, &ids, &mk(10)).expect_err("no height");
        assert!(e.to_string().contains("height"), "{e}");
    }
}
