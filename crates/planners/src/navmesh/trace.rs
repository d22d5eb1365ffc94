//! Tracing a set of raster cells into boundary rings (dissertation Sec. 4.2.2.1: the GO/NO-GO
//! map is turned into polygons before the navigation mesh is triangulated).
//!
//! # Algorithm
//!
//! Every cell of the set `S` contributes the sides of its square that face a cell outside `S`
//! (cells off the map are outside). Each side is directed counter-clockwise around its cell,
//! so `S` lies on the left of every directed side. Every grid vertex then has as many
//! incoming as outgoing sides (0, 1 or 2); two occur only at a *pinch*, where two cells of `S`
//! touch at a corner and the other two cells around the vertex are outside `S`. Walking from
//! side to side until the walk returns to its first side gives one closed ring. At a pinch
//! the walk turns left, i.e. it keeps hugging the cell it came along: cells that touch only at
//! a corner end up on separate rings (or on two separate visits of one ring), and no ring
//! crosses itself or another ring; rings may only *touch* at pinch vertices. Finally every
//! vertex at which the ring goes straight on is dropped, leaving only the corners.
//!
//! Orientation: with `S` on the left, the outer boundary of a component of `S` runs
//! counter-clockwise and the boundary of each hole (a pocket of non-`S` cells inside the
//! component) runs clockwise.
//!
//! Coordinates are grid units (integers: cell `(c, r)` spans `[c, c + 1] x [r, r + 1]`).

use crate::gomap::GoMap;

/// Unit steps of the four directions: east, north, west, south (counter-clockwise order, so
/// `(d + 1) % 4` is a left turn and `(d + 3) % 4` a right turn).
const STEP: [[i64; 2]; 4] = [[1, 0], [0, 1], [-1, 0], [0, -1]];

/// Closed rings (first vertex not repeated at the end) of grid-vertex corners bounding the set
/// of cells `(col, row)` of an `ncols x nrows` raster for which `inside` holds, `S` on the
/// left of every ring. Deterministic: rings start at their lowest (row-major) unused side.
pub(crate) fn trace_rings(
    ncols: usize,
    nrows: usize,
    inside: impl Fn(i64, i64) -> bool,
) -> Vec<Vec<[i64; 2]>> {
    let w = ncols as i64 + 1;
    let vid = |x: i64, y: i64| (y * w + x) as usize;
    // Bit d of out[v]: a directed boundary side leaves vertex v in direction d.
    let mut out = vec![0u8; (ncols + 1) * (nrows + 1)];
    for r in 0..nrows as i64 {
        for c in 0..ncols as i64 {
            if !inside(c, r) {
                continue;
            }
            // Counter-clockwise around the cell: bottom east, right north, top west, left south.
            if !inside(c, r - 1) {
                out[vid(c, r)] |= 1 << 0;
            }
            if !inside(c + 1, r) {
                out[vid(c + 1, r)] |= 1 << 1;
            }
            if !inside(c, r + 1) {
                out[vid(c + 1, r + 1)] |= 1 << 2;
            }
            if !inside(c - 1, r) {
                out[vid(c, r + 1)] |= 1 << 3;
            }
        }
    }
    let mut rings = Vec::new();
    for v0 in 0..out.len() {
        while out[v0] != 0 {
            let d0 = out[v0].trailing_zeros() as usize;
            let start = [(v0 as i64) % w, (v0 as i64) / w];
            rings.push(walk(&mut out, w, start, d0));
        }
    }
    rings
}

/// Follows the sides from `start` (leaving in direction `d0`) back to that first side,
/// consuming them; returns the ring's corners.
fn walk(out: &mut [u8], w: i64, start: [i64; 2], d0: usize) -> Vec<[i64; 2]> {
    let vid = |p: [i64; 2]| (p[1] * w + p[0]) as usize;
    // Directions of the unit sides, in order.
    let mut dirs = Vec::new();
    let mut verts = Vec::new();
    let (mut cur, mut d) = (start, d0);
    loop {
        verts.push(cur);
        dirs.push(d);
        out[vid(cur)] &= !(1u8 << d);
        cur = [cur[0] + STEP[d][0], cur[1] + STEP[d][1]];
        let mut avail = out[vid(cur)];
        if cur == start {
            avail |= 1 << d0;
        }
        // Left turn first (the pinch rule), then straight on, then right; never back.
        let Some(next) = [(d + 1) % 4, d, (d + 3) % 4]
            .into_iter()
            .find(|&e| avail & (1 << e) != 0)
        else {
            // Cannot happen (every vertex has as many sides in as out); close the ring.
            break;
        };
        if cur == start && next == d0 {
            break;
        }
        d = next;
    }
    // Keep the vertices where the direction changes.
    let n = verts.len();
    (0..n)
        .filter(|&i| dirs[(i + n - 1) % n] != dirs[i])
        .map(|i| verts[i])
        .collect()
}

/// Boundary rings of the NO-GO part of `map` in world coordinates: one ring per boundary of
/// each 4-connected component of NO-GO cells (NODATA cells are NO-GO), clipped to the map
/// (a component that touches the map's edge has ring sides along that edge). Vertices are
/// cell corners, only where the boundary turns; the first vertex is not repeated at the end.
/// Outer boundaries run counter-clockwise, boundaries of GO pockets inside a NO-GO component
/// clockwise. Two NO-GO cells that touch only at a corner lie on separate rings, which share
/// that corner; no ring crosses itself. For figures (dissertation Fig. 4.10).
pub fn no_go_polygons(map: &GoMap) -> Vec<Vec<[f64; 2]>> {
    let (nc, nr) = (map.ncols() as i64, map.nrows() as i64);
    let no_go = |c: i64, r: i64| c >= 0 && r >= 0 && c < nc && r < nr && !map.is_go(c, r);
    trace_rings(map.ncols(), map.nrows(), no_go)
        .into_iter()
        .map(|ring| {
            ring.into_iter()
                .map(|q| map.from_grid_units([q[0] as f64, q[1] as f64]))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rings_of(rows: &[&str]) -> Vec<Vec<[i64; 2]>> {
        // Rows given north first; '#' is in the set.
        let nr = rows.len();
        let nc = rows[0].len();
        let cell = |c: i64, r: i64| {
            c >= 0
                && r >= 0
                && (c as usize) < nc
                && (r as usize) < nr
                && rows[nr - 1 - r as usize].as_bytes()[c as usize] == b'#'
        };
        trace_rings(nc, nr, cell)
    }

    fn signed_area(ring: &[[i64; 2]]) -> i64 {
        let n = ring.len();
        (0..n)
            .map(|i| {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum()
    }

    #[test]
    fn a_block_is_one_counter_clockwise_ring_of_its_four_corners() {
        let rings = rings_of(&["....", ".##.", ".##.", "...."]);
        assert_eq!(rings, vec![vec![[1, 1], [3, 1], [3, 3], [1, 3]]]);
        assert_eq!(signed_area(&rings[0]), 2 * 4);
    }

    #[test]
    fn cells_touching_at_a_corner_give_two_rings_sharing_the_pinch_vertex() {
        let rings = rings_of(&["...", ".#.", "#.."]);
        assert_eq!(rings.len(), 2);
        assert_eq!(rings[0], vec![[0, 0], [1, 0], [1, 1], [0, 1]]);
        assert_eq!(rings[1], vec![[1, 1], [2, 1], [2, 2], [1, 2]]);
    }

    #[test]
    fn a_ring_of_cells_has_a_clockwise_hole_and_an_l_shape_keeps_six_corners() {
        let rings = rings_of(&["###", "#.#", "###"]);
        assert_eq!(rings.len(), 2);
        assert_eq!(signed_area(&rings[0]), 2 * 9);
        assert_eq!(signed_area(&rings[1]), -2);
        assert_eq!(rings[1].len(), 4);
        let l = rings_of(&["#..", "#..", "###"]);
        assert_eq!(
            l,
            vec![vec![[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]]]
        );
    }

    #[test]
    fn a_shape_touching_itself_at_a_corner_visits_the_pinch_twice_without_crossing() {
        // One component whose cells (1, 0) and (2, 1) touch at grid vertex (2, 1) around the
        // pocket (1, 1). The pocket is not a hole: it reaches the outside through the pinch
        // (NO-GO cells touching at a corner are not joined). One ring of 7 cells' area that
        // passes the pinch twice: in from the south then out to the east (around cell (2, 1)),
        // and in from the north then out to the west (around cell (1, 0)).
        let rings = rings_of(&["###", "#.#", "##."]);
        assert_eq!(rings.len(), 1);
        let r = &rings[0];
        assert_eq!(signed_area(r), 2 * 7);
        let at: Vec<usize> = (0..r.len()).filter(|&i| r[i] == [2, 1]).collect();
        assert_eq!(at.len(), 2, "{r:?}");
        for &i in &at {
            let (prev, next) = (r[(i + r.len() - 1) % r.len()], r[(i + 1) % r.len()]);
            let (din, dout) = ([2 - prev[0], 1 - prev[1]], [next[0] - 2, next[1] - 1]);
            // Each visit turns left (cross product of the directions positive).
            assert!(din[0] * dout[1] - din[1] * dout[0] > 0, "{r:?}");
        }
        // Two L-shaped components touching at two pinches: two rings of six corners.
        let two = rings_of(&[".##", "#.#", "##."]);
        assert_eq!(two.len(), 2);
        assert!(two.iter().all(|r| r.len() == 6 && signed_area(r) == 2 * 3));
    }
}
