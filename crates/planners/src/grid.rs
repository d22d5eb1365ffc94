//! Uniform grid graphs on a GO/NO-GO map: one node per GO cell at its centre, edges to the
//! 4, 8 or 16 neighbours (the 16-neighbourhood adds the knight moves), Euclidean lengths in
//! map units. No edge crosses NO-GO: a straight move needs every cell its segment passes
//! through to be GO, and a diagonal move also needs its two side cells to be GO unless
//! corner cutting is allowed.

use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};
use crate::gomap::GoMap;
use crate::graph::{Edge, Graph};

/// Neighbourhood of a grid graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Connectivity {
    /// Rook moves.
    Four,
    /// Rook and bishop moves.
    Eight,
    /// Rook, bishop and knight moves.
    Sixteen,
}

impl Connectivity {
    /// From 4, 8 or 16.
    pub fn from_count(k: u32) -> Result<Self> {
        match k {
            4 => Ok(Connectivity::Four),
            8 => Ok(Connectivity::Eight),
            16 => Ok(Connectivity::Sixteen),
            _ => Err(PlanError::InvalidOption(format!(
                "connectivity {k}: use 4, 8 or 16"
            ))),
        }
    }

    /// 4, 8 or 16.
    pub fn count(self) -> u32 {
        match self {
            Connectivity::Four => 4,
            Connectivity::Eight => 8,
            Connectivity::Sixteen => 16,
        }
    }

    /// The moves with a positive row step or a zero row step and positive column step (each
    /// undirected edge once).
    fn forward_moves(self) -> &'static [(i64, i64)] {
        const M4: [(i64, i64); 2] = [(1, 0), (0, 1)];
        const M8: [(i64, i64); 4] = [(1, 0), (0, 1), (1, 1), (-1, 1)];
        const M16: [(i64, i64); 8] = [
            (1, 0),
            (0, 1),
            (1, 1),
            (-1, 1),
            (2, 1),
            (1, 2),
            (-1, 2),
            (-2, 1),
        ];
        match self {
            Connectivity::Four => &M4,
            Connectivity::Eight => &M8,
            Connectivity::Sixteen => &M16,
        }
    }
}

/// A grid graph and the mapping between its nodes and the map's cells.
#[derive(Debug, Clone)]
pub struct GridGraph {
    /// The graph (nodes at cell centres, world coordinates).
    pub graph: Graph,
    /// Row-major cell index of each node.
    pub cell_of_node: Vec<u32>,
    /// Node of each row-major cell, `u32::MAX` for NO-GO.
    pub node_of_cell: Vec<u32>,
    ncols: usize,
}

/// Marks a cell without a node.
pub const NO_NODE: u32 = u32::MAX;

impl GridGraph {
    /// Builds the grid graph of `map`.
    pub fn build(map: &GoMap, conn: Connectivity, corner_cutting: bool) -> Result<Self> {
        let (nc, nr) = (map.ncols(), map.nrows());
        let mask = map.mask();
        let mut node_of_cell = vec![NO_NODE; nc * nr];
        let mut cell_of_node = Vec::with_capacity(map.go_count());
        let mut points = Vec::with_capacity(map.go_count());
        for (i, &g) in mask.iter().enumerate() {
            if g {
                node_of_cell[i] = cell_of_node.len() as u32;
                cell_of_node.push(i as u32);
                points.push(map.cell_center(i % nc, i / nc));
            }
        }
        let cs = map.geo().cellsize;
        let moves = conn.forward_moves();
        let lens: Vec<f64> = moves
            .iter()
            .map(|&(dx, dy)| cs * ((dx * dx + dy * dy) as f64).sqrt())
            .collect();
        let mut edges = Vec::with_capacity(cell_of_node.len() * moves.len());
        for (node, &cell) in cell_of_node.iter().enumerate() {
            let (c, r) = ((cell as usize % nc) as i64, (cell as usize / nc) as i64);
            for (m, &(dx, dy)) in moves.iter().enumerate() {
                let (c2, r2) = (c + dx, r + dy);
                if !map.is_go(c2, r2) || !move_clear(map, c, r, dx, dy, corner_cutting) {
                    continue;
                }
                let other = node_of_cell[r2 as usize * nc + c2 as usize];
                edges.push(Edge {
                    a: node as u32,
                    b: other,
                    len: lens[m],
                });
            }
        }
        // Each move is generated once per cell pair, with the centres' distance as length.
        let graph = Graph::new_euclidean_simple(cell_of_node.len(), edges, points)?;
        Ok(GridGraph {
            graph,
            cell_of_node,
            node_of_cell,
            ncols: nc,
        })
    }

    /// The node at a cell, if GO.
    pub fn node_at(&self, col: usize, row: usize) -> Option<usize> {
        match self.node_of_cell.get(row * self.ncols + col) {
            Some(&n) if n != NO_NODE => Some(n as usize),
            _ => None,
        }
    }

    /// The cell `(col, row)` of a node.
    pub fn cell(&self, node: usize) -> (usize, usize) {
        let i = self.cell_of_node[node] as usize;
        (i % self.ncols, i / self.ncols)
    }
}

/// The cells a move passes through besides its ends must be GO: the side cells of a
/// diagonal (unless corner cutting), the two crossed cells of a knight move.
fn move_clear(map: &GoMap, c: i64, r: i64, dx: i64, dy: i64, corner_cutting: bool) -> bool {
    match (dx.abs(), dy.abs()) {
        (1, 1) => corner_cutting || (map.is_go(c + dx, r) && map.is_go(c, r + dy)),
        // (1, 2): the segment crosses (c, r + sy) and (c + dx, r + sy).
        (1, 2) => map.is_go(c, r + dy.signum()) && map.is_go(c + dx, r + dy.signum()),
        // (2, 1): it crosses (c + sx, r) and (c + sx, r + dy).
        (2, 1) => map.is_go(c + dx.signum(), r) && map.is_go(c + dx.signum(), r + dy),
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;

    fn open(n: usize) -> GoMap {
        GoMap::from_mask(n, n, GeoRef::with_cellsize(1.0), vec![true; n * n]).expect("mask")
    }

    #[test]
    fn edge_counts_of_an_open_square_follow_the_neighbourhood() {
        let m = open(5);
        let e4 = GridGraph::build(&m, Connectivity::Four, false).expect("4");
        let e8 = GridGraph::build(&m, Connectivity::Eight, false).expect("8");
        let e16 = GridGraph::build(&m, Connectivity::Sixteen, false).expect("16");
        // n x n: 2n(n-1) rook, 2(n-1)^2 bishop, 4(n-1)(n-2) knight edges.
        assert_eq!(e4.graph.edge_count(), 40);
        assert_eq!(e8.graph.edge_count(), 40 + 32);
        assert_eq!(e16.graph.edge_count(), 40 + 32 + 48);
    }

    #[test]
    fn grid_graphs_pass_the_full_checks_they_skip() {
        let n = 9;
        let go: Vec<bool> = (0..n * n).map(|i| (i * 5 + i / n) % 4 != 0).collect();
        let m = GoMap::from_mask(n, n, GeoRef::with_cellsize(0.7), go).expect("mask");
        for conn in [
            Connectivity::Four,
            Connectivity::Eight,
            Connectivity::Sixteen,
        ] {
            let g = GridGraph::build(&m, conn, false).expect("grid").graph;
            let pts = g.points().expect("points").to_vec();
            let checked =
                Graph::new(g.node_count(), g.edges().to_vec(), Some(pts)).expect("simple");
            assert!(checked.euclidean_admissible() && g.euclidean_admissible());
        }
    }

    #[test]
    fn every_grid_edge_passes_the_exact_segment_test() {
        // A map with scattered NO-GO cells.
        let n = 9;
        let go: Vec<bool> = (0..n * n).map(|i| (i * 7 + i / n) % 5 != 0).collect();
        let m = GoMap::from_mask(n, n, GeoRef::with_cellsize(2.0), go).expect("mask");
        for cc in [false, true] {
            let g = GridGraph::build(&m, Connectivity::Sixteen, cc).expect("16");
            let p = g.graph.points().expect("points");
            for e in g.graph.edges() {
                assert!(
                    !m.segment_blocked(p[e.a as usize], p[e.b as usize], cc),
                    "edge {e:?} crosses NO-GO"
                );
            }
        }
    }
}
