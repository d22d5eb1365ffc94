//! Case study `maps`: the synthetic maps of Chs. 3-5 (Figs. 3.10, 4.14, 5.8) as `.asc` rasters
//! and PNG figures.
//!
//! The dissertation's maps are pictures, not data; these are seeded stand-ins with the same
//! sizes and ID sets: 1046 x 707 slope and soil IDs 0-9 with 0 = water (Ch. 3), 60 x 60 maps
//! with six IDs (Ch. 4), and a 200 m x 200 m height field with Table 5.1's statistics and a
//! five-soil map (Ch. 5).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context as _;
use ormp_core::streams::{Streams, domains};
use ormp_viz::{Category, LegendKind, RasterStyle, render_raster};
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::asc::{id_grid_to_f64, write_asc};
use terrain_field::piecewise::PiecewiseOptions;
use terrain_field::slope::max_slope;
use terrain_field::table_fields::{IdGroup, piecewise_from_table};

use crate::synth::{Ch3MapConfig, ch3_maps, ch4_maps, ch5_maps};

/// Settings of the `maps` study. Every number is written down; there is no `Default`.
#[derive(Debug, Clone, Serialize)]
pub struct MapsConfig {
    /// Seed of all three map generators.
    pub seed: u64,
    /// Ch. 3 map generator settings.
    pub ch3: Ch3MapConfig,
    /// Ch. 4 cell size (m).
    pub ch4_cellsize: f64,
    /// Ch. 5 map side (m).
    pub ch5_side_m: f64,
    /// Ch. 5 cell size (m).
    pub ch5_cellsize: f64,
}

impl MapsConfig {
    /// The dissertation's map sizes.
    pub fn full(seed: u64) -> Self {
        MapsConfig {
            seed,
            ch3: Ch3MapConfig::DISSERTATION,
            ch4_cellsize: 1.0,
            ch5_side_m: 200.0,
            ch5_cellsize: 1.0,
        }
    }
    /// Small maps for CI smoke runs (same code paths).
    pub fn quick(seed: u64) -> Self {
        MapsConfig {
            seed,
            ch3: Ch3MapConfig {
                ncols: 210,
                nrows: 142,
                water_fraction: 0.08,
                water_length: 24.0,
                region_length: 12.0,
            },
            ch4_cellsize: 1.0,
            ch5_side_m: 200.0,
            ch5_cellsize: 4.0,
        }
    }
}

fn ids_style(title: &str, label: &str, water: bool) -> RasterStyle {
    let mut labels = BTreeMap::new();
    if water {
        labels.insert(0, Category::colored("water", (170, 210, 240)));
    }
    RasterStyle {
        title: title.into(),
        value_label: label.into(),
        legend: LegendKind::Categorical { labels },
        max_side_px: 900,
    }
}

fn save_ids(
    dir: &Path,
    stem: &str,
    ids: &Grid<i32>,
    style: &RasterStyle,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let g = id_grid_to_f64(ids);
    save(dir, stem, &g, style, outputs)
}

fn save(
    dir: &Path,
    stem: &str,
    g: &Grid<f64>,
    style: &RasterStyle,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let asc = dir.join(format!("{stem}.asc"));
    write_asc(&asc, g)?;
    let png = dir.join(format!("{stem}.png"));
    render_raster(g, style, &png).with_context(|| format!("rendering {stem}"))?;
    outputs.push(format!("{stem}.asc"));
    outputs.push(format!("{stem}.png"));
    Ok(())
}

fn id_shares(ids: &Grid<i32>) -> BTreeMap<i32, f64> {
    let mut counts = BTreeMap::new();
    for &v in ids.data() {
        *counts.entry(v).or_insert(0usize) += 1;
    }
    counts
        .into_iter()
        .map(|(k, n)| (k, n as f64 / ids.len() as f64))
        .collect()
}

/// Generates, writes and renders the maps; returns a JSON summary.
pub fn run(cfg: &MapsConfig, dir: &Path) -> anyhow::Result<serde_json::Value> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut outputs = Vec::new();

    let ch3 = ch3_maps(&cfg.ch3, cfg.seed)?;
    save_ids(
        dir,
        "ch3_slope_ids",
        &ch3.slope_ids,
        &ids_style("Ch. 3 slope IDs (cf. Fig. 3.10)", "slope ID", true),
        &mut outputs,
    )?;
    save_ids(
        dir,
        "ch3_soil_ids",
        &ch3.soil_ids,
        &ids_style("Ch. 3 soil IDs (cf. Fig. 3.10)", "soil ID", true),
        &mut outputs,
    )?;

    // One realization of Table 3.1's piecewise fields (Eqs. 3.10-3.16) over the ID maps:
    // slope over the slope IDs, cohesive strength over the soil IDs; water stays NODATA.
    // Stream 100 of the synth-maps domain: apart from the map layers' streams (0-10).
    let mut rng = Streams::new(cfg.seed)
        .domain(domains::SYNTH_MAPS)
        .stream(100);
    let t31 = terrain_field::tables::builtin::table_3_1();
    let opts = PiecewiseOptions::default();
    for (which, ids, param, stem, title, label) in [
        (
            IdGroup::Slope,
            &ch3.slope_ids,
            "slope",
            "ch3_slope_realization",
            "Ch. 3 slope, one realization (Table 3.1)",
            "slope (deg)",
        ),
        (
            IdGroup::Soil,
            &ch3.soil_ids,
            "cohesive_strength",
            "ch3_cohesion_realization",
            "Ch. 3 cohesive strength, one realization (Table 3.1)",
            "cohesive strength",
        ),
    ] {
        let set = piecewise_from_table(&t31, which, 1.0, None, opts)?;
        let k = set
            .names()
            .iter()
            .position(|n| *n == param)
            .context("parameter in Table 3.1")?;
        let field = set.prepare_map(ids)?.swap_remove(k);
        let mut g = field.sample(&mut rng);
        let nodata = g.geo().nodata;
        g.data_mut()
            .iter_mut()
            .filter(|v| v.is_nan())
            .for_each(|v| *v = nodata);
        let style = RasterStyle {
            title: title.into(),
            value_label: label.into(),
            legend: LegendKind::Continuous {
                min: None,
                max: None,
            },
            max_side_px: 900,
        };
        save(dir, stem, &g, &style, &mut outputs)?;
    }

    let ch4 = ch4_maps(cfg.ch4_cellsize, cfg.seed)?;
    save_ids(
        dir,
        "ch4_slope_ids",
        &ch4.slope_ids,
        &ids_style("Ch. 4 slope IDs (cf. Fig. 4.14a)", "slope ID", false),
        &mut outputs,
    )?;
    save_ids(
        dir,
        "ch4_soil_ids",
        &ch4.soil_ids,
        &ids_style("Ch. 4 soil IDs (cf. Fig. 4.14b)", "soil ID", false),
        &mut outputs,
    )?;

    let ch5 = ch5_maps(cfg.ch5_side_m, cfg.ch5_cellsize, cfg.seed)?;
    let cont = |title: &str, label: &str| RasterStyle {
        title: title.into(),
        value_label: label.into(),
        legend: LegendKind::Continuous {
            min: None,
            max: None,
        },
        max_side_px: 700,
    };
    save(
        dir,
        "ch5_height",
        &ch5.height,
        &cont("Ch. 5 height (cf. Fig. 5.8a)", "height (m)"),
        &mut outputs,
    )?;
    save_ids(
        dir,
        "ch5_soil_ids",
        &ch5.soil_ids,
        &ids_style("Ch. 5 soil IDs (cf. Fig. 5.8b)", "soil ID", false),
        &mut outputs,
    )?;
    let smax = max_slope(&ch5.height);
    save(
        dir,
        "ch5_max_slope",
        &smax,
        &cont("Ch. 5 maximum slope (Sec. 5.2.4.2)", "slope (deg)"),
        &mut outputs,
    )?;

    write_manifest_and_summary(
        cfg,
        dir,
        &outputs,
        &ch3.slope_ids,
        &ch3.soil_ids,
        &ch5.height,
        &smax,
    )
}

fn write_manifest_and_summary(
    cfg: &MapsConfig,
    dir: &Path,
    outputs: &[String],
    ch3_slope: &Grid<i32>,
    ch3_soil: &Grid<i32>,
    height: &Grid<f64>,
    smax: &Grid<f64>,
) -> anyhow::Result<serde_json::Value> {
    crate::write_manifest(dir, "maps", cfg, outputs)?;
    let (hmin, hmax) = height.min_max().unwrap_or((f64::NAN, f64::NAN));
    let hmean = height.data().iter().sum::<f64>() / height.len() as f64;
    let (_, smax_max) = smax.min_max().unwrap_or((f64::NAN, f64::NAN));
    Ok(serde_json::json!({
        "dir": dir.display().to_string(),
        "ch3": { "size": [ch3_slope.ncols(), ch3_slope.nrows()], "slope_id_shares": id_shares(ch3_slope), "soil_id_shares": id_shares(ch3_soil) },
        "ch5": { "height_min": hmin, "height_mean": hmean, "height_max": hmax, "max_slope_deg": smax_max },
        "outputs": outputs,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_maps_study_writes_every_output() {
        let dir = tempfile::tempdir().expect("tmp");
        let report = run(&MapsConfig::quick(3), dir.path()).expect("study runs");
        let outputs = report["outputs"].as_array().expect("list");
        assert_eq!(outputs.len(), 18);
        for o in outputs {
            let p = dir.path().join(o.as_str().expect("name"));
            assert!(
                std::fs::metadata(&p).expect("exists").len() > 100,
                "{}",
                p.display()
            );
        }
        let ch3 = terrain_field::asc::read_asc(dir.path().join("ch3_slope_ids.asc")).expect("asc");
        assert_eq!((ch3.ncols(), ch3.nrows()), (210, 142));
        let manifest: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("manifest.json")).expect("manifest"),
        )
        .expect("json");
        assert_eq!(manifest["config"]["seed"], 3);
    }
}
