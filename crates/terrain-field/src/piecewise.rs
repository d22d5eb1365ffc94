//! Piecewise random fields per slope or soil ID (Eqs. 3.10-3.16): each ID region `p` gets its
//! own independent field `mu_p + sigma_p * Z_p` with its own kernel, over the points of that
//! region only (the matrix of Eq. 3.16), and the pieces are assembled back by location
//! (Eq. 3.13).
//!
//! Two ways to sample a region, same distribution:
//! - **dense KL** (Eq. 3.15) on the region's points, truncated at
//!   [`PiecewiseOptions::energy`]; used on paths (arbitrary points) and for map regions with at
//!   most [`PiecewiseOptions::dense_max_points`] cells;
//! - **masked grid field** for large map regions: one exact realization of the same kernel
//!   on the region's bounding box ([`GridSampler`]), read at the region's cells. The
//!   restriction of a Gaussian field to a subset of points is Gaussian with the restricted
//!   mean and covariance, so this is exactly the field of Eq. 3.16 on those cells (with all
//!   terms kept, i.e. energy 1), at `O(box log box)` instead of `O(N_s^3)` cost.
//!
//! IDs without parameters (e.g. 0 = water) give `NaN` with [`MissingId::Nan`] (the default)
//! or an error naming the first such point or cell with [`MissingId::Error`].
//!
//! Randomness: one `u64` is drawn from the caller's `rng` per realization; region `p` then uses
//! stream `p` (the ID's bits) of the `piecewise-field` domain of that seed
//! ([`ormp_core::streams`]). Regions are sampled in parallel and the result does
//! not depend on the number of threads or on which other regions exist.

use crate::error::{FieldError, Result};
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::kl::{KlExpansion, KlOptions, check_points};
use crate::sampler::{GridMethod, GridSampler};
use ormp_core::CoreError;
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Statistics of one region: `mu_ij`, `sigma_ij` and the correlation `rho_ij` of Eqs. 3.15-3.16.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegionParams {
    /// Mean `mu_ij`.
    pub mean: f64,
    /// Standard deviation `sigma_ij` (0 gives the constant `mean`).
    pub std: f64,
    /// Correlation kernel `rho_ij` (lengths in the coordinate unit, metres on a map).
    pub kernel: Kernel,
}

/// What to do at points whose ID has no [`RegionParams`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum MissingId {
    /// The value there is `NaN` (e.g. water or an excluded area).
    #[default]
    Nan,
    /// Preparing the field fails with [`CoreError::InvalidParameter`] naming the point/cell.
    Error,
}

/// Options of a piecewise field. Defaults: `NaN` for missing IDs, dense KL up to 1,500
/// points per region, energy 0.95 (Sec. 3.1.2), [`GridMethod::Auto`] for large regions.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PiecewiseOptions {
    /// Policy for IDs without parameters.
    pub missing: MissingId,
    /// Largest map region sampled by dense KL; larger ones use the masked grid field.
    pub dense_max_points: usize,
    /// Retained energy fraction of the dense KL per region.
    pub energy: f64,
    /// Grid sampler for large map regions.
    pub grid_method: GridMethod,
}

impl Default for PiecewiseOptions {
    fn default() -> Self {
        PiecewiseOptions {
            missing: MissingId::Nan,
            dense_max_points: 1500,
            energy: 0.95,
            grid_method: GridMethod::Auto,
        }
    }
}

/// One uncertain parameter `Y_i(d)` as a union of per-ID fields (Eq. 3.13).
#[derive(Debug, Clone)]
pub struct PiecewiseField {
    regions: BTreeMap<i32, RegionParams>,
    opts: PiecewiseOptions,
}

/// The stream of region `id` in the piecewise-field domain (its bits, so every ID has its
/// own stream).
fn stream_of(id: i32) -> u64 {
    u64::from(id as u32)
}

/// Region `id`'s generator for the realization drawn with seed `base`.
fn region_rng(base: u64, id: i32) -> ChaCha8Rng {
    Streams::new(base)
        .domain(domains::PIECEWISE_FIELD)
        .stream(stream_of(id))
}

impl PiecewiseField {
    /// Validates the per-ID parameters (errors name `regions[id].mean`, `.std` or
    /// `.kernel.lx` / `.kernel.ly`, and a repeated ID) and the options.
    pub fn new(
        regions: impl IntoIterator<Item = (i32, RegionParams)>,
        opts: PiecewiseOptions,
    ) -> Result<Self> {
        if !(opts.energy > 0.0 && opts.energy <= 1.0) {
            return Err(FieldError::invalid(
                "energy",
                opts.energy,
                "the retained energy fraction must lie in (0, 1]",
            ));
        }
        let mut map = BTreeMap::new();
        for (id, p) in regions {
            if !p.mean.is_finite() {
                return Err(FieldError::invalid(
                    format!("regions[{id}].mean"),
                    p.mean,
                    "must be finite",
                ));
            }
            if !(p.std.is_finite() && p.std >= 0.0) {
                return Err(FieldError::invalid(
                    format!("regions[{id}].std"),
                    p.std,
                    "must be finite and >= 0",
                ));
            }
            p.kernel.check().map_err(|e| match e {
                FieldError::Core(CoreError::InvalidParameter {
                    name,
                    value,
                    reason,
                }) => FieldError::Core(CoreError::InvalidParameter {
                    name: format!("regions[{id}].kernel.{name}"),
                    value,
                    reason,
                }),
                other => other,
            })?;
            if map.insert(id, p).is_some() {
                return Err(FieldError::invalid("regions", id, "this ID is given twice"));
            }
        }
        Ok(PiecewiseField { regions: map, opts })
    }

    /// The per-ID parameters.
    pub fn regions(&self) -> &BTreeMap<i32, RegionParams> {
        &self.regions
    }

    /// The options.
    pub fn options(&self) -> &PiecewiseOptions {
        &self.opts
    }

    /// Prepares sampling at arbitrary `points` (e.g. along a mission path) with their `ids`
    /// (Eqs. 3.10, 3.12): one dense KL per ID over that ID's points.
    pub fn prepare_points(&self, points: &[[f64; 2]], ids: &[i32]) -> Result<PointsField> {
        if ids.len() != points.len() {
            return Err(FieldError::dims(
                "IDs of the points",
                points.len(),
                ids.len(),
            ));
        }
        check_points(points)?;
        let mut groups: BTreeMap<i32, Vec<usize>> = BTreeMap::new();
        for (i, &id) in ids.iter().enumerate() {
            if !self.regions.contains_key(&id) && self.opts.missing == MissingId::Error {
                return Err(FieldError::invalid(
                    format!("ids[{i}]"),
                    id,
                    "no parameters for this ID",
                ));
            }
            groups.entry(id).or_default().push(i);
        }
        let kl_opts = KlOptions::with_energy(self.opts.energy);
        let built: Vec<Result<Option<Region>>> = groups
            .into_par_iter()
            .map(|(id, idx)| {
                let Some(p) = self.regions.get(&id) else {
                    return Ok(None);
                };
                let pts: Vec<[f64; 2]> = idx.iter().map(|&i| points[i]).collect();
                let kl = KlExpansion::new(&pts, &p.kernel, &kl_opts)?;
                Ok(Some(Region {
                    id,
                    cells: idx,
                    mean: p.mean,
                    std: p.std,
                    how: How::Dense(Box::new(kl)),
                }))
            })
            .collect();
        let regions = built
            .into_iter()
            .filter_map(Result::transpose)
            .collect::<Result<Vec<_>>>()?;
        Ok(PointsField {
            n: points.len(),
            regions,
        })
    }

    /// Prepares sampling on every cell of the ID map `ids` (cell centres as coordinates):
    /// dense KL for regions of at most `dense_max_points` cells, masked grid fields on the
    /// region's bounding box otherwise.
    pub fn prepare_map(&self, ids: &Grid<i32>) -> Result<MapField> {
        let ncols = ids.ncols();
        let mut groups: BTreeMap<i32, Vec<usize>> = BTreeMap::new();
        for (k, &id) in ids.data().iter().enumerate() {
            if !self.regions.contains_key(&id) && self.opts.missing == MissingId::Error {
                let (col, row) = (k % ncols, k / ncols);
                return Err(FieldError::invalid(
                    format!("ids cell (col {col}, row {row})"),
                    id,
                    "no parameters for this ID",
                ));
            }
            groups.entry(id).or_default().push(k);
        }
        let kl_opts = KlOptions::with_energy(self.opts.energy);
        let h = ids.cellsize();
        let built: Vec<Result<Option<Region>>> = groups
            .into_par_iter()
            .map(|(id, cells)| {
                let Some(p) = self.regions.get(&id) else {
                    return Ok(None);
                };
                let how = if cells.len() <= self.opts.dense_max_points {
                    let pts: Vec<[f64; 2]> = cells
                        .iter()
                        .map(|&k| ids.cell_center(k % ncols, k / ncols))
                        .collect();
                    How::Dense(Box::new(KlExpansion::new(&pts, &p.kernel, &kl_opts)?))
                } else {
                    let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
                    for &k in &cells {
                        let (c, r) = (k % ncols, k / ncols);
                        (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
                    }
                    let (bw, bh) = (c1 - c0 + 1, r1 - r0 + 1);
                    let sampler = GridSampler::new(bw, bh, h, p.kernel, self.opts.grid_method)?;
                    let local = cells
                        .iter()
                        .map(|&k| (k / ncols - r0) * bw + (k % ncols - c0))
                        .collect();
                    How::Masked {
                        sampler: Box::new(sampler),
                        local,
                    }
                };
                Ok(Some(Region {
                    id,
                    cells,
                    mean: p.mean,
                    std: p.std,
                    how,
                }))
            })
            .collect();
        let regions = built
            .into_iter()
            .filter_map(Result::transpose)
            .collect::<Result<Vec<_>>>()?;
        Ok(MapField {
            template: ids.map(|_| f64::NAN),
            regions,
        })
    }
}

#[derive(Debug, Clone)]
enum How {
    Dense(Box<KlExpansion>),
    /// A grid sampler on the bounding box and each cell's index inside the box.
    Masked {
        sampler: Box<GridSampler>,
        local: Vec<usize>,
    },
}

#[derive(Debug, Clone)]
struct Region {
    id: i32,
    /// Indices of the region's points (path index, or linear cell index on a map).
    cells: Vec<usize>,
    mean: f64,
    std: f64,
    how: How,
}

impl Region {
    /// `mu + sigma * Z` at the region's points, from the region's own stream of `base`.
    fn sample(&self, base: u64) -> Vec<f64> {
        let mut rng = region_rng(base, self.id);
        let z = match &self.how {
            How::Dense(kl) => kl.sample(&mut rng),
            How::Masked { sampler, local } => {
                let full = sampler.sample(&mut rng);
                local.iter().map(|&i| full[i]).collect()
            }
        };
        z.into_iter().map(|v| self.mean + self.std * v).collect()
    }

    fn method(&self) -> RegionMethod {
        match &self.how {
            How::Dense(kl) => RegionMethod::DenseKl {
                n_terms: kl.n_terms(),
                energy_fraction: kl.energy_fraction(),
            },
            How::Masked { sampler, .. } => RegionMethod::MaskedGrid {
                method: sampler.method(),
                bbox: sampler.shape(),
            },
        }
    }
}

/// How a prepared region is sampled (for reports and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RegionMethod {
    /// Dense KL with `n_terms` terms holding `energy_fraction` of the trace.
    DenseKl {
        /// Retained terms.
        n_terms: usize,
        /// Retained energy fraction.
        energy_fraction: f64,
    },
    /// Exact grid field on a `bbox = (width, height)` bounding box, masked to the region.
    MaskedGrid {
        /// The grid sampler's method.
        method: GridMethod,
        /// Bounding box size in cells.
        bbox: (usize, usize),
    },
}

fn assemble(regions: &[Region], base: u64, out: &mut [f64]) {
    let parts: Vec<Vec<f64>> = regions.par_iter().map(|r| r.sample(base)).collect();
    for (r, vals) in regions.iter().zip(parts) {
        for (&k, v) in r.cells.iter().zip(vals) {
            out[k] = v;
        }
    }
}

/// A piecewise field prepared on arbitrary points (Eq. 3.13 assembled along a path).
#[derive(Debug, Clone)]
pub struct PointsField {
    n: usize,
    regions: Vec<Region>,
}

impl PointsField {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The sampling method of each ID present, in ascending ID order.
    pub fn methods(&self) -> Vec<(i32, RegionMethod)> {
        self.regions.iter().map(|r| (r.id, r.method())).collect()
    }

    /// One realization at the points (NaN where the ID has no parameters). Draws one `u64`
    /// from `rng`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let base: u64 = rng.random();
        let mut out = vec![f64::NAN; self.n];
        assemble(&self.regions, base, &mut out);
        out
    }
}

/// A piecewise field prepared on every cell of an ID map.
#[derive(Debug, Clone)]
pub struct MapField {
    template: Grid<f64>,
    regions: Vec<Region>,
}

impl MapField {
    /// The sampling method of each ID present, in ascending ID order.
    pub fn methods(&self) -> Vec<(i32, RegionMethod)> {
        self.regions.iter().map(|r| (r.id, r.method())).collect()
    }

    /// One realization on the map's layout (NaN where the ID has no parameters). Draws one
    /// `u64` from `rng`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Grid<f64> {
        let base: u64 = rng.random();
        let mut out = self.template.clone();
        assemble(&self.regions, base, out.data_mut());
        out
    }
}

/// Several parameters over the same ID map (e.g. the six soil parameters of Table 3.1 per
/// soil ID): each is its own independent [`PiecewiseField`].
#[derive(Debug, Clone)]
pub struct PiecewiseSet {
    fields: Vec<(String, PiecewiseField)>,
}

impl PiecewiseSet {
    /// A set of named parameters; names must be unique.
    pub fn new(fields: Vec<(String, PiecewiseField)>) -> Result<Self> {
        for (i, (name, _)) in fields.iter().enumerate() {
            if fields[..i].iter().any(|(n, _)| n == name) {
                return Err(FieldError::invalid(
                    "fields",
                    name,
                    "parameter name given twice",
                ));
            }
        }
        Ok(PiecewiseSet { fields })
    }

    /// Parameter names in order.
    pub fn names(&self) -> Vec<&str> {
        self.fields.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Prepares every parameter on the ID map.
    pub fn prepare_map(&self, ids: &Grid<i32>) -> Result<Vec<MapField>> {
        self.fields
            .iter()
            .map(|(_, f)| f.prepare_map(ids))
            .collect()
    }

    /// Prepares every parameter at the points of a path.
    pub fn prepare_points(&self, points: &[[f64; 2]], ids: &[i32]) -> Result<Vec<PointsField>> {
        self.fields
            .iter()
            .map(|(_, f)| f.prepare_points(points, ids))
            .collect()
    }
}

/// One realization of every prepared parameter, in order (one `u64` drawn per parameter).
pub fn sample_all_maps<R: Rng + ?Sized>(fields: &[MapField], rng: &mut R) -> Vec<Grid<f64>> {
    fields.iter().map(|f| f.sample(rng)).collect()
}

/// One realization of every prepared parameter at the points, in order.
pub fn sample_all_points<R: Rng + ?Sized>(fields: &[PointsField], rng: &mut R) -> Vec<Vec<f64>> {
    fields.iter().map(|f| f.sample(rng)).collect()
}
