//! Funnel smoothing ("string pulling") of a path through a channel of triangles, in the
//! manner of Recast's "simple stupid funnel algorithm".
//!
//! # Algorithm
//!
//! The channel is a sequence of triangles, each sharing a side (a *portal*) with the next.
//! Every portal is given as `(left, right)` as seen by someone walking from the start to the
//! goal. The shortest path from the start to the goal inside the channel is a polyline that
//! bends only at portal endpoints. The funnel keeps an *apex* (the last bend, initially the
//! start) and two rays from it, through the tightest left and right portal endpoints seen so
//! far; everything between the rays is visible from the apex through all portals since. For
//! each next portal (the goal is appended as a portal of zero width):
//!
//! * its right endpoint narrows the funnel if it lies strictly inside the right ray. If it is
//!   also strictly right of the left ray it becomes the new right ray; otherwise (on or
//!   across the left ray) the path must bend around the left ray's vertex: that vertex is
//!   emitted as the new apex and the scan restarts after the portal where it was found;
//! * the left endpoint is treated the same way, mirrored.
//!
//! Collinear cases are resolved so that every corner the path *touches* is a path vertex:
//! of two endpoints on one ray the nearer one is kept, and a point on the other side's ray
//! (beyond its vertex) counts as crossing it. Then no segment passes through a corner of
//! NO-GO in its interior, which [`crate::GoMap::segment_blocked`] without corner cutting
//! would reject. A portal endpoint equal to the apex leaves that side open (the funnel is
//! degenerate there until another endpoint closes it). Each bend has a larger portal index
//! than the one before, so the scan ends after at most `portals x bends` steps.
//!
//! All coordinates are grid units; portal endpoints are integer-valued, so the orientation
//! tests on them are exact.

use super::mesh::cross;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Where `p` lies relative to the ray from `apex` through `v`, seen from the side whose
/// inward direction is given by `sign` (+1: inward is to the left of the ray, for the right
/// side of the funnel; -1: inward is to the right, for the left side).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rel {
    /// Strictly inward of the ray, or on it nearer to the apex than `v`.
    Inside,
    /// On the ray at or beyond `v`, or strictly outward of it.
    Outside,
    /// On the line of the ray, on the other side of the apex.
    Behind,
}

fn rel(apex: P, v: P, p: P, sign: f64) -> Rel {
    let c = sign * cross(apex, v, p);
    if c > 0.0 {
        return Rel::Inside;
    }
    if c < 0.0 {
        return Rel::Outside;
    }
    let (dv, dp) = (sub(v, apex), sub(p, apex));
    if dot(dv, dp) <= 0.0 {
        Rel::Behind
    } else if dot(dp, dp) < dot(dv, dv) {
        Rel::Inside
    } else {
        Rel::Outside
    }
}

/// The shortest polyline from `start` to `goal` through `portals` (each `(left, right)`),
/// start and goal included (once when they coincide). Grid units.
pub(crate) fn string_pull(start: P, goal: P, portals: &[(P, P)]) -> Vec<P> {
    let mut ports: Vec<(P, P)> = portals.to_vec();
    ports.push((goal, goal));
    let mut path = vec![start];
    let (mut apex, mut left, mut right) = (start, start, start);
    let (mut li, mut ri) = (0usize, 0usize);
    let mut i = 0;
    while i < ports.len() {
        let (l, r) = ports[i];
        // Right side: inward is to the left of the right ray.
        if r != apex && (right == apex || rel(apex, right, r, 1.0) == Rel::Inside) {
            if left == apex || rel(apex, left, r, -1.0) != Rel::Outside {
                right = r;
                ri = i;
            } else {
                // `r` reaches over the left ray: bend at its vertex.
                apex = left;
                path.push(apex);
                (left, right, ri) = (apex, apex, li);
                i = li + 1;
                continue;
            }
        }
        // Left side, mirrored.
        if l != apex && (left == apex || rel(apex, left, l, -1.0) == Rel::Inside) {
            if right == apex || rel(apex, right, l, 1.0) != Rel::Outside {
                left = l;
                li = i;
            } else {
                apex = right;
                path.push(apex);
                (left, right, li) = (apex, apex, ri);
                i = ri + 1;
                continue;
            }
        }
        i += 1;
    }
    if path.last() != Some(&goal) {
        path.push(goal);
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    fn length(p: &[P]) -> f64 {
        p.windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }

    #[test]
    fn an_open_corridor_gives_the_straight_line() {
        // Walking north through three horizontal portals of width 4.
        let ports = [
            ([-2.0, 1.0], [2.0, 1.0]),
            ([-2.0, 2.0], [2.0, 2.0]),
            ([-2.0, 3.0], [2.0, 3.0]),
        ];
        let p = string_pull([0.0, 0.0], [1.0, 4.0], &ports);
        assert_eq!(p, vec![[0.0, 0.0], [1.0, 4.0]]);
    }

    #[test]
    fn the_path_bends_at_the_corner_it_wraps_around() {
        // Walking north then east around the corner (1, 1): portals fan around it.
        let ports = [
            ([0.0, 1.0], [1.0, 1.0]),
            ([0.0, 2.0], [1.0, 1.0]),
            ([1.0, 2.0], [1.0, 1.0]),
            ([2.0, 2.0], [1.0, 1.0]),
        ];
        let p = string_pull([0.5, 0.0], [2.5, 1.5], &ports);
        assert_eq!(p, vec![[0.5, 0.0], [1.0, 1.0], [2.5, 1.5]]);
        assert!((length(&p) - (0.5f64.hypot(1.0) + 1.5f64.hypot(0.5))).abs() < 1e-12);
    }

    #[test]
    fn a_corner_touched_on_the_straight_line_is_kept_as_a_vertex() {
        // The straight line (0,0) -> (2,2) touches the right endpoint (1, 1).
        let ports = [([0.0, 1.0], [1.0, 1.0]), ([1.0, 2.0], [1.0, 1.0])];
        let p = string_pull([0.0, 0.0], [2.0, 2.0], &ports);
        assert_eq!(p, vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]);
    }

    #[test]
    fn a_start_on_the_first_portal_and_coincident_ends_are_handled() {
        let ports = [([-1.0, 0.0], [1.0, 0.0]), ([-1.0, 0.0], [0.0, 1.0])];
        let p = string_pull([0.0, 0.0], [-0.5, 0.8], &ports);
        assert_eq!(p, vec![[0.0, 0.0], [-0.5, 0.8]]);
        assert_eq!(string_pull([0.3, 0.3], [0.3, 0.3], &[]), vec![[0.3, 0.3]]);
    }
}
