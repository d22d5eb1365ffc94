//! Single-band GeoTIFF rasters: heights ([`read_geotiff`]) and ID maps ([`read_geotiff_ids`])
//! read into the same [`Grid`](crate::Grid)s as their `.asc` equivalents, and written back
//! ([`write_geotiff`]) so that rasters round-trip, through the pure-Rust `tiff` crate.
//!
//! **What is read.** The first image (IFD) of a classic or BigTIFF file, with one sample per
//! pixel of type `u8`, `i8`, `u16`, `i16`, `u32`, `i32`, `f32` or `f64`, in strips or tiles,
//! uncompressed, LZW, Deflate or PackBits (with or without a predictor). Later images, such
//! as GDAL's overviews, are ignored. Every sample type converts to `f64` exactly.
//!
//! **Georeference.** From `ModelPixelScaleTag` (33550) with one `ModelTiepointTag` (33922),
//! or from a `ModelTransformationTag` (34264) without rotation or shear. The tie point may sit
//! at any raster point. `GTRasterTypeGeoKey` (1025) of the `GeoKeyDirectoryTag` (34735) says
//! whether raster coordinates name pixel corners (`PixelIsArea`, 1, the default when the key or
//! the directory is absent) or pixel centres (`PixelIsPoint`, 2, which moves the raster's
//! corner half a cell left and up, as GDAL does). Pixels must be square (relative difference
//! of the two scales at most [`SQUARE_TOLERANCE`]) and the raster north-up. The CRS keys are
//! not read: ORMP works in one metric plane.
//!
//! **Rows.** A TIFF stores the northern row first; a [`Grid`](crate::Grid) has row 0 at the
//! south, so rows are flipped on the way in and out, exactly as [`crate::asc`] does: a GeoTIFF
//! and the `.asc` of the same raster give equal grids.
//!
//! **NODATA.** From `GDAL_NODATA` (42113, ASCII), `-9999` when absent (the `.asc` default).
//! Cells equal to it are NODATA and keep it, as `read_asc` keeps `NODATA_value` (`f32`
//! samples are compared in `f32`, as GDAL does). A NaN or infinite `GDAL_NODATA` cannot be a
//! grid's NODATA (a `.asc` NODATA is finite): such cells become [`NODATA_FOR_NAN`], which is
//! then the grid's NODATA, and a valid cell that holds that value is refused. Every other
//! cell must be finite.
//!
//! **Memory.** Before anything is decoded, the first directory's tags must declare no more
//! value bytes than the file holds, and the raster (its `f64` grid plus the decoded samples)
//! must fit the memory budget ([`ormp_core::budget`]) and be no larger than the file's bytes
//! can decode to: at most [`max_expansion`] decoded bytes per byte of file for its compression
//! (1 uncompressed). The decoder's limits are then set to that size (and tag values and
//! compressed chunks to the file's size). So a header claiming 10^10 cells is refused without
//! allocating, and a grid read from `n` bytes has at most `n * max_expansion(compression)`
//! cells.
//!
//! **Refused, with messages naming the tag:** more than one sample per pixel, bit depths other
//! than 8/16/32/64 and sample formats other than the above, `WhiteIsZero` (the decoder would
//! invert the values), other compressions (JPEG, ...), missing georeference tags, several tie
//! points (ground control points: rectify first), a rotated or sheared transformation, both a
//! transformation and a tie point, non-square or south-up pixels, and unknown raster types.
//!
//! ```
//! use terrain_field::geotiff::{format_geotiff, parse_geotiff, GeoTiffOptions};
//! use terrain_field::{GeoRef, Grid};
//! let geo = GeoRef { xll: 500.0, yll: 4000.0, cellsize: 2.0, nodata: -9999.0 };
//! let g = Grid::from_fn(3, 2, geo, |c, r| (c + 10 * r) as f64).unwrap();
//! let bytes = format_geotiff(&g, &GeoTiffOptions::default()).unwrap();
//! let back = parse_geotiff(&bytes, std::path::Path::new("<memory>")).unwrap();
//! assert_eq!(back, g);
//! ```

mod georef;
mod read;
mod scan;
mod write;

use std::path::Path;

use crate::error::FieldError;

pub use read::{parse_geotiff, parse_geotiff_ids, read_geotiff, read_geotiff_ids};
pub use write::{
    GeoTiffOptions, SampleType, TiffCompression, format_geotiff, write_geotiff, write_geotiff_with,
};

/// `ModelPixelScaleTag`: `(ScaleX, ScaleY, ScaleZ)`, the cell size along x and y.
pub const MODEL_PIXEL_SCALE_TAG: u16 = 33550;
/// `ModelTiepointTag`: `(I, J, K, X, Y, Z)`, raster point `(I, J)` at world point `(X, Y)`.
pub const MODEL_TIEPOINT_TAG: u16 = 33922;
/// `ModelTransformationTag`: a 4 x 4 raster-to-world matrix, row-major.
pub const MODEL_TRANSFORMATION_TAG: u16 = 34264;
/// `GeoKeyDirectoryTag`: the GeoKeys, of which ORMP reads `GTRasterTypeGeoKey`.
pub const GEO_KEY_DIRECTORY_TAG: u16 = 34735;
/// `GTRasterTypeGeoKey`: 1 `PixelIsArea`, 2 `PixelIsPoint`.
pub const GT_RASTER_TYPE_GEO_KEY: u16 = 1025;
/// `GDAL_NODATA`: the NODATA value as ASCII text.
pub const GDAL_NODATA_TAG: u16 = 42113;

/// The NODATA value of a grid read from a GeoTIFF whose `GDAL_NODATA` is NaN or infinite
/// (the `.asc` default).
pub const NODATA_FOR_NAN: f64 = -9999.0;

/// Largest relative difference `|ScaleX - ScaleY| / ScaleX` read as square pixels (the two
/// scales of a square raster written in decimal may differ in the last bits).
pub const SQUARE_TOLERANCE: f64 = 1e-9;

/// The most bytes that one byte of a file in `compression` (the TIFF `Compression` tag) may
/// decode to, or `None` for a compression that is not read.
///
/// Uncompressed: 1. PackBits (32773): 64 (a two-byte run code repeats a byte 128 times).
/// Deflate (8, 32946): 1032 (deflate's largest ratio: a 258-byte match in at most two bits).
/// LZW (5): 4096 (a code is at least 9 bits and decodes to at most its table's 4096 bytes).
pub fn max_expansion(compression: u16) -> Option<u64> {
    match compression {
        1 => Some(1),
        32773 => Some(64),
        8 | 32946 => Some(1032),
        5 => Some(4096),
        _ => None,
    }
}

/// The largest [`max_expansion`] of any compression read: a grid parsed from `n` bytes has
/// at most `n * MAX_EXPANSION` cells.
pub const MAX_EXPANSION: u64 = 4096;

/// A [`FieldError::Raster`] of `path`.
fn raster_error(path: &Path, message: impl Into<String>) -> FieldError {
    FieldError::Raster {
        path: path.to_path_buf(),
        message: message.into(),
    }
}
