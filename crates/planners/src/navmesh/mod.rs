//! A navigation mesh on a GO/NO-GO map (dissertation Sec. 4.2.2.1, Fig. 4.10): the GO
//! region is cut into triangles, and the planning network has one node at the centroid of
//! every triangle and one at the midpoint of every side two GO triangles share, each
//! centroid joined to the midpoints of its shared sides.
//!
//! # Pipeline
//!
//! 1. [`no_go_polygons`] / `trace`: the GO/NO-GO boundary is traced into rings of cell
//!    corners (collinear runs merged, pinch vertices kept apart).
//! 2. `mesh`: a constrained Delaunay triangulation (spade) of the map with the rings as
//!    constraints; only GO triangles are kept. Every triangle is convex and wholly GO, so a
//!    straight segment between two points of one triangle never crosses NO-GO: no network
//!    edge does.
//! 3. [`NavMesh::build`]: the network of Fig. 4.10 with Euclidean edge lengths, and the
//!    *corners* of the GO region (grid vertices with one NO-GO cell among their four) with the
//!    straight edges between corners that see each other through the mesh (`visibility`).
//! 4. [`NavMesh::with_endpoints`] adds starts and goals to the network of Fig. 4.10;
//!    [`NavMesh::with_endpoints_and_corners`] also adds the corners and every straight edge
//!    between two of the points and corners that see each other. A node path found on either
//!    (e.g. by [`crate::search::dijkstra`]) is turned into a channel of triangles
//!    ([`NavMesh::channel`]) and pulled taut by the funnel algorithm (`funnel`) in
//!    [`NavMesh::smooth`].
//!
//! # Which network for the shortest path
//!
//! The funnel gives the shortest path *inside the channel* the node path picked. On the
//! network of Fig. 4.10 that channel can go around an obstacle on the worse side (the
//! zig-zag through centroids and midpoints misjudges the lengths): on random 8-24 cell maps
//! with 15-35 % NO-GO, 91 of 3000 such paths were more than one cell longer than the
//! 16-connected grid optimum, the worst by 10 cells. With the corners and their visibility
//! edges the network contains the true shortest path in the GO region (it bends only at
//! corners), so Dijkstra on [`NavMesh::with_endpoints_and_corners`] picks the optimal
//! channel and the smoothed path is the Euclidean shortest path, never longer than any grid
//! path ([`NavMesh::shortest_path`] does both steps). The network of Fig. 4.10 stays the
//! graph of [`NavMesh::graph`] and [`NavMesh::with_endpoints`] (e.g. for the Physarum
//! solver); [`NavMesh::smooth`] works on paths of either.
//!
//! # Pinches
//!
//! Where two NO-GO cells touch only at a corner, the two GO cells beside that *pinch* touch
//! only at the same point. No triangle side joins them, so no channel passes a pinch: like
//! the grid graphs without corner cutting, the mesh treats a pinch as closed. (Note that
//! [`GoMap::segment_blocked`] rejects a diagonal pass through a pinch but lets a segment
//! along a grid line slip through it.)
//!
//! # Node numbering
//!
//! With `T` triangles, `P` shared sides (portals), `K` added points and `C` corners: node
//! `t < T` is the centroid of triangle `t`; node `T + p` is the midpoint of portal `p`; node
//! `T + P + k` is `points[k]`; in a graph from [`NavMesh::with_endpoints_and_corners`], node
//! `T + P + K + c` is corner `c` ([`NavMesh::corners`]). Edges come portal by portal
//! (centroid of the portal's first triangle, then of its second), then each point's edges to
//! its triangle's nodes, then (with corners) corner-corner, point-corner and point-point
//! visibility edges. [`NavMesh::site`] maps a node to its triangle(s).

mod channel;
mod funnel;
mod mesh;
mod trace;
mod visibility;

#[cfg(test)]
mod tests;

use std::sync::OnceLock;

use terrain_field::GeoRef;

pub use trace::no_go_polygons;

use crate::error::{PlanError, Result};
use crate::gomap::GoMap;
use crate::graph::{Edge, Graph};
use mesh::{NONE, cross};
use visibility::{Corner, tangent};

/// What a network node stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeSite {
    /// The centroid of a triangle.
    Centroid {
        /// The triangle.
        triangle: usize,
    },
    /// The midpoint of a side shared by two triangles.
    Midpoint {
        /// The portal (index into [`NavMesh::portals`]).
        portal: usize,
        /// The two triangles sharing it.
        triangles: [usize; 2],
    },
    /// A point added by [`NavMesh::with_endpoints`].
    Endpoint {
        /// Its index in the `points` given.
        index: usize,
        /// The triangle holding it ([`NavMesh::triangle_of`]).
        triangle: usize,
    },
    /// A corner of the GO region, added by [`NavMesh::with_endpoints_and_corners`].
    Corner {
        /// Its index in [`NavMesh::corners`].
        index: usize,
    },
}

/// Default spacing (cells) of the interior Steiner vertices of the planning meshes
/// ([`crate::plan::MeshKind::NavMesh`]); [`NavMesh::build`] adds none.
pub const DEFAULT_STEINER_SPACING: usize = 4;

/// A navigation mesh: the GO triangles of a map and the network on them (Fig. 4.10).
#[derive(Debug, Clone)]
pub struct NavMesh {
    geo: GeoRef,
    /// Corners (counter-clockwise) in grid units.
    grid_tris: Vec<[[f64; 2]; 3]>,
    /// Corners (counter-clockwise) in world units.
    tris: Vec<[[f64; 2]; 3]>,
    /// GO triangle across side `k` (corner `k` to `k + 1`), or `NONE`.
    nbr: Vec<[u32; 3]>,
    /// Portal on side `k`, or `NONE`.
    side_portal: Vec<[u32; 3]>,
    /// The two triangles of each portal.
    portals: Vec<[usize; 2]>,
    /// Mesh vertex ids of each triangle's corners.
    ids: Vec<[u32; 3]>,
    /// Corner index of each mesh vertex, or `NONE`.
    vertex_corner: Vec<u32>,
    /// Corners of the GO region.
    corners: Vec<Corner>,
    /// Tangent visibility edges between corners `(i, j, world length)`, found on first use.
    corner_edges: OnceLock<Vec<(u32, u32, f64)>>,
    graph: Graph,
}

impl NavMesh {
    /// Triangulates the GO region of `map`, builds the network of Fig. 4.10 and finds the
    /// corners of the GO region (the visibility edges between them are found on first use,
    /// by [`NavMesh::with_endpoints_and_corners`]). Errors with [`PlanError::InvalidGraph`]
    /// when the map has no GO cell.
    pub fn build(map: &GoMap) -> Result<NavMesh> {
        Self::build_with_spacing(map, 0)
    }

    /// [`NavMesh::build`] with Steiner vertices at every `spacing`-th interior grid vertex
    /// (0: none, the boundary vertices only).
    pub fn build_with_spacing(map: &GoMap, spacing: usize) -> Result<NavMesh> {
        let m = mesh::triangulate(map, spacing)?;
        let nt = m.tris.len();
        let mut side_portal = vec![[NONE; 3]; nt];
        let mut portals = Vec::new();
        for t in 0..nt {
            for s in 0..3 {
                let u = m.nbr[t][s];
                if u != NONE && (u as usize) > t {
                    let us = (0..3)
                        .find(|&k| m.nbr[u as usize][k] == t as u32)
                        .ok_or_else(|| {
                            PlanError::InvalidGraph(format!("triangles {t} and {u}: one-sided"))
                        })?;
                    side_portal[t][s] = portals.len() as u32;
                    side_portal[u as usize][us] = portals.len() as u32;
                    portals.push([t, u as usize]);
                }
            }
        }
        let tris: Vec<[[f64; 2]; 3]> = m
            .tris
            .iter()
            .map(|t| t.map(|q| map.from_grid_units(q)))
            .collect();
        let mut mesh = NavMesh {
            geo: *map.geo(),
            grid_tris: m.tris,
            tris,
            nbr: m.nbr,
            side_portal,
            portals,
            ids: m.ids,
            vertex_corner: Vec::new(),
            corners: Vec::new(),
            corner_edges: OnceLock::new(),
            graph: Graph::new(0, Vec::new(), Some(Vec::new()))?,
        };
        mesh.find_corners(&m.verts, |c, r| map.is_go(c, r));
        let mut points: Vec<[f64; 2]> = (0..nt).map(|t| mesh.centroid(t)).collect();
        points.extend((0..mesh.portals.len()).map(|p| mesh.midpoint(p)));
        let mut edges = Vec::with_capacity(2 * mesh.portals.len());
        for (p, tt) in mesh.portals.iter().enumerate() {
            for &t in tt {
                edges.push(Edge {
                    a: t as u32,
                    b: (nt + p) as u32,
                    len: dist(points[t], points[nt + p]),
                });
            }
        }
        mesh.graph = Graph::new(points.len(), edges, Some(points))?;
        Ok(mesh)
    }

    /// The network of Fig. 4.10 (world coordinates; see the module docs for the numbering).
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The GO triangles, corners counter-clockwise, world coordinates.
    pub fn triangles(&self) -> &[[[f64; 2]; 3]] {
        &self.tris
    }

    /// The two triangles of each portal (side shared by two GO triangles).
    pub fn portals(&self) -> &[[usize; 2]] {
        &self.portals
    }

    /// The GO triangle across side `k` (corner `k` to corner `k + 1`) of triangle `t`.
    pub fn neighbour(&self, t: usize, k: usize) -> Option<usize> {
        let u = self.nbr[t][k];
        (u != NONE).then_some(u as usize)
    }

    /// Centroid of triangle `t` (world).
    pub fn centroid(&self, t: usize) -> [f64; 2] {
        let [a, b, c] = self.tris[t];
        [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0]
    }

    /// Midpoint of portal `p` (world).
    pub fn midpoint(&self, p: usize) -> [f64; 2] {
        let (a, b) = self.portal_ends(p, self.portals[p][0]);
        let (a, b) = (self.to_world(a), self.to_world(b));
        [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
    }

    /// Ends of portal `p` in grid units, as `(left, right)` for a walk out of triangle `from`
    /// (one of its two triangles).
    fn portal_ends(&self, p: usize, from: usize) -> ([f64; 2], [f64; 2]) {
        let s = (0..3)
            .find(|&k| self.side_portal[from][k] == p as u32)
            .unwrap_or(0);
        let t = &self.grid_tris[from];
        // Side s runs from corner s to s + 1 with the triangle on its left: leaving through
        // it, corner s + 1 is on the left hand.
        (t[(s + 1) % 3], t[s])
    }

    /// The GO triangle holding `p` (world), boundary inclusive (the lowest index when `p`
    /// lies on a side or corner shared by several); `None` off the GO triangles.
    pub fn triangle_of(&self, p: [f64; 2]) -> Option<usize> {
        const EPS: f64 = 1e-9;
        let q = self.to_grid(p);
        if !q[0].is_finite() || !q[1].is_finite() {
            return None;
        }
        self.grid_tris.iter().position(|t| {
            let lo = |k: usize| t[0][k].min(t[1][k]).min(t[2][k]) - EPS;
            let hi = |k: usize| t[0][k].max(t[1][k]).max(t[2][k]) + EPS;
            if q[0] < lo(0) || q[0] > hi(0) || q[1] < lo(1) || q[1] > hi(1) {
                return false;
            }
            (0..3).all(|s| {
                let (a, b) = (t[s], t[(s + 1) % 3]);
                cross(a, b, q) >= -EPS * dist(a, b)
            })
        })
    }

    /// What node `node` of a graph from [`NavMesh::with_endpoints`] or
    /// [`NavMesh::with_endpoints_and_corners`] with `points` stands for (`points` empty for
    /// [`NavMesh::graph`]; see the module docs for the numbering). Errors for a node beyond
    /// the nodes of the graph with corners, or a point outside the GO triangles.
    pub fn site(&self, node: usize, points: &[[f64; 2]]) -> Result<NodeSite> {
        let nt = self.tris.len();
        let base = self.graph.node_count();
        let k = points.len();
        if node < nt {
            Ok(NodeSite::Centroid { triangle: node })
        } else if node < base {
            let portal = node - nt;
            Ok(NodeSite::Midpoint {
                portal,
                triangles: self.portals[portal],
            })
        } else if node < base + k {
            let index = node - base;
            Ok(NodeSite::Endpoint {
                index,
                triangle: self.endpoint_triangle(index, points[index])?,
            })
        } else if node < base + k + self.corners.len() {
            Ok(NodeSite::Corner {
                index: node - base - k,
            })
        } else {
            Err(PlanError::InvalidGraph(format!(
                "node {node} is beyond the {base} network nodes, {k} points and {} corners",
                self.corners.len()
            )))
        }
    }

    /// The corners of the GO region (world): grid vertices with exactly one NO-GO cell among
    /// the four around them, where a shortest path may bend.
    pub fn corners(&self) -> Vec<[f64; 2]> {
        self.corners.iter().map(|c| self.to_world(c.at)).collect()
    }

    /// Number of corner pairs that see each other through the mesh along a line tangent to
    /// the NO-GO cell at both corners (the corner-corner edges of
    /// [`NavMesh::with_endpoints_and_corners`]).
    pub fn corner_edge_count(&self) -> usize {
        self.corner_edges().len()
    }

    /// A copy of the network with each of `points` (world) added as node `T + P + k`, joined
    /// by straight edges to the centroid of its triangle ([`NavMesh::triangle_of`]) and to the
    /// midpoints of that triangle's shared sides (an edge of zero length, when the point is
    /// such a node's position, is left out). Returns the graph and the node of each point.
    /// Errors with [`PlanError::BadEndpoint`] (`which` = `"point k"`, `k` its index in
    /// `points`) when a point is not in a GO triangle.
    pub fn with_endpoints(&self, points: &[[f64; 2]]) -> Result<(Graph, Vec<usize>)> {
        let base = self.graph.node_count();
        let mut coords = self.graph.points().unwrap_or_default().to_vec();
        let mut edges = self.graph.edges().to_vec();
        let mut nodes = Vec::with_capacity(points.len());
        for (k, &p) in points.iter().enumerate() {
            let t = self.endpoint_triangle(k, p)?;
            let node = base + k;
            coords.push(p);
            nodes.push(node);
            let mut join = |other: usize, q: [f64; 2]| {
                let len = dist(p, q);
                if len > 0.0 {
                    edges.push(Edge {
                        a: other as u32,
                        b: node as u32,
                        len,
                    });
                }
            };
            join(t, self.centroid(t));
            for s in 0..3 {
                let pp = self.side_portal[t][s];
                if pp != NONE {
                    join(self.tris.len() + pp as usize, self.midpoint(pp as usize));
                }
            }
        }
        Ok((Graph::new(coords.len(), edges, Some(coords))?, nodes))
    }

    fn endpoint_triangle(&self, k: usize, p: [f64; 2]) -> Result<usize> {
        self.triangle_of(p).ok_or_else(|| PlanError::BadEndpoint {
            which: format!("point {k}"),
            detail: format!(
                "({}, {}) is not in a GO triangle of the navigation mesh",
                p[0], p[1]
            ),
        })
    }

    /// [`NavMesh::with_endpoints`] plus the corners as nodes `T + P + K + c` and straight
    /// edges between every two of the points and corners that see each other through the
    /// mesh (for a corner, only along lines tangent to its NO-GO cell, as a shortest path
    /// runs; and no edge through a third corner, which is a node of its own). Dijkstra on
    /// this graph finds the Euclidean shortest path in the GO region (see the module docs);
    /// [`NavMesh::smooth`] turns its node path into that polyline. Errors as
    /// [`NavMesh::with_endpoints`].
    pub fn with_endpoints_and_corners(&self, points: &[[f64; 2]]) -> Result<(Graph, Vec<usize>)> {
        let (g, ends) = self.with_endpoints(points)?;
        let cbase = g.node_count();
        let mut coords = g.points().unwrap_or_default().to_vec();
        coords.extend(self.corners());
        let mut edges = g.edges().to_vec();
        edges.extend(self.corner_edges().iter().map(|&(i, j, len)| Edge {
            a: cbase as u32 + i,
            b: cbase as u32 + j,
            len,
        }));
        let zones: Vec<([f64; 2], Vec<usize>)> = points
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                let q = self.to_grid(p);
                Ok((q, self.zone(self.endpoint_triangle(k, p)?, q)))
            })
            .collect::<Result<_>>()?;
        for (k, (q, zone)) in zones.iter().enumerate() {
            let node = ends[k] as u32;
            for c in self.visible_corners(*q, zone) {
                let at = self.corners[c].at;
                let d = [at[0] - q[0], at[1] - q[1]];
                let len = dist(points[k], coords[cbase + c]);
                if tangent(&self.corners[c], d) && len > 0.0 {
                    edges.push(Edge {
                        a: node,
                        b: (cbase + c) as u32,
                        len,
                    });
                }
            }
            for (j, (qj, zj)) in zones.iter().enumerate().skip(k + 1) {
                let len = dist(points[k], points[j]);
                let sees = zone.iter().any(|t| zj.contains(t))
                    || self
                        .segment_channel(*q, zone, *qj, zj)
                        .is_some_and(|ch| !self.grazes(*q, *qj, &ch));
                if sees && len > 0.0 {
                    edges.push(Edge {
                        a: node,
                        b: ends[j] as u32,
                        len,
                    });
                }
            }
        }
        Ok((Graph::new(coords.len(), edges, Some(coords))?, ends))
    }

    /// The Euclidean shortest path (world) from `start` to `goal` through the GO triangles:
    /// Dijkstra on [`NavMesh::with_endpoints_and_corners`] for the two points, then
    /// [`NavMesh::smooth`]. `Ok(None)` when they lie in different GO regions; errors as
    /// [`NavMesh::with_endpoints`] (`"point 0"` is the start, `"point 1"` the goal).
    pub fn shortest_path(&self, start: [f64; 2], goal: [f64; 2]) -> Result<Option<Vec<[f64; 2]>>> {
        let pts = [start, goal];
        let (g, ends) = self.with_endpoints_and_corners(&pts)?;
        match crate::search::dijkstra(&g, ends[0], ends[1])? {
            Some(sp) => Ok(Some(self.smooth(&sp.nodes, &pts)?)),
            None => Ok(None),
        }
    }

    /// World point in grid units, snapped to a multiple of 1/1024 when within 1e-9 of one
    /// (so cell centres and corners given in world units are exact, and the orientation
    /// tests of the sweep and the funnel on them too).
    fn to_grid(&self, p: [f64; 2]) -> [f64; 2] {
        let cs = self.geo.cellsize;
        let snap = |x: f64| {
            let s = (x * 1024.0).round() / 1024.0;
            if (s - x).abs() < 1e-9 { s } else { x }
        };
        [
            snap((p[0] - self.geo.xll) / cs),
            snap((p[1] - self.geo.yll) / cs),
        ]
    }

    fn to_world(&self, q: [f64; 2]) -> [f64; 2] {
        let cs = self.geo.cellsize;
        [self.geo.xll + q[0] * cs, self.geo.yll + q[1] * cs]
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Length of a polyline.
pub fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| dist(w[0], w[1])).sum()
}
