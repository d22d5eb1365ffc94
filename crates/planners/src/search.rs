//! Dijkstra's algorithm and A* (Euclidean heuristic) with early exit at the goal, and
//! shortest paths between every start and every goal of a set.
//!
//! Ties in the queue are broken by node index, so the same graph always gives the same path.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::error::{PlanError, Result, node_problem};
use crate::graph::Graph;

/// A shortest path and what it cost to find.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPath {
    /// Nodes from the start to the goal.
    pub nodes: Vec<usize>,
    /// Sum of the edge lengths.
    pub length: f64,
    /// Nodes taken off the queue.
    pub settled: usize,
}

#[derive(Clone, Copy, PartialEq)]
struct Entry {
    key: f64,
    g: f64,
    node: u32,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on the key; among equal keys the deeper entry (larger g, so A* runs
        // along a front rather than widening it), then the smaller node.
        o.key
            .total_cmp(&self.key)
            .then_with(|| self.g.total_cmp(&o.g))
            .then_with(|| o.node.cmp(&self.node))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

fn check_node(g: &Graph, v: usize, what: &str) -> Result<()> {
    match node_problem(v, g.node_count()) {
        Some(detail) => Err(PlanError::BadEndpoint {
            which: what.into(),
            detail,
        }),
        None => Ok(()),
    }
}

/// Search state reused by [`dijkstra`], [`astar`] and [`distances_to`].
struct Search {
    dist: Vec<f64>,
    prev: Vec<u32>,
    done: Vec<bool>,
    heap: BinaryHeap<Entry>,
}

impl Search {
    fn new(n: usize, s: usize) -> Self {
        let mut dist = vec![f64::INFINITY; n];
        dist[s] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Entry {
            key: 0.0,
            g: 0.0,
            node: s as u32,
        });
        Search {
            dist,
            prev: vec![u32::MAX; n],
            done: vec![false; n],
            heap,
        }
    }

    fn path_to(&self, t: usize) -> Vec<usize> {
        let mut nodes = vec![t];
        let mut v = t;
        while self.prev[v] != u32::MAX {
            v = self.prev[v] as usize;
            nodes.push(v);
        }
        nodes.reverse();
        nodes
    }

    /// Runs until `stop(node)` is true for a settled node or the queue is empty; `h` is the
    /// heuristic. Returns the settled count.
    fn run(
        &mut self,
        g: &Graph,
        h: impl Fn(usize) -> f64,
        mut stop: impl FnMut(usize) -> bool,
    ) -> usize {
        let mut settled = 0;
        while let Some(Entry { node, .. }) = self.heap.pop() {
            let u = node as usize;
            if self.done[u] {
                continue;
            }
            self.done[u] = true;
            settled += 1;
            if stop(u) {
                break;
            }
            let du = self.dist[u];
            for (&(v, _), &len) in g.neighbours(u).iter().zip(g.neighbour_lengths(u)) {
                let v = v as usize;
                if self.done[v] {
                    continue;
                }
                let nd = du + len;
                if nd < self.dist[v] {
                    self.dist[v] = nd;
                    self.prev[v] = u as u32;
                    self.heap.push(Entry {
                        key: nd + h(v),
                        g: nd,
                        node: v as u32,
                    });
                }
            }
        }
        settled
    }
}

/// Shortest path from `s` to `t` by Dijkstra's algorithm, stopping when `t` is settled.
/// `Ok(None)` when `t` cannot be reached.
pub fn dijkstra(g: &Graph, s: usize, t: usize) -> Result<Option<ShortestPath>> {
    check_node(g, s, "start")?;
    check_node(g, t, "goal")?;
    let mut st = Search::new(g.node_count(), s);
    let settled = st.run(g, |_| 0.0, |u| u == t);
    Ok(st.done[t].then(|| ShortestPath {
        nodes: st.path_to(t),
        length: st.dist[t],
        settled,
    }))
}

/// Shortest path from `s` to `t` by A* with the straight-line distance to `t` as heuristic.
/// Errors when the graph has no coordinates or an edge shorter than the straight line
/// between its ends (the heuristic would not be admissible).
pub fn astar(g: &Graph, s: usize, t: usize) -> Result<Option<ShortestPath>> {
    check_node(g, s, "start")?;
    check_node(g, t, "goal")?;
    if !g.euclidean_admissible() {
        return Err(PlanError::InvalidOption(
            "A* needs node coordinates and edges no shorter than the straight line between \
             their ends (use Dijkstra)"
                .into(),
        ));
    }
    let p = g.points().unwrap_or_default();
    let goal = p[t];
    let h = |v: usize| {
        let (dx, dy) = (p[v][0] - goal[0], p[v][1] - goal[1]);
        (dx * dx + dy * dy).sqrt()
    };
    let mut st = Search::new(g.node_count(), s);
    let settled = st.run(g, h, |u| u == t);
    Ok(st.done[t].then(|| ShortestPath {
        nodes: st.path_to(t),
        length: st.dist[t],
        settled,
    }))
}

/// Shortest paths from `s` to each of `goals` by one Dijkstra search that stops when every
/// goal is settled; `None` for a goal that cannot be reached.
pub fn paths_to(g: &Graph, s: usize, goals: &[usize]) -> Result<Vec<Option<ShortestPath>>> {
    check_node(g, s, "start")?;
    for (i, &t) in goals.iter().enumerate() {
        check_node(g, t, &format!("goal {}", i + 1))?;
    }
    let mut want: Vec<bool> = vec![false; g.node_count()];
    let mut left = 0;
    for &t in goals {
        if !want[t] {
            want[t] = true;
            left += 1;
        }
    }
    let mut st = Search::new(g.node_count(), s);
    let settled = st.run(
        g,
        |_| 0.0,
        |u| {
            if want[u] {
                left -= 1;
            }
            left == 0
        },
    );
    Ok(goals
        .iter()
        .map(|&t| {
            st.done[t].then(|| ShortestPath {
                nodes: st.path_to(t),
                length: st.dist[t],
                settled,
            })
        })
        .collect())
}

/// Shortest paths between every start (rows) and every goal (columns).
pub fn all_pairs(
    g: &Graph,
    starts: &[usize],
    goals: &[usize],
) -> Result<Vec<Vec<Option<ShortestPath>>>> {
    starts.iter().map(|&s| paths_to(g, s, goals)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Edge;

    #[test]
    fn dijkstra_takes_the_detour_when_it_is_shorter() {
        // 0-1 direct 10, or 0-2-3-1 of 1+1+1.
        let e = |a, b, len| Edge { a, b, len };
        let g = Graph::new(
            4,
            vec![e(0, 1, 10.0), e(0, 2, 1.0), e(2, 3, 1.0), e(3, 1, 1.0)],
            None,
        )
        .expect("graph");
        let p = dijkstra(&g, 0, 1).expect("ok").expect("path");
        assert_eq!(p.nodes, vec![0, 2, 3, 1]);
        assert_eq!(p.length, 3.0);
        let far = Graph::new(3, vec![e(0, 1, 1.0)], None).expect("graph");
        assert!(dijkstra(&far, 0, 2).expect("ok").is_none());
        assert!(dijkstra(&far, 0, 7).is_err());
    }
}
