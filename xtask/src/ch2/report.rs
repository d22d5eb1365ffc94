//! The Ch. 2 study's outputs: Tables 2.1 and 2.2 as CSV, the figures as PNG, and
//! `summary.json`, `summary.txt` and `README.md` with our numbers beside the dissertation's.

use std::fmt::Write as _;
use std::path::Path;

use narx_ensemble::{Method, NarxModel, PathPrediction};
use ormp_viz::{LineChart, Overlay, RasterStyle, Series, categorical_color, line_chart};
use terrain_field::Grid;

use super::{Ch2Config, ScenarioResult, Trained, data, dissertation};

/// Writes everything; returns the summary.
pub(super) fn write(
    cfg: &Ch2Config,
    dir: &Path,
    maps: &[Grid<f64>],
    trained: &[Trained],
    seconds: f64,
) -> anyhow::Result<serde_json::Value> {
    let mut outputs = Vec::new();
    outputs.push(table_2_2(dir, trained)?);
    if let Some(t) = trained.first() {
        outputs.push(table_2_1(dir, t)?);
        outputs.extend(figures(cfg, dir, maps, t)?);
    }
    let results: Vec<&ScenarioResult> = trained.iter().map(|t| &t.result).collect();
    let text = summary_text(cfg, &results, seconds);
    ormp_core::fsio::write_atomic(dir.join("summary.txt"), text.as_bytes())?;
    let readme = format!(
        "# Case study ch2 (dissertation Sec. 2.3)\n\nRegenerate with `cargo xtask case-study ch2{}`.\n\n```text\n{text}```\n\nFigures: {}.\n",
        if cfg.quick { " --quick" } else { "" },
        outputs
            .iter()
            .filter(|o| o.ends_with(".png"))
            .map(|o| format!("`{o}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    ormp_core::fsio::write_atomic(dir.join("README.md"), readme.as_bytes())?;
    outputs.extend([
        "summary.txt".into(),
        "summary.json".into(),
        "README.md".into(),
    ]);
    let summary = serde_json::json!({
        "study": "ch2",
        "quick": cfg.quick,
        "seconds": seconds,
        "scenarios": results,
        "dissertation": {
            "table_2_2": dissertation::TABLE_2_2,
            "table_2_1": dissertation::TABLE_2_1,
            "clusters": dissertation::CLUSTERS,
        },
    });
    ormp_core::fsio::write_atomic(
        dir.join("summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    crate::write_manifest(dir, "ch2", cfg, &outputs)?;
    Ok(summary)
}

fn table_2_2(dir: &Path, trained: &[Trained]) -> anyhow::Result<String> {
    let mut csv = String::from(
        "method,scenario,train_paths,test_paths,rmse,mae,dissertation_rmse,dissertation_mae,train_seconds\n",
    );
    for (k, t) in trained.iter().enumerate() {
        for s in &t.result.scores {
            let d = dissertation::TABLE_2_2.iter().find(|r| r.0 == s.method);
            let (dr, dm) = d.map_or((f64::NAN, f64::NAN), |r| {
                if k == 0 { (r.1, r.3) } else { (r.2, r.4) }
            });
            writeln!(
                csv,
                "{},{},{},{},{:.4},{:.4},{dr},{dm},{:.2}",
                s.method,
                t.result.scenario.name,
                t.result.scenario.train,
                t.result.scenario.test,
                s.rmse,
                s.mae,
                s.train_seconds
            )?;
        }
    }
    ormp_core::fsio::write_atomic(dir.join("table_2_2.csv"), csv.as_bytes())?;
    Ok("table_2_2.csv".into())
}

fn table_2_1(dir: &Path, t: &Trained) -> anyhow::Result<String> {
    let mut csv =
        String::from("method,cluster,lags_p,lags_q,added_lags,one_step_errors,recursive_errors\n");
    for (m, model) in &t.models {
        if let NarxModel::Dena(d) = model {
            if d.report.lag_search.is_empty() {
                continue;
            }
            for (i, (lags, search)) in d.report.lags.iter().zip(&d.report.lag_search).enumerate() {
                let list = |v: &[f64]| {
                    v.iter()
                        .map(|e| format!("{e:.4}"))
                        .collect::<Vec<_>>()
                        .join(";")
                };
                writeln!(
                    csv,
                    "{},{},{},{},{},{},{}",
                    m.label(),
                    i + 1,
                    lags.p,
                    lags.q,
                    search.chosen,
                    list(&search.errors),
                    list(&search.recursive_errors)
                )?;
            }
        }
    }
    ormp_core::fsio::write_atomic(dir.join("table_2_1.csv"), csv.as_bytes())?;
    Ok("table_2_1.csv".into())
}

fn series(name: &str, x0: f64, ds: f64, y: &[f64], from: usize) -> Series {
    Series {
        name: name.into(),
        points: y
            .iter()
            .enumerate()
            .skip(from)
            .map(|(k, v)| (x0 + k as f64 * ds, *v))
            .collect(),
    }
}

fn chart(
    dir: &Path,
    file: &str,
    title: &str,
    y_label: &str,
    s: Vec<Series>,
) -> anyhow::Result<String> {
    line_chart(
        &LineChart {
            title: title.into(),
            x_label: "distance along the path (m)".into(),
            y_label: y_label.into(),
            series: s,
            size: (1100, 480),
        },
        &dir.join(file),
    )?;
    Ok(file.into())
}

fn pred_of(t: &Trained, m: Method) -> Option<&PathPrediction> {
    t.predictions.iter().find(|(k, _)| *k == m).map(|(_, p)| p)
}

/// Figs. 2.7/2.9 (a map with the paths), 2.10, 2.11, 2.13-2.20 for Scenario 1's first test
/// path.
fn figures(
    cfg: &Ch2Config,
    dir: &Path,
    maps: &[Grid<f64>],
    t: &Trained,
) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    if let Some(map) = maps.first() {
        let overlays: Vec<Overlay> = data::scenario_paths(cfg, false)
            .into_iter()
            .enumerate()
            .map(|(k, (a, b))| {
                Overlay::path(vec![a, b], categorical_color(k), format!("path {}", k + 1))
            })
            .collect();
        let style = RasterStyle {
            title: format!(
                "Map 1 and Scenario 1's paths (sd {} m, correlation {} m)",
                cfg.height_sd, cfg.correlation_length
            ),
            value_label: "height (m)".into(),
            ..RasterStyle::default()
        };
        ormp_viz::render_raster_with(map, &style, &overlays, &dir.join("fig_2_9_map_paths.png"))?;
        out.push("fig_2_9_map_paths.png".into());
    }
    let s = &t.first_test;
    let ds = cfg.ds;
    let w = t.result.warmup;
    out.push(chart(
        dir,
        "fig_2_10_test_path.png",
        "Test path 1: terrain height and vertical acceleration",
        "",
        vec![
            series("height (m)", 0.0, ds, &s.u, 0),
            series("vertical acceleration (m/s^2)", 0.0, ds, &s.a, 0),
        ],
    )?);
    let groups: [(&str, &str, &[Method]); 3] = [
        (
            "2_14",
            "2_17",
            &[Method::GpNarx, Method::Lstm, Method::NarxNet],
        ),
        ("2_15", "2_18", &[Method::DenaGp, Method::DenaNet]),
        ("2_16", "2_19", &[Method::DenaDiffGp, Method::DenaDiffNet]),
    ];
    for (fp, fe, ms) in groups {
        let mut p = vec![series("true (simulator)", 0.0, ds, &s.a, w)];
        let mut e = Vec::new();
        for m in ms {
            if let Some(pr) = pred_of(t, *m) {
                p.push(series(m.label(), 0.0, ds, &pr.mean, w));
                if m.uses_gp() && *m != Method::GpNarx {
                    // The ensemble's 95 % band (Eq. 2.25), for the GP ensembles.
                    for (sign, tag) in [(1.0, "+"), (-1.0, "-")] {
                        let band: Vec<f64> = pr
                            .mean
                            .iter()
                            .zip(&pr.std)
                            .map(|(m, s)| m + sign * 2.0 * s)
                            .collect();
                        p.push(series(
                            &format!("{} {tag} 2 sd", m.label()),
                            0.0,
                            ds,
                            &band,
                            w,
                        ));
                    }
                }
                let err: Vec<f64> = pr
                    .mean
                    .iter()
                    .zip(&s.a)
                    .map(|(a, b)| (a - b).abs())
                    .collect();
                e.push(series(m.label(), 0.0, ds, &err, w));
            }
        }
        let names: Vec<&str> = ms.iter().map(|m| m.label()).collect();
        out.push(chart(
            dir,
            &format!("fig_{fp}_prediction.png"),
            &format!("Test path 1: {} against the simulator", names.join(", ")),
            "vertical acceleration (m/s^2)",
            p,
        )?);
        out.push(chart(
            dir,
            &format!("fig_{fe}_abs_error.png"),
            &format!("Test path 1: absolute error of {}", names.join(", ")),
            "|error| (m/s^2)",
            e,
        )?);
    }
    out.push(error_distribution(dir, t)?);
    if let Some(pr) = pred_of(t, Method::DenaGp)
        && let Some(wts) = &pr.weights
    {
        let q = wts.len() / s.len().max(1);
        let curves = (0..q)
            .map(|i| {
                let y: Vec<f64> = (0..s.len()).map(|k| wts[k * q + i]).collect();
                series(&format!("cluster {}", i + 1), 0.0, ds, &y, w)
            })
            .collect();
        out.push(chart(
            dir,
            "fig_2_13_cluster_weights.png",
            "Test path 1: DENA-GP ensemble weights (Eqs. 2.21-2.23)",
            "weight",
            curves,
        )?);
    }
    out.extend(cluster_figures(dir, t)?);
    Ok(out)
}

/// Fig. 2.11: the Dirichlet process's effective clusters per iteration and the component
/// weights (Scenario 1's first DENA method).
fn cluster_figures(dir: &Path, t: &Trained) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    let hist = &t.result.cluster_history;
    if !hist.is_empty() {
        line_chart(
            &LineChart {
                title: "Dirichlet process, Scenario 1: effective clusters (weight > 0.01) per iteration".into(),
                x_label: "variational iteration".into(),
                y_label: "clusters".into(),
                series: vec![Series {
                    name: "effective clusters".into(),
                    points: hist.iter().enumerate().map(|(k, c)| (k as f64 + 1.0, *c as f64)).collect(),
                }],
                size: (900, 420),
            },
            &dir.join("fig_2_11a_cluster_history.png"),
        )?;
        out.push("fig_2_11a_cluster_history.png".into());
        line_chart(
            &LineChart {
                title: "Dirichlet process, Scenario 1: expected weight of each component".into(),
                x_label: "component".into(),
                y_label: "weight".into(),
                series: vec![Series {
                    name: "expected stick-breaking weight".into(),
                    points: t
                        .result
                        .component_weights
                        .iter()
                        .enumerate()
                        .map(|(k, c)| (k as f64 + 1.0, *c))
                        .collect(),
                }],
                size: (900, 420),
            },
            &dir.join("fig_2_11b_component_weights.png"),
        )?;
        out.push("fig_2_11b_component_weights.png".into());
    }
    Ok(out)
}

/// Fig. 2.20: the distribution of the prediction error on the test path, one density curve
/// per method (histogram of 0.25 m/s^2 bins).
fn error_distribution(dir: &Path, t: &Trained) -> anyhow::Result<String> {
    let s = &t.first_test;
    let w = t.result.warmup;
    let bin = 0.25;
    let curves = t
        .predictions
        .iter()
        .map(|(m, pr)| {
            let err: Vec<f64> = pr.mean[w..]
                .iter()
                .zip(&s.a[w..])
                .map(|(a, b)| a - b)
                .collect();
            let lim = 40;
            let mut h = vec![0usize; 2 * lim + 1];
            for e in &err {
                let k = ((e / bin).round() as i64).clamp(-(lim as i64), lim as i64) + lim as i64;
                h[k as usize] += 1;
            }
            let total = err.len().max(1) as f64;
            Series {
                name: m.label().into(),
                points: h
                    .iter()
                    .enumerate()
                    .map(|(k, c)| ((k as f64 - lim as f64) * bin, *c as f64 / (total * bin)))
                    .collect(),
            }
        })
        .collect();
    line_chart(
        &LineChart {
            title: "Test path 1: distribution of the prediction error".into(),
            x_label: "prediction - simulator (m/s^2)".into(),
            y_label: "density".into(),
            series: curves,
            size: (1000, 480),
        },
        &dir.join("fig_2_20_error_distribution.png"),
    )?;
    Ok("fig_2_20_error_distribution.png".into())
}

fn rank(results: &[(String, f64)]) -> Vec<String> {
    let mut r = results.to_vec();
    r.sort_by(|a, b| a.1.total_cmp(&b.1));
    r.into_iter().map(|x| x.0).collect()
}

fn summary_text(cfg: &Ch2Config, results: &[&ScenarioResult], seconds: f64) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Ch. 2 case study{} (seed {}), {seconds:.0} s",
        if cfg.quick { " (quick)" } else { "" },
        cfg.seed
    );
    let _ = writeln!(
        t,
        "Terrain: {} maps {} m x {} m, sd {} m, correlation length {} m; HMMWV at full throttle; series every {} m.",
        cfg.maps, cfg.map_size, cfg.map_size, cfg.height_sd, cfg.correlation_length, cfg.ds
    );
    let l = cfg.train.lags;
    let cands: Vec<String> = cfg
        .lag_candidates
        .iter()
        .map(|c| format!("({},{})", c.p, c.q))
        .collect();
    let _ = writeln!(
        t,
        "Lags (p, q) chosen per base model by recursive validation among {}, lead {} ({} m ahead); DENA-DIFF adds {:?} to both, scored {:?}.\n",
        cands.join(" "),
        l.lead,
        l.lead as f64 * cfg.ds,
        cfg.train.dena.added_lags,
        cfg.train.dena.criterion
    );
    for (k, r) in results.iter().enumerate() {
        let _ = writeln!(
            t,
            "{}: {} paths ({}-{} steps), {} train / {} test; acceleration rms {:.2} m/s^2, 1 kHz peak {:.0} m/s^2; recursion from step {}.",
            r.scenario.name,
            r.paths,
            r.steps.0,
            r.steps.1,
            r.scenario.train,
            r.scenario.test,
            r.acceleration_rms,
            r.acceleration_peak_raw,
            r.warmup
        );
        let _ = writeln!(
            t,
            "  {:<14} {:>7} {:>9} {:>9} {:>11} {:>11} {:>9}",
            "method", "lags", "RMSE", "MAE", "diss. RMSE", "diss. MAE", "train s"
        );
        for s in &r.scores {
            let d = dissertation::TABLE_2_2.iter().find(|x| x.0 == s.method);
            let (dr, dm) = d.map_or((f64::NAN, f64::NAN), |x| {
                if k == 0 { (x.1, x.3) } else { (x.2, x.4) }
            });
            let extra = match (&s.clusters, &s.cluster_lags) {
                (Some(q), Some(lags)) => format!("  Q = {q}, p per cluster {lags:?}"),
                _ => String::new(),
            };
            let _ = writeln!(
                t,
                "  {:<14} {:>7} {:>9.3} {:>9.3} {:>11.3} {:>11.3} {:>9.1}{extra}",
                s.method,
                format!("{},{}", s.lags.0, s.lags.1),
                s.rmse,
                s.mae,
                dr,
                dm,
                s.train_seconds
            );
        }
        let ours = rank(
            &r.scores
                .iter()
                .map(|s| (s.method.clone(), s.rmse))
                .collect::<Vec<_>>(),
        );
        let theirs = rank(
            &dissertation::TABLE_2_2
                .iter()
                .map(|x| (x.0.to_string(), if k == 0 { x.1 } else { x.2 }))
                .collect::<Vec<_>>(),
        );
        let _ = writeln!(t, "  ranking by RMSE, ours:         {}", ours.join(" < "));
        let _ = writeln!(
            t,
            "  ranking by RMSE, dissertation: {}\n",
            theirs.join(" < ")
        );
    }
    if let Some(r) = results.first() {
        let _ = writeln!(
            t,
            "Scenario 1 clusters: {} (dissertation: {}).",
            r.scores.iter().find_map(|s| s.clusters).unwrap_or(0),
            dissertation::CLUSTERS
        );
        for (m, theirs) in dissertation::TABLE_2_1 {
            if let Some(s) = r.scores.iter().find(|s| s.method == m) {
                let _ = writeln!(
                    t,
                    "Table 2.1, {m}: exogenous lags p per cluster {:?} (dissertation, 3 clusters: {theirs:?}).",
                    s.cluster_lags.clone().unwrap_or_default()
                );
            }
        }
    }
    t.push_str(&comparison(results));
    t.push_str(&discussion(cfg, results));
    t
}

/// Why the rankings differ, from what the run measured.
fn discussion(cfg: &Ch2Config, results: &[&ScenarioResult]) -> String {
    let mut t = String::from("\nWhy:\n");
    let get = |r: &ScenarioResult, m: &str| r.scores.iter().find(|s| s.method == m).cloned();
    if let Some(r) = results.first() {
        let mut order: Vec<_> = r.scores.iter().collect();
        order.sort_by(|a, b| a.rmse.total_cmp(&b.rmse));
        let lstm_rank = order
            .iter()
            .position(|s| s.method == "LSTM")
            .map_or(0, |k| k + 1);
        let _ = writeln!(
            t,
            "- LSTM (rank {lstm_rank} of 7 in {}) sees the heights only (the exogenous window at each step) and feeds nothing back; every NARX method feeds its own predictions back (Eq. 2.26), so its errors accumulate along a 280-396 m path. The dissertation's LSTM was its worst method.",
            r.scenario.name
        );
        for m in ["GP-NARX", "NARX-Net"] {
            if let Some(s) = get(r, m)
                && !s.lag_validation.is_empty()
            {
                let v: Vec<String> = s
                    .lag_validation
                    .iter()
                    .map(|((p, q), e)| format!("({p},{q}) {e:.2}"))
                    .collect();
                let _ = writeln!(
                    t,
                    "- {m}'s recursive validation RMSE per lag candidate ({}): {}. The choice is made on the recursion, which is what is scored; a one-step fit cannot see a closed loop that drifts.",
                    r.scenario.name,
                    v.join(", ")
                );
            }
        }
        let q = r.scores.iter().find_map(|s| s.clusters).unwrap_or(0);
        let _ = writeln!(
            t,
            "- Clusters: the Dirichlet-process mixture keeps {q} components above weight 0.01 (the dissertation: {}). On DENA-GP's {}-D rows of ride data, which are not Gaussian blobs, the variational posterior keeps more components; Eq. 2.18 then tops every cluster up to N_T / Q rows.",
            dissertation::CLUSTERS,
            get(r, "DENA-GP").map_or(cfg.train.lags.dim(), |s| s.lags.0 + s.lags.1)
        );
    }
    if let [a, b] = results
        && let (Some(x), Some(y)) = (get(a, "GP-NARX"), get(b, "GP-NARX"))
    {
        let _ = writeln!(
            t,
            "- Each GP is fitted on at most {} rows (a seeded subset): more training paths give a GP other rows, not more, so GP-NARX goes {:.3} -> {:.3} from {} to {} paths, while the networks and the LSTM train on every row.",
            cfg.train.gp.max_train, x.rmse, y.rmse, a.scenario.train, b.scenario.train
        );
    }
    t
}

/// Where our ranking agrees with the dissertation's, stated from the numbers.
fn comparison(results: &[&ScenarioResult]) -> String {
    let mut t = String::new();
    let get = |r: &ScenarioResult, m: &str| r.scores.iter().find(|s| s.method == m).map(|s| s.rmse);
    for r in results {
        let pairs = [
            ("DENA-GP", "GP-NARX"),
            ("DENA-DIFF-GP", "DENA-GP"),
            ("DENA-Net", "NARX-Net"),
            ("DENA-DIFF-Net", "DENA-Net"),
            ("NARX-Net", "LSTM"),
        ];
        for (a, b) in pairs {
            if let (Some(x), Some(y)) = (get(r, a), get(r, b)) {
                let diss = |m: &str| {
                    dissertation::TABLE_2_2
                        .iter()
                        .find(|d| d.0 == m)
                        .map(|d| if r.scenario.nine_paths { d.2 } else { d.1 })
                };
                let theirs = match (diss(a), diss(b)) {
                    (Some(p), Some(q)) => {
                        if p < q {
                            "better"
                        } else {
                            "worse"
                        }
                    }
                    _ => "?",
                };
                let ours = if x < y { "better" } else { "worse" };
                let _ = writeln!(
                    t,
                    "{}: {a} {ours} than {b} ({x:.3} vs {y:.3}); dissertation: {theirs} -> {}",
                    r.scenario.name,
                    if ours == theirs {
                        "agrees"
                    } else {
                        "disagrees"
                    }
                );
            }
        }
    }
    if let [a, b] = results {
        let improved = a
            .scores
            .iter()
            .zip(&b.scores)
            .filter(|(x, y)| y.rmse < x.rmse)
            .count();
        let _ = writeln!(
            t,
            "More training paths: {improved} of {} methods improve from {} to {} paths (dissertation: all but GP-NARX).",
            a.scores.len(),
            a.scenario.train,
            b.scenario.train
        );
    }
    t
}
