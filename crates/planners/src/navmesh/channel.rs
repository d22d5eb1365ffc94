//! From a node path to its channel of triangles, and the funnel-smoothed path through it.
//!
//! Every edge of the networks runs straight inside the mesh, so a node path is a polyline
//! whose channel is found edge by edge: an edge between two nodes of one triangle (all edges
//! of Fig. 4.10, and the edges of an added point to its own triangle's nodes) lies in that
//! triangle; a longer edge (between corners, or from an added point to a corner or another
//! point) is followed through the mesh by the visibility sweep of [`super::visibility`],
//! whose depth-first stack is the edge's channel. At a node where one edge's channel ends
//! and the next one's begins in another triangle around the node, the triangles around the
//! node in between are inserted. Finally loops are cut: when the channel comes back to a
//! triangle, everything since its first visit is dropped, so no triangle repeats and each
//! shares a side with the next.

use super::mesh::NONE;
use super::{NavMesh, NodeSite, funnel};
use crate::error::{PlanError, Result};

/// A node's position (world and grid units) and the triangles holding it.
struct NodeZone {
    world: [f64; 2],
    grid: [f64; 2],
    zone: Vec<usize>,
}

impl NavMesh {
    fn node_zone(&self, node: usize, points: &[[f64; 2]]) -> Result<NodeZone> {
        let (world, grid, zone) = match self.site(node, points)? {
            NodeSite::Centroid { triangle } => {
                let c = self.centroid(triangle);
                (c, self.to_grid(c), vec![triangle])
            }
            NodeSite::Midpoint { portal, triangles } => {
                let (a, b) = self.portal_ends(portal, triangles[0]);
                let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                (self.midpoint(portal), m, triangles.to_vec())
            }
            NodeSite::Endpoint { index, triangle } => {
                let q = self.to_grid(points[index]);
                (points[index], q, self.zone(triangle, q))
            }
            NodeSite::Corner { index } => {
                let c = &self.corners[index];
                (self.to_world(c.at), c.at, self.zone(c.seed, c.at))
            }
        };
        Ok(NodeZone { world, grid, zone })
    }

    /// The channel of a node path on a graph from [`NavMesh::with_endpoints`] or
    /// [`NavMesh::with_endpoints_and_corners`] for `points` (empty for a path on
    /// [`NavMesh::graph`]): the triangles its edges run through, in order, with every loop cut
    /// out (when the path leaves a triangle and later comes back to it, the part in between is
    /// dropped), so no triangle repeats and each shares a side with the next. Errors when two
    /// consecutive nodes are not joined by a straight line inside the mesh.
    pub fn channel(&self, nodes: &[usize], points: &[[f64; 2]]) -> Result<Vec<usize>> {
        let info: Vec<NodeZone> = nodes
            .iter()
            .map(|&v| self.node_zone(v, points))
            .collect::<Result<_>>()?;
        let mut seq: Vec<usize> = Vec::with_capacity(2 * nodes.len());
        if let [only] = info.as_slice() {
            seq.push(only.zone[0]);
        }
        for (w, pair) in info.windows(2).zip(nodes.windows(2)) {
            let (a, b) = (&w[0], &w[1]);
            let piece = if let Some(&t) = a.zone.iter().find(|t| b.zone.contains(t)) {
                vec![t]
            } else if let Some(ch) = self.segment_channel(a.grid, &a.zone, b.grid, &b.zone) {
                ch
            } else if let Some(mut ch) = self.segment_channel(b.grid, &b.zone, a.grid, &a.zone) {
                ch.reverse();
                ch
            } else {
                return Err(PlanError::InvalidGraph(format!(
                    "nodes {} and {} are not joined by a straight line inside the mesh",
                    pair[0], pair[1]
                )));
            };
            if let Some(&last) = seq.last() {
                let around = self.path_in_zone(&a.zone, last, piece[0]).ok_or_else(|| {
                    PlanError::InvalidGraph(format!(
                        "the channel breaks at node {} (triangles {last} and {})",
                        pair[0], piece[0]
                    ))
                })?;
                seq.extend(around);
            }
            seq.extend(piece);
        }
        self.cut_loops(seq)
    }

    /// Triangles strictly after `from` up to and excluding `to` on a path through `zone`
    /// (triangles around one point) by shared sides.
    fn path_in_zone(&self, zone: &[usize], from: usize, to: usize) -> Option<Vec<usize>> {
        if from == to {
            return Some(Vec::new());
        }
        let idx = |t: usize| zone.iter().position(|&u| u == t);
        let (f, g) = (idx(from)?, idx(to)?);
        let mut prev = vec![usize::MAX; zone.len()];
        prev[f] = f;
        let mut queue = vec![f];
        let mut k = 0;
        while k < queue.len() {
            let i = queue[k];
            k += 1;
            for &u in &self.nbr[zone[i]] {
                if u == NONE {
                    continue;
                }
                if let Some(j) = idx(u as usize) {
                    if prev[j] == usize::MAX {
                        prev[j] = i;
                        queue.push(j);
                    }
                }
            }
        }
        if prev[g] == usize::MAX {
            return None;
        }
        let mut out = Vec::new();
        let mut j = prev[g];
        while j != f {
            out.push(zone[j]);
            j = prev[j];
        }
        out.reverse();
        Some(out)
    }

    fn cut_loops(&self, seq: Vec<usize>) -> Result<Vec<usize>> {
        // `pos[t]` is the place of `t` in `out`, if there.
        let mut pos = vec![usize::MAX; self.tris.len()];
        let mut out: Vec<usize> = Vec::new();
        for t in seq {
            if pos[t] != usize::MAX {
                for &u in &out[pos[t] + 1..] {
                    pos[u] = usize::MAX;
                }
                out.truncate(pos[t] + 1);
                continue;
            }
            if let Some(&last) = out.last() {
                if !self.nbr[last].contains(&(t as u32)) {
                    return Err(PlanError::InvalidGraph(format!(
                        "triangles {last} and {t} of the path share no side"
                    )));
                }
            }
            pos[t] = out.len();
            out.push(t);
        }
        Ok(out)
    }

    /// The shortest polyline (world) inside the channel of a node path (see
    /// [`NavMesh::channel`]) from the path's first node to its last, by the funnel algorithm.
    /// `points` are those given to [`NavMesh::with_endpoints`] or
    /// [`NavMesh::with_endpoints_and_corners`] for the graph the path was found on (empty for
    /// a path on [`NavMesh::graph`]). The first and last points are exactly the first and last
    /// nodes' positions; between them come the triangle corners where the path bends or which
    /// it touches. A one-node path gives one point, an empty one none.
    pub fn smooth(&self, nodes: &[usize], points: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
        let (Some(&first), Some(&last)) = (nodes.first(), nodes.last()) else {
            return Ok(Vec::new());
        };
        let start = self.node_zone(first, points)?;
        if nodes.len() == 1 {
            return Ok(vec![start.world]);
        }
        let goal = self.node_zone(last, points)?;
        let ch = self.channel(nodes, points)?;
        let ports: Vec<([f64; 2], [f64; 2])> = ch
            .windows(2)
            .map(|w| {
                let s = (0..3)
                    .find(|&k| self.nbr[w[0]][k] == w[1] as u32)
                    .unwrap_or(0);
                self.portal_ends(self.side_portal[w[0]][s] as usize, w[0])
            })
            .collect();
        let pulled = funnel::string_pull(start.grid, goal.grid, &ports);
        let n = pulled.len();
        let mut out: Vec<[f64; 2]> = pulled.into_iter().map(|q| self.to_world(q)).collect();
        out[0] = start.world;
        if n > 1 {
            out[n - 1] = goal.world;
        }
        Ok(out)
    }
}
