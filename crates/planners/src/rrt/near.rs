//! The neighbour set of a point in the RRT* tree: the nodes within the radius of Eq. 5.2
//! ([`Neighbours::Radius`]) or the `k = ceil(k_rrt ln n)` nearest nodes
//! ([`Neighbours::KNearest`], k-nearest RRT*), with their distances to the point.
//!
//! The k nearest are found with a kd-tree ball query around the point, of a radius that
//! probably holds k nodes (1.25 times the k-th distance of the last query), grown until it
//! holds at least k: then the k nodes nearest to the point lie in the ball, and are picked
//! from it by (distance, id). This is exact, and the set does not depend on the radius tried
//! (ties included); one ball query of about k nodes is cheaper than kiddo's `nearest_n`,
//! which keeps a heap.

use kiddo::SquaredEuclidean;

use super::tree::{Tree, dist};
use super::{Neighbours, RrtOptions};

/// Points closer than this are the same node.
pub(crate) const SAME: f64 = 1e-9;

/// The first ball tried for k neighbours is this many times the last query's k-th distance.
const HINT_MARGIN: f64 = 1.25;

/// A neighbour of the point being connected: node, distance, cost through it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Near {
    pub(crate) id: usize,
    pub(crate) d: f64,
    pub(crate) key: f64,
}

/// The rule of the neighbour set, and what the k-nearest search learnt from its last query.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Neighbourhood {
    how: Neighbours,
    gamma: f64,
    range: f64,
    /// The k-th distance of the last k-nearest query (0 before the first).
    kth: f64,
}

impl Neighbourhood {
    /// The set of `how`, with `gamma` and `range` for [`Neighbours::Radius`].
    pub(crate) fn new(how: Neighbours, gamma: f64, range: f64) -> Self {
        Neighbourhood {
            how,
            gamma,
            range,
            kth: 0.0,
        }
    }

    /// The neighbour set of `p` in `tree`, into `near` (with each node's distance to `p`, in
    /// no particular order): with [`Neighbours::Radius`] the nodes within the radius of
    /// Eq. 5.2 for the current node count, with [`Neighbours::KNearest`] the
    /// [`RrtOptions::neighbour_count`] nearest nodes (ties by id). A node within [`SAME`] of
    /// `p` is never part of the set (nor counted among the k): it is returned instead.
    pub(crate) fn gather<S: Clone>(
        &mut self,
        tree: &Tree<S>,
        p: [f64; 2],
        near: &mut Vec<Near>,
    ) -> Option<usize> {
        near.clear();
        match self.how {
            Neighbours::Radius => {
                let r = RrtOptions::neighbour_radius(self.gamma, self.range, tree.len());
                ball(tree, p, r, near).0
            }
            Neighbours::KNearest => self.k_nearest(tree, p, near),
        }
    }

    fn k_nearest<S: Clone>(
        &mut self,
        tree: &Tree<S>,
        p: [f64; 2],
        near: &mut Vec<Near>,
    ) -> Option<usize> {
        let n = tree.len();
        let k = RrtOptions::neighbour_count(n);
        let mut r = (HINT_MARGIN * self.kth).max(SAME);
        let same = loop {
            near.clear();
            let (same, inside) = ball(tree, p, r, near);
            // Then all k nearest (and all nodes tied with the k-th) lie within r.
            if near.len() >= k || inside == n {
                break same;
            }
            r *= 2.0;
        };
        if near.len() > k {
            let by = |a: &Near, b: &Near| a.d.total_cmp(&b.d).then(a.id.cmp(&b.id));
            if k > 0 {
                near.select_nth_unstable_by(k - 1, by);
            }
            near.truncate(k);
        }
        if let Some(kth) = near.iter().map(|nb| nb.d).max_by(f64::total_cmp) {
            self.kth = kth;
        }
        same
    }
}

/// The nodes within `r` of `p` (the distance computed as every edge length is), into
/// `near`; returns a node within [`SAME`] of `p`, which is not put in `near`, and how many
/// nodes the kd-tree found within `max(r, SAME)`.
fn ball<S: Clone>(
    tree: &Tree<S>,
    p: [f64; 2],
    r: f64,
    near: &mut Vec<Near>,
) -> (Option<usize>, usize) {
    let q = r.max(SAME);
    let mut same = None;
    let found = tree.kd.within_unsorted::<SquaredEuclidean>(&p, q * q);
    for nb in &found {
        let id = nb.item as usize;
        let d = dist(tree.pos[id], p);
        if d < SAME {
            same = Some(id);
        } else if d <= r {
            near.push(Near { id, d, key: 0.0 });
        }
    }
    (same, found.len())
}
