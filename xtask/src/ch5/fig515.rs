//! Fig. 5.15: the Monte Carlo behind RRT*'s `MMR_v` and `MMR_a` (Sec. 5.3.3): on each
//! verification sample, the lowest predicted speed over the path's speed points and the
//! largest predicted `|a|` over its acceleration steps, sorted (an empirical distribution),
//! against the thresholds `v_e` and `a_th`. Points and steps are placed as the planners
//! place them (`planners::rrt::reliable`), so the shares beyond the thresholds are one minus
//! the table's MMRs.

use ormp_viz::Series;
use reliability::mmr::MapSamples;
use reliability::smr::model::SpeedModel;

use super::Ch5Data;
use super::config::Ch5Config;
use super::physics::speed_points;

/// Per sample, the lowest speed and the largest `|a|` along `path`.
pub fn extremes(
    cfg: &Ch5Config,
    data: &Ch5Data,
    ms: &MapSamples,
    path: &[[f64; 2]],
    spacing: f64,
) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let n = ms.samples();
    let mut t = ms.point_terms();
    let (mut hi, mut lo, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let dim = data.speed.model.dim();
    let mut min_v = vec![f64::INFINITY; n];
    let hs = 0.5 * cfg.slope_step_m;
    for (p, d) in speed_points(path, spacing) {
        let id = ms
            .soil_at(p)
            .ok_or_else(|| anyhow::anyhow!("a point off the map"))?;
        ms.load([p[0] + hs * d[0], p[1] + hs * d[1]], &mut t);
        ms.heights(&t, &mut hi)?;
        ms.load([p[0] - hs * d[0], p[1] - hs * d[1]], &mut t);
        ms.heights(&t, &mut lo)?;
        ms.load(p, &mut t);
        let mut rows = vec![0.0; n * dim];
        for s in 0..n {
            rows[s * dim] = ((hi[s] - lo[s]) / cfg.slope_step_m)
                .max(0.0)
                .atan()
                .to_degrees();
        }
        for k in 0..dim - 1 {
            ms.soil_values(id, k, &t, &mut v)?;
            for s in 0..n {
                rows[s * dim + 1 + k] = v[s];
            }
        }
        let mut mean = vec![0.0; n];
        data.speed.model.predict(&rows, &mut mean, None)?;
        for (m, x) in min_v.iter_mut().zip(&mean) {
            *m = m.min(*x);
        }
    }
    // Acceleration: steps every ds of arc length from the start, as the planners take them.
    let model = data
        .accel
        .model(narx_ensemble::Method::DenaNet)
        .ok_or_else(|| anyhow::anyhow!("no DENA-Net model"))?;
    ms.load(path[0], &mut t);
    let mut last = vec![0.0; n];
    ms.heights(&t, &mut last)?;
    let mut w = model.start_windows(&vec![0.0; n])?;
    let mut max_a = vec![0.0f64; n];
    let total: f64 = path
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let (mut seg, mut acc) = (0, 0.0);
    let mut s = cfg.ds;
    let mut out = vec![0.0; n];
    while s <= total + 1e-9 {
        let mut l = (path[seg + 1][0] - path[seg][0]).hypot(path[seg + 1][1] - path[seg][1]);
        while s > acc + l + 1e-9 && seg + 2 < path.len() {
            acc += l;
            seg += 1;
            l = (path[seg + 1][0] - path[seg][0]).hypot(path[seg + 1][1] - path[seg][1]);
        }
        let f = ((s - acc) / l).min(1.0);
        let p = [
            path[seg][0] + f * (path[seg + 1][0] - path[seg][0]),
            path[seg][1] + f * (path[seg + 1][1] - path[seg][1]),
        ];
        ms.load(p, &mut t);
        ms.heights(&t, &mut v)?;
        for (x, l0) in v.iter_mut().zip(last.iter_mut()) {
            let d = *x - *l0;
            *l0 = *x;
            *x = d;
        }
        model.step_batch(&mut w, &v, &mut out)?;
        for (m, a) in max_a.iter_mut().zip(&out) {
            *m = m.max(a.abs());
        }
        s += cfg.ds;
    }
    Ok((min_v, max_a))
}

/// Draws Fig. 5.15 (two panels as two PNGs) and returns their names.
pub fn draw(
    cfg: &Ch5Config,
    min_v: &[f64],
    max_a: &[f64],
    planner: &str,
    dir: &std::path::Path,
) -> anyhow::Result<Vec<String>> {
    let sorted = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len() as f64;
        s.into_iter()
            .enumerate()
            .map(|(i, x)| ((i as f64 + 0.5) / n, x))
            .collect::<Vec<_>>()
    };
    let flat = |y: f64| vec![(0.0, y), (1.0, y)];
    let names = ["fig_5_15a_min_speed.png", "fig_5_15b_max_accel.png"];
    super::figures::chart(
        &dir.join(names[0]),
        &format!("{planner}: lowest predicted speed along the path, per sample (cf. Fig. 5.15)"),
        "share of samples (sorted)",
        "lowest speed (m/s)",
        vec![
            Series {
                name: "samples".into(),
                points: sorted(min_v),
            },
            Series {
                name: format!("v_e = {} m/s", cfg.v_e),
                points: flat(cfg.v_e),
            },
        ],
    )?;
    super::figures::chart(
        &dir.join(names[1]),
        &format!("{planner}: largest predicted |a| along the path, per sample (cf. Fig. 5.15)"),
        "share of samples (sorted)",
        "largest |a| (m/s^2)",
        vec![
            Series {
                name: "samples".into(),
                points: sorted(max_a),
            },
            Series {
                name: format!("a_th = {} m/s^2", cfg.a_th),
                points: flat(cfg.a_th),
            },
        ],
    )?;
    Ok(names.iter().map(|s| s.to_string()).collect())
}
