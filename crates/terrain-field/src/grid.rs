//! `Grid<T>`: a georeferenced raster with a lower-left origin, square cells and a NODATA
//! value, plus cell/world coordinate mapping and bilinear sampling.
//!
//! Layout: `data[row * ncols + col]` with **row 0 at the south edge** (y grows with the row
//! index, as the dissertation's coordinate `d_2` does). ESRI ASCII files store the northern row
//! first; [`crate::asc`] flips rows on the way in and out.

use crate::error::{FieldError, Result};

/// Georeference of a raster: lower-left corner, cell size, NODATA marker.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeoRef {
    /// World x of the lower-left corner of the lower-left cell (m).
    pub xll: f64,
    /// World y of the lower-left corner of the lower-left cell (m).
    pub yll: f64,
    /// Side length of a square cell (m).
    pub cellsize: f64,
    /// Value that marks a cell without data.
    pub nodata: f64,
}

impl Default for GeoRef {
    fn default() -> Self {
        GeoRef {
            xll: 0.0,
            yll: 0.0,
            cellsize: 1.0,
            nodata: -9999.0,
        }
    }
}

impl GeoRef {
    /// A georeference at the origin with the given cell size and NODATA -9999.
    pub fn with_cellsize(cellsize: f64) -> Self {
        GeoRef {
            cellsize,
            ..GeoRef::default()
        }
    }
}

/// A raster of `T` on a regular grid of `ncols x nrows` square cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<T> {
    ncols: usize,
    nrows: usize,
    geo: GeoRef,
    data: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// A grid with every cell set to `value`.
    pub fn filled(ncols: usize, nrows: usize, geo: GeoRef, value: T) -> Result<Self> {
        check_shape(ncols, nrows, &geo)?;
        check_budget::<T>(ncols, nrows)?;
        Ok(Grid {
            ncols,
            nrows,
            geo,
            data: vec![value; ncols * nrows],
        })
    }
}

impl<T> Grid<T> {
    /// A grid from row-major data (row 0 south). Fails when `data.len() != ncols * nrows`.
    pub fn from_vec(ncols: usize, nrows: usize, geo: GeoRef, data: Vec<T>) -> Result<Self> {
        check_shape(ncols, nrows, &geo)?;
        if data.len() != ncols * nrows {
            return Err(FieldError::dims(
                format!("grid data of {ncols} x {nrows} cells"),
                ncols * nrows,
                data.len(),
            ));
        }
        Ok(Grid {
            ncols,
            nrows,
            geo,
            data,
        })
    }

    /// A grid whose cell `(col, row)` is `f(col, row)`.
    pub fn from_fn(
        ncols: usize,
        nrows: usize,
        geo: GeoRef,
        mut f: impl FnMut(usize, usize) -> T,
    ) -> Result<Self> {
        check_shape(ncols, nrows, &geo)?;
        check_budget::<T>(ncols, nrows)?;
        let mut data = Vec::with_capacity(ncols * nrows);
        for row in 0..nrows {
            for col in 0..ncols {
                data.push(f(col, row));
            }
        }
        Ok(Grid {
            ncols,
            nrows,
            geo,
            data,
        })
    }

    /// Number of columns (cells along x).
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Number of rows (cells along y).
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// True when the grid has no cells (never, for a grid built by this module).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// The georeference.
    pub fn geo(&self) -> &GeoRef {
        &self.geo
    }
    /// Cell size (m).
    pub fn cellsize(&self) -> f64 {
        self.geo.cellsize
    }
    /// Row-major data, row 0 south.
    pub fn data(&self) -> &[T] {
        &self.data
    }
    /// Mutable row-major data, row 0 south.
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }
    /// Consumes the grid, returning its data.
    pub fn into_data(self) -> Vec<T> {
        self.data
    }
    /// Linear index of cell `(col, row)`.
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.ncols + col
    }
    /// The cell `(col, row)`, or `None` outside the grid.
    pub fn get(&self, col: usize, row: usize) -> Option<&T> {
        (col < self.ncols && row < self.nrows).then(|| &self.data[row * self.ncols + col])
    }
    /// Mutable access to cell `(col, row)`, or `None` outside the grid.
    pub fn get_mut(&mut self, col: usize, row: usize) -> Option<&mut T> {
        (col < self.ncols && row < self.nrows).then(|| &mut self.data[row * self.ncols + col])
    }
    /// World coordinates of the centre of cell `(col, row)`.
    pub fn cell_center(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.geo.xll + (col as f64 + 0.5) * self.geo.cellsize,
            self.geo.yll + (row as f64 + 0.5) * self.geo.cellsize,
        ]
    }
    /// The cell that contains world point `(x, y)`, or `None` outside the raster.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = (x - self.geo.xll) / self.geo.cellsize;
        let fy = (y - self.geo.yll) / self.geo.cellsize;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (col, row) = (fx.floor() as usize, fy.floor() as usize);
        (col < self.ncols && row < self.nrows).then_some((col, row))
    }
    /// World extent `[xmin, ymin, xmax, ymax]` of the raster's outer edges.
    pub fn extent(&self) -> [f64; 4] {
        [
            self.geo.xll,
            self.geo.yll,
            self.geo.xll + self.ncols as f64 * self.geo.cellsize,
            self.geo.yll + self.nrows as f64 * self.geo.cellsize,
        ]
    }
    /// Centres of all cells, in data order.
    pub fn cell_centers(&self) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(self.len());
        for row in 0..self.nrows {
            for col in 0..self.ncols {
                out.push(self.cell_center(col, row));
            }
        }
        out
    }
    /// Iterates `(col, row, &value)` in data order.
    pub fn iter_cells(&self) -> impl Iterator<Item = (usize, usize, &T)> + '_ {
        let ncols = self.ncols;
        self.data
            .iter()
            .enumerate()
            .map(move |(k, v)| (k % ncols, k / ncols, v))
    }
    /// A grid of the same shape and georeference with `f` applied to every cell.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Grid<U> {
        Grid {
            ncols: self.ncols,
            nrows: self.nrows,
            geo: self.geo,
            data: self.data.iter().map(f).collect(),
        }
    }
    /// A grid of the same shape and georeference holding `data` (row-major, row 0 south).
    pub fn with_data<U>(&self, data: Vec<U>) -> Result<Grid<U>> {
        Grid::from_vec(self.ncols, self.nrows, self.geo, data)
    }
    /// True when `other` has the same shape and georeference.
    pub fn same_layout<U>(&self, other: &Grid<U>) -> bool {
        self.ncols == other.ncols && self.nrows == other.nrows && self.geo == other.geo
    }
}

impl Grid<f64> {
    /// True when `v` is this grid's NODATA marker (or NaN).
    pub fn is_nodata(&self, v: f64) -> bool {
        v.is_nan() || v == self.geo.nodata
    }

    /// Bilinear interpolation between cell centres at world point `(x, y)`.
    ///
    /// Points between the outermost cell centres and the raster edge take the edge value
    /// (clamped); points outside the raster, or whose four neighbours include NODATA, give
    /// `None`.
    pub fn sample_bilinear(&self, x: f64, y: f64) -> Option<f64> {
        let [xmin, ymin, xmax, ymax] = self.extent();
        if !(x >= xmin && x <= xmax && y >= ymin && y <= ymax) {
            return None;
        }
        let cs = self.geo.cellsize;
        let fx = ((x - self.geo.xll) / cs - 0.5).clamp(0.0, (self.ncols - 1) as f64);
        let fy = ((y - self.geo.yll) / cs - 0.5).clamp(0.0, (self.nrows - 1) as f64);
        let c0 = (fx.floor() as usize).min(self.ncols.saturating_sub(2));
        let r0 = (fy.floor() as usize).min(self.nrows.saturating_sub(2));
        let c1 = (c0 + 1).min(self.ncols - 1);
        let r1 = (r0 + 1).min(self.nrows - 1);
        let tx = fx - c0 as f64;
        let ty = fy - r0 as f64;
        let v00 = self.data[self.index(c0, r0)];
        let v10 = self.data[self.index(c1, r0)];
        let v01 = self.data[self.index(c0, r1)];
        let v11 = self.data[self.index(c1, r1)];
        if [v00, v10, v01, v11].iter().any(|&v| self.is_nodata(v)) {
            return None;
        }
        Some((1.0 - ty) * ((1.0 - tx) * v00 + tx * v10) + ty * ((1.0 - tx) * v01 + tx * v11))
    }

    /// Smallest and largest value that is not NODATA, or `None` when every cell is NODATA.
    pub fn min_max(&self) -> Option<(f64, f64)> {
        let mut it = self.data.iter().copied().filter(|&v| !self.is_nodata(v));
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }
}

fn check_shape(ncols: usize, nrows: usize, geo: &GeoRef) -> Result<()> {
    if ncols == 0 || nrows == 0 {
        return Err(FieldError::invalid(
            "grid shape",
            format!("{ncols} x {nrows}"),
            "a grid needs at least one cell",
        ));
    }
    if ncols.checked_mul(nrows).is_none() {
        return Err(FieldError::invalid(
            "grid shape",
            format!("{ncols} x {nrows}"),
            "the number of cells overflows",
        ));
    }
    if !(geo.cellsize.is_finite() && geo.cellsize > 0.0) {
        return Err(FieldError::invalid(
            "cellsize",
            geo.cellsize,
            "must be a positive finite number",
        ));
    }
    if !(geo.xll.is_finite() && geo.yll.is_finite()) {
        return Err(FieldError::invalid(
            "lower-left corner",
            format!("({}, {})", geo.xll, geo.yll),
            "must be finite",
        ));
    }
    Ok(())
}

/// Refuses a grid of `ncols x nrows` values of `T` over the memory budget.
fn check_budget<T>(ncols: usize, nrows: usize) -> Result<()> {
    ormp_core::budget::check(
        format!("a grid of {ncols} x {nrows} cells"),
        ormp_core::budget::bytes_for::<T>(&[ncols, nrows]),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ormp_core::CoreError;

    fn plane() -> Grid<f64> {
        // v = 2x + 3y at cell centres, cellsize 0.5, origin (10, 20).
        let geo = GeoRef {
            xll: 10.0,
            yll: 20.0,
            cellsize: 0.5,
            nodata: -9999.0,
        };
        Grid::from_fn(8, 5, geo, |c, r| {
            let x = 10.0 + (c as f64 + 0.5) * 0.5;
            let y = 20.0 + (r as f64 + 0.5) * 0.5;
            2.0 * x + 3.0 * y
        })
        .expect("valid grid")
    }

    #[test]
    fn cell_world_round_trip() {
        let g = plane();
        for (c, r, _) in g.iter_cells() {
            let [x, y] = g.cell_center(c, r);
            assert_eq!(g.world_to_cell(x, y), Some((c, r)));
        }
        assert_eq!(g.world_to_cell(9.99, 20.1), None);
        assert_eq!(g.world_to_cell(14.01, 20.1), None);
        assert_eq!(g.extent(), [10.0, 20.0, 14.0, 22.5]);
    }

    #[test]
    fn bilinear_reproduces_a_plane_exactly() {
        let g = plane();
        for &(x, y) in &[(10.3, 20.4), (11.77, 21.01), (13.74, 22.24), (12.0, 21.0)] {
            let v = g.sample_bilinear(x, y).expect("inside");
            assert!((v - (2.0 * x + 3.0 * y)).abs() < 1e-12, "({x},{y}) -> {v}");
        }
        assert_eq!(g.sample_bilinear(9.0, 21.0), None);
    }

    #[test]
    fn bilinear_hits_cell_values_and_skips_nodata() {
        let mut g = plane();
        let [x, y] = g.cell_center(3, 2);
        assert!((g.sample_bilinear(x, y).expect("inside") - g.data()[g.index(3, 2)]).abs() < 1e-12);
        *g.get_mut(3, 2).expect("cell") = -9999.0;
        assert_eq!(g.sample_bilinear(x + 0.1, y + 0.1), None);
        assert!(g.min_max().is_some());
    }

    #[test]
    fn shape_errors() {
        assert!(matches!(
            Grid::from_vec(2, 2, GeoRef::default(), vec![0.0; 3]),
            Err(FieldError::Core(CoreError::DimensionMismatch {
                expected: 4,
                got: 3,
                ..
            }))
        ));
        assert!(matches!(
            Grid::filled(0, 2, GeoRef::default(), 0.0),
            Err(FieldError::Core(CoreError::InvalidParameter { .. }))
        ));
        assert!(matches!(
            Grid::filled(2, 2, GeoRef::with_cellsize(-1.0), 0.0),
            Err(FieldError::Core(CoreError::InvalidParameter { .. }))
        ));
        // Overflowing and over-budget shapes are refused before anything is allocated.
        assert!(matches!(
            Grid::filled(1 << 40, 1 << 40, GeoRef::default(), 0.0),
            Err(FieldError::Core(CoreError::InvalidParameter { .. }))
        ));
        let e =
            Grid::from_fn(1 << 30, 1 << 10, GeoRef::default(), |_, _| 0.0).expect_err("too large");
        assert!(
            matches!(e, FieldError::Core(CoreError::TooLarge { .. }))
                && e.to_string().contains("would need"),
            "{e}"
        );
    }
}
