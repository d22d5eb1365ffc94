//! `cargo xtask bench physarum`: the Physarum solver against a plain SciPy implementation of
//! the same update (issue: planners part 1, target >= 20x) on a 30 x 30 4-connected grid with
//! 20 % of the nodes removed, both run to the same stopping rule (`sum |dD| <= 1e-6`, edges
//! below 1e-10 removed, only the source's component solved).
//!
//! The SciPy side assembles the grounded Laplacian as a sparse matrix every iteration and
//! solves it with `scipy.sparse.linalg.spsolve`, the direct way to write Eqs. 4.20-4.22 in
//! Python. It runs where `python3` with numpy and scipy is found; otherwise the report says
//! so and gives only the Rust figures. Written to `target/bench/physarum.json`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use planners::physarum::{Physarum, PhysarumOptions, plan_single};
use planners::{Connectivity, GoMap, GridGraph};
use serde::Serialize;
use terrain_field::GeoRef;

/// The reference, as a Python program: reads `edges.csv` (a,b,len), argv = s t threshold
/// floor max_iter repeats; prints JSON.
const SCIPY_REFERENCE: &str = r#"
import json, sys, time
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

d = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1, ndmin=2)
a, b, L = d[:, 0].astype(int), d[:, 1].astype(int), d[:, 2]
s, t = int(sys.argv[2]), int(sys.argv[3])
th, floor, max_iter, repeats = float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6]), int(sys.argv[7])
n = int(max(a.max(), b.max())) + 1

def solve():
    D = np.full(len(L), 0.5)
    alive = np.ones(len(L), bool)
    it = 0
    while it < max_iter:
        ea, eb, w = a[alive], b[alive], D[alive] / L[alive]
        adj = sp.coo_matrix((np.ones(len(ea)), (ea, eb)), shape=(n, n))
        _, comp = connected_components(adj, directed=False)
        keep = np.flatnonzero(comp == comp[s])
        idx = -np.ones(n, int)
        unknown = keep[keep != t]
        idx[unknown] = np.arange(len(unknown))
        rows, cols, vals = [], [], []
        inside = (comp[ea] == comp[s]) & (comp[eb] == comp[s])
        ia, ib, wi = idx[ea[inside]], idx[eb[inside]], w[inside]
        for (p, q) in ((ia, ib), (ib, ia)):
            m = (p >= 0) & (q >= 0)
            rows.append(p[m]); cols.append(q[m]); vals.append(-wi[m])
        for p in (ia, ib):
            m = p >= 0
            rows.append(p[m]); cols.append(p[m]); vals.append(wi[m])
        A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(len(unknown), len(unknown)))
        rhs = np.zeros(len(unknown)); rhs[idx[s]] = 1.0
        x = spla.spsolve(A, rhs)
        p = np.zeros(n); p[unknown] = x
        solved = np.zeros(n, bool); solved[keep] = True
        Q = np.where(solved[a] & solved[b] & alive, D / L * (p[a] - p[b]), 0.0)
        new = np.where(alive, 0.5 * (np.abs(Q) + D), 0.0)
        change = np.abs(new - D)[alive].sum()
        died = alive & (new < floor)
        new[died] = 0.0
        alive &= ~died
        D = new
        it += 1
        if change <= th:
            break
    return it, D

times = []
for _ in range(repeats):
    t0 = time.perf_counter(); it, D = solve(); times.append(time.perf_counter() - t0)
# Path: largest conductivity from s.
path, seen, u = [s], {s}, s
nbr = {}
for k in range(len(L)):
    nbr.setdefault(a[k], []).append((b[k], k)); nbr.setdefault(b[k], []).append((a[k], k))
while u != t and len(path) <= n:
    best = max(((D[k], v) for v, k in nbr.get(u, []) if v not in seen), default=None)
    if best is None or best[0] <= 0: break
    u = best[1]; path.append(int(u)); seen.add(u)
print(json.dumps({"iterations": it, "median_s": sorted(times)[len(times) // 2], "path": [int(v) for v in path]}))
"#;

/// The benchmark's findings.
#[derive(Debug, Clone, Serialize)]
pub struct PhysarumBench {
    /// Graph size.
    pub nodes: usize,
    /// Graph size.
    pub edges: usize,
    /// Rust: iterations to the stopping rule.
    pub rust_iterations: usize,
    /// Rust: median seconds of one solve.
    pub rust_median_s: f64,
    /// SciPy: iterations, `None` without Python.
    pub scipy_iterations: Option<usize>,
    /// SciPy: median seconds of one solve.
    pub scipy_median_s: Option<f64>,
    /// SciPy time / Rust time.
    pub speedup: Option<f64>,
    /// Whether the two paths are the same node for node.
    pub same_path: Option<bool>,
    /// Why SciPy was not run, if it was not.
    pub scipy_note: Option<String>,
    /// Where the report was written.
    pub written: PathBuf,
}

/// The 30 x 30 map with 20 % of the cells removed (a fixed pseudo-random pattern; the
/// corners kept).
fn map() -> anyhow::Result<GoMap> {
    let n = 30;
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut go = Vec::with_capacity(n * n);
    for _ in 0..n * n {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        go.push((state >> 33) as f64 / (1u64 << 31) as f64 >= 0.2);
    }
    go[0] = true;
    go[n * n - 1] = true;
    Ok(GoMap::from_mask(n, n, GeoRef::with_cellsize(1.0), go)?)
}

/// Runs the comparison, writing `dir/physarum.json`.
pub fn run(dir: &Path, quick: bool) -> anyhow::Result<PhysarumBench> {
    std::fs::create_dir_all(dir)?;
    let gg = GridGraph::build(&map()?, Connectivity::Four, false)?;
    let g = &gg.graph;
    let (s, t) = (0, g.node_count() - 1);
    let opts = PhysarumOptions::default();
    let repeats = if quick { 3 } else { 31 };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let mut p = Physarum::new(g, opts)?;
        let r = plan_single(&mut p, s, t)?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let rust = last.ok_or_else(|| anyhow::anyhow!("no run"))?;
    let rust_median_s = times[times.len() / 2];

    let edges = dir.join("physarum_edges.csv");
    let mut text = String::from("a,b,len\n");
    for e in g.edges() {
        text.push_str(&format!("{},{},{:.17e}\n", e.a, e.b, e.len));
    }
    std::fs::write(&edges, text)?;
    let script = dir.join("physarum_scipy.py");
    std::fs::write(&script, SCIPY_REFERENCE)?;
    let out = Command::new("python3")
        .arg(&script)
        .arg(&edges)
        .args([s, t].map(|v| v.to_string()))
        .args([opts.threshold, opts.floor].map(|v| format!("{v:e}")))
        .arg(opts.max_iterations.to_string())
        .arg(if quick { "1" } else { "5" })
        .output();
    let mut bench = PhysarumBench {
        nodes: g.node_count(),
        edges: g.edge_count(),
        rust_iterations: rust.run.iterations,
        rust_median_s,
        scipy_iterations: None,
        scipy_median_s: None,
        speedup: None,
        same_path: None,
        scipy_note: None,
        written: dir.join("physarum.json"),
    };
    match out {
        Ok(o) if o.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout)?;
            let it = v["iterations"].as_u64().map(|x| x as usize);
            let secs = v["median_s"].as_f64();
            let path: Option<Vec<usize>> = serde_json::from_value(v["path"].clone()).ok();
            bench.scipy_iterations = it;
            bench.scipy_median_s = secs;
            bench.speedup = secs.map(|x| x / rust_median_s);
            bench.same_path = path.map(|p| p == rust.nodes);
        }
        Ok(o) => {
            bench.scipy_note = Some(format!(
                "python3 with numpy and scipy not usable here ({}); `pip install numpy scipy` and rerun",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("no message")
            ));
        }
        Err(e) => {
            bench.scipy_note = Some(format!("python3 not found ({e}): SciPy reference skipped"))
        }
    }
    std::fs::write(&bench.written, serde_json::to_string_pretty(&bench)? + "\n")?;
    Ok(bench)
}
