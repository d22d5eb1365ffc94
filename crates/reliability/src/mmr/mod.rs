//! Mission mobility reliability (MMR) of a path (dissertation Eqs. 3.8, 3.9, 3.28): the
//! probability that the vehicle is mobile at every point of the path, `V(d) >= e` for all
//! `d` on it, where the terrain parameters at the points are realizations of per-ID random
//! fields (Eqs. 3.10-3.16). A sample fails when any point fails (Eq. 3.9).
//!
//! *Fields.* Each parameter of a statistics table's slope and soil groups is, over the area
//! of each ID, a stationary Gaussian field with that ID's mean, standard deviation and
//! squared-exponential correlation `exp(-(dx/l1)^2 - (dy/l2)^2)` (Eq. 3.7 with the table's
//! lengths, in the table's length unit: map cells for Table 3.1); fields of different IDs
//! and different parameters are independent. A path needs the fields at its points only, so
//! each is sampled exactly there, `Y = mu + sigma L z`, with `L` the Cholesky factor of the
//! correlation matrix of the field's points plus a fixed nugget [`NUGGET`] (the factor of a
//! squared-exponential kernel at points much closer than its length is otherwise not
//! numerically positive definite; the nugget adds white noise of `1e-4 sigma`) and `z`
//! standard normals. The dissertation's KL expansion at 95 % energy is an approximation of
//! the same distribution.
//!
//! *Extension.* The factor is built row by row (Cholesky-Banachiewicz), so appending points
//! adds rows and leaves the old ones as they were; the normals of the `q`-th point of a
//! field come from their own stream (domain [`domains::MMR_PATH`], keyed by the field and
//! `q`). A path extended by a segment therefore has, sample by sample, exactly the
//! realizations of the longer path computed afresh, and since each sample keeps its survival
//! (the index of its first failing point), the MMR of the extension costs the segment alone
//! ([`PathMmr::extend`]).
//!
//! ```
//! use reliability::mmr::{Eq342, PathMmr, PathPoint};
//! use terrain_field::tables::builtin::table_3_1;
//!
//! let table = table_3_1();
//! let mut mmr = PathMmr::new(&table, 2.0, 2000, 7)?;
//! let path: Vec<PathPoint> = (0..20)
//!     .map(|k| PathPoint { x: 2.0 * k as f64, y: 0.0, slope_id: Some(3), soil_id: 2 })
//!     .collect();
//! mmr.extend(&Eq342, &path)?;
//! let e = mmr.estimate();
//! assert!(e.mmr <= e.smr_min);
//! # Ok::<(), reliability::ReliabilityError>(())
//! ```

use ormp_core::streams::{DomainStreams, Streams, domains};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use terrain_field::tables::{PropertyGroup, StatsTable};

use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;
use crate::smr::model::SpeedModel;

mod eq342;
pub use eq342::Eq342;

/// Nugget added to the diagonal of every field's correlation matrix (module docs).
pub const NUGGET: f64 = 1e-8;

/// Samples per chunk of normals (one stream each).
const CHUNK: usize = 4096;

/// Samples per parallel tile of a segment's realizations and model calls (small enough for
/// a field's new realizations and one column of normals to stay in cache).
const TILE: usize = 256;

/// Largest number of points of one field (19 bits of the stream number are the chunk, 20 the
/// point, 25 the field).
const MAX_FIELD_POINTS: usize = 1 << 20;

/// Marker of a sample that has not failed at any point.
const ALIVE: u32 = u32::MAX;

/// One point of a path: coordinates in the statistics table's length unit and its IDs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// First coordinate (`d_1`).
    pub x: f64,
    /// Second coordinate (`d_2`).
    pub y: f64,
    /// Slope ID (required when the table has slope statistics, ignored otherwise).
    pub slope_id: Option<i32>,
    /// Soil ID.
    pub soil_id: i32,
}

/// MMR of the path so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MmrEstimate {
    /// `MMR = Pr{V(d) >= e for every point d}` (Eq. 3.28).
    pub mmr: f64,
    /// The mission failure probability `1 - MMR` (Eq. 3.9), its COV and Wilson interval.
    pub failure: Estimate,
    /// The smallest per-point SMR on the same samples (an upper bound of MMR).
    pub smr_min: f64,
    /// Points on the path.
    pub points: usize,
}

/// One parameter's field on one ID, restricted to the path's points.
#[derive(Debug, Clone)]
struct Field {
    /// Stream key: group, parameter and ID.
    key: u64,
    mean: f64,
    std: f64,
    lengths: (f64, f64),
    /// Coordinates of the field's points, in path order.
    xy: Vec<[f64; 2]>,
    /// Packed lower-triangular Cholesky factor, row `q` at `q (q + 1) / 2`.
    l: Vec<f64>,
    /// Standard normals, point-major: `z[q * n + s]`.
    z: Vec<f64>,
}

impl Field {
    /// Appends a point: a new row of the factor and its column of normals (drawn chunk by
    /// chunk, each chunk from its own stream, so independent of the thread count); returns
    /// the point's index in the field.
    fn add_point(&mut self, xy: [f64; 2], n: usize, streams: &DomainStreams) -> usize {
        let q = self.xy.len();
        let (l1, l2) = self.lengths;
        let corr = |a: [f64; 2], b: [f64; 2]| {
            let (dx, dy) = ((a[0] - b[0]) / l1, (a[1] - b[1]) / l2);
            (-(dx * dx) - dy * dy).exp()
        };
        let row0 = self.l.len();
        for j in 0..q {
            let rj = j * (j + 1) / 2;
            let mut v = corr(xy, self.xy[j]);
            for k in 0..j {
                v -= self.l[row0 + k] * self.l[rj + k];
            }
            self.l.push(v / self.l[rj + j]);
        }
        let ss: f64 = self.l[row0..].iter().map(|v| v * v).sum();
        // 1 + nugget - |row|^2 >= nugget up to rounding: the factor stays positive.
        self.l.push((1.0 + NUGGET - ss).max(NUGGET).sqrt());
        self.xy.push(xy);
        let base = self.z.len();
        self.z.resize(base + n, 0.0);
        let key = self.key;
        self.z[base..]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, zs)| {
                let mut rng = streams.stream((key << 39) | ((q as u64) << 19) | c as u64);
                for z in zs {
                    *z = StandardNormal.sample(&mut rng);
                }
            });
        q
    }

    /// Realizations of the field's points `q0..q1` for samples `s0..s0 + len` of `n`:
    /// `out[(q - q0) len + s] = mu + sigma sum_j L[q, j] z[j, s0 + s]`, the sum over `j` in
    /// increasing order with entries below 1e-14 skipped (they move a realization by less
    /// than 1e-13 sigma), whatever the segment and tile the point is computed in.
    fn realize(
        &self,
        (q0, q1): (usize, usize),
        (s0, len): (usize, usize),
        n: usize,
        out: &mut [f64],
    ) {
        out.fill(0.0);
        for j in 0..q1 {
            let zj = &self.z[j * n + s0..j * n + s0 + len];
            for q in q0.max(j)..q1 {
                let lqj = self.l[q * (q + 1) / 2 + j];
                if lqj.abs() >= 1e-14 {
                    let yq = &mut out[(q - q0) * len..(q - q0 + 1) * len];
                    for (y, z) in yq.iter_mut().zip(zj) {
                        *y += lqj * z;
                    }
                }
            }
        }
        for y in out.iter_mut() {
            *y = self.mean + self.std * *y;
        }
    }

    /// Appends a point and returns its realizations for every sample (tests).
    #[cfg(test)]
    fn push(&mut self, xy: [f64; 2], n: usize, streams: &DomainStreams) -> Vec<f64> {
        let q = self.add_point(xy, n, streams);
        let mut y = vec![0.0; n];
        self.realize((q, q + 1), (0, n), n, &mut y);
        y
    }
}

/// The MMR of a path built point by point (module docs).
#[derive(Debug, Clone)]
pub struct PathMmr {
    slope: Option<PropertyGroup>,
    soil: PropertyGroup,
    water_id: Option<i32>,
    threshold: f64,
    n: usize,
    streams: DomainStreams,
    fields: Vec<Field>,
    /// `(group, parameter, id)` of each field, for lookup.
    field_keys: Vec<(u8, usize, i32)>,
    points: Vec<PathPoint>,
    first_failure: Vec<u32>,
    passes: Vec<u32>,
}

impl PathMmr {
    /// An empty path on `table`'s fields, failure below speed `threshold` (m/s, the `e` of
    /// Eq. 3.9), `n` samples from `seed`.
    pub fn new(table: &StatsTable, threshold: f64, n: usize, seed: u64) -> Result<Self> {
        if !threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                threshold,
                "must be finite",
            ));
        }
        if n == 0 || n > (1 << 31) {
            return Err(ReliabilityError::invalid(
                "samples",
                n,
                "must lie in [1, 2^31]",
            ));
        }
        let params =
            table.soil.parameters.len() + table.slope.as_ref().map_or(0, |g| g.parameters.len());
        if params > 256 {
            return Err(ReliabilityError::invalid(
                "table parameters",
                params,
                "at most 256 per group",
            ));
        }
        Ok(PathMmr {
            slope: table.slope.clone(),
            soil: table.soil.clone(),
            water_id: table.water_id,
            threshold,
            n,
            streams: Streams::new(seed).domain(domains::MMR_PATH),
            fields: Vec::new(),
            field_keys: Vec::new(),
            points: Vec::new(),
            first_failure: vec![ALIVE; n],
            passes: Vec::new(),
        })
    }

    /// Input row length: the slope parameters, then the soil parameters.
    pub fn dim(&self) -> usize {
        self.slope.as_ref().map_or(0, |g| g.parameters.len()) + self.soil.parameters.len()
    }

    /// Appends `segment` to the path and evaluates `model` at its points for every sample
    /// (the model's input rows: the slope parameters, then the soil parameters).
    pub fn extend<M: SpeedModel + ?Sized>(
        &mut self,
        model: &M,
        segment: &[PathPoint],
    ) -> Result<()> {
        if model.dim() != self.dim() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "speed model inputs against the table's parameters",
                expected: self.dim(),
                got: model.dim(),
            });
        }
        let start = self.points.len();
        // Check the whole segment first, so that a bad point leaves the path unchanged.
        for (k, p) in segment.iter().enumerate() {
            self.check_point(start + k, p)?;
        }
        if start + segment.len() > MAX_FIELD_POINTS {
            return Err(ReliabilityError::invalid(
                "path points",
                start + segment.len(),
                "at most 2^20",
            ));
        }
        // The normals kept per field point (one per sample and parameter), plus a segment
        // point's input rows: refused before allocating beyond the memory budget.
        let total = start + segment.len();
        let kept = ormp_core::budget::bytes_for::<f64>(&[total, self.dim() + 1, self.n]);
        ormp_core::budget::check(
            format!(
                "the MMR of a {total}-point path with {} samples of {} inputs",
                self.n,
                self.dim()
            ),
            kept,
        )?;
        let (n, dim) = (self.n, self.dim());
        // 1. Factor rows and normals, in path order; each segment point's inputs are
        //    (field, index in the field) per input column.
        let mut cols: Vec<(usize, usize)> = Vec::with_capacity(segment.len() * dim);
        for p in segment {
            let groups: [(u8, Option<i32>); 2] = [(0, p.slope_id), (1, Some(p.soil_id))];
            for (g, id) in groups {
                let count = match (g, &self.slope) {
                    (0, Some(s)) => s.parameters.len(),
                    (0, None) => continue,
                    _ => self.soil.parameters.len(),
                };
                let Some(id) = id else { continue };
                for param in 0..count {
                    let f = self.field(g, param, id)?;
                    let q = self.fields[f].add_point([p.x, p.y], n, &self.streams);
                    cols.push((f, q));
                }
            }
        }
        // The new points of each field, `q0..q1`.
        let mut spans: Vec<Option<(usize, usize)>> = vec![None; self.fields.len()];
        for &(f, q) in &cols {
            let sp = spans[f].get_or_insert((q, q + 1));
            sp.0 = sp.0.min(q);
            sp.1 = sp.1.max(q + 1);
        }
        // 2. Tiles of samples in parallel: realizations, the model at every point, and each
        //    sample's first failure in the segment.
        let tiles: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(TILE))
            .into_par_iter()
            .map(|t| self.segment_tile(model, &cols, &spans, segment.len(), t))
            .collect::<Result<_>>()?;
        let mut passes = vec![0u32; segment.len()];
        for (t, (pass, first)) in tiles.iter().enumerate() {
            for (a, b) in passes.iter_mut().zip(pass) {
                *a += b;
            }
            for (s, &k) in first.iter().enumerate() {
                let f = &mut self.first_failure[t * TILE + s];
                if *f == ALIVE && k != ALIVE {
                    *f = (start + k as usize) as u32;
                }
            }
        }
        self.passes.extend(passes);
        self.points.extend_from_slice(segment);
        Ok(())
    }

    /// One tile of samples of a segment (see `extend`): per segment point the samples that
    /// pass, and per sample of the tile the first failing segment point ([`ALIVE`] if none).
    fn segment_tile<M: SpeedModel + ?Sized>(
        &self,
        model: &M,
        cols: &[(usize, usize)],
        spans: &[Option<(usize, usize)>],
        points: usize,
        t: usize,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        let (n, dim) = (self.n, self.dim());
        let s0 = t * TILE;
        let len = TILE.min(n - s0);
        let mut ys: Vec<Vec<f64>> = vec![Vec::new(); self.fields.len()];
        for (f, sp) in spans.iter().enumerate() {
            if let Some((q0, q1)) = *sp {
                ys[f] = vec![0.0; (q1 - q0) * len];
                self.fields[f].realize((q0, q1), (s0, len), n, &mut ys[f]);
            }
        }
        let mut rows = vec![0.0; len * dim];
        let mut speed = vec![0.0; len];
        let mut pass = vec![0u32; points];
        let mut first = vec![ALIVE; len];
        for k in 0..points {
            for (c, &(f, q)) in cols[k * dim..(k + 1) * dim].iter().enumerate() {
                let q0 = spans[f].map_or(0, |sp| sp.0);
                let y = &ys[f][(q - q0) * len..(q - q0 + 1) * len];
                for (s, v) in y.iter().enumerate() {
                    rows[s * dim + c] = *v;
                }
            }
            model.predict(&rows, &mut speed, None)?;
            for (s, &v) in speed.iter().enumerate() {
                if !v.is_finite() {
                    return Err(ReliabilityError::NonFinite {
                        what: "speed model".into(),
                        value: v,
                        point: rows[s * dim..(s + 1) * dim].to_vec(),
                    });
                }
                if v >= self.threshold {
                    pass[k] += 1;
                } else if first[s] == ALIVE {
                    first[s] = k as u32;
                }
            }
        }
        Ok((pass, first))
    }

    /// The estimate over the path so far (MMR 1 on an empty path).
    pub fn estimate(&self) -> MmrEstimate {
        let failures = self.first_failure.iter().filter(|f| **f != ALIVE).count() as u64;
        let failure = Estimate::from_counts(failures, self.n as u64);
        let smr_min = self
            .passes
            .iter()
            .map(|p| f64::from(*p) / self.n as f64)
            .fold(1.0, f64::min);
        MmrEstimate {
            mmr: (self.n as u64 - failures) as f64 / self.n as f64,
            failure,
            smr_min,
            points: self.points.len(),
        }
    }

    /// Per sample, the index of the first point where it fails (`None`: mobile everywhere).
    pub fn first_failures(&self) -> impl Iterator<Item = Option<usize>> + '_ {
        self.first_failure
            .iter()
            .map(|f| (*f != ALIVE).then_some(*f as usize))
    }

    /// The SMR of each point on the same samples (`Pr{V >= e}` there, Eq. 4.8).
    pub fn point_smr(&self) -> Vec<f64> {
        self.passes
            .iter()
            .map(|p| f64::from(*p) / self.n as f64)
            .collect()
    }

    /// The path's points.
    pub fn points(&self) -> &[PathPoint] {
        &self.points
    }

    /// Samples per point.
    pub fn samples(&self) -> usize {
        self.n
    }

    fn check_point(&self, index: usize, p: &PathPoint) -> Result<()> {
        let bad = |message: String| {
            Err(ReliabilityError::Path {
                point: index,
                message,
            })
        };
        if !(p.x.is_finite() && p.y.is_finite()) {
            return bad(format!("coordinates ({}, {}) are not finite", p.x, p.y));
        }
        let ids = [
            ("slope", self.slope.as_ref(), p.slope_id),
            ("soil", Some(&self.soil), Some(p.soil_id)),
        ];
        for (what, group, id) in ids {
            let Some(group) = group else { continue };
            let Some(id) = id else {
                return bad(format!("no {what} ID (the table has {what} statistics)"));
            };
            if Some(id) == self.water_id {
                return bad(format!("{what} ID {id} is water (no statistics)"));
            }
            if !(0..=i32::from(u16::MAX)).contains(&id) {
                return bad(format!("{what} ID {id} is outside [0, 65535]"));
            }
            let Some(stats) = group.id(id) else {
                return bad(format!(
                    "{what} ID {id} is not in the table (IDs {:?})",
                    group.id_list()
                ));
            };
            if let Some(k) = stats.values.iter().position(|v| v.lengths.is_none()) {
                return bad(format!(
                    "{what} ID {id}: parameter {} has no correlation lengths (a random variable, \
                     not a field)",
                    group.parameters[k].name
                ));
            }
        }
        Ok(())
    }

    /// The field of `(group, param, id)`, created on first use (the point was checked).
    fn field(&mut self, group: u8, param: usize, id: i32) -> Result<usize> {
        if let Some(f) = self
            .field_keys
            .iter()
            .position(|k| *k == (group, param, id))
        {
            return Ok(f);
        }
        let g = if group == 0 {
            self.slope.as_ref()
        } else {
            Some(&self.soil)
        };
        let stat = g
            .and_then(|g| g.id(id))
            .map(|s| s.values[param])
            .ok_or_else(|| ReliabilityError::invalid("path ID", id, "not in the table"))?;
        let lengths = stat.lengths.ok_or_else(|| {
            ReliabilityError::invalid("path ID", id, "has no correlation lengths")
        })?;
        // Key: group (1 bit), parameter (8 bits), ID (16 bits, checked); the point index and
        // the chunk take the low 39 bits of the stream number.
        let key = (u64::from(group) << 24) | ((param as u64) << 16) | u64::from(id as u16);
        self.fields.push(Field {
            key,
            mean: stat.mean,
            std: stat.std,
            lengths,
            xy: Vec::new(),
            l: Vec::new(),
            z: Vec::new(),
        });
        self.field_keys.push((group, param, id));
        Ok(self.fields.len() - 1)
    }
}

#[cfg(test)]
mod tests;
