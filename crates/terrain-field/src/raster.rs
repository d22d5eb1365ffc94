//! One entry point for raster files whatever their format: the extension picks the reader
//! (`.asc` ESRI ASCII grids through [`crate::asc`], `.tif` / `.tiff` GeoTIFFs through
//! [`crate::geotiff`]); both give the same [`Grid`] for the same raster.

use std::path::Path;

use crate::error::{FieldError, Result};
use crate::grid::Grid;
use crate::{asc, geotiff};

/// The raster formats that are read, by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RasterFormat {
    /// ESRI ASCII grid (`.asc`).
    Asc,
    /// GeoTIFF (`.tif`, `.tiff`).
    GeoTiff,
}

/// What the error for an unknown extension lists.
const SUPPORTED: &str = ".asc (ESRI ASCII grid), .tif or .tiff (GeoTIFF)";

impl RasterFormat {
    /// The format of `path` from its extension (any letter case), or an error naming the
    /// supported formats.
    pub fn of(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("asc") => Ok(RasterFormat::Asc),
            Some("tif" | "tiff") => Ok(RasterFormat::GeoTiff),
            other => Err(FieldError::Raster {
                path: path.to_path_buf(),
                message: format!(
                    "unknown raster format ({}); the supported formats are {SUPPORTED}",
                    other.map_or("no extension".to_string(), |e| format!("extension `.{e}`"))
                ),
            }),
        }
    }
}

/// Reads a height (or any real-valued) raster: [`asc::read_asc`] or
/// [`geotiff::read_geotiff`] by the extension of `path`.
pub fn read_height_raster(path: impl AsRef<Path>) -> Result<Grid<f64>> {
    let path = path.as_ref();
    match RasterFormat::of(path)? {
        RasterFormat::Asc => asc::read_asc(path),
        RasterFormat::GeoTiff => geotiff::read_geotiff(path),
    }
}

/// Reads an ID map (soil or slope IDs) keeping the file's integer NODATA:
/// [`asc::read_id_map`] or [`geotiff::read_geotiff_ids`] by the extension of `path`.
pub fn read_id_raster(path: impl AsRef<Path>) -> Result<Grid<i32>> {
    let path = path.as_ref();
    match RasterFormat::of(path)? {
        RasterFormat::Asc => asc::read_id_map(path),
        RasterFormat::GeoTiff => geotiff::read_geotiff_ids(path),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extensions_pick_the_format_in_any_case() {
        assert_eq!(
            RasterFormat::of(Path::new("a/b.ASC")).ok(),
            Some(RasterFormat::Asc)
        );
        assert_eq!(
            RasterFormat::of(Path::new("b.tif")).ok(),
            Some(RasterFormat::GeoTiff)
        );
        assert_eq!(
            RasterFormat::of(Path::new("b.TIFF")).ok(),
            Some(RasterFormat::GeoTiff)
        );
        let e = RasterFormat::of(Path::new("map.png"))
            .expect_err("png")
            .to_string();
        assert_eq!(
            e,
            "map.png: unknown raster format (extension `.png`); the supported formats are .asc \
             (ESRI ASCII grid), .tif or .tiff (GeoTIFF)"
        );
        let e = read_height_raster("heights").expect_err("none").to_string();
        assert!(
            e.starts_with("heights: unknown raster format (no extension)"),
            "{e}"
        );
    }
}
