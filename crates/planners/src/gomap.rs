//! A GO/NO-GO map: which cells of a raster a vehicle may enter, the conversion between
//! world coordinates and cells, and an exact test of whether a straight segment crosses
//! NO-GO.
//!
//! Rasters are those `ormp smr-map` writes: 1 = GO, 0 = NO-GO, NODATA = NO-GO. Outside the
//! map counts as NO-GO.

use terrain_field::{GeoRef, Grid};

use crate::error::{PlanError, Result};

/// Cells a vehicle may enter, on the raster's georeference.
#[derive(Debug, Clone, PartialEq)]
pub struct GoMap {
    ncols: usize,
    nrows: usize,
    geo: GeoRef,
    go: Vec<bool>,
}

impl GoMap {
    /// From a GO/NO-GO raster. Errors for a value other than 0, 1 or NODATA (naming the cell).
    pub fn from_grid(grid: &Grid<f64>) -> Result<Self> {
        let mut go = Vec::with_capacity(grid.len());
        for (col, row, &v) in grid.iter_cells() {
            if grid.is_nodata(v) || v == 0.0 {
                go.push(false);
            } else if v == 1.0 {
                go.push(true);
            } else {
                return Err(PlanError::InvalidGraph(format!(
                    "cell (col {col}, row {row} from the south) holds {v}: a GO/NO-GO map \
                     holds 1 (GO), 0 (NO-GO) or NODATA"
                )));
            }
        }
        Ok(GoMap {
            ncols: grid.ncols(),
            nrows: grid.nrows(),
            geo: *grid.geo(),
            go,
        })
    }

    /// From a boolean mask in row-major order (row 0 south). Errors when the sizes disagree
    /// or the cell size is not positive.
    pub fn from_mask(ncols: usize, nrows: usize, geo: GeoRef, go: Vec<bool>) -> Result<Self> {
        if go.len() != ncols * nrows || ncols == 0 || nrows == 0 {
            return Err(PlanError::InvalidGraph(format!(
                "a {ncols} x {nrows} mask needs {} cells, got {}",
                ncols * nrows,
                go.len()
            )));
        }
        if !(geo.cellsize > 0.0) || !geo.cellsize.is_finite() {
            return Err(PlanError::InvalidGraph(format!(
                "cell size {} is not positive",
                geo.cellsize
            )));
        }
        Ok(GoMap {
            ncols,
            nrows,
            geo,
            go,
        })
    }

    /// Columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }
    /// Rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }
    /// Georeference.
    pub fn geo(&self) -> &GeoRef {
        &self.geo
    }
    /// Row-major GO mask (row 0 south).
    pub fn mask(&self) -> &[bool] {
        &self.go
    }
    /// Number of GO cells.
    pub fn go_count(&self) -> usize {
        self.go.iter().filter(|&&g| g).count()
    }

    /// GO at a cell given as signed indices; outside the map is NO-GO.
    pub fn is_go(&self, col: i64, row: i64) -> bool {
        col >= 0
            && row >= 0
            && (col as usize) < self.ncols
            && (row as usize) < self.nrows
            && self.go[row as usize * self.ncols + col as usize]
    }

    /// Sets a cell to NO-GO (e.g. a new obstacle). Ignores cells off the map.
    pub fn block(&mut self, col: usize, row: usize) {
        if col < self.ncols && row < self.nrows {
            self.go[row * self.ncols + col] = false;
        }
    }

    /// A copy with every cell whose centre lies in the rectangle `[xmin, ymin, xmax, ymax]`
    /// (world coordinates, edges included) set to NO-GO: a new obstacle.
    pub fn with_obstacle(&self, rect: [f64; 4]) -> GoMap {
        let mut m = self.clone();
        for r in 0..m.nrows {
            for c in 0..m.ncols {
                let [x, y] = m.cell_center(c, r);
                if x >= rect[0] && x <= rect[2] && y >= rect[1] && y <= rect[3] {
                    m.block(c, r);
                }
            }
        }
        m
    }

    /// World coordinates of a cell centre.
    pub fn cell_center(&self, col: usize, row: usize) -> [f64; 2] {
        let cs = self.geo.cellsize;
        [
            self.geo.xll + (col as f64 + 0.5) * cs,
            self.geo.yll + (row as f64 + 0.5) * cs,
        ]
    }

    /// The cell holding a world point, `None` off the map (the east and north edges belong
    /// to the last column and row).
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let [u, v] = self.to_grid(p);
        if !(u >= 0.0 && v >= 0.0 && u <= self.ncols as f64 && v <= self.nrows as f64) {
            return None;
        }
        let col = (u.floor() as usize).min(self.ncols - 1);
        let row = (v.floor() as usize).min(self.nrows - 1);
        Some((col, row))
    }

    /// World point in grid units (cell (c, r) spans `[c, c+1] x [r, r+1]`).
    pub fn to_grid(&self, p: [f64; 2]) -> [f64; 2] {
        let cs = self.geo.cellsize;
        [(p[0] - self.geo.xll) / cs, (p[1] - self.geo.yll) / cs]
    }

    /// World point from grid units.
    pub fn from_grid_units(&self, q: [f64; 2]) -> [f64; 2] {
        let cs = self.geo.cellsize;
        [self.geo.xll + q[0] * cs, self.geo.yll + q[1] * cs]
    }

    /// Describes why a world point cannot be a start or goal, `None` when it is GO.
    pub fn endpoint_problem(&self, p: [f64; 2]) -> Option<String> {
        if !p[0].is_finite() || !p[1].is_finite() {
            return Some(format!("({}, {}) is not a finite point", p[0], p[1]));
        }
        let [x0, y0] = [self.geo.xll, self.geo.yll];
        let cs = self.geo.cellsize;
        match self.cell_of(p) {
            None => Some(format!(
                "({}, {}) is off the map (x {x0}..{}, y {y0}..{})",
                p[0],
                p[1],
                x0 + self.ncols as f64 * cs,
                y0 + self.nrows as f64 * cs
            )),
            Some((c, r)) if !self.go[r * self.ncols + c] => Some(format!(
                "({}, {}) lies in NO-GO (cell col {c}, row {r} from the south)",
                p[0], p[1]
            )),
            Some(_) => None,
        }
    }

    /// True when the straight segment `a -> b` (world coordinates) enters NO-GO: it passes
    /// through the inside of a NO-GO cell or off the map, runs along a line between two NO-GO
    /// cells, or (unless `corner_cutting`) passes diagonally through a grid vertex with a
    /// NO-GO cell on either side, or through a pinch (a vertex where two NO-GO cells touch
    /// only at their corners). Touching the boundary of NO-GO is allowed.
    pub fn segment_blocked(&self, a: [f64; 2], b: [f64; 2], corner_cutting: bool) -> bool {
        let (p, q) = (self.to_grid(a), self.to_grid(b));
        let d = [q[0] - p[0], q[1] - p[1]];
        // Parameters where the segment meets a grid line.
        let mut ts = vec![0.0, 1.0];
        for axis in 0..2 {
            if d[axis] != 0.0 {
                let (lo, hi) = (p[axis].min(q[axis]), p[axis].max(q[axis]));
                let mut k = lo.ceil();
                while k <= hi {
                    let t = (k - p[axis]) / d[axis];
                    if t > 0.0 && t < 1.0 {
                        ts.push(t);
                    }
                    k += 1.0;
                }
            }
        }
        ts.sort_by(f64::total_cmp);
        let at = |t: f64| [p[0] + t * d[0], p[1] + t * d[1]];
        for w in ts.windows(2) {
            if w[1] - w[0] <= 1e-12 {
                continue;
            }
            if self.open_point_blocked(at(0.5 * (w[0] + w[1]))) {
                return true;
            }
        }
        if self.open_point_blocked(p) || self.open_point_blocked(q) {
            return true;
        }
        if !corner_cutting {
            for &t in &ts[1..ts.len() - 1] {
                let m = at(t);
                let (ru, rv) = (m[0].round(), m[1].round());
                if (m[0] - ru).abs() < 1e-9 && (m[1] - rv).abs() < 1e-9 {
                    let (vc, vr) = (ru as i64, rv as i64);
                    // The four cells around vertex (vc, vr): SW, SE, NW, NE.
                    let [sw, se, nw, ne] = [(-1, -1), (0, -1), (-1, 0), (0, 0)]
                        .map(|(dc, dr)| self.is_go(vc + dc, vr + dr));
                    // A pinch: two NO-GO cells touching at the vertex only. Any pass through
                    // it squeezes between them.
                    if (!sw && !ne && se && nw) || (!se && !nw && sw && ne) {
                        return true;
                    }
                    if d[0] != 0.0 && d[1] != 0.0 {
                        // A diagonal pass: the two cells beside the direction of travel must
                        // be GO.
                        let sides = if (d[0] > 0.0) == (d[1] > 0.0) {
                            [se, nw]
                        } else {
                            [sw, ne]
                        };
                        if !sides[0] || !sides[1] {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// True when a point (grid units) is inside NO-GO: inside a NO-GO cell, on a line between
    /// two NO-GO cells, at a vertex whose four cells are all NO-GO, or off the map.
    fn open_point_blocked(&self, m: [f64; 2]) -> bool {
        const E: f64 = 1e-9;
        let on = |x: f64| (x - x.round()).abs() < E;
        let (onu, onv) = (on(m[0]), on(m[1]));
        let cols: Vec<i64> = if onu {
            vec![m[0].round() as i64 - 1, m[0].round() as i64]
        } else {
            vec![m[0].floor() as i64]
        };
        let rows: Vec<i64> = if onv {
            vec![m[1].round() as i64 - 1, m[1].round() as i64]
        } else {
            vec![m[1].floor() as i64]
        };
        if m[0] < -E || m[1] < -E || m[0] > self.ncols as f64 + E || m[1] > self.nrows as f64 + E {
            return true;
        }
        !cols.iter().any(|&c| rows.iter().any(|&r| self.is_go(c, r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3 x 3 map with the centre cell NO-GO.
    fn ring() -> GoMap {
        let mut go = vec![true; 9];
        go[4] = false;
        GoMap::from_mask(3, 3, GeoRef::with_cellsize(2.0), go).expect("mask")
    }

    #[test]
    fn segments_through_the_obstacle_are_blocked_and_those_around_it_are_not() {
        let m = ring();
        // Centre to centre across the obstacle.
        assert!(m.segment_blocked([1.0, 3.0], [5.0, 3.0], false));
        // Along the bottom row.
        assert!(!m.segment_blocked([1.0, 1.0], [5.0, 1.0], false));
        // Along the obstacle's lower edge (y = 2): touching is allowed.
        assert!(!m.segment_blocked([0.5, 2.0], [5.5, 2.0], false));
        // Diagonal (0,0) -> (1,1)? That ends in NO-GO.
        assert!(m.segment_blocked([1.0, 1.0], [3.0, 3.0], true));
        // Off the map.
        assert!(m.segment_blocked([1.0, 1.0], [-1.0, 1.0], false));
    }

    #[test]
    fn corner_cutting_is_a_diagonal_through_a_vertex_beside_no_go() {
        // 2 x 2 with cell (1, 0) NO-GO: the diagonal (0,0) -> (1,1) passes its corner.
        let go = vec![true, false, true, true];
        let m = GoMap::from_mask(2, 2, GeoRef::with_cellsize(1.0), go).expect("mask");
        assert!(m.segment_blocked([0.5, 0.5], [1.5, 1.5], false));
        assert!(!m.segment_blocked([0.5, 0.5], [1.5, 1.5], true));
        // The other diagonal passes through the NO-GO cell itself.
        assert!(m.segment_blocked([0.5, 1.5], [1.5, 0.5], true));
    }

    #[test]
    fn a_pinch_between_two_no_go_cells_is_closed_without_corner_cutting() {
        // 2 x 2 with (0,0) and (1,1) NO-GO: they touch at the vertex (1, 1).
        let go = vec![false, true, true, false];
        let m = GoMap::from_mask(2, 2, GeoRef::with_cellsize(1.0), go).expect("mask");
        // Along the line y = 1 through the pinch, and the GO diagonal.
        assert!(m.segment_blocked([0.2, 1.0], [1.8, 1.0], false));
        assert!(m.segment_blocked([1.5, 0.5], [0.5, 1.5], false));
        assert!(!m.segment_blocked([1.5, 0.5], [0.5, 1.5], true));
        // Along y = 1 but stopping short of the pinch is fine.
        assert!(!m.segment_blocked([1.2, 1.0], [1.8, 1.0], false));
    }

    #[test]
    fn values_other_than_go_no_go_and_nodata_are_refused() {
        let g = Grid::from_vec(2, 1, GeoRef::default(), vec![1.0, 0.5]).expect("grid");
        let err = GoMap::from_grid(&g).expect_err("0.5").to_string();
        assert!(err.contains("col 1, row 0"), "{err}");
    }
}
