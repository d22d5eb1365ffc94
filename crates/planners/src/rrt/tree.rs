//! The RRT* tree: positions, parents, costs and constraint states in parallel arrays, children
//! as intrusive doubly linked sibling lists (O(1) re-parenting, no allocation per node), a
//! kd-tree (kiddo) over the positions, and the best node in the goal region.
//!
//! Costs only ever decrease (a node is re-parented only when that lowers its cost), so the
//! best goal cost is kept up to date by looking at every node whose cost changes.

use kiddo::KdTree;

use super::EdgeConstraint;

/// No node (the root's parent, the end of a sibling list).
pub(crate) const NONE: usize = usize::MAX;

/// Euclidean distance: the one function every edge length comes from, so that a node's cost
/// is exactly the sum of the edge lengths on its tree path.
#[inline]
pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

pub(crate) struct Tree<S> {
    pub(crate) pos: Vec<[f64; 2]>,
    pub(crate) parent: Vec<usize>,
    pub(crate) cost: Vec<f64>,
    /// Length of the edge from the parent.
    edge: Vec<f64>,
    first_child: Vec<usize>,
    next_sib: Vec<usize>,
    prev_sib: Vec<usize>,
    pub(crate) states: Vec<S>,
    in_goal: Vec<bool>,
    pub(crate) goal_nodes: Vec<usize>,
    pub(crate) kd: KdTree<f64, 2>,
    goal: [f64; 2],
    goal_tol: f64,
    /// Lowest cost of a node in the goal region (`INFINITY` while there is none).
    pub(crate) best: f64,
    pub(crate) best_node: Option<usize>,
    /// Scratch of `reparent`: a re-parented subtree in breadth-first order, and its
    /// tentative states.
    order: Vec<usize>,
    tmp: Vec<S>,
}

impl<S: Clone> Tree<S> {
    /// A tree holding only the root; nodes within `goal_tol` of `goal` are in the goal region.
    pub(crate) fn new(root: [f64; 2], state: S, goal: [f64; 2], goal_tol: f64, cap: usize) -> Self {
        let mut t = Tree {
            pos: Vec::with_capacity(cap),
            parent: Vec::with_capacity(cap),
            cost: Vec::with_capacity(cap),
            edge: Vec::with_capacity(cap),
            first_child: Vec::with_capacity(cap),
            next_sib: Vec::with_capacity(cap),
            prev_sib: Vec::with_capacity(cap),
            states: Vec::with_capacity(cap),
            in_goal: Vec::with_capacity(cap),
            goal_nodes: Vec::new(),
            kd: KdTree::with_capacity(cap.max(64)),
            goal,
            goal_tol,
            best: f64::INFINITY,
            best_node: None,
            order: Vec::new(),
            tmp: Vec::new(),
        };
        t.push(root, NONE, 0.0, state);
        t
    }

    pub(crate) fn len(&self) -> usize {
        self.pos.len()
    }

    /// Adds a node below `parent` (`NONE` for the root) with an edge of length `len`.
    pub(crate) fn push(&mut self, p: [f64; 2], parent: usize, len: f64, state: S) -> usize {
        let id = self.pos.len();
        let cost = if parent == NONE {
            0.0
        } else {
            self.cost[parent] + len
        };
        self.pos.push(p);
        self.parent.push(parent);
        self.cost.push(cost);
        self.edge.push(len);
        self.first_child.push(NONE);
        self.next_sib.push(NONE);
        self.prev_sib.push(NONE);
        self.states.push(state);
        let in_goal = dist(p, self.goal) <= self.goal_tol;
        self.in_goal.push(in_goal);
        if parent != NONE {
            self.link(id, parent);
        }
        self.kd.add(&p, id as u64);
        if in_goal {
            self.goal_nodes.push(id);
            self.note_cost(id);
        }
        id
    }

    /// Updates the best goal node if `id` (in the goal region) beats it.
    #[inline]
    fn note_cost(&mut self, id: usize) {
        if self.cost[id] < self.best {
            self.best = self.cost[id];
            self.best_node = Some(id);
        }
    }

    fn link(&mut self, id: usize, parent: usize) {
        let head = self.first_child[parent];
        self.next_sib[id] = head;
        self.prev_sib[id] = NONE;
        if head != NONE {
            self.prev_sib[head] = id;
        }
        self.first_child[parent] = id;
        self.parent[id] = parent;
    }

    fn unlink(&mut self, id: usize) {
        let (prev, next) = (self.prev_sib[id], self.next_sib[id]);
        if prev != NONE {
            self.next_sib[prev] = next;
        } else if self.parent[id] != NONE {
            self.first_child[self.parent[id]] = next;
        }
        if next != NONE {
            self.prev_sib[next] = prev;
        }
        self.prev_sib[id] = NONE;
        self.next_sib[id] = NONE;
    }

    /// Makes `p` the parent of `x` through an edge of length `len`, if the constraint allows
    /// it: `x`'s state becomes `extend(state(p), p, x)` and every descendant's state is
    /// recomputed top-down along its existing edge; if any of these is `None`, nothing
    /// changes and the result is false. On success the cost decrease is propagated to the
    /// whole subtree. The caller guarantees that the segment is free and that
    /// `cost(p) + len < cost(x)` (so `p` is not a descendant of `x`).
    ///
    /// For a zero-sized state the descendants' states are not recomputed: `extend` is pure
    /// and their edges and (trivial) parent states are unchanged, so it would accept them
    /// again.
    pub(crate) fn reparent<C>(&mut self, c: &C, x: usize, p: usize, len: f64) -> bool
    where
        C: EdgeConstraint<State = S> + ?Sized,
    {
        let Some(sx) = c.extend(&self.states[p], self.pos[p], self.pos[x]) else {
            return false;
        };
        self.order.clear();
        self.tmp.clear();
        self.order.push(x);
        let stateless = std::mem::size_of::<S>() == 0;
        if stateless {
            self.states[x] = sx;
        } else {
            self.tmp.push(sx);
        }
        // Breadth-first over the subtree of x (its children do not change): first its size
        // against the constraint's bound, then the states.
        let mut at = vec![0usize];
        let mut k = 0;
        while k < self.order.len() {
            let mut ch = self.first_child[self.order[k]];
            while ch != NONE {
                self.order.push(ch);
                at.push(k);
                ch = self.next_sib[ch];
            }
            k += 1;
        }
        if c.max_rewire_subtree()
            .is_some_and(|m| self.order.len() - 1 > m)
        {
            return false;
        }
        if !stateless {
            for (k, &pk) in at.iter().enumerate().skip(1) {
                let ch = self.order[k];
                // The parent's new state is in `tmp` at its place in `order`.
                let u = self.order[pk];
                match c.reextend(&self.tmp[pk], self.pos[u], self.pos[ch], &self.states[ch]) {
                    Some(s) => self.tmp.push(s),
                    None => return false,
                }
            }
        }
        self.unlink(x);
        self.link(x, p);
        self.edge[x] = len;
        // `tmp` is empty for a zero-sized state (x's was set above).
        let mut tmp = std::mem::take(&mut self.tmp);
        for (k, s) in tmp.drain(..).enumerate() {
            self.states[self.order[k]] = s;
        }
        self.tmp = tmp;
        for k in 0..self.order.len() {
            let u = self.order[k];
            self.cost[u] = self.cost[self.parent[u]] + self.edge[u];
            if self.in_goal[u] {
                self.note_cost(u);
            }
        }
        true
    }

    /// Positions from the root to `id`.
    pub(crate) fn path_to(&self, id: usize) -> Vec<[f64; 2]> {
        let mut path = Vec::new();
        let mut u = id;
        while u != NONE {
            path.push(self.pos[u]);
            u = self.parent[u];
        }
        path.reverse();
        path
    }
}
