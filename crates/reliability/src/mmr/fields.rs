//! The per-ID random fields of a statistics table, sampled exactly at a path's points
//! (Eqs. 3.10-3.16; see the module docs of [`crate::mmr`]): [`PathFields`].
//!
//! Each field keeps its points in path order, the packed lower Cholesky factor `L` of their
//! correlation matrix (plus [`NUGGET`]), built row by row, and a column of standard normals
//! per point (one per sample). A realization is `y_q = mu + sigma sum_{k <= q} L[q, k] z_k`.
//! Because the factor is in path order, the conditional law of a point given the points
//! before it is `mu + sigma (sum_{k < q} L[q, k] z_k + L[q, q] z_q)` with `z_q` fresh: the
//! particle filter of `bayes-update` conditions a path's unfinished part on its finished part
//! (Eqs. 3.34-3.38) by keeping each particle's own normals of the finished points
//! ([`PathFields::realize_with`], [`PathFields::factor_row`]).

use ormp_core::streams::{DomainStreams, Streams, domains};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use terrain_field::tables::{PropertyGroup, StatsTable};

use super::{NUGGET, PathPoint};
use crate::error::{ReliabilityError, Result};

/// Samples per chunk of normals (one stream each).
const CHUNK: usize = 4096;

/// Largest number of points of one field (19 bits of the stream number are the chunk, 20 the
/// point, 25 the field).
pub(crate) const MAX_FIELD_POINTS: usize = 1 << 20;

/// Factor entries below this are skipped in realizations (they move one by less than
/// `1e-13 sigma`).
const FACTOR_FLOOR: f64 = 1e-14;

/// The nugget of a truncated factor: small against the truncation, so that it does not
/// decide which points add a column (a point's conditional variance in the regularised
/// system carries about `nugget |w|^2`, `w` its interpolation weights), and large enough to
/// keep the pivot block's condition number below `1e10`.
const TRUNCATED_NUGGET: f64 = 1e-10;

/// Default truncation of the factor: a point whose conditional variance given the earlier
/// points (in units of `sigma^2`, nugget excluded) is at most this adds no column (module
/// docs of [`crate::mmr`]).
pub const DEFAULT_TRUNCATION: f64 = 1e-6;

/// One parameter's field on one ID, restricted to the path's points.
#[derive(Debug, Clone)]
pub(crate) struct Field {
    /// Stream key: group, parameter and ID.
    pub(crate) key: u64,
    pub(crate) mean: f64,
    pub(crate) std: f64,
    pub(crate) lengths: (f64, f64),
    /// Truncation of the factor (0: every point is a column).
    pub(crate) truncation: f64,
    /// Coordinates of the field's points, in path order.
    pub(crate) xy: Vec<[f64; 2]>,
    /// Rows of the lower-triangular factor over the columns, packed: row `q` at
    /// `rows[row_at[q].0..][..row_at[q].1]`.
    pub(crate) rows: Vec<f64>,
    pub(crate) row_at: Vec<(usize, usize)>,
    /// The point of each column.
    pub(crate) pivots: Vec<usize>,
    /// Standard normals of each column, one per sample.
    pub(crate) z: Vec<Box<[f64]>>,
}

impl Field {
    /// An empty field.
    pub(crate) fn new(key: u64, mean: f64, std: f64, lengths: (f64, f64), truncation: f64) -> Self {
        Field {
            key,
            mean,
            std,
            lengths,
            truncation,
            xy: Vec::new(),
            rows: Vec::new(),
            row_at: Vec::new(),
            pivots: Vec::new(),
            z: Vec::new(),
        }
    }

    /// Appends a point: its row of the factor over the existing columns and, unless its
    /// conditional variance is within the truncation, a new column with its normals (drawn
    /// chunk by chunk, each chunk from its own stream keyed by the point, so independent of
    /// the thread count); returns the point's index in the field.
    #[cfg(test)]
    pub(crate) fn add_point(&mut self, xy: [f64; 2], n: usize, streams: &DomainStreams) -> usize {
        let q = self.add_row(xy, n);
        fill_normals(streams, self.pending_normals(q));
        q
    }

    /// [`Field::add_point`] without its normals: a new column gets a buffer of zeros that
    /// [`Field::pending_normals`] hands to [`fill_normals`] (so that a segment's columns
    /// are drawn in one parallel pass).
    pub(crate) fn add_row(&mut self, xy: [f64; 2], n: usize) -> usize {
        let q = self.xy.len();
        let (l1, l2) = self.lengths;
        let corr = |a: [f64; 2], b: [f64; 2]| {
            let (dx, dy) = ((a[0] - b[0]) / l1, (a[1] - b[1]) / l2);
            (-(dx * dx) - dy * dy).exp()
        };
        let mut v: Vec<f64> = Vec::with_capacity(self.pivots.len() + 1);
        for (j, &p) in self.pivots.iter().enumerate() {
            let rp = self.row(p);
            let mut a = corr(xy, self.xy[p]);
            for k in 0..j {
                a -= v[k] * rp[k];
            }
            v.push(a / rp[j]);
        }
        let ss: f64 = v.iter().map(|x| x * x).sum();
        // The nugget keeps every pivot positive (1 + nugget - |row|^2 >= nugget up to
        // rounding) and the pivot block's condition number below 1 / nugget, so the rows of
        // points without a column stay accurate. With truncation a point whose conditional
        // variance beyond the nugget is at most `truncation` adds no column.
        let nugget = if self.truncation > 0.0 {
            TRUNCATED_NUGGET
        } else {
            NUGGET
        };
        let d = (1.0 + nugget - ss).max(nugget);
        let column =
            self.pivots.is_empty() || self.truncation <= 0.0 || d - nugget > self.truncation;
        if column {
            v.push(d.sqrt());
            self.pivots.push(q);
            self.z.push(vec![0.0; n].into_boxed_slice());
        }
        self.row_at.push((self.rows.len(), v.len()));
        self.rows.extend_from_slice(&v);
        self.xy.push(xy);
        q
    }

    /// The normals still to draw for the columns of points `from..`: per chunk of
    /// [`CHUNK`] samples its stream number and buffer.
    pub(crate) fn pending_normals(&mut self, from: usize) -> Vec<(u64, &mut [f64])> {
        let first = self.pivots.partition_point(|&p| p < from);
        let key = self.key;
        let mut jobs = Vec::new();
        for (&q, z) in self.pivots[first..].iter().zip(&mut self.z[first..]) {
            for (c, zs) in z.chunks_mut(CHUNK).enumerate() {
                jobs.push(((key << 39) | ((q as u64) << 19) | c as u64, zs));
            }
        }
        jobs
    }

    /// Appends a point of a KL field: its coordinates only (the basis is rebuilt for all
    /// points by [`Field::rebuild_kl`]).
    pub(crate) fn add_kl_point(&mut self, xy: [f64; 2]) -> usize {
        self.xy.push(xy);
        self.xy.len() - 1
    }

    /// The KL expansion of the field's points at energy `energy` (Eqs. 3.13-3.16): row `q`
    /// is `sqrt(lambda_j) eta_j(q)` over the retained modes `j`, and mode `j`'s normals come
    /// from the stream of (field, `j`) (the same for every length of the path).
    pub(crate) fn rebuild_kl(
        &mut self,
        energy: f64,
        n: usize,
        streams: &DomainStreams,
    ) -> Result<()> {
        let kernel = terrain_field::kernel::Kernel::SquaredExponential {
            lx: self.lengths.0,
            ly: self.lengths.1,
        };
        let kl = terrain_field::kl::KlExpansion::new(
            &self.xy,
            &kernel,
            &terrain_field::kl::KlOptions::with_energy(energy),
        )?;
        let p = kl.n_terms();
        let vectors: Vec<Vec<f64>> = (0..p)
            .map(|j| kl.eigenvector(j).unwrap_or_default())
            .collect();
        let scale: Vec<f64> = kl.eigenvalues().iter().map(|l| l.max(0.0).sqrt()).collect();
        self.rows.clear();
        self.row_at.clear();
        for q in 0..self.xy.len() {
            self.row_at.push((self.rows.len(), p));
            let row = vectors.iter().zip(&scale).map(|(v, s)| s * v[q]);
            self.rows.extend(row);
        }
        let have = self.z.len();
        for j in have..p {
            let mut z = vec![0.0; n].into_boxed_slice();
            let key = self.key;
            z.par_chunks_mut(CHUNK).enumerate().for_each(|(c, zs)| {
                let mut rng = streams.stream((key << 39) | ((j as u64) << 19) | c as u64);
                for z in zs {
                    *z = StandardNormal.sample(&mut rng);
                }
            });
            self.z.push(z);
        }
        self.z.truncate(p);
        self.pivots = (0..p).collect();
        Ok(())
    }

    /// Row `q` of the factor (one entry per column up to its own, if it has one).
    pub(crate) fn row(&self, q: usize) -> &[f64] {
        let (at, len) = self.row_at[q];
        &self.rows[at..at + len]
    }

    /// Realizations of the field's points `q0..q1` for samples `s0..s0 + len` from the
    /// normals `col(j)` of each column `j` (at least `s0 + len` long):
    /// `out[(q - q0) len + s] = mu + sigma sum_j L[q, j] col(j)[s0 + s]`, the sum over `j` in
    /// increasing order with entries below [`FACTOR_FLOOR`] skipped, whatever the segment
    /// and tile the point is computed in.
    pub(crate) fn realize_cols<'a>(
        &self,
        col: impl Fn(usize) -> &'a [f64],
        (q0, q1): (usize, usize),
        (s0, len): (usize, usize),
        out: &mut [f64],
    ) {
        use faer::traits::pulp::{Arch, Simd, WithSimd};
        struct Op<'f, 'o, F> {
            field: &'f Field,
            col: F,
            q: (usize, usize),
            s: (usize, usize),
            out: &'o mut [f64],
        }
        impl<'a, F: Fn(usize) -> &'a [f64]> WithSimd for Op<'_, '_, F> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, _: S) {
                let Op {
                    field,
                    col,
                    q: (q0, q1),
                    s: (s0, len),
                    out,
                } = self;
                for (q, yq) in (q0..q1).zip(out.chunks_mut(len)) {
                    // The first product initialises the sum (bit for bit `0 + l z` once the
                    // mean is added: only the sign of a zero can differ).
                    let mut started = false;
                    for (j, &lqj) in field.row(q).iter().enumerate() {
                        if lqj.abs() >= FACTOR_FLOOR {
                            let zj = &col(j)[s0..s0 + len];
                            if started {
                                for (y, z) in yq.iter_mut().zip(zj) {
                                    *y += lqj * z;
                                }
                            } else {
                                for (y, z) in yq.iter_mut().zip(zj) {
                                    *y = lqj * z;
                                }
                                started = true;
                            }
                        }
                    }
                    if !started {
                        yq.fill(0.0);
                    }
                    for y in yq.iter_mut() {
                        *y = field.mean + field.std * *y;
                    }
                }
            }
        }
        // Separate multiplications and additions (never fused), so the vector code of
        // every machine gives the bits of the scalar code.
        Arch::new().dispatch(Op {
            field: self,
            col,
            q: (q0, q1),
            s: (s0, len),
            out,
        });
    }

    /// [`Field::realize_cols`] on the field's own normals.
    pub(crate) fn realize(&self, q: (usize, usize), s: (usize, usize), out: &mut [f64]) {
        self.realize_cols(|j| &self.z[j], q, s, out);
    }

    /// Appends a point and returns its realizations for every sample (tests).
    #[cfg(test)]
    pub(crate) fn push(&mut self, xy: [f64; 2], n: usize, streams: &DomainStreams) -> Vec<f64> {
        let q = self.add_point(xy, n, streams);
        let mut y = vec![0.0; n];
        self.realize((q, q + 1), (0, n), &mut y);
        y
    }
}

/// Draws the standard normals of `jobs` (stream number and buffer each, see
/// [`Field::pending_normals`]) in parallel: every buffer from its own stream, so the values
/// do not depend on the thread count or on how points are grouped into segments.
pub(crate) fn fill_normals(streams: &DomainStreams, jobs: Vec<(u64, &mut [f64])>) {
    jobs.into_par_iter().for_each(|(k, zs)| {
        let mut rng = streams.stream(k);
        for z in zs {
            *z = StandardNormal.sample(&mut rng);
        }
    });
}

/// Reusable buffers of [`PathFields::realize_tile`].
#[derive(Debug, Clone, Default)]
pub struct RowScratch {
    /// Per field, the span of its points in a tile and where their realizations start.
    spans: Vec<Option<(usize, usize, usize)>>,
    ys: Vec<f64>,
    /// The tile's points `k0..k1` and samples per column.
    tile: (usize, usize, usize),
}

/// The input columns of a path over `table`'s fields: its slope parameters, then its soil
/// parameters (the rows every MMR speed model and observation file is written in).
pub fn input_names(table: &StatsTable) -> Vec<String> {
    group_input_names(table.slope.as_ref(), &table.soil)
}

fn group_input_names(slope: Option<&PropertyGroup>, soil: &PropertyGroup) -> Vec<String> {
    let slope = slope.into_iter().flat_map(|g| g.parameters.iter());
    slope
        .chain(soil.parameters.iter())
        .map(|p| p.name.clone())
        .collect()
}

/// Where an input of a path point comes from: field `field`, its point `q`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldPoint {
    /// Index of the field ([`PathFields::field_count`]).
    pub field: usize,
    /// Index of the point within the field.
    pub q: usize,
}

/// Mean, standard deviation and `(group, parameter, id)` of one field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldInfo {
    /// `0` slope, `1` soil.
    pub group: u8,
    /// Index of the parameter within its group.
    pub parameter: usize,
    /// Slope or soil ID.
    pub id: i32,
    /// Mean of the field.
    pub mean: f64,
    /// Standard deviation of the field.
    pub std: f64,
    /// Points of the path in this field.
    pub points: usize,
}

/// The per-ID fields of a table at a path's points, `n` samples each (module docs).
#[derive(Debug, Clone)]
pub struct PathFields {
    slope: Option<PropertyGroup>,
    soil: PropertyGroup,
    water_id: Option<i32>,
    n: usize,
    truncation: f64,
    kl_energy: Option<f64>,
    streams: DomainStreams,
    fields: Vec<Field>,
    /// `(group, parameter, id)` of each field, for lookup.
    field_keys: Vec<(u8, usize, i32)>,
    points: Vec<PathPoint>,
    /// Per path point, `dim` sources of its input columns.
    cols: Vec<FieldPoint>,
}

impl PathFields {
    /// The fields of `table` on an empty path, `n` samples from `seed` (stream domain
    /// [`domains::MMR_PATH`]), the factor truncated at [`DEFAULT_TRUNCATION`].
    pub fn new(table: &StatsTable, n: usize, seed: u64) -> Result<Self> {
        Self::with_truncation(table, n, seed, DEFAULT_TRUNCATION)
    }

    /// [`PathFields::new`] with the factor truncated at `truncation` (0: the full Cholesky
    /// factor, one column per point; 0.05 keeps at least 95 % of every point's variance).
    pub fn with_truncation(
        table: &StatsTable,
        n: usize,
        seed: u64,
        truncation: f64,
    ) -> Result<Self> {
        if !(0.0..1.0).contains(&truncation) {
            return Err(ReliabilityError::invalid(
                "truncation",
                truncation,
                "must lie in [0, 1)",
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
        Ok(PathFields {
            slope: table.slope.clone(),
            soil: table.soil.clone(),
            water_id: table.water_id,
            n,
            truncation,
            kl_energy: None,
            streams: Streams::new(seed).domain(domains::MMR_PATH),
            fields: Vec::new(),
            field_keys: Vec::new(),
            points: Vec::new(),
            cols: Vec::new(),
        })
    }

    /// [`PathFields::new`] with every field a KL expansion of its path points at `energy`
    /// in `(0, 1]` (the dissertation's option, Eqs. 3.13-3.16, 95 % in Ch. 3). The basis is
    /// that of all the path's points, so appending points changes the realizations of the
    /// earlier ones: [`super::PathMmr::extend`] then re-evaluates the whole path.
    pub fn with_kl(table: &StatsTable, n: usize, seed: u64, energy: f64) -> Result<Self> {
        if !(energy > 0.0 && energy <= 1.0) {
            return Err(ReliabilityError::invalid(
                "KL energy",
                energy,
                "must lie in (0, 1]",
            ));
        }
        let mut f = Self::with_truncation(table, n, seed, 0.0)?;
        f.kl_energy = Some(energy);
        Ok(f)
    }

    /// Whether the fields are KL expansions (their earlier points change with the path).
    pub fn is_kl(&self) -> bool {
        self.kl_energy.is_some()
    }

    /// Input row length: the slope parameters, then the soil parameters.
    pub fn dim(&self) -> usize {
        self.slope.as_ref().map_or(0, |g| g.parameters.len()) + self.soil.parameters.len()
    }

    /// Samples per point.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// The path's points.
    pub fn points(&self) -> &[PathPoint] {
        &self.points
    }

    /// Number of fields the path touches.
    pub fn field_count(&self) -> usize {
        self.fields.len()
    }

    /// Field `f`'s group, parameter, ID, moments and point count.
    pub fn field_info(&self, f: usize) -> FieldInfo {
        let (group, parameter, id) = self.field_keys[f];
        let fd = &self.fields[f];
        FieldInfo {
            group,
            parameter,
            id,
            mean: fd.mean,
            std: fd.std,
            points: fd.xy.len(),
        }
    }

    /// The names of the input columns (slope parameters, then soil parameters).
    pub fn input_names(&self) -> Vec<String> {
        group_input_names(self.slope.as_ref(), &self.soil)
    }

    /// The sources of path point `k`'s input columns.
    pub fn point_sources(&self, k: usize) -> &[FieldPoint] {
        let d = self.dim();
        &self.cols[k * d..(k + 1) * d]
    }

    /// The standard normals of field `f`'s column `j`, one per sample (those of every
    /// realization [`PathFields::tile_rows`] makes). Without truncation column `j` is point
    /// `j`.
    pub fn normals(&self, f: usize, j: usize) -> &[f64] {
        &self.fields[f].z[j]
    }

    /// Number of columns of field `f`'s factor (its points, without truncation).
    pub fn columns(&self, f: usize) -> usize {
        self.fields[f].pivots.len()
    }

    /// Row `q` of field `f`'s factor over its columns (`L[q, 0..=q]` without truncation).
    pub fn factor_row(&self, f: usize, q: usize) -> &[f64] {
        self.fields[f].row(q)
    }

    /// Realizations of field `f`'s points `q0..q1` from caller-given normals `z`
    /// (column-major, `width` values per column, every column the points' rows use):
    /// `out[(q - q0) width + s]`.
    pub fn realize_with(
        &self,
        f: usize,
        z: &[f64],
        width: usize,
        (q0, q1): (usize, usize),
        out: &mut [f64],
    ) -> Result<()> {
        let fd = &self.fields[f];
        let cols = (q0..q1).map(|q| fd.row(q).len()).max().unwrap_or(0);
        if q0 > q1 || q1 > fd.xy.len() || z.len() < cols * width || out.len() != (q1 - q0) * width {
            return Err(ReliabilityError::DimensionMismatch {
                what: "normals or output of a field realization",
                expected: cols * width,
                got: z.len(),
            });
        }
        fd.realize_cols(
            |j| &z[j * width..(j + 1) * width],
            (q0, q1),
            (0, width),
            out,
        );
        Ok(())
    }

    /// The input row of sample `s` at path point `k`.
    pub fn row(&self, s: usize, k: usize) -> Vec<f64> {
        self.point_sources(k)
            .iter()
            .map(|fp| {
                let mut y = [0.0];
                self.fields[fp.field].realize((fp.q, fp.q + 1), (s, 1), &mut y);
                y[0]
            })
            .collect()
    }

    /// Appends `segment` (every point checked first, so that a bad point leaves the path
    /// unchanged; refused beyond the memory budget): a factor row and a column of normals
    /// per point and field.
    pub fn push(&mut self, segment: &[PathPoint]) -> Result<()> {
        let start = self.points.len();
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
        // point's input rows.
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
        let n = self.n;
        let mut touched = Vec::new();
        let before: Vec<usize> = self.fields.iter().map(|f| f.xy.len()).collect();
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
                    let q = if self.kl_energy.is_some() {
                        touched.push(f);
                        self.fields[f].add_kl_point([p.x, p.y])
                    } else {
                        self.fields[f].add_row([p.x, p.y], n)
                    };
                    self.cols.push(FieldPoint { field: f, q });
                }
            }
        }
        // The new columns' normals, all in one parallel pass.
        let jobs = self
            .fields
            .iter_mut()
            .enumerate()
            .flat_map(|(f, fd)| fd.pending_normals(before.get(f).copied().unwrap_or(0)))
            .collect();
        fill_normals(&self.streams, jobs);
        if let Some(energy) = self.kl_energy {
            touched.sort_unstable();
            touched.dedup();
            for f in touched {
                self.fields[f].rebuild_kl(energy, n, &self.streams)?;
            }
        }
        self.points.extend_from_slice(segment);
        Ok(())
    }

    /// Input rows of path points `k0..k1` for samples `s0..s0 + len`, point-major:
    /// `rows[(k - k0) len dim + s dim + c]`.
    pub fn tile_rows(&self, (k0, k1): (usize, usize), (s0, len): (usize, usize)) -> Vec<f64> {
        let dim = self.dim();
        let mut scratch = RowScratch::default();
        self.realize_tile((k0, k1), (s0, len), &mut scratch);
        let mut rows = vec![0.0; (k1 - k0) * len * dim];
        for k in k0..k1 {
            let block = &mut rows[(k - k0) * len * dim..(k - k0 + 1) * len * dim];
            for c in 0..dim {
                let y = self.tile_column(&scratch, k, c);
                for (row, v) in block.chunks_exact_mut(dim).zip(y) {
                    row[c] = *v;
                }
            }
        }
        rows
    }

    /// Realizes the fields at path points `k0..k1` for samples `s0..s0 + len` into
    /// `scratch`, whose input columns [`PathFields::tile_column`] then reads (the values of
    /// [`PathFields::tile_rows`], column by column).
    pub fn realize_tile(
        &self,
        (k0, k1): (usize, usize),
        (s0, len): (usize, usize),
        scratch: &mut RowScratch,
    ) {
        let dim = self.dim();
        let cols = &self.cols[k0 * dim..k1 * dim];
        // The points of each field among `k0..k1`, `q0..q1`, and where their realizations
        // start in the scratch buffer.
        let RowScratch { spans, ys, tile } = scratch;
        *tile = (k0, k1, len);
        spans.clear();
        spans.resize(self.fields.len(), None);
        for fp in cols {
            let sp = spans[fp.field].get_or_insert((fp.q, fp.q + 1, 0));
            sp.0 = sp.0.min(fp.q);
            sp.1 = sp.1.max(fp.q + 1);
        }
        let mut total = 0;
        for (q0, q1, at) in spans.iter_mut().flatten() {
            *at = total;
            total += (*q1 - *q0) * len;
        }
        ys.resize(total, 0.0);
        for (f, sp) in spans.iter().enumerate() {
            if let Some((q0, q1, at)) = *sp {
                let y = &mut ys[at..at + (q1 - q0) * len];
                self.fields[f].realize((q0, q1), (s0, len), y);
            }
        }
    }

    /// Input column `c` of path point `k` for the samples of the last
    /// [`PathFields::realize_tile`] into `scratch` (`k` among its points).
    pub fn tile_column<'s>(&self, scratch: &'s RowScratch, k: usize, c: usize) -> &'s [f64] {
        let (k0, k1, len) = scratch.tile;
        assert!(
            (k0..k1).contains(&k) && c < self.dim(),
            "point {k} of a tile of points {k0}..{k1}"
        );
        let fp = self.cols[k * self.dim() + c];
        let (q0, _, at) = scratch.spans[fp.field].unwrap_or_default();
        &scratch.ys[at + (fp.q - q0) * len..][..len]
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
                     not a field): the table needs its correlation lengths (or default lengths)",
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
        self.fields.push(Field::new(
            key,
            stat.mean,
            stat.std,
            lengths,
            self.truncation,
        ));
        self.field_keys.push((group, param, id));
        Ok(self.fields.len() - 1)
    }
}
