//! A mission run's files: `path.csv`, `report.json` (every number, deterministic: no
//! timings, no cache state), `timings.json`, `report.md` (the numbers and what they mean),
//! the PNG figures and `report.html` (self-contained, the figures embedded).
//!
//! Figures: `map.png` (mean height with the path, start and goal), `smr.png` (each cell's
//! SMR on its steepest grade, with the path), `gonogo.png` (GO where the SMR reaches
//! `R_v`), `surrogate.png` (AK-MCS's least U against the simulator calls, with the stop
//! level), `mmr_along_path.png` (MMR_v of the path so far against the distance driven, on
//! the verification samples, with the target).

use std::collections::BTreeMap;
use std::path::Path;

use ormp_viz::{
    Category, LegendKind, LineChart, Overlay, RasterStyle, Series, line_chart, render_raster_with,
};
use serde::Serialize;
use terrain_field::Grid;

use crate::accel::AccelScore;
use crate::error::{MissionError, Result};
use crate::gonogo::{SMR_NODATA, SmrGoNoGo};
use crate::inputs::Inputs;
use crate::pipeline::{Outcome, Resolved};
use crate::route::Route;
use crate::spec::Mission;
use crate::verify::{MmrCheck, PhysicsCheck, Share};

/// The figures, in the order the reports show them: `(file, caption)`.
pub const FIGURES: [(&str, &str); 5] = [
    (
        "map.png",
        "Mean height (the DEM) with the planned path from the start (green) to the goal (red).",
    ),
    (
        "smr.png",
        "State mobility reliability: the share of the planning samples in which the vehicle \
         reaches the speed threshold on the steepest grade of each cell (white: no soil).",
    ),
    (
        "gonogo.png",
        "GO/NO-GO map: GO where the SMR reaches the speed target R_v; the planners stay on GO.",
    ),
    (
        "surrogate.png",
        "Speed surrogate: AK-MCS's least U over the population against the simulator calls; \
         learning stops when it reaches the stop level (every population row then lies on a \
         known side of the threshold with 97.7 % confidence).",
    ),
    (
        "mmr_along_path.png",
        "MMR_v of the path so far against the distance driven, on fresh verification samples: \
         the share of terrains on which the vehicle is still mobile. It can only fall.",
    ),
];

/// [`FIGURES`] with the captions of a slope-ID mission (`by_id`) where they differ.
pub fn figures(by_id: bool) -> [(&'static str, &'static str); 5] {
    let mut f = FIGURES;
    if by_id {
        f[0].1 = "Slope IDs (the classes of the table's slope statistics) with the planned path \
                  from the start (green) to the goal (red).";
        f[1].1 = "State mobility reliability by ID pair (Eq. 4.8): the share of the planning \
                  samples of a cell's slope- and soil-ID distributions in which the vehicle \
                  reaches the speed threshold (white: no soil).";
    }
    f
}

/// The acceleration model in numbers (no cache state: `report.json` is the same either way).
#[derive(Debug, Clone, Serialize)]
pub struct AccelSummary<'a> {
    /// Its scores on the held-out ride.
    pub score: &'a AccelScore,
    /// Sample spacing (m).
    pub ds: f64,
    /// Output delay (steps of `ds`).
    pub output_delay: usize,
    /// Its identity (cache entry of a trained model, hash of a model file).
    pub key: Option<&'a str>,
}

/// What `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct MissionReport<'a> {
    /// Mission name.
    pub mission: &'a str,
    /// Seed.
    pub seed: u64,
    /// Start and goal.
    pub start: [f64; 2],
    /// Goal.
    pub goal: [f64; 2],
    /// The maps.
    pub maps: MapsSummary,
    /// Resolved settings.
    pub settings: &'a Resolved,
    /// The speed surrogate.
    pub surrogate: SurrogateSummary,
    /// The acceleration model of MC-RRT* (absent for the other planners).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_model: Option<AccelSummary<'a>>,
    /// KL terms per expansion.
    pub kl_terms: &'a [usize],
    /// GO/NO-GO counts.
    pub gonogo: GoSummary,
    /// The path.
    pub path: &'a Route,
    /// Verification on fresh samples.
    pub verification: &'a MmrCheck,
    /// The physics re-check.
    pub physics: Option<&'a PhysicsCheck>,
    /// Targets against the verified values.
    pub targets: TargetsSummary,
}

/// The maps in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct MapsSummary {
    /// Columns and rows.
    pub size: (usize, usize),
    /// Cell (m).
    pub cellsize: f64,
    /// Extent `[xmin, ymin, xmax, ymax]`.
    pub extent: [f64; 4],
    /// Lowest and highest mean height (m; `None` on a slope-ID mission).
    pub height_range: Option<(f64, f64)>,
    /// Cells per slope ID of a slope-ID mission.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slope_cells: Option<BTreeMap<String, usize>>,
    /// Height cells that were NODATA.
    pub height_nodata: usize,
    /// Cells per soil ID (`"none"`: impassable).
    pub soil_cells: BTreeMap<String, usize>,
    /// The statistics table's name.
    pub table: String,
}

/// The surrogate in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct SurrogateSummary {
    /// `(name, lower, upper, scale)` of each input.
    pub inputs: Vec<(String, f64, f64, String)>,
    /// Simulator calls.
    pub calls: usize,
    /// Why AK-MCS stopped.
    pub stop: String,
    /// Final least U.
    pub final_min_u: Option<f64>,
    /// Share of population rows below the threshold.
    pub pf_population: f64,
    /// Population rows.
    pub population: usize,
    /// `speed-<hash>` of what the surrogate depends on (its cache entry's name).
    pub key: String,
}

/// GO/NO-GO counts.
#[derive(Debug, Clone, Serialize)]
pub struct GoSummary {
    /// Cells of the map.
    pub cells: usize,
    /// GO cells.
    pub go: usize,
    /// Cell (m).
    pub cellsize: f64,
}

/// One target against its verified estimate.
#[derive(Debug, Clone, Serialize)]
pub struct TargetCheck {
    /// The target.
    pub target: f64,
    /// The estimate.
    pub estimate: Option<Share>,
    /// Whether the estimate reaches the target.
    pub met: Option<bool>,
    /// Whether the Wilson lower bound does.
    pub met_with_95_confidence: Option<bool>,
}

/// Both targets.
#[derive(Debug, Clone, Serialize)]
pub struct TargetsSummary {
    /// MMR_v against R_v (Monte Carlo on fresh samples).
    pub speed: TargetCheck,
    /// MMR_a against R_a (physics rides).
    pub accel: TargetCheck,
}

fn target_check(target: f64, s: Option<Share>) -> TargetCheck {
    TargetCheck {
        target,
        estimate: s,
        met: s.map(|s| s.value >= target),
        met_with_95_confidence: s.map(|s| s.ci95.0 >= target),
    }
}

/// The report of an outcome.
pub fn report(o: &Outcome) -> MissionReport<'_> {
    let s = &o.mission.spec;
    let h = &o.inputs.soil_ids;
    let height_range = o.inputs.height.as_ref().map(|g| {
        g.data()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            })
    });
    let slope_cells = o.inputs.slope_ids.as_ref().map(|g| {
        let nodata = g.geo().nodata as i32;
        let mut m: BTreeMap<String, usize> = BTreeMap::new();
        for &id in g.data() {
            let k = if id == nodata {
                "none".to_string()
            } else {
                id.to_string()
            };
            *m.entry(k).or_default() += 1;
        }
        m
    });
    let soil_cells = o
        .inputs
        .soil_cells
        .iter()
        .map(|(k, v)| (k.map_or("none".to_string(), |id| id.to_string()), *v))
        .collect();
    let rec = &o.speed.record;
    MissionReport {
        mission: &s.name,
        seed: s.seed,
        start: s.start,
        goal: s.goal,
        maps: MapsSummary {
            size: (h.ncols(), h.nrows()),
            cellsize: h.cellsize(),
            extent: h.extent(),
            height_range,
            slope_cells,
            height_nodata: o.inputs.height_nodata,
            soil_cells,
            table: o.inputs.table.table.clone(),
        },
        settings: &o.resolved,
        surrogate: SurrogateSummary {
            inputs: o
                .speed
                .schema
                .inputs
                .iter()
                .map(|i| (i.name.clone(), i.lower, i.upper, i.scale.name().to_string()))
                .collect(),
            calls: rec.calls,
            stop: format!("{:?}", rec.stop),
            final_min_u: rec.history.last().map(|it| it.criterion),
            pf_population: rec.pf_population,
            population: rec.population,
            key: o.speed.key_name.clone(),
        },
        accel_model: o.accel.as_ref().map(|a| AccelSummary {
            score: &a.score,
            ds: a.ds,
            output_delay: a.output_delay,
            key: a.key_name.as_deref(),
        }),
        kl_terms: &o.kl_terms,
        gonogo: GoSummary {
            cells: o.maps.gonogo.ncols() * o.maps.gonogo.nrows(),
            go: o.maps.gonogo.go_count(),
            cellsize: o.maps.gonogo.geo().cellsize,
        },
        path: &o.route,
        verification: &o.check,
        physics: o.physics.as_ref(),
        targets: TargetsSummary {
            speed: target_check(s.targets.speed, Some(o.check.mmr_v)),
            accel: target_check(s.targets.accel, o.physics.as_ref().map(|p| p.mmr_a)),
        },
    }
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    ormp_core::fsio::write_atomic(path, text.as_bytes()).map_err(|e| MissionError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn fig_err(path: &Path, source: ormp_viz::VizError) -> MissionError {
    MissionError::Figure {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `path.csv` (`x,y,s`: vertices and arc length).
fn write_path(route: &Route, file: &Path) -> Result<()> {
    let mut text = String::from("x,y,s\n");
    let mut s = 0.0;
    for (i, p) in route.path.iter().enumerate() {
        if i > 0 {
            let q = route.path[i - 1];
            s += (p[0] - q[0]).hypot(p[1] - q[1]);
        }
        text.push_str(&format!("{},{},{}\n", p[0], p[1], s));
    }
    write_text(file, &text)
}

fn overlays(m: &Mission, path: Option<&[[f64; 2]]>) -> Vec<Overlay> {
    let s = &m.spec;
    let mut v = Vec::new();
    if let Some(p) = path {
        v.push(Overlay::path(p.to_vec(), (220, 30, 30), "path"));
    }
    v.push(Overlay::markers(vec![s.start], (0, 160, 0), 6, "start"));
    v.push(Overlay::markers(vec![s.goal], (200, 0, 0), 6, "goal"));
    v
}

/// Draws `map.png`, `smr.png` and `gonogo.png` into `dir` (created), with the path when
/// there is one.
pub fn write_maps(
    m: &Mission,
    inputs: &Inputs,
    maps: &SmrGoNoGo,
    path: Option<&[[f64; 2]]>,
    dir: &Path,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| MissionError::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let ov = overlays(m, path);
    let name = &m.spec.name;
    let f = dir.join("map.png");
    let and_path = if path.is_some() { " and path" } else { "" };
    if let Some(h) = &inputs.height {
        let style = RasterStyle {
            title: format!("{name}: mean height{and_path}"),
            value_label: "height (m)".into(),
            legend: LegendKind::Continuous {
                min: None,
                max: None,
            },
            max_side_px: 800,
        };
        render_raster_with(h, &style, &ov, &f).map_err(|e| fig_err(&f, e))?;
    } else if let Some(ids) = &inputs.slope_ids {
        let nodata = ids.geo().nodata;
        let g = ids.map(|&v| f64::from(v));
        debug_assert_eq!(g.geo().nodata, nodata);
        let style = RasterStyle {
            title: format!("{name}: slope IDs{and_path}"),
            value_label: "slope ID".into(),
            legend: LegendKind::Continuous {
                min: None,
                max: None,
            },
            max_side_px: 800,
        };
        render_raster_with(&g, &style, &ov, &f).map_err(|e| fig_err(&f, e))?;
    }

    let f = dir.join("smr.png");
    let style = RasterStyle {
        title: format!("{name}: SMR (v >= {} m/s)", m.spec.thresholds.speed),
        value_label: "SMR".into(),
        legend: LegendKind::Continuous {
            min: Some(0.0),
            max: Some(1.0),
        },
        max_side_px: 800,
    };
    render_raster_with(&maps.smr, &style, &ov, &f).map_err(|e| fig_err(&f, e))?;

    let f = dir.join("gonogo.png");
    let g = &maps.gonogo;
    let data: Vec<f64> = g
        .mask()
        .iter()
        .zip(maps.smr.data())
        .map(|(&go, &v)| {
            if v == SMR_NODATA {
                SMR_NODATA
            } else if go {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let grid: Grid<f64> = maps.smr.with_data(data)?;
    let mut labels = BTreeMap::new();
    labels.insert(0, Category::colored("NO-GO", (90, 90, 90)));
    labels.insert(1, Category::colored("GO", (200, 230, 190)));
    let style = RasterStyle {
        title: format!("{name}: GO/NO-GO at R_v = {}", m.spec.targets.speed),
        value_label: "cell".into(),
        legend: LegendKind::Categorical { labels },
        max_side_px: 800,
    };
    render_raster_with(&grid, &style, &ov, &f).map_err(|e| fig_err(&f, e))
}

/// Draws the five figures into `dir`.
pub fn write_figures(o: &Outcome, dir: &Path) -> Result<()> {
    write_maps(&o.mission, &o.inputs, &o.maps, Some(&o.route.path), dir)?;

    let f = dir.join("surrogate.png");
    let hist = &o.speed.record.history;
    let u: Vec<(f64, f64)> = hist
        .iter()
        .filter(|it| it.criterion.is_finite())
        .map(|it| (it.calls as f64, it.criterion))
        .collect();
    let calls = (
        hist.first().map_or(0.0, |it| it.calls as f64),
        hist.last().map_or(1.0, |it| it.calls as f64),
    );
    let chart = LineChart {
        title: "speed surrogate: AK-MCS convergence".into(),
        x_label: "simulator calls".into(),
        y_label: "least U over the population".into(),
        series: vec![
            Series {
                name: "min U".into(),
                points: u,
            },
            Series {
                name: format!("stop at U = {}", o.mission.spec.surrogate.u_stop),
                points: vec![
                    (calls.0, o.mission.spec.surrogate.u_stop),
                    (calls.1.max(calls.0 + 1.0), o.mission.spec.surrogate.u_stop),
                ],
            },
        ],
        size: (800, 500),
    };
    line_chart(&chart, &f).map_err(|e| fig_err(&f, e))?;

    let f = dir.join("mmr_along_path.png");
    let along = &o.check.along;
    let end = along.last().map_or(1.0, |p| p.0);
    let mut pts = vec![(0.0, 1.0)];
    pts.extend(along.iter().copied());
    let t = o.mission.spec.targets.speed;
    let chart = LineChart {
        title: format!(
            "MMR_v along the path ({} fresh samples)",
            o.check.mmr_v.samples
        ),
        x_label: "distance driven (m)".into(),
        y_label: "MMR_v so far".into(),
        series: vec![
            Series {
                name: "MMR_v".into(),
                points: pts,
            },
            Series {
                name: format!("target R_v = {t}"),
                points: vec![(0.0, t), (end.max(1.0), t)],
            },
        ],
        size: (800, 500),
    };
    line_chart(&chart, &f).map_err(|e| fig_err(&f, e))?;
    Ok(())
}

/// Writes every file into `dir` (created): `path.csv`, `report.json`, `timings.json`,
/// `report.md`, the figures and `report.html`. Returns `report.json`'s text.
pub fn write_all(o: &Outcome, dir: &Path) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| MissionError::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    write_path(&o.route, &dir.join("path.csv"))?;
    let rep = report(o);
    let json = serde_json::to_string_pretty(&rep).map_err(|e| MissionError::Write {
        path: dir.join("report.json"),
        message: e.to_string(),
    })? + "\n";
    write_text(&dir.join("report.json"), &json)?;
    let timings: BTreeMap<&str, f64> = o.timings.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let t = serde_json::json!({
        "seconds": timings,
        "surrogate_from_cache": o.speed.cached,
        "results_from_cache": o.results_cached,
    });
    write_text(
        &dir.join("timings.json"),
        &(serde_json::to_string_pretty(&t).unwrap_or_default() + "\n"),
    )?;
    write_figures(o, dir)?;
    let md = crate::summary::markdown(o, &rep);
    write_text(&dir.join("report.md"), &md)?;
    crate::summary::write_html(o, &rep, dir)?;
    Ok(json)
}
