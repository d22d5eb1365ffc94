//! Visibility through the mesh, and the corners of the GO region.
//!
//! # Why
//!
//! The network of Fig. 4.10 (centroids and midpoints) fixes the *channel* of triangles a
//! path runs through; the funnel then finds the shortest path inside that channel, but a
//! shortest path on the centroid/midpoint network can pick a channel that winds around an
//! obstacle on the worse side (on random maps of 8-24 cells with 15-35 % NO-GO, 91 of 3000
//! smoothed paths were more than one cell longer than the 16-connected grid optimum, the
//! worst by 10 cells). The shortest path in the GO region is a polyline that bends only at
//! *corners*: grid vertices with three GO cells and one NO-GO cell around them (the GO
//! region is locally non-convex there; at a pinch each GO side is a 90-degree wedge, which a
//! taut path never wraps, and the mesh does not join the two sides of a pinch at all).
//! Joining every two corners that see each other by a straight edge (the visibility graph of
//! Lozano-Perez and Wesley) therefore contains the shortest path, and Dijkstra's algorithm on
//! it picks the optimal channel.
//!
//! # Sweep
//!
//! What a point `a` sees is found in the mesh itself: start in the triangles that hold `a`
//! (its *zone*: one triangle, two when `a` lies on a shared side, the fan around `a` at a
//! vertex) and walk depth-first through the shared sides, keeping the *cone* of rays from `a`
//! that pass through every side crossed so far (the intersection of the wedges from `a` to
//! each side's ends). A side whose wedge misses the cone is not crossed. A point of a
//! triangle reached this way that lies in the closed cone is visible, the triangles on the
//! depth-first stack being the channel of the straight segment. Cones are closed, so rays
//! that graze a corner count; in grid units every mesh vertex has integer coordinates, so the
//! orientation tests are exact for integer apexes and for points on a 1/1024 grid such as
//! cell centres (`NavMesh::to_grid` snaps world points to it when they are within 1e-9).
//!
//! Only edges tangent to the NO-GO cell at each corner end are kept (a taut path wraps a
//! corner, so both its segments there leave the NO-GO quadrant on one side), and no edge
//! whose segment runs through a third mesh vertex (such a vertex is a corner the segment
//! grazes, and the path through it is as short); neither loses the shortest path, and the
//! second keeps every edge clear of `GoMap::segment_blocked` without corner cutting, which
//! rejects a segment passing diagonally through a corner of NO-GO.

use super::NavMesh;
use super::mesh::{NONE, cross};

type P = [f64; 2];

/// A corner of the GO region: a grid vertex with exactly one NO-GO cell among its four.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Corner {
    /// Position, grid units.
    pub at: P,
    /// Direction signs `(sx, sy)` of the NO-GO quadrant seen from the corner.
    pub quad: [f64; 2],
    /// A GO triangle that has the corner as a vertex.
    pub seed: usize,
}

/// Whether the line through a corner in direction `d` leaves the corner's NO-GO quadrant on
/// one side (does not point strictly into it or strictly away from it).
pub(crate) fn tangent(c: &Corner, d: P) -> bool {
    d[0] * d[1] * c.quad[0] * c.quad[1] <= 0.0
}

/// Whether `p` lies in the closed cone `(left, right)` from `a` (`None`: everything).
pub(crate) fn in_cone(a: P, cone: Option<(P, P)>, p: P) -> bool {
    match cone {
        None => true,
        Some((l, r)) => cross(a, r, p) >= 0.0 && cross(a, l, p) <= 0.0,
    }
}

/// Whether `p` lies on the closed segment `a b` (exact for the inputs used here).
fn on_segment(a: P, b: P, p: P) -> bool {
    cross(a, b, p) == 0.0
        && p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

impl NavMesh {
    /// The triangles holding `x` (grid units) reachable from `seed` (which holds `x`) across
    /// sides that hold `x`; `seed` first.
    pub(crate) fn zone(&self, seed: usize, x: P) -> Vec<usize> {
        let mut out = vec![seed];
        let mut k = 0;
        while k < out.len() {
            let t = out[k];
            let c = &self.grid_tris[t];
            for s in 0..3 {
                let u = self.nbr[t][s];
                if u != NONE && !out.contains(&(u as usize)) && on_segment(c[s], c[(s + 1) % 3], x)
                {
                    out.push(u as usize);
                }
            }
            k += 1;
        }
        out
    }

    /// Depth-first sweep of the triangles visible from `a` (grid units) whose zone is
    /// `zone`. Calls `visit(stack, cone)` for every triangle reached, `stack` ending with it
    /// (the channel from a zone triangle), `cone` `None` in the zone. Stops and returns true
    /// as soon as `visit` does.
    pub(crate) fn sweep(
        &self,
        a: P,
        zone: &[usize],
        mut visit: impl FnMut(&[usize], Option<(P, P)>) -> bool,
    ) -> bool {
        struct Frame {
            tri: usize,
            entry: usize,
            cone: (P, P),
            next: usize,
        }
        let mut on_stack = vec![false; self.tris.len()];
        for &z in zone {
            on_stack[z] = true;
        }
        let mut stack: Vec<usize> = Vec::new();
        let mut frames: Vec<Frame> = Vec::new();
        for &z in zone {
            stack.clear();
            stack.push(z);
            if visit(&stack, None) {
                return true;
            }
            // Exits of the zone triangle: sides not holding `a`, each a full wedge.
            let mut exits: Vec<(usize, usize, (P, P))> = Vec::new();
            for s in 0..3 {
                let u = self.nbr[z][s];
                if u != NONE && !on_stack[u as usize] {
                    let c = &self.grid_tris[z];
                    exits.push((z, s, (c[(s + 1) % 3], c[s])));
                }
            }
            let mut pending = exits.into_iter();
            loop {
                // Descend from the top frame, or take the next exit of the zone triangle.
                let step = match frames.last_mut() {
                    Some(f) if f.next < 2 => {
                        let s = (f.entry + 1 + f.next) % 3;
                        f.next += 1;
                        let c = &self.grid_tris[f.tri];
                        Some((f.tri, s, narrow(a, f.cone, (c[(s + 1) % 3], c[s]))))
                    }
                    Some(_) => {
                        if let Some(f) = frames.pop() {
                            on_stack[f.tri] = false;
                            stack.pop();
                        }
                        continue;
                    }
                    None => pending.next().map(|(t, s, w)| (t, s, Some(w))),
                };
                let Some((t, s, cone)) = step else {
                    break;
                };
                let Some(cone) = cone else {
                    continue;
                };
                let u = self.nbr[t][s];
                if u == NONE || on_stack[u as usize] {
                    continue;
                }
                let u = u as usize;
                let entry = (0..3).find(|&k| self.nbr[u][k] == t as u32).unwrap_or(0);
                on_stack[u] = true;
                stack.push(u);
                frames.push(Frame {
                    tri: u,
                    entry,
                    cone,
                    next: 0,
                });
                if visit(&stack, Some(cone)) {
                    return true;
                }
            }
        }
        false
    }

    /// Corners (indices into `self.corners`) visible from `a` with zone `zone`, each once,
    /// leaving out those whose segment from `a` passes through another mesh vertex (the path
    /// through that vertex, a corner, is as short).
    pub(crate) fn visible_corners(&self, a: P, zone: &[usize]) -> Vec<usize> {
        let mut seen = vec![false; self.corners.len()];
        let mut out = Vec::new();
        self.sweep(a, zone, |stack, cone| {
            let t = stack[stack.len() - 1];
            for k in 0..3 {
                let j = self.vertex_corner[self.ids[t][k] as usize];
                let v = self.grid_tris[t][k];
                if j == NONE || seen[j as usize] || !in_cone(a, cone, v) {
                    continue;
                }
                // Only a point on a boundary ray of the cone can have a vertex before it.
                let on_edge =
                    cone.is_some_and(|(l, r)| cross(a, l, v) == 0.0 || cross(a, r, v) == 0.0);
                if !on_edge || !self.grazes(a, v, stack) {
                    seen[j as usize] = true;
                    out.push(j as usize);
                }
            }
            false
        });
        out
    }

    /// Whether an end of a side between consecutive triangles of `stack` lies strictly
    /// inside the segment `a b`.
    pub(crate) fn grazes(&self, a: P, b: P, stack: &[usize]) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        stack.windows(2).any(|w| {
            let Some(s) = (0..3).find(|&k| self.nbr[w[0]][k] == w[1] as u32) else {
                return false;
            };
            let c = &self.grid_tris[w[0]];
            [c[s], c[(s + 1) % 3]].into_iter().any(|x| {
                let t = (x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1];
                cross(a, b, x) == 0.0 && t > 0.0 && t < d[0] * d[0] + d[1] * d[1]
            })
        })
    }

    /// The channel of the straight segment from `a` (zone `za`) to `b` (zone `zb`), from a
    /// triangle of `za` to one of `zb`, when `b` is visible from `a`.
    pub(crate) fn segment_channel(
        &self,
        a: P,
        za: &[usize],
        b: P,
        zb: &[usize],
    ) -> Option<Vec<usize>> {
        let mut found = None;
        self.sweep(a, za, |stack, cone| {
            let t = stack[stack.len() - 1];
            if zb.contains(&t) && in_cone(a, cone, b) {
                found = Some(stack.to_vec());
                return true;
            }
            false
        });
        found
    }

    /// Finds the corners of the GO region (mesh vertices with exactly one NO-GO cell among
    /// the four around them, `is_go` telling the cells).
    pub(crate) fn find_corners(&mut self, verts: &[[i64; 2]], is_go: impl Fn(i64, i64) -> bool) {
        let mut vertex_corner = vec![NONE; verts.len()];
        let mut seed = vec![NONE; verts.len()];
        for (t, ids) in self.ids.iter().enumerate() {
            for &v in ids {
                seed[v as usize] = t as u32;
            }
        }
        let mut corners = Vec::new();
        for (v, q) in verts.iter().enumerate() {
            let cells = [(-1, -1), (0, -1), (-1, 0), (0, 0)];
            let no: Vec<(i64, i64)> = cells
                .iter()
                .copied()
                .filter(|&(dc, dr)| !is_go(q[0] + dc, q[1] + dr))
                .collect();
            if let [(dc, dr)] = no[..] {
                if seed[v] != NONE {
                    vertex_corner[v] = corners.len() as u32;
                    corners.push(Corner {
                        at: [q[0] as f64, q[1] as f64],
                        quad: [(2 * dc + 1) as f64, (2 * dr + 1) as f64],
                        seed: seed[v] as usize,
                    });
                }
            }
        }
        self.vertex_corner = vertex_corner;
        self.corners = corners;
    }

    /// The tangent visibility edges between corners `(i, j, length in world units)`, `i < j`,
    /// computed on first use: one sweep per corner, so the cost grows with the number of
    /// corners times the triangles each sees (and the edge count with up to the square of
    /// the number of corners on open maps dotted with single NO-GO cells).
    pub(crate) fn corner_edges(&self) -> &[(u32, u32, f64)] {
        self.corner_edges.get_or_init(|| {
            let cs = self.geo.cellsize;
            let mut edges = Vec::new();
            for (i, c) in self.corners.iter().enumerate() {
                let zone = self.zone(c.seed, c.at);
                for j in self.visible_corners(c.at, &zone) {
                    let d = self.corners[j];
                    let dir = [d.at[0] - c.at[0], d.at[1] - c.at[1]];
                    if j > i && tangent(c, dir) && tangent(&d, dir) {
                        edges.push((i as u32, j as u32, cs * dir[0].hypot(dir[1])));
                    }
                }
            }
            edges
        })
    }
}

/// The cone `cone` from `a` narrowed to the wedge through the side `(left, right)`; `None`
/// when nothing is left (a cone of zero width along one ray is kept).
fn narrow(a: P, cone: (P, P), side: (P, P)) -> Option<(P, P)> {
    let (mut l, mut r) = cone;
    if cross(a, l, side.0) < 0.0 {
        l = side.0;
    }
    if cross(a, r, side.1) > 0.0 {
        r = side.1;
    }
    (cross(a, r, l) >= 0.0).then_some((l, r))
}
