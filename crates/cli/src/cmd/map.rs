//! `ormp map ...`: slope maps from height maps and PNG rendering of rasters.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::bail;
use clap::{Args, Subcommand, ValueEnum};
use ormp_viz::{Category, LegendKind, MAX_SIDE_PX, MIN_SIDE_PX, RasterStyle, render_raster};
use serde_json::json;
use terrain_field::Grid;
use terrain_field::asc::{read_asc, write_asc};
use terrain_field::slope::{directional_slope, max_slope};

use crate::output::emit_json;

#[derive(Debug, Subcommand)]
pub enum MapCmd {
    /// Slope (deg) from a height map: along a heading (Fig. 1.3) or the maximum (Sec. 5.2.4.2).
    Slope(SlopeArgs),
    /// Draws a raster as a coloured PNG with a legend.
    Render(RenderArgs),
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("direction").required(true).args(["heading", "max"])))]
pub struct SlopeArgs {
    /// Height map (.asc, metres).
    #[arg(long)]
    height: PathBuf,
    /// Heading in degrees (any finite value), counter-clockwise from +x (east); positive
    /// slope is uphill.
    #[arg(long, allow_negative_numbers = true)]
    heading: Option<f64>,
    /// The maximum slope over all headings (the worst case).
    #[arg(long)]
    max: bool,
    /// Output slope map (.asc).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum LegendArg {
    /// Integer values with few distinct values are categories, others continuous.
    Auto,
    /// One swatch per integer value (ID maps, GO/NO-GO).
    Categorical,
    /// A colour bar.
    Continuous,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Raster to draw (.asc).
    raster: PathBuf,
    /// Output PNG (the name must end in `.png`).
    #[arg(long)]
    out: PathBuf,
    /// Figure title (default: the file name).
    #[arg(long)]
    title: Option<String>,
    /// Legend heading: the quantity and its unit, e.g. "height (m)" or "soil ID"
    /// (default: the raster's file name without `.asc`, e.g. `slope_deg`).
    #[arg(long)]
    label: Option<String>,
    /// Legend kind; `categorical` needs integer values (at most 64 distinct).
    #[arg(long, value_enum, default_value = "auto")]
    legend: LegendArg,
    /// Category labels, e.g. `0=water,1=sand` (categorical legends).
    #[arg(long, value_name = "V=NAME,...", allow_hyphen_values = true)]
    names: Option<String>,
    /// Colour-bar range `MIN,MAX`, finite with MIN below MAX (continuous legends).
    #[arg(long, value_name = "MIN,MAX", allow_hyphen_values = true)]
    range: Option<String>,
    /// Longest side of the map in pixels, between 16 and 10000.
    #[arg(long, default_value_t = 800, allow_negative_numbers = true)]
    size: i64,
}

pub fn run(cmd: MapCmd) -> anyhow::Result<()> {
    match cmd {
        MapCmd::Slope(a) => slope(a),
        MapCmd::Render(a) => render(a),
    }
}

fn slope(a: SlopeArgs) -> anyhow::Result<()> {
    let h = read_asc(&a.height)?;
    let (s, kind) = match a.heading {
        Some(deg) => (directional_slope(&h, deg)?, format!("heading {deg} deg")),
        None => (max_slope(&h), "max".to_string()),
    };
    write_asc(&a.out, &s)?;
    let (lo, hi) = s.min_max().unwrap_or((f64::NAN, f64::NAN));
    emit_json(
        &json!({ "out": a.out.display().to_string(), "slope": kind, "min_deg": lo, "max_deg": hi }),
        None,
    )
}

fn render(a: RenderArgs) -> anyhow::Result<()> {
    let size = match u32::try_from(a.size) {
        Ok(px) if (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&px) => px,
        _ => bail!(
            "--size {}: the map's longest side must be between {MIN_SIDE_PX} and {MAX_SIDE_PX} px",
            a.size
        ),
    };
    let grid = read_asc(&a.raster)?;
    let labels = parse_names(a.names.as_deref())?;
    let (min, max) = match &a.range {
        Some(r) => {
            let (lo, hi) = r
                .split_once(',')
                .and_then(|(lo, hi)| {
                    Some((
                        lo.trim().parse::<f64>().ok()?,
                        hi.trim().parse::<f64>().ok()?,
                    ))
                })
                .ok_or_else(|| anyhow::anyhow!("--range `{r}`: expected MIN,MAX like `0,1`"))?;
            if !(lo.is_finite() && hi.is_finite()) {
                bail!("--range `{r}`: MIN and MAX must be finite numbers");
            }
            if !(lo < hi) {
                bail!("--range `{r}`: MIN must be below MAX");
            }
            (Some(lo), Some(hi))
        }
        None => (None, None),
    };
    if matches!(a.legend, LegendArg::Categorical) {
        check_categorical(&grid, &a.raster)?;
    }
    let legend = match a.legend {
        LegendArg::Auto if labels.is_empty() => LegendKind::Auto,
        LegendArg::Auto | LegendArg::Categorical => LegendKind::Categorical { labels },
        LegendArg::Continuous => LegendKind::Continuous { min, max },
    };
    let stem = |p: &std::path::Path| {
        p.file_stem()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let title = a.title.unwrap_or_else(|| {
        a.raster
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let style = RasterStyle {
        title,
        value_label: a.label.unwrap_or_else(|| stem(&a.raster)),
        legend,
        max_side_px: size,
    };
    render_raster(&grid, &style, &a.out)?;
    emit_json(
        &json!({ "out": a.out.display().to_string(), "ncols": grid.ncols(), "nrows": grid.nrows() }),
        None,
    )
}

/// `--names 0=water,1=sand` as category labels.
fn parse_names(names: Option<&str>) -> anyhow::Result<BTreeMap<i64, Category>> {
    let mut labels = BTreeMap::new();
    for item in names
        .unwrap_or_default()
        .split(',')
        .filter(|s| !s.trim().is_empty())
    {
        let Some((v, name)) = item.split_once('=') else {
            bail!("--names item `{item}`: expected VALUE=NAME, like `0=water`");
        };
        let v: i64 = v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--names item `{item}`: `{v}` is not an integer"))?;
        labels.insert(v, Category::named(name.trim()));
    }
    Ok(labels)
}

/// Refuses `--legend categorical` for a raster with non-integer values (a continuous map).
fn check_categorical(grid: &Grid<f64>, raster: &std::path::Path) -> anyhow::Result<()> {
    let mut cells = grid.iter_cells().filter(|(_, _, v)| !grid.is_nodata(**v));
    if let Some((col, row, v)) = cells.find(|(_, _, v)| v.fract() != 0.0) {
        bail!(
            "--legend categorical: {} is a continuous map (cell column {col}, row {row} from the \
             south holds {v}, not an integer ID); use --legend continuous or auto",
            raster.display()
        );
    }
    Ok(())
}
