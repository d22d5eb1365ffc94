//! Coloured raster maps with a legend: categorical (ID maps, GO/NO-GO) or continuous (height,
//! slope, SMR) with a colour bar.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;
use terrain_field::Grid;

use crate::overlay::{MapFrame, Overlay, draw_overlays};
use crate::palette::{categorical_color, viridis};
use crate::{
    FONT, MAX_CATEGORIES, MIN_SIDE_PX, Result, VizError, canvas, check_png_path, check_side,
    draw_err, ensure_font, invalid, save_png,
};

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Label and optional fixed colour of one category of a categorical legend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Category {
    /// Text beside the swatch.
    pub name: String,
    /// Colour; `None` takes the next colour of the qualitative palette.
    pub color: Option<Rgb>,
}

impl Category {
    /// A category with a label and a palette colour.
    pub fn named(name: impl Into<String>) -> Self {
        Category {
            name: name.into(),
            color: None,
        }
    }
    /// A category with a label and a fixed colour.
    pub fn colored(name: impl Into<String>, color: Rgb) -> Self {
        Category {
            name: name.into(),
            color: Some(color),
        }
    }
}

/// How the legend reads the values.
#[derive(Debug, Clone, PartialEq)]
pub enum LegendKind {
    /// Decide from the data: integers with at most 24 distinct values are categories.
    Auto,
    /// Integer categories; each value gets a swatch and a label (`labels` override "ID k").
    Categorical {
        /// Optional label and colour per value.
        labels: BTreeMap<i64, Category>,
    },
    /// A continuous colour bar between `min` and `max` (`None`: the data range).
    Continuous {
        /// Lower end of the colour bar.
        min: Option<f64>,
        /// Upper end of the colour bar.
        max: Option<f64>,
    },
}

/// Style of a raster figure.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterStyle {
    /// Title above the map.
    pub title: String,
    /// What the values are (legend heading), e.g. "soil ID" or "height (m)".
    pub value_label: String,
    /// Legend kind.
    pub legend: LegendKind,
    /// Largest side of the map area in pixels (the raster is scaled to fit), between
    /// [`crate::MIN_SIDE_PX`] and [`crate::MAX_SIDE_PX`].
    pub max_side_px: u32,
}

impl Default for RasterStyle {
    fn default() -> Self {
        RasterStyle {
            title: String::new(),
            value_label: "value".into(),
            legend: LegendKind::Auto,
            max_side_px: 800,
        }
    }
}

const LEFT: u32 = 70;
const TOP: u32 = 44;
const BOTTOM: u32 = 50;
const LEGEND_W: u32 = 190;
const NODATA_RGB: (u8, u8, u8) = (255, 255, 255);

/// Draws `grid` as a PNG at `path`: north up, one colour per cell, NODATA white, with world
/// coordinates on the axes and a legend on the right.
///
/// Errors ([`VizError::Invalid`]) when `path` does not end in `.png`, when
/// [`RasterStyle::max_side_px`] is outside `[MIN_SIDE_PX, MAX_SIDE_PX]`, for a categorical
/// legend of non-integer values or of more than [`MAX_CATEGORIES`] values, and for a colour
/// bar whose ends are not finite or not in order. The PNG is written atomically: a failure
/// leaves no half-written file, and an unwritable place is a [`VizError::Write`].
pub fn render_raster(grid: &Grid<f64>, style: &RasterStyle, path: &Path) -> Result<()> {
    render_raster_with(grid, style, &[], path)
}

/// [`render_raster`] with lines and markers drawn over the map (paths, mesh edges,
/// obstacles), in world coordinates; overlays with a label get a legend entry.
pub fn render_raster_with(
    grid: &Grid<f64>,
    style: &RasterStyle,
    overlays: &[Overlay],
    path: &Path,
) -> Result<()> {
    check_png_path(path)?;
    check_side(path, "the map size", style.max_side_px, MIN_SIDE_PX)?;
    ensure_font();
    let Some((lo, hi)) = grid.min_max() else {
        return Err(VizError::Empty {
            path: path.to_path_buf(),
            message: "every cell is NODATA".into(),
        });
    };
    let legend = resolve_legend(grid, &style.legend, lo, hi).map_err(|m| invalid(path, m))?;

    // Scale so the longer side is `max_side_px` (integer up-scaling for small maps).
    let (nc, nr) = (grid.ncols() as f64, grid.nrows() as f64);
    let scale = (style.max_side_px as f64 / nc.max(nr)).max(1e-3);
    let scale = if scale >= 1.0 { scale.floor() } else { scale };
    let map_w = ((nc * scale).round() as u32).clamp(1, style.max_side_px);
    let map_h = ((nr * scale).round() as u32).clamp(1, style.max_side_px);
    let width = LEFT + map_w + LEGEND_W;
    let height = (TOP + map_h + BOTTOM).max(TOP + 40 + 22 * legend_rows(&legend) as u32 + BOTTOM);
    let pixels = map_pixels(grid, &legend, map_w, map_h);
    let mut buf = canvas(path, width, height)?;
    {
        let backend = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(
            &mut buf,
            (width, height),
        )
        .map_err(|e| draw_err(path, e))?;
        let root = backend.into_drawing_area();
        draw_map(&root, grid, style, &legend, (map_w, map_h), pixels, path)?;
        let frame = MapFrame {
            left: LEFT as i32,
            top: TOP as i32,
            size: (map_w, map_h),
            extent: grid.extent(),
        };
        let legend_top = TOP as i32 + 40 + 22 * legend_rows(&legend) as i32;
        draw_overlays(
            &root,
            &frame,
            overlays,
            (LEFT + map_w + 20) as i32,
            legend_top,
            path,
        )?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    save_png(path, &buf, width, height)
}

/// The RGB pixels of the map area, `map_w x map_h`, row 0 at the top (north).
fn map_pixels(grid: &Grid<f64>, legend: &Resolved, map_w: u32, map_h: u32) -> Vec<u8> {
    let (nc, nr) = (grid.ncols() as f64, grid.nrows() as f64);
    let mut pixels = vec![0u8; (map_w as usize) * (map_h as usize) * 3];
    for py in 0..map_h {
        // Pixel row 0 is the top (north): grid row nrows-1.
        let row = grid.nrows()
            - 1
            - ((py as f64 + 0.5) / map_h as f64 * nr)
                .floor()
                .min(nr - 1.0) as usize;
        for px in 0..map_w {
            let col = ((px as f64 + 0.5) / map_w as f64 * nc)
                .floor()
                .min(nc - 1.0) as usize;
            let v = grid.data()[grid.index(col, row)];
            let rgb = if grid.is_nodata(v) {
                NODATA_RGB
            } else {
                legend.color(v)
            };
            let k = ((py as usize) * (map_w as usize) + px as usize) * 3;
            pixels[k..k + 3].copy_from_slice(&[rgb.0, rgb.1, rgb.2]);
        }
    }
    pixels
}

pub(crate) type Area<'a> =
    DrawingArea<BitMapBackend<'a, plotters::backend::RGBPixel>, plotters::coord::Shift>;

/// Draws the title, the map, its axes and the legend on `root`.
fn draw_map(
    root: &Area<'_>,
    grid: &Grid<f64>,
    style: &RasterStyle,
    legend: &Resolved,
    (map_w, map_h): (u32, u32),
    pixels: Vec<u8>,
    path: &Path,
) -> Result<()> {
    root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
    let title_font = (FONT, 20).into_font();
    let font = (FONT, 14).into_font();
    root.draw_text(&style.title, &title_font.color(&BLACK), (LEFT as i32, 12))
        .map_err(|e| draw_err(path, e))?;
    let image = BitMapElement::with_owned_buffer((LEFT as i32, TOP as i32), (map_w, map_h), pixels)
        .ok_or_else(|| draw_err(path, "raster buffer has the wrong size"))?;
    root.draw(&image).map_err(|e| draw_err(path, e))?;
    let frame = Rectangle::new(
        [
            (LEFT as i32 - 1, TOP as i32 - 1),
            ((LEFT + map_w) as i32, (TOP + map_h) as i32),
        ],
        BLACK,
    );
    root.draw(&frame).map_err(|e| draw_err(path, e))?;

    // Axes: world coordinates of the raster edges and the middle.
    let [xmin, ymin, xmax, ymax] = grid.extent();
    let style_txt = font.color(&BLACK);
    for (k, frac) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let x = xmin + frac * (xmax - xmin);
        let px = LEFT as i32 + (frac * map_w as f64) as i32 - if k == 0 { 0 } else { 18 };
        root.draw_text(&fmt_num(x), &style_txt, (px, (TOP + map_h + 6) as i32))
            .map_err(|e| draw_err(path, e))?;
        let y = ymin + frac * (ymax - ymin);
        let py = (TOP + map_h) as i32 - (frac * map_h as f64) as i32 - 7;
        root.draw_text(&fmt_num(y), &style_txt, (4, py))
            .map_err(|e| draw_err(path, e))?;
    }
    root.draw_text(
        "x (m)",
        &style_txt,
        ((LEFT + map_w / 2) as i32 - 15, (TOP + map_h + 26) as i32),
    )
    .map_err(|e| draw_err(path, e))?;
    root.draw_text("y (m)", &style_txt, (4, TOP as i32 - 22))
        .map_err(|e| draw_err(path, e))?;

    // Legend.
    let lx = (LEFT + map_w + 20) as i32;
    root.draw_text(&style.value_label, &style_txt, (lx, TOP as i32))
        .map_err(|e| draw_err(path, e))?;
    match legend {
        Resolved::Categorical(entries) => {
            for (k, (_, label, rgb)) in entries.iter().enumerate() {
                let y = TOP as i32 + 26 + 22 * k as i32;
                let c = RGBColor(rgb.0, rgb.1, rgb.2);
                root.draw(&Rectangle::new([(lx, y), (lx + 16, y + 16)], c.filled()))
                    .map_err(|e| draw_err(path, e))?;
                root.draw(&Rectangle::new([(lx, y), (lx + 16, y + 16)], BLACK))
                    .map_err(|e| draw_err(path, e))?;
                root.draw_text(label, &style_txt, (lx + 24, y + 1))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        Resolved::Continuous { min, max } => {
            let bar_h = map_h.clamp(60, 300) as i32;
            let top = TOP as i32 + 26;
            for i in 0..bar_h {
                let t = 1.0 - i as f64 / (bar_h - 1).max(1) as f64;
                let (r, g, b) = viridis(t);
                root.draw(&Rectangle::new(
                    [(lx, top + i), (lx + 20, top + i + 1)],
                    RGBColor(r, g, b).filled(),
                ))
                .map_err(|e| draw_err(path, e))?;
            }
            root.draw(&Rectangle::new([(lx, top), (lx + 20, top + bar_h)], BLACK))
                .map_err(|e| draw_err(path, e))?;
            for frac in [0.0, 0.25, 0.5, 0.75, 1.0] {
                let v = min + frac * (max - min);
                // Snap rounding noise at zero so the bar reads "0", not "4e-7".
                let v = if v.abs() < 1e-9 * (max - min).abs() {
                    0.0
                } else {
                    v
                };
                let y = top + bar_h - (frac * bar_h as f64) as i32 - 7;
                root.draw_text(&fmt_num(v), &style_txt, (lx + 26, y))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
    }
    Ok(())
}

enum Resolved {
    Categorical(Vec<(i64, String, (u8, u8, u8))>),
    Continuous { min: f64, max: f64 },
}

impl Resolved {
    fn color(&self, v: f64) -> (u8, u8, u8) {
        match self {
            Resolved::Categorical(entries) => {
                let key = v.round() as i64;
                entries
                    .iter()
                    .find(|e| e.0 == key)
                    .map_or((0, 0, 0), |e| e.2)
            }
            Resolved::Continuous { min, max } => {
                let span = max - min;
                viridis(if span > 0.0 { (v - min) / span } else { 0.5 })
            }
        }
    }
}

fn legend_rows(l: &Resolved) -> usize {
    match l {
        Resolved::Categorical(e) => e.len(),
        Resolved::Continuous { .. } => 14,
    }
}

/// The legend to draw, or why the requested one cannot be drawn.
fn resolve_legend(
    grid: &Grid<f64>,
    kind: &LegendKind,
    lo: f64,
    hi: f64,
) -> std::result::Result<Resolved, String> {
    let values = || grid.iter_cells().filter(|(_, _, v)| !grid.is_nodata(**v));
    let distinct = || {
        let mut vals: Vec<i64> = values().map(|(_, _, v)| v.round() as i64).collect();
        vals.sort_unstable();
        vals.dedup();
        vals
    };
    let categorical = |labels: &BTreeMap<i64, Category>| {
        if let Some((col, row, v)) = values().find(|(_, _, v)| v.fract() != 0.0) {
            return Err(format!(
                "a categorical legend needs integer values (IDs), but cell (column {col}, row \
                 {row} from the south) holds {v}; draw this map with a continuous legend"
            ));
        }
        let vals = distinct();
        if vals.len() > MAX_CATEGORIES {
            return Err(format!(
                "a categorical legend of {} distinct values is too many to draw (at most \
                 {MAX_CATEGORIES}); draw this map with a continuous legend",
                vals.len()
            ));
        }
        Ok(Resolved::Categorical(
            vals.iter()
                .enumerate()
                .map(|(k, &v)| {
                    let c = labels
                        .get(&v)
                        .cloned()
                        .unwrap_or_else(|| Category::named(format!("ID {v}")));
                    (v, c.name, c.color.unwrap_or_else(|| categorical_color(k)))
                })
                .collect(),
        ))
    };
    let continuous = |min: f64, max: f64| {
        if !(min.is_finite() && max.is_finite()) {
            return Err(format!(
                "the colour bar needs finite ends, got {min} to {max} (the raster holds \
                 infinite values, or the range given is not finite)"
            ));
        }
        if min > max {
            return Err(format!(
                "the colour bar's lower end {min} is above its upper end {max}"
            ));
        }
        Ok(Resolved::Continuous { min, max })
    };
    match kind {
        LegendKind::Categorical { labels } => categorical(labels),
        LegendKind::Continuous { min, max } => continuous(min.unwrap_or(lo), max.unwrap_or(hi)),
        LegendKind::Auto => {
            let all_int = values().all(|(_, _, v)| v.fract() == 0.0);
            if all_int && distinct().len() <= 24 {
                categorical(&BTreeMap::new())
            } else {
                continuous(lo, hi)
            }
        }
    }
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e5).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;

    fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(path).expect("png exists"),
        ));
        let mut reader = decoder.read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("png frame");
        buf.truncate(info.buffer_size());
        assert_eq!(info.color_type, png::ColorType::Rgb);
        (info.width, info.height, buf)
    }

    fn pixel(img: &(u32, u32, Vec<u8>), x: u32, y: u32) -> (u8, u8, u8) {
        let k = ((y * img.0 + x) * 3) as usize;
        (img.2[k], img.2[k + 1], img.2[k + 2])
    }

    #[test]
    fn id_map_colours_and_orientation() {
        // 4 x 2 map: south row IDs 1, north row IDs 2; the NE cell is NODATA.
        let g = Grid::from_fn(4, 2, GeoRef::default(), |c, r| {
            if r == 1 && c == 3 {
                -9999.0
            } else {
                (r + 1) as f64
            }
        })
        .expect("grid");
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("ids.png");
        let style = RasterStyle {
            max_side_px: 400,
            ..RasterStyle::default()
        };
        render_raster(&g, &style, &path).expect("render");
        let img = read_png(&path);
        // 100 px per cell; map starts at (LEFT, TOP). North row (top) = ID 2 = second colour.
        assert_eq!(pixel(&img, LEFT + 50, TOP + 50), categorical_color(1));
        assert_eq!(pixel(&img, LEFT + 50, TOP + 150), categorical_color(0));
        assert_eq!(pixel(&img, LEFT + 350, TOP + 50), NODATA_RGB);
        assert_eq!(img.0, LEFT + 400 + LEGEND_W);
    }

    #[test]
    fn continuous_map_spans_viridis() {
        let g = Grid::from_fn(50, 10, GeoRef::default(), |c, _| c as f64 * 0.37).expect("grid");
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("h.png");
        render_raster(
            &g,
            &RasterStyle {
                max_side_px: 500,
                ..RasterStyle::default()
            },
            &path,
        )
        .expect("render");
        let img = read_png(&path);
        assert_eq!(pixel(&img, LEFT + 5, TOP + 20), viridis(0.0));
        assert_eq!(pixel(&img, LEFT + 495, TOP + 20), viridis(1.0));
    }

    #[test]
    fn bad_requests_are_plain_errors_and_leave_nothing_behind() {
        let g = Grid::from_fn(50, 10, GeoRef::default(), |c, _| c as f64 * 0.37).expect("grid");
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("h.png");
        let draw = |style: &RasterStyle, path: &Path| {
            render_raster(&g, style, path)
                .expect_err("refused")
                .to_string()
        };
        for px in [0, 1, 15, 10_001, 100_000] {
            let style = RasterStyle {
                max_side_px: px,
                ..RasterStyle::default()
            };
            let e = draw(&style, &path);
            assert!(
                e.contains(&format!("{px} px")) && e.contains("between 16 and 10000 px"),
                "{e}"
            );
        }
        let e = draw(&RasterStyle::default(), &dir.path().join("h.jpg"));
        assert!(e.contains("must end in `.png`"), "{e}");
        let e = draw(&RasterStyle::default(), &dir.path().join("no/such/h.png"));
        assert!(
            e.contains("cannot write the figure") && e.contains("does not exist"),
            "{e}"
        );
        assert!(
            !e.contains("Error {") && !e.contains("Os {"),
            "no debug dump: {e}"
        );
        let cat = RasterStyle {
            legend: LegendKind::Categorical {
                labels: BTreeMap::new(),
            },
            ..RasterStyle::default()
        };
        let e = draw(&cat, &path);
        assert!(
            e.contains("needs integer values") && e.contains("continuous"),
            "{e}"
        );
        let many = Grid::from_fn(100, 2, GeoRef::default(), |c, _| c as f64).expect("grid");
        let e = render_raster(&many, &cat, &path)
            .expect_err("too many")
            .to_string();
        assert!(e.contains("100 distinct values"), "{e}");
        let bar = RasterStyle {
            legend: LegendKind::Continuous {
                min: Some(2.0),
                max: Some(1.0),
            },
            ..RasterStyle::default()
        };
        assert!(draw(&bar, &path).contains("above its upper end"));
        let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert!(left.is_empty(), "nothing written: {left:?}");
        // A good figure replaces an old file whole.
        std::fs::write(&path, b"old").expect("write");
        render_raster(&g, &RasterStyle::default(), &path).expect("render");
        assert_eq!(read_png(&path).0, LEFT + 800 + LEGEND_W);
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
    }

    #[test]
    fn all_nodata_is_an_error() {
        let g = Grid::filled(3, 3, GeoRef::default(), -9999.0).expect("grid");
        let e = render_raster(&g, &RasterStyle::default(), Path::new("/tmp/never.png"))
            .expect_err("empty");
        assert!(matches!(e, VizError::Empty { .. }));
    }
}
