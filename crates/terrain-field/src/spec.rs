//! Field specifications in RON (`ormp field sample --spec FIELD.ron`): a grid, a mean, a
//! standard deviation and a correlation kernel, checked once and sampled by seed.
//!
//! ```
//! use terrain_field::spec::FieldSpec;
//! let spec = FieldSpec::from_ron_str(r#"(
//!     grid: (ncols: 40, nrows: 30, cellsize: 1.0),
//!     mean: 1.3, std: 0.45,
//!     kernel: SquaredExponential(lx: 6.0, ly: 6.0),
//! )"#, std::path::Path::new("inline.ron")).unwrap();
//! let fields = spec.sample(2, 7).unwrap();
//! assert_eq!(fields.len(), 2);
//! assert_eq!(fields[0].ncols(), 40);
//! ```

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{FieldError, Result};
use crate::grid::{GeoRef, Grid};
use crate::kernel::Kernel;
use crate::sampler::{GridMethod, GridSampler};
use ormp_core::ron_io::{parse_ron, read_ron};
use ormp_core::streams::{Streams, domains};

/// A regular grid: shape, cell size and lower-left corner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Cells along x.
    pub ncols: usize,
    /// Cells along y.
    pub nrows: usize,
    /// Cell size (m).
    pub cellsize: f64,
    /// x of the lower-left corner (m).
    #[serde(default)]
    pub xll: f64,
    /// y of the lower-left corner (m).
    #[serde(default)]
    pub yll: f64,
}

impl GridSpec {
    /// The georeference of this grid (NODATA -9999).
    pub fn geo(&self) -> GeoRef {
        GeoRef {
            xll: self.xll,
            yll: self.yll,
            cellsize: self.cellsize,
            nodata: -9999.0,
        }
    }
}

/// A stationary Gaussian random field on a grid: `Y = mean + std * Z` with `Z` a unit-variance
/// field of correlation `kernel` (Eqs. 2.2, 3.6, 5.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldSpec {
    /// The grid.
    pub grid: GridSpec,
    /// Mean `mu`.
    pub mean: f64,
    /// Standard deviation `sigma`.
    pub std: f64,
    /// Correlation kernel, lengths in metres.
    pub kernel: Kernel,
    /// Sampler choice; `Auto` by default.
    #[serde(default)]
    pub method: GridMethod,
}

/// What the values of a field are, for the legends of figures: the optional `quantity` and
/// `unit` keys of a spec file (e.g. `quantity: "height", unit: "m"`), read beside the
/// [`FieldSpec`] by [`FieldSpec::load_with_label`]. Both default to empty.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldLabel {
    /// What the values are, e.g. `"height"`.
    #[serde(default)]
    pub quantity: String,
    /// Unit of the values, e.g. `"m"`.
    #[serde(default)]
    pub unit: String,
}

impl FieldLabel {
    /// The legend heading: `"height (m)"`, `"height"`, or `"value"` when no quantity is
    /// given (`"value (m)"` with only a unit).
    pub fn legend(&self) -> String {
        let q = match self.quantity.trim() {
            "" => "value",
            q => q,
        };
        match self.unit.trim() {
            "" => q.to_string(),
            u => format!("{q} ({u})"),
        }
    }
}

impl FieldSpec {
    /// Parses and checks a spec from RON text (`path` labels errors).
    pub fn from_ron_str(text: &str, path: &Path) -> Result<Self> {
        let s: FieldSpec = parse_ron(text, path)?;
        s.check()?;
        Ok(s)
    }
    /// Reads and checks a spec file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let s: FieldSpec = read_ron(path)?;
        s.check()?;
        Ok(s)
    }
    /// Reads and checks a spec file, with its optional `quantity` and `unit` ([`FieldLabel`]).
    pub fn load_with_label(path: impl AsRef<Path>) -> Result<(Self, FieldLabel)> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ormp_core::CoreError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let spec = Self::from_ron_str(&text, path)?;
        // The other keys of the spec are skipped here, as these two are by `FieldSpec`.
        let label: FieldLabel = parse_ron(&text, path)?;
        Ok((spec, label))
    }

    /// Checks every number; errors name the field.
    pub fn check(&self) -> Result<()> {
        if self.grid.ncols == 0 || self.grid.nrows == 0 {
            return Err(FieldError::invalid(
                "grid",
                format!("{} x {}", self.grid.ncols, self.grid.nrows),
                "needs at least one cell",
            ));
        }
        if !(self.grid.cellsize.is_finite() && self.grid.cellsize > 0.0) {
            return Err(FieldError::invalid(
                "grid.cellsize",
                self.grid.cellsize,
                "must be positive",
            ));
        }
        if !self.mean.is_finite() {
            return Err(FieldError::invalid("mean", self.mean, "must be finite"));
        }
        if !(self.std.is_finite() && self.std >= 0.0) {
            return Err(FieldError::invalid(
                "std",
                self.std,
                "must be finite and >= 0",
            ));
        }
        self.kernel.check()
    }
    /// The sampler of this spec's unit-variance field.
    pub fn sampler(&self) -> Result<GridSampler> {
        GridSampler::new(
            self.grid.ncols,
            self.grid.nrows,
            self.grid.cellsize,
            self.kernel,
            self.method,
        )
    }
    /// `n` realizations; realization `k` draws from stream `k` of the
    /// [`domains::FIELD_REALIZATION`] domain of `seed` ([`ormp_core::streams`]), so the result
    /// does not depend on the thread count and realization `k` is the same whatever `n`.
    pub fn sample(&self, n: usize, seed: u64) -> Result<Vec<Grid<f64>>> {
        self.sample_range(&self.sampler()?, 0..n, seed)
    }

    /// Realizations `range` (realization `k` from stream `k` of the field-realization domain
    /// of `seed`, as in [`FieldSpec::sample`]) from a prepared `sampler` of this spec, in
    /// parallel; used to write long batches in bounded memory.
    pub fn sample_range(
        &self,
        sampler: &GridSampler,
        range: std::ops::Range<usize>,
        seed: u64,
    ) -> Result<Vec<Grid<f64>>> {
        ormp_core::budget::check(
            format!(
                "{} realizations of {} x {} cells held at once",
                range.len(),
                self.grid.ncols,
                self.grid.nrows
            ),
            ormp_core::budget::bytes_for::<f64>(&[range.len(), self.grid.ncols, self.grid.nrows]),
        )?;
        let streams = Streams::new(seed).domain(domains::FIELD_REALIZATION);
        range
            .into_par_iter()
            .map(|k| {
                let mut rng = streams.stream(k as u64);
                let mut z = sampler.sample(&mut rng);
                crate::kl::scale(&mut z, self.mean, self.std);
                Grid::from_vec(self.grid.ncols, self.grid.nrows, self.grid.geo(), z)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = "(grid: (ncols: 30, nrows: 20, cellsize: 2.0), mean: 5.0, std: 2.0, kernel: SquaredExponential(lx: 8.0, ly: 4.0))";

    #[test]
    fn realizations_are_reproducible_and_independent_of_batch_size() {
        let s = FieldSpec::from_ron_str(SPEC, Path::new("s.ron")).expect("valid");
        let a = s.sample(3, 11).expect("sample");
        let b = s.sample(5, 11).expect("sample");
        assert_eq!(a[..], b[..3]);
        assert_ne!(a[0], a[1]);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let c = pool.install(|| s.sample(3, 11)).expect("sample");
        assert_eq!(a, c);
    }

    #[test]
    fn mean_and_std_are_applied() {
        // Pool all cells of many realizations: E = 5, SD = 2 (cells are correlated, so the
        // tolerance is set by the ~ (30*2/8)*(20*2/4) = 75 effective independent cells per map).
        let s = FieldSpec::from_ron_str(SPEC, Path::new("s.ron")).expect("valid");
        let maps = s.sample(400, 3).expect("sample");
        let all: Vec<f64> = maps.iter().flat_map(|g| g.data().iter().copied()).collect();
        let n = all.len() as f64;
        let mean = all.iter().sum::<f64>() / n;
        let var = all.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let n_eff: f64 = 400.0 * 75.0;
        assert!((mean - 5.0).abs() < 5.0 * 2.0 / n_eff.sqrt(), "mean {mean}");
        assert!(
            (var.sqrt() - 2.0).abs() < 5.0 * 2.0 / (2.0 * n_eff).sqrt(),
            "std {}",
            var.sqrt()
        );
    }

    #[test]
    fn labels_carry_quantity_and_unit() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("s.ron");
        std::fs::write(&path, SPEC).expect("write");
        let (s, label) = FieldSpec::load_with_label(&path).expect("valid");
        assert_eq!(s, FieldSpec::from_ron_str(SPEC, &path).expect("valid"));
        assert_eq!(label.legend(), "value");
        let with = SPEC.replace("mean:", "quantity: \"height\", unit: \"m\", mean:");
        std::fs::write(&path, with).expect("write");
        let (t, label) = FieldSpec::load_with_label(&path).expect("valid");
        assert_eq!((t, label.legend()), (s, "height (m)".to_string()));
    }

    #[test]
    fn huge_grids_and_batches_are_refused_before_allocating() {
        let big = SPEC.replace("ncols: 30, nrows: 20", "ncols: 100000, nrows: 100000");
        let s = FieldSpec::from_ron_str(&big, Path::new("s.ron")).expect("valid");
        let e = s.sampler().expect_err("too large").to_string();
        assert!(e.contains("would need") && e.contains("100000"), "{e}");
        let s = FieldSpec::from_ron_str(SPEC, Path::new("s.ron")).expect("valid");
        let sampler = s.sampler().expect("sampler");
        let e = s
            .sample_range(&sampler, 0..usize::MAX / 2, 1)
            .expect_err("too many")
            .to_string();
        assert!(
            e.contains("realizations") && e.contains("would need"),
            "{e}"
        );
    }

    #[test]
    fn bad_specs_name_the_field() {
        let e = FieldSpec::from_ron_str(&SPEC.replace("std: 2.0", "std: -2.0"), Path::new("s.ron"))
            .expect_err("std");
        assert!(e.to_string().contains("`std`"), "{e}");
        let e = FieldSpec::from_ron_str(&SPEC.replace("lx: 8.0", "lx: 0.0"), Path::new("s.ron"))
            .expect_err("lx");
        assert!(e.to_string().contains("lx"), "{e}");
        let e = FieldSpec::from_ron_str(&SPEC.replace("mean: 5.0, ", ""), Path::new("s.ron"))
            .expect_err("missing");
        assert!(
            matches!(e, FieldError::Core(ormp_core::CoreError::Ron { .. }))
                && e.to_string().contains("mean"),
            "{e}"
        );
    }
}
