//! Writing an [`SmrMapProduct`]: every map as `.asc` with a PNG beside it (legends with the
//! quantity and unit), the GO/NO-GO maps with the grid's NODATA where there is no data, and
//! a CSV of the slope/soil combinations.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ormp_viz::{Category, LegendKind, RasterStyle, render_raster};
use reliability::smr::NO_DATA;
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::asc::write_asc;

use crate::error::{MissionError, Result};
use crate::smr_maps::{GoNoGoMap, SmrMapProduct};

/// File stems and figure titles of the outputs.
#[derive(Debug, Clone)]
pub struct Stems {
    /// SMR map.
    pub smr: String,
    /// Speed at the mean inputs.
    pub speed_at_mean: String,
    /// Expected speed.
    pub expected_speed: String,
    /// Prefix of the GO/NO-GO maps (followed by the target, e.g. `go_nogo_rt0.9`).
    pub go_prefix: String,
    /// Combinations table (without `.csv`).
    pub combos: String,
    /// Prefix of every figure title (e.g. a dissertation figure to compare with).
    pub title_prefix: String,
    /// Longest side of the PNGs (pixels).
    pub max_side_px: u32,
}

impl Stems {
    /// `smr`, `speed_at_mean`, `expected_speed`, `go_nogo_rt{R}`, `combos`.
    pub fn standard() -> Stems {
        Stems {
            smr: "smr".into(),
            speed_at_mean: "speed_at_mean".into(),
            expected_speed: "expected_speed".into(),
            go_prefix: "go_nogo_rt".into(),
            combos: "combos".into(),
            title_prefix: String::new(),
            max_side_px: 800,
        }
    }
}

/// One written raster: its `.asc` and, where it has data, its PNG.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RasterFile {
    /// The `.asc`.
    pub asc: PathBuf,
    /// The PNG (none for a map without data).
    pub png: Option<PathBuf>,
}

/// One written GO/NO-GO map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoFile {
    /// Its target.
    pub r_t: f64,
    /// The raster.
    pub file: RasterFile,
}

/// Everything [`write_smr_product`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SmrMapFiles {
    /// The directory.
    pub dir: PathBuf,
    /// SMR.
    pub smr: RasterFile,
    /// Speed at the mean inputs.
    pub speed_at_mean: RasterFile,
    /// Expected speed.
    pub expected_speed: RasterFile,
    /// GO/NO-GO maps, in the job's target order.
    pub go_nogo: Vec<GoFile>,
    /// The combinations CSV (ID maps only).
    pub combos_csv: Option<PathBuf>,
}

/// A GO/NO-GO map as `f64` for writing: 0 / 1, `nodata` where [`NO_DATA`].
pub fn go_grid_f64(go: &Grid<u8>, nodata: f64) -> Grid<f64> {
    go.map(|&v| if v == NO_DATA { nodata } else { f64::from(v) })
}

/// Writes `grid` as `dir/stem.asc` and, if it has data, `dir/stem.png`.
pub fn write_raster(
    dir: &Path,
    stem: &str,
    grid: &Grid<f64>,
    title: &str,
    value_label: &str,
    legend: LegendKind,
    max_side_px: u32,
) -> Result<RasterFile> {
    let asc = dir.join(format!("{stem}.asc"));
    write_asc(&asc, grid)?;
    let has_data = grid.data().iter().any(|v| !grid.is_nodata(*v));
    let png = if has_data {
        let path = dir.join(format!("{stem}.png"));
        let style = RasterStyle {
            title: title.to_string(),
            value_label: value_label.to_string(),
            legend,
            max_side_px,
        };
        render_raster(grid, &style, &path).map_err(|source| MissionError::Figure {
            path: path.clone(),
            source,
        })?;
        Some(path)
    } else {
        None
    };
    Ok(RasterFile { asc, png })
}

/// The legend of GO/NO-GO maps.
pub fn go_legend() -> LegendKind {
    LegendKind::Categorical {
        labels: BTreeMap::from([
            (0, Category::colored("NO-GO", (200, 40, 40))),
            (1, Category::colored("GO", (40, 160, 60))),
        ]),
    }
}

/// Writes the product into `dir` (which must exist).
pub fn write_smr_product(p: &SmrMapProduct, dir: &Path, stems: &Stems) -> Result<SmrMapFiles> {
    let maps = &p.maps;
    let t = &stems.title_prefix;
    let cont = |min, max| LegendKind::Continuous { min, max };
    let px = stems.max_side_px;
    let smr = write_raster(
        dir,
        &stems.smr,
        &maps.smr,
        &format!("{t}SMR"),
        "SMR (-)",
        cont(Some(0.0), Some(1.0)),
        px,
    )?;
    let speed_at_mean = write_raster(
        dir,
        &stems.speed_at_mean,
        &maps.speed_at_mean,
        &format!("{t}speed at the mean inputs"),
        "V (m/s)",
        cont(None, None),
        px,
    )?;
    let expected_speed = write_raster(
        dir,
        &stems.expected_speed,
        &maps.expected_speed,
        &format!("{t}expected speed E[V]"),
        "V (m/s)",
        cont(None, None),
        px,
    )?;
    let nodata = maps.smr.geo().nodata;
    let go_nogo = p
        .go_maps
        .iter()
        .map(|g: &GoNoGoMap| {
            let file = write_raster(
                dir,
                &format!("{}{}", stems.go_prefix, g.r_t),
                &go_grid_f64(&g.grid, nodata),
                &format!("{t}GO/NO-GO at reliability target {}", g.r_t),
                "mobility",
                go_legend(),
                px,
            )?;
            Ok(GoFile { r_t: g.r_t, file })
        })
        .collect::<Result<Vec<_>>>()?;
    let combos_csv = if maps.combos.is_empty() {
        None
    } else {
        let path = dir.join(format!("{}.csv", stems.combos));
        write_combos(&path, p).map_err(|e| MissionError::Write {
            path: path.clone(),
            message: e.to_string(),
        })?;
        Some(path)
    };
    Ok(SmrMapFiles {
        dir: dir.to_path_buf(),
        smr,
        speed_at_mean,
        expected_speed,
        go_nogo,
        combos_csv,
    })
}

/// Any failure of [`write_combos`], for its message.
type WriteFailure = Box<dyn std::error::Error>;

fn write_combos(path: &Path, p: &SmrMapProduct) -> std::result::Result<(), WriteFailure> {
    let mut w = csv::Writer::from_writer(ormp_core::fsio::AtomicFile::create(path)?);
    w.write_record([
        "slope_id",
        "soil_id",
        "cells",
        "smr",
        "ci_lo",
        "ci_hi",
        "speed_at_mean",
        "expected_speed",
        "extrapolated_samples",
        "uncertain_samples",
    ])?;
    for (slope, soil, cells, c) in &p.maps.combos {
        w.write_record([
            slope.to_string(),
            soil.to_string(),
            cells.to_string(),
            c.smr.to_string(),
            c.ci95.0.to_string(),
            c.ci95.1.to_string(),
            c.speed_at_mean.to_string(),
            c.expected_speed.to_string(),
            c.extrapolated.to_string(),
            c.uncertain.to_string(),
        ])?;
    }
    w.into_inner().map_err(|e| e.to_string())?.commit()?;
    Ok(())
}
