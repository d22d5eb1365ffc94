//! Shortcutting a planned path (a common post-processing of sampling-based plans, beyond
//! the dissertation): from each kept vertex, jump to the farthest later vertex whose
//! straight segment is free and accepted by the constraint, driven from the kept prefix's
//! state. The result is never longer than the input, keeps its endpoints, has at most as
//! many bends, and every prefix of it satisfies the constraint (it is driven edge by edge as
//! a tree would be).

use super::{EdgeConstraint, Workspace};

/// The shortcut path and the state at its end (`None` when even the input path is refused,
/// which cannot happen for a path the planner returned with this constraint).
pub fn shortcut<W, C>(ws: &W, c: &C, path: &[[f64; 2]]) -> (Vec<[f64; 2]>, Option<C::State>)
where
    W: Workspace + ?Sized,
    C: EdgeConstraint + ?Sized,
{
    let Some(&first) = path.first() else {
        return (Vec::new(), None);
    };
    let mut out = vec![first];
    let mut state = c.root(first);
    let mut i = 0;
    while i + 1 < path.len() {
        let mut next = None;
        // The farthest vertex reachable in one accepted segment (the next one always is,
        // for a path that satisfied the constraint edge by edge from the same prefix state;
        // if even it is refused the input is kept from here on).
        for j in (i + 1..path.len()).rev() {
            if !ws.segment_free(path[i], path[j]) {
                continue;
            }
            if let Some(s) = c.extend(&state, path[i], path[j]) {
                next = Some((j, s));
                break;
            }
        }
        let Some((j, s)) = next else {
            out.extend_from_slice(&path[i + 1..]);
            return (out, None);
        };
        out.push(path[j]);
        state = s;
        i = j;
    }
    (out, Some(state))
}
