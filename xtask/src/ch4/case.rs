//! The planning case on the study's GO/NO-GO maps ([`crate::synth::CH4_CASE`]): whether its
//! endpoints are GO, how much NO-GO the straight S-T segment meets, whether GO cells connect
//! the endpoints, with and without the new obstacle, and whether the obstacle lies on the
//! S-T shortest grid path. These check the layout; the planning itself is `planners'`.
//!
//! *Moves.* Side-adjacent GO cells connect; a diagonal step needs both cells beside it GO
//! (no squeezing between two NO-GO cells that touch at a corner), so a pass counts only if
//! a vehicle of one cell's width can drive through it.

use reliability::smr::GO;
use serde::Serialize;
use terrain_field::Grid;

use crate::synth::Ch4Case;

/// The planning case checked on one GO/NO-GO map.
#[derive(Debug, Clone, Serialize)]
pub struct CaseCheck {
    /// The map's reliability target.
    pub r_t: f64,
    /// Share of the map's cells that are GO.
    pub go_share: f64,
    /// Endpoints (S, T, starts, goals) that are not GO (world coordinates).
    pub endpoints_not_go: Vec<[f64; 2]>,
    /// Cells the straight S-T segment passes through.
    pub straight_line_cells: usize,
    /// Of those, the NO-GO ones.
    pub straight_line_no_go_cells: usize,
    /// Whether side-adjacent GO cells connect S and T.
    pub start_goal_connected: bool,
    /// The same with the new obstacle's cells closed.
    pub start_goal_connected_with_obstacle: bool,
    /// GO cells the new obstacle closes.
    pub obstacle_closes_go_cells: usize,
    /// Length (m) of the shortest S-T path over GO cells (8 moves, no corner cutting,
    /// centre to centre); `None` if there is none.
    pub grid_path_length: Option<f64>,
    /// The same with the new obstacle's cells closed.
    pub grid_path_length_with_obstacle: Option<f64>,
    /// Whether that shortest path (without the obstacle) crosses the obstacle: the obstacle
    /// cuts it and the vehicle must re-plan.
    pub obstacle_cuts_shortest_path: bool,
    /// `[i][j]`: whether GO cells connect start `i` and goal `j` of the multi-vehicle case.
    pub multi_connected: [[bool; 3]; 3],
    /// The same with the new obstacle's cells closed.
    pub multi_connected_with_obstacle: [[bool; 3]; 3],
}

impl CaseCheck {
    /// Whether the map is the planning problem the layout is made for: every endpoint GO,
    /// the straight S-T segment through NO-GO, S-T and every start-goal pair connected with
    /// and without the obstacle, and the obstacle on the S-T shortest path.
    pub fn is_planning_problem(&self) -> bool {
        let all = |m: &[[bool; 3]; 3]| m.iter().flatten().all(|c| *c);
        self.endpoints_not_go.is_empty()
            && self.straight_line_no_go_cells > 0
            && self.start_goal_connected
            && self.start_goal_connected_with_obstacle
            && self.obstacle_cuts_shortest_path
            && all(&self.multi_connected)
            && all(&self.multi_connected_with_obstacle)
    }
}

/// The cell of world point `p`, if on the map.
fn cell_of(go: &Grid<u8>, p: [f64; 2]) -> Option<usize> {
    go.world_to_cell(p[0], p[1]).map(|(c, r)| go.index(c, r))
}

/// The cells (indices) the segment `a`-`b` passes through, in order, sampled every 1/32 of
/// a cell.
pub fn segment_cells(go: &Grid<u8>, a: [f64; 2], b: [f64; 2]) -> Vec<usize> {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]) / go.cellsize();
    let steps = (32.0 * len).ceil().max(1.0) as usize;
    let mut cells: Vec<usize> = Vec::new();
    for k in 0..=steps {
        let f = k as f64 / steps as f64;
        let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        if let Some(i) = cell_of(go, p) {
            if cells.last() != Some(&i) {
                cells.push(i);
            }
        }
    }
    cells
}

/// Labels of the side-adjacent (4-connected) components of the `open` cells (`u32::MAX`
/// where closed).
fn components(open: &[bool], ncols: usize) -> Vec<u32> {
    let mut label = vec![u32::MAX; open.len()];
    let mut next = 0;
    let mut stack = Vec::new();
    for s in 0..open.len() {
        if !open[s] || label[s] != u32::MAX {
            continue;
        }
        label[s] = next;
        stack.push(s);
        while let Some(i) = stack.pop() {
            let (c, r) = (i % ncols, i / ncols);
            let mut nb = Vec::with_capacity(4);
            if c > 0 {
                nb.push(i - 1);
            }
            if c + 1 < ncols {
                nb.push(i + 1);
            }
            if r > 0 {
                nb.push(i - ncols);
            }
            if i + ncols < open.len() {
                nb.push(i + ncols);
            }
            for j in nb {
                if open[j] && label[j] == u32::MAX {
                    label[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    label
}

/// The shortest path over the `open` cells of a grid of `ncols` columns from cell `a` to cell
/// `b` (moves of the module docs, lengths in cells): its length and cells.
pub fn shortest_path(open: &[bool], ncols: usize, a: usize, b: usize) -> Option<(f64, Vec<usize>)> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let nrows = open.len() / ncols.max(1);
    if !open.get(a).copied().unwrap_or(false) || !open.get(b).copied().unwrap_or(false) {
        return None;
    }
    let at = |c: i64, r: i64| {
        ((0..ncols as i64).contains(&c) && (0..nrows as i64).contains(&r))
            .then(|| r as usize * ncols + c as usize)
            .filter(|&i| open[i])
    };
    let mut dist = vec![f64::INFINITY; open.len()];
    let mut prev = vec![usize::MAX; open.len()];
    let mut heap = BinaryHeap::new();
    dist[a] = 0.0;
    // Distances are sums of 1 and sqrt 2: their bits order them as the values do.
    heap.push(Reverse((0u64, a)));
    while let Some(Reverse((bits, i))) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > dist[i] {
            continue;
        }
        if i == b {
            break;
        }
        let (c, r) = ((i % ncols) as i64, (i / ncols) as i64);
        for (dc, dr) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let Some(j) = at(c + dc, r + dr) else {
                continue;
            };
            let diagonal = dc != 0 && dr != 0;
            if diagonal && (at(c + dc, r).is_none() || at(c, r + dr).is_none()) {
                continue;
            }
            let nd = d + if diagonal {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            if nd < dist[j] {
                dist[j] = nd;
                prev[j] = i;
                heap.push(Reverse((nd.to_bits(), j)));
            }
        }
    }
    if !dist[b].is_finite() {
        return None;
    }
    let mut path = vec![b];
    while let Some(&k) = path.last().filter(|&&k| k != a) {
        path.push(prev[k]);
    }
    path.reverse();
    Some((dist[b], path))
}

/// Whether `a` and `b` lie in one component of `labels`.
fn joined(go: &Grid<u8>, labels: &[u32], a: [f64; 2], b: [f64; 2]) -> bool {
    match (cell_of(go, a), cell_of(go, b)) {
        (Some(i), Some(j)) => labels[i] != u32::MAX && labels[i] == labels[j],
        _ => false,
    }
}

/// Checks `case` on the GO/NO-GO map `go` of target `r_t`.
pub fn check_case(go: &Grid<u8>, case: &Ch4Case, r_t: f64) -> CaseCheck {
    let open: Vec<bool> = go.data().iter().map(|v| *v == GO).collect();
    let mut blocked = open.clone();
    let mut closes = 0;
    for (c, r, _) in go.iter_cells() {
        let i = go.index(c, r);
        if case.new_obstacle.contains(go.cell_center(c, r)) {
            closes += usize::from(open[i]);
            blocked[i] = false;
        }
    }
    let (free, shut) = (
        components(&open, go.ncols()),
        components(&blocked, go.ncols()),
    );
    let line = segment_cells(go, case.start, case.goal);
    let ends = (cell_of(go, case.start), cell_of(go, case.goal));
    let path = |open: &[bool]| match ends {
        (Some(a), Some(b)) => shortest_path(open, go.ncols(), a, b),
        _ => None,
    };
    let (free_path, shut_path) = (path(&open), path(&blocked));
    let cuts = free_path.as_ref().is_some_and(|(_, cells)| {
        cells.iter().any(|&i| {
            case.new_obstacle
                .contains(go.cell_center(i % go.ncols(), i / go.ncols()))
        })
    });
    let multi = |labels: &[u32]| {
        let mut m = [[false; 3]; 3];
        for (i, a) in case.starts.iter().enumerate() {
            for (j, b) in case.goals.iter().enumerate() {
                m[i][j] = joined(go, labels, *a, *b);
            }
        }
        m
    };
    CaseCheck {
        r_t,
        go_share: open.iter().filter(|o| **o).count() as f64 / open.len().max(1) as f64,
        endpoints_not_go: case
            .endpoints()
            .into_iter()
            .filter(|p| cell_of(go, *p).is_none_or(|i| !open[i]))
            .collect(),
        straight_line_cells: line.len(),
        straight_line_no_go_cells: line.iter().filter(|i| !open[**i]).count(),
        start_goal_connected: joined(go, &free, case.start, case.goal),
        start_goal_connected_with_obstacle: joined(go, &shut, case.start, case.goal),
        obstacle_closes_go_cells: closes,
        grid_path_length: free_path.map(|(l, _)| l * go.cellsize()),
        grid_path_length_with_obstacle: shut_path.map(|(l, _)| l * go.cellsize()),
        obstacle_cuts_shortest_path: cuts,
        multi_connected: multi(&free),
        multi_connected_with_obstacle: multi(&shut),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{CH4_CASE, Rect};
    use reliability::smr::NO_GO;
    use terrain_field::GeoRef;

    /// A 60 x 60 map, GO but for a wall of cells with `col + row` in `[58, 62)` (59 + 60 +
    /// 59 + 58 cells) with a gap at columns `[10, 14)`, far from the case's obstacle.
    fn walled(gap: bool) -> Grid<u8> {
        Grid::from_fn(60, 60, GeoRef::with_cellsize(1.0), |c, r| {
            let on_wall = (58..62).contains(&(c + r));
            if on_wall && !(gap && (10..14).contains(&c)) {
                NO_GO
            } else {
                GO
            }
        })
        .expect("grid")
    }

    #[test]
    fn a_wall_with_a_gap_is_crossed_and_passable_until_the_obstacle_closes_the_gap() {
        let go = walled(true);
        let chk = check_case(&go, &CH4_CASE, 0.9);
        assert!(chk.endpoints_not_go.is_empty());
        // The diagonal cells (29, 29) and (30, 30) are on the wall.
        assert_eq!(chk.straight_line_no_go_cells, 2, "{chk:?}");
        assert!(chk.start_goal_connected && chk.start_goal_connected_with_obstacle);
        // The case's obstacle is far from the gap: not on the shortest path.
        assert!(!chk.obstacle_cuts_shortest_path && !chk.is_planning_problem());
        assert_eq!(chk.grid_path_length, chk.grid_path_length_with_obstacle);
        // An obstacle over the gap cuts every pair.
        let case = Ch4Case {
            new_obstacle: Rect {
                xmin: 8.0,
                ymin: 42.0,
                xmax: 16.0,
                ymax: 52.0,
            },
            ..CH4_CASE
        };
        let chk = check_case(&go, &case, 0.9);
        assert!(chk.start_goal_connected && !chk.start_goal_connected_with_obstacle);
        assert!(chk.obstacle_cuts_shortest_path);
        assert_eq!(chk.grid_path_length_with_obstacle, None);
        assert!(
            chk.multi_connected_with_obstacle
                .iter()
                .flatten()
                .all(|c| !c)
        );
        assert!(!chk.is_planning_problem());
        let closed = check_case(&walled(false), &CH4_CASE, 0.9);
        assert!(!closed.start_goal_connected);
        assert_eq!(closed.go_share, 1.0 - 236.0 / 3600.0);
    }

    #[test]
    fn segment_cells_follow_the_diagonal() {
        let go = walled(true);
        let cells = segment_cells(&go, [0.5, 0.5], [59.5, 59.5]);
        assert_eq!(cells.first(), Some(&0));
        assert_eq!(cells.last(), Some(&(60 * 60 - 1)));
        assert!(cells.len() >= 60);
    }

    #[test]
    fn shortest_paths_take_diagonals_but_do_not_cut_corners() {
        // 3 x 3, open but for the centre: from corner to corner every diagonal step would
        // cut a corner of the centre, so the path is four side steps.
        let mut open = vec![true; 9];
        open[4] = false;
        let (len, path) = shortest_path(&open, 3, 0, 8).expect("path");
        assert_eq!(len, 4.0);
        assert_eq!(
            (path.first(), path.last(), path.len()),
            (Some(&0), Some(&8), 5)
        );
        // Fully open: two diagonal steps.
        let (len, _) = shortest_path(&[true; 9], 3, 0, 8).expect("path");
        assert!((len - 2.0 * std::f64::consts::SQRT_2).abs() < 1e-12);
        // Two NO-GO cells touching at a corner close the diagonal between the others.
        let open = [true, false, false, true];
        assert!(shortest_path(&open, 2, 0, 3).is_none());
    }
}
