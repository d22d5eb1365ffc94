//! Where the RRT* planner may go: the [`Workspace`] trait (sampling domain, free points, free
//! straight segments, free area for the default neighbour radius), the continuous
//! [`Obstacles`] map of discs and polygons in a rectangle, and the GO/NO-GO raster
//! ([`GoMap`]) as a workspace.
//!
//! Touching an obstacle is allowed everywhere: a point on a disc's circle or on a polygon's
//! boundary is free, and so is a segment that grazes a disc or runs along a polygon side.

use crate::error::{PlanError, Result};
use crate::gomap::GoMap;

/// Distance (m) within which a point counts as lying on a polygon's boundary.
const BOUNDARY_EPS: f64 = 1e-9;

/// The space an RRT* tree grows in (dissertation Sec. 5.1.3).
///
/// `point_free` and `segment_free` are called from the planner's hot loop; implementations
/// should make them cheap and must make them pure (same answer for the same arguments).
pub trait Workspace: Sync {
    /// `[xmin, ymin, xmax, ymax]` of the sampling domain.
    fn bounds(&self) -> [f64; 4];
    /// `None` when `p` is a valid free point, `Some(description)` otherwise (used for the
    /// errors about a start or goal).
    fn point_problem(&self, p: [f64; 2]) -> Option<String>;
    /// True when the straight segment `a -> b` stays in free space (touching obstacles is
    /// allowed).
    fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool;
    /// Area of the free space (exact or an estimate), for the default neighbour-radius
    /// constant of Eq. 5.2.
    fn free_area(&self) -> f64;
    /// True when `p` is free. Same answer as `point_problem(p).is_none()`; override it to
    /// avoid building a message for every rejected sample.
    fn point_free(&self, p: [f64; 2]) -> bool {
        self.point_problem(p).is_none()
    }
}

/// A disc obstacle: centre `c`, radius `r` (> 0). Its inside (distance < r) is blocked; its
/// circle is free.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Disc {
    /// Centre.
    pub c: [f64; 2],
    /// Radius.
    pub r: f64,
}

/// A polygon obstacle given by its vertices in order (either orientation; the even-odd rule
/// decides what is inside if the ring crosses itself). Its interior is blocked; its boundary
/// is free.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Polygon(pub Vec<[f64; 2]>);

/// Disc and polygon obstacles in a rectangle: a continuous workspace with exact segment
/// tests. Built by [`Obstacles::new`], which validates everything.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    bounds: [f64; 4],
    discs: Vec<Disc>,
    polygons: Vec<Polygon>,
    /// Bounding box of each polygon, `[xmin, ymin, xmax, ymax]`.
    boxes: Vec<[f64; 4]>,
    free_area: f64,
}

fn finite(p: [f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Squared distance from `c` to the closest point of the segment `a -> b`.
pub(crate) fn segment_point_dist2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let d = sub(b, a);
    let len2 = dot(d, d);
    let t = if len2 > 0.0 {
        (dot(sub(c, a), d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * d[0] - c[0], a[1] + t * d[1] - c[1]];
    dot(q, q)
}

/// Shoelace area of a ring (absolute value).
fn ring_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let s: f64 = (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum();
    0.5 * s.abs()
}

fn boxes_overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

impl Obstacles {
    /// Validates and builds the workspace: finite numbers, `xmin < xmax` and `ymin < ymax`,
    /// every disc radius > 0 and every polygon with at least 3 vertices and a non-zero area.
    /// Obstacles may overlap each other and stick out of the bounds. Errors name the
    /// offending disc or polygon (counted from 1).
    pub fn new(bounds: [f64; 4], discs: Vec<Disc>, polygons: Vec<Polygon>) -> Result<Self> {
        let [x0, y0, x1, y1] = bounds;
        if !bounds.iter().all(|v| v.is_finite()) || !(x0 < x1) || !(y0 < y1) {
            return Err(PlanError::InvalidOption(format!(
                "workspace bounds [{x0}, {y0}, {x1}, {y1}] must be finite [xmin, ymin, xmax, \
                 ymax] with xmin < xmax and ymin < ymax"
            )));
        }
        for (i, d) in discs.iter().enumerate() {
            if !finite(d.c) {
                return Err(PlanError::InvalidOption(format!(
                    "disc {} (counted from 1) has a centre ({}, {}) that is not finite",
                    i + 1,
                    d.c[0],
                    d.c[1]
                )));
            }
            if !(d.r > 0.0) || !d.r.is_finite() {
                return Err(PlanError::InvalidOption(format!(
                    "disc {} (counted from 1, centre ({}, {})) has radius {}: a disc radius \
                     must be a finite number > 0",
                    i + 1,
                    d.c[0],
                    d.c[1],
                    d.r
                )));
            }
        }
        let mut boxes = Vec::with_capacity(polygons.len());
        for (i, p) in polygons.iter().enumerate() {
            let v = &p.0;
            if v.len() < 3 {
                return Err(PlanError::InvalidOption(format!(
                    "polygon {} (counted from 1) has {} vertices: a polygon needs at least 3",
                    i + 1,
                    v.len()
                )));
            }
            if let Some(k) = v.iter().position(|&q| !finite(q)) {
                return Err(PlanError::InvalidOption(format!(
                    "polygon {} (counted from 1): vertex {} is not a finite point",
                    i + 1,
                    k + 1
                )));
            }
            if !(ring_area(v) > 0.0) {
                return Err(PlanError::InvalidOption(format!(
                    "polygon {} (counted from 1) has zero area (all vertices on one line)",
                    i + 1
                )));
            }
            let mut b = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for q in v {
                b = [
                    b[0].min(q[0]),
                    b[1].min(q[1]),
                    b[2].max(q[0]),
                    b[3].max(q[1]),
                ];
            }
            boxes.push(b);
        }
        let mut ws = Obstacles {
            bounds,
            discs,
            polygons,
            boxes,
            free_area: 0.0,
        };
        ws.free_area = ws.compute_free_area();
        Ok(ws)
    }

    /// The disc obstacles.
    pub fn discs(&self) -> &[Disc] {
        &self.discs
    }

    /// The polygon obstacles.
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }

    /// Exact free area when the obstacles lie inside the bounds and do not overlap one
    /// another (discs by their centre distance, polygons by their bounding boxes); otherwise
    /// an estimate from the free share of a 512 x 512 lattice of points.
    fn compute_free_area(&self) -> f64 {
        let [x0, y0, x1, y1] = self.bounds;
        let total = (x1 - x0) * (y1 - y0);
        let disc_box = |d: &Disc| [d.c[0] - d.r, d.c[1] - d.r, d.c[0] + d.r, d.c[1] + d.r];
        let inside = |b: [f64; 4]| b[0] >= x0 && b[1] >= y0 && b[2] <= x1 && b[3] <= y1;
        let mut simple =
            self.discs.iter().all(|d| inside(disc_box(d))) && self.boxes.iter().all(|&b| inside(b));
        for (i, a) in self.discs.iter().enumerate() {
            for b in &self.discs[i + 1..] {
                let dc = sub(a.c, b.c);
                simple &= dot(dc, dc).sqrt() >= a.r + b.r;
            }
            simple &= self.boxes.iter().all(|&pb| !boxes_overlap(disc_box(a), pb));
        }
        for (i, &a) in self.boxes.iter().enumerate() {
            simple &= self.boxes[i + 1..].iter().all(|&b| !boxes_overlap(a, b));
        }
        if simple {
            let discs: f64 = self
                .discs
                .iter()
                .map(|d| std::f64::consts::PI * d.r * d.r)
                .sum();
            let polys: f64 = self.polygons.iter().map(|p| ring_area(&p.0)).sum();
            return (total - discs - polys).max(0.0);
        }
        const N: usize = 512;
        let (dx, dy) = ((x1 - x0) / N as f64, (y1 - y0) / N as f64);
        let mut free = 0usize;
        for i in 0..N {
            for j in 0..N {
                let p = [x0 + (i as f64 + 0.5) * dx, y0 + (j as f64 + 0.5) * dy];
                free += usize::from(self.obstacle_at(p).is_none());
            }
        }
        total * free as f64 / (N * N) as f64
    }

    /// The first obstacle whose inside holds `p`: `Some((is_disc, index))`.
    fn obstacle_at(&self, p: [f64; 2]) -> Option<(bool, usize)> {
        for (i, d) in self.discs.iter().enumerate() {
            let q = sub(p, d.c);
            if dot(q, q) < d.r * d.r {
                return Some((true, i));
            }
        }
        for (i, (poly, b)) in self.polygons.iter().zip(&self.boxes).enumerate() {
            if p[0] > b[0]
                && p[0] < b[2]
                && p[1] > b[1]
                && p[1] < b[3]
                && strictly_inside(&poly.0, p)
            {
                return Some((false, i));
            }
        }
        None
    }

    fn in_bounds(&self, p: [f64; 2]) -> bool {
        let [x0, y0, x1, y1] = self.bounds;
        p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1
    }
}

/// True when `p` lies in the interior of the ring `v` (even-odd rule) and farther than
/// [`BOUNDARY_EPS`] from its boundary.
fn strictly_inside(v: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = v.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if segment_point_dist2(a, b, p) <= BOUNDARY_EPS * BOUNDARY_EPS {
            return false;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// True when the segment `a -> b` passes through the interior of the ring `v`: the segment is
/// cut at every point where it meets the boundary (crossings, vertices on it, ends of
/// collinear overlaps), and a piece is blocked when its midpoint lies strictly inside.
fn segment_enters_ring(v: &[[f64; 2]], a: [f64; 2], b: [f64; 2]) -> bool {
    let d = sub(b, a);
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return strictly_inside(v, a);
    }
    let mut ts: Vec<f64> = vec![0.0, 1.0];
    let n = v.len();
    let len = len2.sqrt();
    for i in 0..n {
        let (p, q) = (v[i], v[(i + 1) % n]);
        // A vertex on (or within the boundary tolerance of) the segment.
        let ap = sub(p, a);
        let t = dot(ap, d) / len2;
        if (0.0..=1.0).contains(&t) && (cross(d, ap) / len).abs() <= BOUNDARY_EPS {
            ts.push(t);
        }
        let e = sub(q, p);
        let den = cross(d, e);
        if den != 0.0 {
            let t = cross(ap, e) / den;
            let u = cross(ap, d) / den;
            if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                ts.push(t);
            }
        } else if cross(ap, d) == 0.0 {
            // Collinear: the ends of the overlap.
            for w in [p, q] {
                let t = dot(sub(w, a), d) / len2;
                if (0.0..=1.0).contains(&t) {
                    ts.push(t);
                }
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    ts.windows(2).any(|w| {
        w[1] - w[0] > 1e-12 && {
            let m = 0.5 * (w[0] + w[1]);
            strictly_inside(v, [a[0] + m * d[0], a[1] + m * d[1]])
        }
    })
}

impl Workspace for Obstacles {
    fn bounds(&self) -> [f64; 4] {
        self.bounds
    }

    fn point_problem(&self, p: [f64; 2]) -> Option<String> {
        if !finite(p) {
            return Some(format!("({}, {}) is not a finite point", p[0], p[1]));
        }
        if !self.in_bounds(p) {
            let [x0, y0, x1, y1] = self.bounds;
            return Some(format!(
                "({}, {}) lies outside the workspace (x {x0}..{x1}, y {y0}..{y1})",
                p[0], p[1]
            ));
        }
        match self.obstacle_at(p) {
            Some((true, i)) => {
                let d = self.discs[i];
                Some(format!(
                    "({}, {}) lies inside disc {} (counted from 1, centre ({}, {}), radius {})",
                    p[0],
                    p[1],
                    i + 1,
                    d.c[0],
                    d.c[1],
                    d.r
                ))
            }
            Some((false, i)) => Some(format!(
                "({}, {}) lies inside polygon {} (counted from 1)",
                p[0],
                p[1],
                i + 1
            )),
            None => None,
        }
    }

    fn point_free(&self, p: [f64; 2]) -> bool {
        finite(p) && self.in_bounds(p) && self.obstacle_at(p).is_none()
    }

    fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        // The bounds are convex: both ends inside means the whole segment is.
        if !finite(a) || !finite(b) || !self.in_bounds(a) || !self.in_bounds(b) {
            return false;
        }
        for d in &self.discs {
            if segment_point_dist2(a, b, d.c) < d.r * d.r {
                return false;
            }
        }
        let sb = [
            a[0].min(b[0]),
            a[1].min(b[1]),
            a[0].max(b[0]),
            a[1].max(b[1]),
        ];
        for (poly, &pb) in self.polygons.iter().zip(&self.boxes) {
            let touches = sb[0] <= pb[2] && pb[0] <= sb[2] && sb[1] <= pb[3] && pb[1] <= sb[3];
            if touches && segment_enters_ring(&poly.0, a, b) {
                return false;
            }
        }
        true
    }

    fn free_area(&self) -> f64 {
        self.free_area
    }
}

/// A GO/NO-GO raster as an RRT* workspace: the map's extent is the sampling domain, a point is
/// free in a GO cell, a segment is free when [`GoMap::segment_blocked`] (without corner
/// cutting) says so, and the free area is the GO cell count times the cell area.
impl Workspace for GoMap {
    fn bounds(&self) -> [f64; 4] {
        let g = self.geo();
        [
            g.xll,
            g.yll,
            g.xll + self.ncols() as f64 * g.cellsize,
            g.yll + self.nrows() as f64 * g.cellsize,
        ]
    }

    fn point_problem(&self, p: [f64; 2]) -> Option<String> {
        self.endpoint_problem(p)
    }

    fn point_free(&self, p: [f64; 2]) -> bool {
        finite(p)
            && self
                .cell_of(p)
                .is_some_and(|(c, r)| self.is_go(c as i64, r as i64))
    }

    fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        finite(a) && finite(b) && !self.segment_blocked(a, b, false)
    }

    fn free_area(&self) -> f64 {
        let cs = self.geo().cellsize;
        self.go_count() as f64 * cs * cs
    }
}
