//! # ormp-viz
//!
//! Figures for ORMP, drawn as PNG with an embedded font (DejaVu Sans), so they render the same
//! on any machine: coloured raster maps with a legend ([`render_raster`]; soil/slope-ID maps,
//! height maps, SMR and GO/NO-GO maps) and line charts ([`line_chart`]); and self-contained
//! HTML reports that embed such figures ([`html::HtmlReport`]: one file, no external
//! resource, opens offline in any browser).
//!
//! Architecture invariant: this crate draws; it computes nothing that a figure's caption
//! would quote.

mod chart;
pub mod html;
mod overlay;
mod palette;
mod raster;

pub use chart::{LineChart, Series, line_chart};
pub use overlay::Overlay;
pub use palette::{categorical_color, viridis};
pub use raster::{Category, LegendKind, RasterStyle, Rgb, render_raster, render_raster_with};

use std::path::{Path, PathBuf};

/// Smallest accepted map side ([`RasterStyle::max_side_px`]), in pixels.
pub const MIN_SIDE_PX: u32 = 16;
/// Smallest accepted chart side ([`LineChart::size`]), in pixels: room for the axes.
pub const MIN_CHART_PX: u32 = 120;
/// Largest accepted side of a map or a chart, in pixels.
pub const MAX_SIDE_PX: u32 = 10_000;
/// Most categories a categorical legend draws (one swatch each).
pub const MAX_CATEGORIES: usize = 64;

/// Result alias of this crate.
pub type Result<T, E = VizError> = std::result::Result<T, E>;

/// Errors while drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The drawing backend failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// Output file.
        path: PathBuf,
        /// Backend message.
        message: String,
    },
    /// Nothing to draw (every cell NODATA, an empty series, ...).
    #[error("nothing to draw in {path}: {message}")]
    Empty {
        /// Output file.
        path: PathBuf,
        /// What was empty.
        message: String,
    },
    /// A figure that cannot be drawn as asked: a size out of range, a file name without
    /// `.png`, a categorical legend of non-integer values, a bad colour-bar range.
    #[error("cannot draw {path}: {message}")]
    Invalid {
        /// Output file.
        path: PathBuf,
        /// What is wrong, in plain words.
        message: String,
    },
    /// The PNG could not be written (the directory does not exist, no permission, ...).
    #[error("cannot write the figure {path}: {message}")]
    Write {
        /// Output file.
        path: PathBuf,
        /// Why, in plain words.
        message: String,
    },
    /// A figure for an HTML report that cannot be embedded: the file is missing or
    /// unreadable, or its bytes are not a PNG that decodes.
    #[error("cannot embed the figure {figure} in the report: {message}")]
    Figure {
        /// The figure: its file (in backticks) or, for bytes, its caption.
        figure: String,
        /// What is wrong, in plain words.
        message: String,
    },
    /// An HTML report could not be written (the directory does not exist, no permission,
    /// ...).
    #[error("cannot write the report {path}: {message}")]
    Report {
        /// Output file.
        path: PathBuf,
        /// Why, in plain words.
        message: String,
    },
    /// The figure would exceed the memory budget ([`ormp_core::budget`]).
    #[error("cannot draw {path}: {source}")]
    TooLarge {
        /// Output file.
        path: PathBuf,
        /// The budget error, with the estimate (boxed: it is rare and large).
        #[source]
        source: Box<ormp_core::CoreError>,
    },
}

const FONT: &str = "sans-serif";

/// Registers the embedded font with the text renderer once per process.
fn ensure_font() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the `dejavu` crate; a failure here
        // would only mean text is not drawn, never a crash.
        let _ = plotters::style::register_font(
            FONT,
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> VizError {
    VizError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn invalid(path: &Path, message: impl Into<String>) -> VizError {
    VizError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Refuses an output name that does not end in `.png` (the only format written).
fn check_png_path(path: &Path) -> Result<()> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png || path.file_stem().is_none_or(|s| s.is_empty()) {
        return Err(invalid(
            path,
            "the file name must end in `.png` (figures are written as PNG only)",
        ));
    }
    Ok(())
}

/// Refuses a side of `px` pixels outside `[min, MAX_SIDE_PX]`; `what` names the setting.
fn check_side(path: &Path, what: &str, px: u32, min: u32) -> Result<()> {
    if !(min..=MAX_SIDE_PX).contains(&px) {
        return Err(invalid(
            path,
            format!(
                "{what} of {px} px is out of range: it must be between {min} and {MAX_SIDE_PX} px"
            ),
        ));
    }
    Ok(())
}

/// A white RGB canvas of `width x height` pixels, refused over the memory budget.
fn canvas(path: &Path, width: u32, height: u32) -> Result<Vec<u8>> {
    let (w, h) = (width as usize, height as usize);
    // The canvas, and the encoded PNG at worst as large again.
    let bytes = ormp_core::budget::bytes_for::<[u8; 6]>(&[w, h]);
    ormp_core::budget::check(format!("a figure of {width} x {height} px"), bytes).map_err(
        |source| VizError::TooLarge {
            path: path.to_path_buf(),
            source: Box::new(source),
        },
    )?;
    Ok(vec![255; w * h * 3])
}

/// Encodes the RGB `pixels` as PNG and writes them to `path` atomically (a temporary file
/// beside it, renamed when complete), so a failure never leaves a half-written figure.
fn save_png(path: &Path, pixels: &[u8], width: u32, height: u32) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| draw_err(path, e))?;
        w.write_image_data(pixels).map_err(|e| draw_err(path, e))?;
        w.finish().map_err(|e| draw_err(path, e))?;
    }
    ormp_core::fsio::write_atomic(path, &bytes).map_err(|e| VizError::Write {
        path: path.to_path_buf(),
        message: write_reason(path, &e),
    })
}

/// The reason a write failed, in plain words (without repeating the path).
fn write_reason(path: &Path, e: &ormp_core::CoreError) -> String {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match e {
        ormp_core::CoreError::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound if !dir.is_dir() => {
                format!("the directory `{}` does not exist", dir.display())
            }
            std::io::ErrorKind::PermissionDenied => {
                format!(
                    "no permission to write in the directory `{}`",
                    dir.display()
                )
            }
            _ => source.to_string(),
        },
        other => other.to_string(),
    }
}
