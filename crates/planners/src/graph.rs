//! An undirected weighted graph in compressed adjacency form, optionally with node
//! coordinates (map units) for A*'s heuristic and for drawing.

use crate::error::{PlanError, Result};

/// One undirected edge `a - b` of length `len` (map units; finite and positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// One end.
    pub a: u32,
    /// The other end.
    pub b: u32,
    /// Length (> 0).
    pub len: f64,
}

/// An undirected graph with positive edge lengths.
///
/// Adjacency is stored compressed: the neighbours of node `i` are
/// `adj[offsets[i]..offsets[i + 1]]`, each as `(neighbour, edge index)`, in the order the
/// edges were given (so every traversal is deterministic).
#[derive(Debug, Clone)]
pub struct Graph {
    n: usize,
    edges: Vec<Edge>,
    offsets: Vec<u32>,
    adj: Vec<(u32, u32)>,
    adj_len: Vec<f64>,
    points: Option<Vec<[f64; 2]>>,
    admissible: bool,
}

impl Graph {
    /// A graph on `n` nodes. Errors for an edge with an end `>= n`, a self-loop, a length that
    /// is not finite and positive, an edge given twice, more than `u32::MAX` nodes or edges,
    /// or `points` whose length is not `n` or that are not finite.
    pub fn new(n: usize, edges: Vec<Edge>, points: Option<Vec<[f64; 2]>>) -> Result<Self> {
        let mut g = Self::assemble(n, edges, points)?;
        g.admissible = g.check_admissible();
        g.check_simple()?;
        Ok(g)
    }

    /// A graph a builder knows to be simple and whose lengths are the Euclidean distances of
    /// its node coordinates (a grid graph): the checks of [`Graph::new`] that cost a pass
    /// over every edge with random access are skipped; the per-edge checks are kept.
    pub(crate) fn new_euclidean_simple(
        n: usize,
        edges: Vec<Edge>,
        points: Vec<[f64; 2]>,
    ) -> Result<Self> {
        let mut g = Self::assemble(n, edges, Some(points))?;
        g.admissible = true;
        Ok(g)
    }

    fn assemble(n: usize, edges: Vec<Edge>, points: Option<Vec<[f64; 2]>>) -> Result<Self> {
        if n >= u32::MAX as usize || edges.len() >= u32::MAX as usize {
            return Err(PlanError::InvalidGraph(format!(
                "{n} nodes and {} edges: at most {} of each",
                edges.len(),
                u32::MAX - 1
            )));
        }
        if let Some(p) = &points {
            if p.len() != n {
                return Err(PlanError::InvalidGraph(format!(
                    "{} node coordinates for {n} nodes",
                    p.len()
                )));
            }
            if let Some(i) = p
                .iter()
                .position(|q| !q[0].is_finite() || !q[1].is_finite())
            {
                return Err(PlanError::InvalidGraph(format!(
                    "node {i} has a coordinate that is not finite"
                )));
            }
        }
        let mut degree = vec![0u32; n + 1];
        for (k, e) in edges.iter().enumerate() {
            if e.a as usize >= n || e.b as usize >= n {
                return Err(PlanError::InvalidGraph(format!(
                    "edge {k} ({} - {}) names a node >= {n}",
                    e.a, e.b
                )));
            }
            if e.a == e.b {
                return Err(PlanError::InvalidGraph(format!(
                    "edge {k} is a self-loop at node {}",
                    e.a
                )));
            }
            if !(e.len > 0.0) || !e.len.is_finite() {
                return Err(PlanError::InvalidGraph(format!(
                    "edge {k} ({} - {}) has length {}: lengths must be finite and > 0",
                    e.a, e.b, e.len
                )));
            }
            degree[e.a as usize + 1] += 1;
            degree[e.b as usize + 1] += 1;
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut adj = vec![(0u32, 0u32); 2 * edges.len()];
        let mut adj_len = vec![0.0; 2 * edges.len()];
        for (k, e) in edges.iter().enumerate() {
            let at = fill[e.a as usize] as usize;
            adj[at] = (e.b, k as u32);
            adj_len[at] = e.len;
            fill[e.a as usize] += 1;
            let at = fill[e.b as usize] as usize;
            adj[at] = (e.a, k as u32);
            adj_len[at] = e.len;
            fill[e.b as usize] += 1;
        }
        let g = Graph {
            n,
            edges,
            offsets,
            adj,
            adj_len,
            admissible: false,
            points,
        };
        Ok(g)
    }

    fn check_simple(&self) -> Result<()> {
        let mut last = vec![u32::MAX; self.n];
        for i in 0..self.n {
            for &(j, k) in self.neighbours(i) {
                if last[j as usize] == i as u32 {
                    return Err(PlanError::InvalidGraph(format!(
                        "nodes {i} and {j} are joined twice (edge {k} repeats an earlier edge)"
                    )));
                }
                last[j as usize] = i as u32;
            }
        }
        Ok(())
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The edges, in the order given.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// `(neighbour, edge index)` of every edge at node `i`.
    pub fn neighbours(&self, i: usize) -> &[(u32, u32)] {
        &self.adj[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Lengths of the edges at node `i`, in the order of [`Graph::neighbours`].
    pub fn neighbour_lengths(&self, i: usize) -> &[f64] {
        &self.adj_len[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Node coordinates, when the graph is geometric.
    pub fn points(&self) -> Option<&[[f64; 2]]> {
        self.points.as_deref()
    }

    /// The edge joining `a` and `b`, if any.
    pub fn edge_between(&self, a: usize, b: usize) -> Option<usize> {
        self.neighbours(a)
            .iter()
            .find(|&&(j, _)| j as usize == b)
            .map(|&(_, k)| k as usize)
    }

    /// Length of a node path (sum of its edges). Errors when two consecutive nodes are not
    /// joined.
    pub fn path_length(&self, nodes: &[usize]) -> Result<f64> {
        let mut len = 0.0;
        for w in nodes.windows(2) {
            let k = self.edge_between(w[0], w[1]).ok_or_else(|| {
                PlanError::InvalidGraph(format!("nodes {} and {} are not joined", w[0], w[1]))
            })?;
            len += self.edges[k].len;
        }
        Ok(len)
    }

    /// The same nodes without the edges listed (e.g. those an obstacle cut); edge indices of
    /// the result follow the remaining edges' order.
    pub fn without(&self, removed: &[usize]) -> Graph {
        let mut drop = vec![false; self.edges.len()];
        for &k in removed {
            if k < drop.len() {
                drop[k] = true;
            }
        }
        let edges = self
            .edges
            .iter()
            .zip(&drop)
            .filter(|&(_, &d)| !d)
            .map(|(e, _)| *e)
            .collect();
        Graph::new(self.n, edges, self.points.clone())
            .expect("a subgraph of a valid graph is valid")
    }

    /// True when every edge is at least as long as the straight line between its ends, so
    /// that the Euclidean distance is an admissible A* heuristic. False without coordinates.
    pub fn euclidean_admissible(&self) -> bool {
        self.admissible
    }

    fn check_admissible(&self) -> bool {
        let Some(p) = &self.points else {
            return false;
        };
        self.edges.iter().all(|e| {
            let (u, v) = (p[e.a as usize], p[e.b as usize]);
            let (dx, dy) = (u[0] - v[0], u[1] - v[1]);
            let d = (dx * dx + dy * dy).sqrt();
            e.len >= d * (1.0 - 1e-12)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(a: u32, b: u32, len: f64) -> Edge {
        Edge { a, b, len }
    }

    #[test]
    fn adjacency_lists_every_edge_at_both_ends() {
        let g = Graph::new(3, vec![e(0, 1, 1.0), e(1, 2, 2.0)], None).expect("graph");
        assert_eq!(g.neighbours(1), &[(0, 0), (2, 1)]);
        assert_eq!(g.neighbours(0), &[(1, 0)]);
        assert_eq!(g.path_length(&[0, 1, 2]).expect("joined"), 3.0);
        assert!(g.path_length(&[0, 2]).is_err());
    }

    #[test]
    fn malformed_graphs_are_refused_with_the_edge_named() {
        let cases = [
            (vec![e(0, 3, 1.0)], "names a node >= 3"),
            (vec![e(1, 1, 1.0)], "self-loop"),
            (vec![e(0, 1, 0.0)], "finite and > 0"),
            (vec![e(0, 1, f64::NAN)], "finite and > 0"),
            (vec![e(0, 1, 1.0), e(1, 0, 2.0)], "joined twice"),
        ];
        for (edges, want) in cases {
            let err = Graph::new(3, edges, None)
                .expect_err("malformed")
                .to_string();
            assert!(err.contains(want), "{err}");
        }
    }
}
