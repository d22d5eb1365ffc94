//! The exact shortest path among disc obstacles in a rectangle, independent of the RRT* code,
//! for tests and benchmarks.
//!
//! A shortest path among disjoint discs consists of straight pieces tangent to the discs (or
//! ending at the start or goal) and arcs along the discs' circles. So the *tangent visibility
//! graph* contains it: its nodes are the start, the goal and the tangent points (of the two
//! tangents from the start and from the goal to each disc, and of the four common tangents of
//! every pair of discs), its edges the free tangent segments (and the straight start-goal
//! segment) and, on each disc, the arcs between consecutive tangent points (length
//! `r * angle`). Dijkstra on it gives the optimum.
//!
//! Assumptions, checked: the discs are pairwise disjoint (neither overlapping nor touching;
//! then no arc can enter another disc) and lie inside the bounds (then no tangent segment or
//! arc leaves the rectangle, which is convex).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

use super::workspace::{Disc, Obstacles, Workspace};
use crate::error::{PlanError, Result};

/// Largest angle between two points of an arc in [`OraclePath::polyline`] (0.5 degree).
pub const ARC_STEP: f64 = std::f64::consts::PI / 360.0;

/// An exact shortest path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OraclePath {
    /// Its length.
    pub length: f64,
    /// Its points from the start to the goal, arcs sampled every [`ARC_STEP`] at most (the
    /// chords of an arc cut into its disc by at most `r (1 - cos(ARC_STEP / 2))`, about
    /// `1e-5 r`: the polyline is for plotting; `length` is the exact arc length).
    pub polyline: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy)]
enum Piece {
    Line,
    /// Along disc `disc` from angle `from`, sweeping `sweep` (signed, radians).
    Arc {
        disc: usize,
        from: f64,
        sweep: f64,
    },
}

struct Graph {
    pts: Vec<[f64; 2]>,
    adj: Vec<Vec<(usize, f64, Piece)>>,
    /// Per disc: (angle in [0, 2 pi), node) of its tangent points.
    on_disc: Vec<Vec<(f64, usize)>>,
}

impl Graph {
    fn node(&mut self, p: [f64; 2]) -> usize {
        self.pts.push(p);
        self.adj.push(Vec::new());
        self.pts.len() - 1
    }

    fn tangent_point(&mut self, disc: usize, d: &Disc, angle: f64) -> usize {
        let id = self.node([d.c[0] + d.r * angle.cos(), d.c[1] + d.r * angle.sin()]);
        self.on_disc[disc].push((angle.rem_euclid(TAU), id));
        id
    }

    fn edge(&mut self, a: usize, b: usize, len: f64, piece: Piece) {
        self.adj[a].push((b, len, piece));
        let back = match piece {
            Piece::Line => Piece::Line,
            Piece::Arc { disc, from, sweep } => Piece::Arc {
                disc,
                from: from + sweep,
                sweep: -sweep,
            },
        };
        self.adj[b].push((a, len, back));
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// True when no disc's interior meets the segment `a -> b`, with a relative tolerance of 1e-9
/// on the radius (tangent segments touch their own discs).
fn line_free(discs: &[Disc], a: [f64; 2], b: [f64; 2]) -> bool {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    discs.iter().all(|k| {
        let w = [k.c[0] - a[0], k.c[1] - a[1]];
        let t = if len2 > 0.0 {
            ((w[0] * d[0] + w[1] * d[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + t * d[0], a[1] + t * d[1]];
        dist(q, k.c) >= k.r * (1.0 - 1e-9)
    })
}

fn check(bounds: [f64; 4], discs: &[Disc], start: [f64; 2], goal: [f64; 2]) -> Result<()> {
    let [x0, y0, x1, y1] = bounds;
    if !bounds.iter().all(|v| v.is_finite()) || !(x0 < x1) || !(y0 < y1) {
        return Err(PlanError::InvalidOption(format!(
            "oracle bounds [{x0}, {y0}, {x1}, {y1}] are not a finite rectangle"
        )));
    }
    for (i, d) in discs.iter().enumerate() {
        let ok = d.r > 0.0
            && d.r.is_finite()
            && d.c[0] - d.r >= x0
            && d.c[0] + d.r <= x1
            && d.c[1] - d.r >= y0
            && d.c[1] + d.r <= y1;
        if !ok {
            return Err(PlanError::InvalidOption(format!(
                "oracle: disc {} (counted from 1, centre ({}, {}), radius {}) must have a \
                 radius > 0 and lie inside the bounds",
                i + 1,
                d.c[0],
                d.c[1],
                d.r
            )));
        }
        for (j, e) in discs.iter().enumerate().skip(i + 1) {
            if dist(d.c, e.c) <= d.r + e.r {
                return Err(PlanError::InvalidOption(format!(
                    "oracle: discs {} and {} (counted from 1) overlap or touch; the exact \
                     shortest path here assumes disjoint discs",
                    i + 1,
                    j + 1
                )));
            }
        }
    }
    for (which, p) in [("start", start), ("goal", goal)] {
        let inside = p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1;
        let problem = if !inside {
            Some(format!("({}, {}) lies outside the bounds", p[0], p[1]))
        } else {
            discs
                .iter()
                .position(|d| dist(p, d.c) < d.r)
                .map(|i| format!("({}, {}) lies inside disc {}", p[0], p[1], i + 1))
        };
        if let Some(detail) = problem {
            return Err(PlanError::BadEndpoint {
                which: which.into(),
                detail,
            });
        }
    }
    Ok(())
}

/// The tangent visibility graph; node 0 is the start, node 1 the goal.
fn build(discs: &[Disc], start: [f64; 2], goal: [f64; 2]) -> Graph {
    let mut g = Graph {
        pts: Vec::new(),
        adj: Vec::new(),
        on_disc: vec![Vec::new(); discs.len()],
    };
    let (s, t) = (g.node(start), g.node(goal));
    if line_free(discs, start, goal) {
        g.edge(s, t, dist(start, goal), Piece::Line);
    }
    // Tangents from the start and the goal.
    for (end, p) in [(s, start), (t, goal)] {
        for (k, d) in discs.iter().enumerate() {
            let dc = dist(p, d.c);
            let phi = (p[1] - d.c[1]).atan2(p[0] - d.c[0]);
            let alpha = (d.r / dc).min(1.0).acos();
            for a in [phi + alpha, phi - alpha] {
                let q = [d.c[0] + d.r * a.cos(), d.c[1] + d.r * a.sin()];
                if line_free(discs, p, q) {
                    let id = g.tangent_point(k, d, a);
                    g.edge(end, id, dist(p, q), Piece::Line);
                }
            }
        }
    }
    // The four common tangents of each pair: outer (same normal n on both discs,
    // n . (cj - ci) = ri - rj) and inner (opposite normals, n . (cj - ci) = ri + rj).
    for (i, di) in discs.iter().enumerate() {
        for (j, dj) in discs.iter().enumerate().skip(i + 1) {
            let dc = dist(di.c, dj.c);
            let phi = (dj.c[1] - di.c[1]).atan2(dj.c[0] - di.c[0]);
            let outer = ((di.r - dj.r) / dc).acos();
            let inner = ((di.r + dj.r) / dc).acos();
            for (a, flip) in [
                (phi + outer, false),
                (phi - outer, false),
                (phi + inner, true),
                (phi - inner, true),
            ] {
                let aj = if flip { a + std::f64::consts::PI } else { a };
                let p = [di.c[0] + di.r * a.cos(), di.c[1] + di.r * a.sin()];
                let q = [dj.c[0] + dj.r * aj.cos(), dj.c[1] + dj.r * aj.sin()];
                if line_free(discs, p, q) {
                    let (u, v) = (g.tangent_point(i, di, a), g.tangent_point(j, dj, aj));
                    g.edge(u, v, dist(p, q), Piece::Line);
                }
            }
        }
    }
    // Arcs between consecutive tangent points of each disc.
    for (k, d) in discs.iter().enumerate() {
        let mut pts = std::mem::take(&mut g.on_disc[k]);
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if pts.len() >= 2 {
            for w in 0..pts.len() {
                let (a, ia) = pts[w];
                let (b, ib) = pts[(w + 1) % pts.len()];
                let sweep = if w + 1 == pts.len() {
                    b + TAU - a
                } else {
                    b - a
                };
                g.edge(
                    ia,
                    ib,
                    d.r * sweep,
                    Piece::Arc {
                        disc: k,
                        from: a,
                        sweep,
                    },
                );
            }
        }
    }
    g
}

#[derive(PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The exact shortest path from `start` to `goal` among pairwise disjoint `discs` lying in
/// `bounds` (`[xmin, ymin, xmax, ymax]`). Touching a disc is allowed. Errors for overlapping
/// or touching discs, discs not inside the bounds, a start or goal outside the bounds or
/// inside a disc, and (`NoPath`) when the discs cut the goal off.
pub fn shortest_path_among_discs(
    bounds: [f64; 4],
    discs: &[Disc],
    start: [f64; 2],
    goal: [f64; 2],
) -> Result<OraclePath> {
    check(bounds, discs, start, goal)?;
    let g = build(discs, start, goal);
    let n = g.pts.len();
    let mut best = vec![f64::INFINITY; n];
    let mut prev: Vec<Option<(usize, Piece)>> = vec![None; n];
    let mut heap = BinaryHeap::new();
    best[0] = 0.0;
    heap.push(Entry(0.0, 0));
    while let Some(Entry(c, u)) = heap.pop() {
        if c > best[u] {
            continue;
        }
        if u == 1 {
            break;
        }
        for &(v, len, piece) in &g.adj[u] {
            let nc = c + len;
            if nc < best[v] {
                best[v] = nc;
                prev[v] = Some((u, piece));
                heap.push(Entry(nc, v));
            }
        }
    }
    if !best[1].is_finite() {
        return Err(PlanError::NoPath {
            from: format!("start ({}, {})", start[0], start[1]),
            to: format!("goal ({}, {})", goal[0], goal[1]),
            detail: "the discs cut the goal off from the start".into(),
        });
    }
    // Walk back, then sample the arcs going forwards.
    let mut steps = Vec::new();
    let mut u = 1;
    while let Some((p, piece)) = prev[u] {
        steps.push((u, piece));
        u = p;
    }
    steps.reverse();
    let mut polyline = vec![start];
    for (v, piece) in steps {
        if let Piece::Arc { disc, from, sweep } = piece {
            let d = discs[disc];
            let k = (sweep.abs() / ARC_STEP).ceil().max(1.0) as usize;
            for i in 1..k {
                let a = from + sweep * i as f64 / k as f64;
                polyline.push([d.c[0] + d.r * a.cos(), d.c[1] + d.r * a.sin()]);
            }
        }
        polyline.push(g.pts[v]);
    }
    Ok(OraclePath {
        length: best[1],
        polyline,
    })
}

/// [`shortest_path_among_discs`] for an [`Obstacles`] workspace without polygons.
pub fn shortest_path(ws: &Obstacles, start: [f64; 2], goal: [f64; 2]) -> Result<OraclePath> {
    if !ws.polygons().is_empty() {
        return Err(PlanError::InvalidOption(format!(
            "the exact oracle handles disc obstacles only; this workspace has {} polygons",
            ws.polygons().len()
        )));
    }
    shortest_path_among_discs(ws.bounds(), ws.discs(), start, goal)
}
