//! Constrained Delaunay triangulation of the GO region (dissertation Sec. 4.2.2.1).
//!
//! # Algorithm
//!
//! 1. The boundary of the GO cells (off-map counts as NO-GO) is traced into rings of cell
//!    corners ([`super::trace`]); only corners where the boundary turns are kept.
//! 2. The ring vertices and the map's four corners are inserted into a constrained Delaunay
//!    triangulation (spade) **in grid units**, where every vertex has integer coordinates so
//!    that spade's exact predicates never see rounded input; the ring sides are the
//!    constraint edges. The map's rectangle need not be a constraint: the sides of the GO
//!    boundary that run along the map's edge are already ring sides, and the rectangle's
//!    corners make the triangulated hull the whole map.
//! 3. No vertex lies inside a constraint edge (a straight run of the boundary passes a grid
//!    vertex only where no other boundary side meets it), so the constraints are exactly the
//!    GO/NO-GO boundary and no triangle straddles it: every triangle is wholly GO or wholly
//!    NO-GO. Each is classified by the cell under its centroid: a small disc around the
//!    centroid lies inside the triangle, so every cell that disc touches (in particular the
//!    one `floor` picks when the centroid lies on a grid line) has the triangle's class.
//!    NO-GO triangles are dropped. Triangles of zero area cannot arise from a valid
//!    triangulation of distinct points and are rejected if they did.

use std::collections::HashMap;

use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::trace::trace_rings;
use crate::error::{PlanError, Result};
use crate::gomap::GoMap;

/// Marks a side without a neighbouring GO triangle.
pub(crate) const NONE: u32 = u32::MAX;

/// The GO triangles of a map, in grid units.
#[derive(Debug, Clone)]
pub(crate) struct Mesh {
    /// Corners of each triangle, counter-clockwise, grid units (integer valued).
    pub tris: Vec<[[f64; 2]; 3]>,
    /// Vertex ids (into `verts`) of each triangle's corners.
    pub ids: Vec<[u32; 3]>,
    /// The GO triangle across side `k` (corner `k` to corner `k + 1`), or [`NONE`].
    pub nbr: Vec<[u32; 3]>,
    /// Vertex positions, grid units.
    pub verts: Vec<[i64; 2]>,
}

/// Twice the signed area of `a, b, c` (positive when counter-clockwise).
pub(crate) fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Triangulates the GO region of `map`. Errors when the map has no GO cell or spade reports
/// crossing constraints (which the tracing rules out).
pub(crate) fn triangulate(map: &GoMap, spacing: usize) -> Result<Mesh> {
    if map.go_count() == 0 {
        return Err(PlanError::InvalidGraph(
            "the map has no GO cell: there is nothing to triangulate".into(),
        ));
    }
    let (nc, nr) = (map.ncols() as i64, map.nrows() as i64);
    let rings = trace_rings(map.ncols(), map.nrows(), |c, r| map.is_go(c, r));
    let mut index: HashMap<[i64; 2], usize> = HashMap::new();
    let mut verts: Vec<[i64; 2]> = Vec::new();
    let mut id = |q: [i64; 2]| {
        *index.entry(q).or_insert_with(|| {
            verts.push(q);
            verts.len() - 1
        })
    };
    for q in [[0, 0], [nc, 0], [nc, nr], [0, nr]] {
        id(q);
    }
    // Steiner vertices: every `spacing`-th grid vertex whose four cells are GO (so none lies
    // on the boundary). They keep the triangles from growing long and thin across open
    // ground, which makes the centre/midpoint network's paths close to straight.
    if spacing > 0 {
        for r in (spacing as i64..nr).step_by(spacing) {
            for c in (spacing as i64..nc).step_by(spacing) {
                if map.is_go(c - 1, r - 1)
                    && map.is_go(c, r - 1)
                    && map.is_go(c - 1, r)
                    && map.is_go(c, r)
                {
                    id([c, r]);
                }
            }
        }
    }
    let mut edges = Vec::new();
    for ring in &rings {
        for k in 0..ring.len() {
            edges.push([id(ring[k]), id(ring[(k + 1) % ring.len()])]);
        }
    }
    let points: Vec<Point2<f64>> = verts
        .iter()
        .map(|q| Point2::new(q[0] as f64, q[1] as f64))
        .collect();
    let mut conflicts = Vec::new();
    let cdt =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(points, edges, |e| {
            conflicts.push(e)
        })
        .map_err(|e| PlanError::InvalidGraph(format!("triangulation failed: {e:?}")))?;
    if let Some(e) = conflicts.first() {
        return Err(PlanError::InvalidGraph(format!(
            "{} boundary sides cross another (first: vertices {:?})",
            conflicts.len(),
            e
        )));
    }
    let mut tris = Vec::new();
    let mut ids = Vec::new();
    for face in cdt.inner_faces() {
        let vs = face.vertices();
        let mut p = vs.map(|v| [v.position().x, v.position().y]);
        let mut k = vs.map(|v| v.fix().index() as u32);
        let area2 = cross(p[0], p[1], p[2]);
        if area2 == 0.0 {
            return Err(PlanError::InvalidGraph(format!(
                "the triangulation has a degenerate triangle {p:?}"
            )));
        }
        if area2 < 0.0 {
            p.swap(1, 2);
            k.swap(1, 2);
        }
        if centroid_is_go(map, &p) {
            tris.push(p);
            ids.push(k);
        }
    }
    let nbr = neighbours(&ids);
    Ok(Mesh {
        tris,
        ids,
        nbr,
        verts,
    })
}

/// Whether the cell under the centroid of a triangle (grid units) is GO.
fn centroid_is_go(map: &GoMap, p: &[[f64; 2]; 3]) -> bool {
    let cx = (p[0][0] + p[1][0] + p[2][0]) / 3.0;
    let cy = (p[0][1] + p[1][1] + p[2][1]) / 3.0;
    map.is_go(cx.floor() as i64, cy.floor() as i64)
}

/// For each triangle and side, the triangle sharing that side.
fn neighbours(ids: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut side_of: HashMap<(u32, u32), (u32, u8)> = HashMap::with_capacity(3 * ids.len());
    let mut nbr = vec![[NONE; 3]; ids.len()];
    for (t, k) in ids.iter().enumerate() {
        for s in 0..3 {
            let (a, b) = (k[s], k[(s + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if let Some(&(u, us)) = side_of.get(&key) {
                nbr[t][s] = u;
                nbr[u as usize][us as usize] = t as u32;
            } else {
                side_of.insert(key, (t as u32, s as u8));
            }
        }
    }
    nbr
}
