//! Where a GeoTIFF's raster lies: its lower-left corner and square cell size, from the pixel
//! scale and tie point or the transformation matrix, and the raster type (pixel corners or
//! centres) from the GeoKey directory.

use std::path::Path;

use super::{SQUARE_TOLERANCE, raster_error};
use crate::error::Result;

/// The georeferencing tags of a GeoTIFF's first image, as read (`None`: absent).
#[derive(Debug, Clone, Default)]
pub(super) struct GeoTags {
    /// `ModelPixelScaleTag`.
    pub scale: Option<Vec<f64>>,
    /// `ModelTiepointTag`.
    pub tiepoints: Option<Vec<f64>>,
    /// `ModelTransformationTag`.
    pub transform: Option<Vec<f64>>,
    /// `GeoKeyDirectoryTag`.
    pub keys: Option<Vec<u16>>,
}

/// What raster coordinates name (`GTRasterTypeGeoKey`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RasterType {
    /// `RasterPixelIsArea` (1): raster point `(0, 0)` is the upper-left corner of the
    /// upper-left pixel.
    Area,
    /// `RasterPixelIsPoint` (2): raster point `(0, 0)` is the centre of the upper-left pixel.
    Point,
}

/// The lower-left corner and cell size of a raster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Placement {
    /// World x of the raster's western edge.
    pub xll: f64,
    /// World y of the raster's southern edge.
    pub yll: f64,
    /// Side of a square cell.
    pub cellsize: f64,
}

/// The raster type of a GeoKey directory: `PixelIsArea` unless `GTRasterTypeGeoKey` says
/// otherwise. A malformed directory is an error, not a silent default.
pub(super) fn raster_type(keys: &[u16], path: &Path) -> Result<RasterType> {
    let err = |m: String| raster_error(path, m);
    if keys.len() < 4 {
        return Err(err(format!(
            "GeoKeyDirectoryTag (34735) holds {} values, fewer than its 4-value header",
            keys.len()
        )));
    }
    if keys[0] != 1 {
        return Err(err(format!(
            "GeoKeyDirectoryTag (34735) has KeyDirectoryVersion {}; GeoTIFF's is 1",
            keys[0]
        )));
    }
    let n = usize::from(keys[3]);
    let Some(entries) = keys.get(4..4 + 4 * n) else {
        return Err(err(format!(
            "GeoKeyDirectoryTag (34735) declares {n} keys but holds only {} values (4 + 4 per key)",
            keys.len()
        )));
    };
    let mut found = None;
    for key in entries.chunks_exact(4) {
        if key[0] != super::GT_RASTER_TYPE_GEO_KEY {
            continue;
        }
        if key[1] != 0 || key[2] != 1 {
            return Err(err(format!(
                "GTRasterTypeGeoKey (1025) is not one SHORT value in the directory (location {}, \
                 count {})",
                key[1], key[2]
            )));
        }
        let t = match key[3] {
            1 => RasterType::Area,
            2 => RasterType::Point,
            v => {
                return Err(err(format!(
                    "GTRasterTypeGeoKey (1025) = {v} is neither RasterPixelIsArea (1) nor \
                     RasterPixelIsPoint (2)"
                )));
            }
        };
        if found.is_some_and(|f| f != t) {
            return Err(err(
                "GTRasterTypeGeoKey (1025) appears twice with different values".into(),
            ));
        }
        found = Some(t);
    }
    Ok(found.unwrap_or(RasterType::Area))
}

/// A raster point `(i, j)` at world point `(x, y)`, with the cell size along x and y (y
/// positive for a north-up raster) and where they were read, for messages.
struct Anchor {
    i: f64,
    j: f64,
    x: f64,
    y: f64,
    sx: f64,
    sy: f64,
    source: &'static str,
}

/// The placement of an `ncols x nrows` raster from its georeferencing tags.
pub(super) fn placement(
    tags: &GeoTags,
    ncols: usize,
    nrows: usize,
    path: &Path,
) -> Result<Placement> {
    let err = |m: &str| raster_error(path, m);
    let kind = match &tags.keys {
        Some(keys) => raster_type(keys, path)?,
        None => RasterType::Area,
    };
    let a = match (&tags.transform, &tags.scale, &tags.tiepoints) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(err(
                "has both a ModelTransformationTag (34264) and a ModelPixelScaleTag (33550) or \
                 ModelTiepointTag (33922); GeoTIFF uses one or the other, so where the raster \
                 lies is ambiguous",
            ));
        }
        (Some(m), None, None) => from_transform(m, path)?,
        (None, Some(s), Some(t)) => from_scale_and_tie(s, t, path)?,
        (None, None, None) => {
            return Err(err(
                "not georeferenced: it has neither ModelPixelScaleTag (33550) with \
                 ModelTiepointTag (33922) nor ModelTransformationTag (34264)",
            ));
        }
        (None, Some(_), None) => {
            return Err(err(
                "has a ModelPixelScaleTag (33550) but no ModelTiepointTag (33922): where the \
                 raster lies is unknown",
            ));
        }
        (None, None, Some(_)) => {
            return Err(err(
                "has a ModelTiepointTag (33922) but no ModelPixelScaleTag (33550): the cell size \
                 is unknown",
            ));
        }
    };
    let cellsize = check_scale(&a, path)?;
    // Under PixelIsPoint the anchor is a pixel centre: the raster's corner is half a cell
    // further left and up. `y` is computed from the southern edge so that a tie point at
    // the lower-left corner (row `nrows`) gives `yll` exactly.
    let half = if kind == RasterType::Point { 0.5 } else { 0.0 };
    let xll = a.x - (a.i + half) * cellsize;
    let yll = a.y - (nrows as f64 - a.j - half) * cellsize;
    let (xmax, ymax) = (xll + ncols as f64 * cellsize, yll + nrows as f64 * cellsize);
    if !(xll.is_finite() && yll.is_finite() && xmax.is_finite() && ymax.is_finite()) {
        return Err(raster_error(
            path,
            format!(
                "the raster's extent is not finite: corner ({xll}, {yll}) plus {ncols} x {nrows} \
                 cells of {cellsize}"
            ),
        ));
    }
    Ok(Placement { xll, yll, cellsize })
}

/// The anchor of a `ModelTransformationTag` (raster `(0, 0)` at its translation), refusing
/// rotation and shear.
fn from_transform(m: &[f64], path: &Path) -> Result<Anchor> {
    let err = |m: String| raster_error(path, m);
    if m.len() != 16 {
        return Err(err(format!(
            "ModelTransformationTag (34264) holds {} values, not the 16 of a 4 x 4 matrix",
            m.len()
        )));
    }
    let (a, b, d, e, f, h) = (m[0], m[1], m[3], m[4], m[5], m[7]);
    if ![a, b, d, e, f, h].iter().all(|v| v.is_finite()) {
        return Err(err(
            "ModelTransformationTag (34264) holds a value that is not a finite number".into(),
        ));
    }
    if b != 0.0 || e != 0.0 {
        return Err(err(format!(
            "ModelTransformationTag (34264) rotates or shears the raster (terms [0][1] = {b}, \
             [1][0] = {e}); ORMP reads north-up rasters: warp it first (e.g. gdalwarp)"
        )));
    }
    Ok(Anchor {
        i: 0.0,
        j: 0.0,
        x: d,
        y: h,
        sx: a,
        sy: -f,
        source: "ModelTransformationTag (34264) terms [0][0] and -[1][1]",
    })
}

/// The anchor of a pixel scale and one tie point.
fn from_scale_and_tie(scale: &[f64], tie: &[f64], path: &Path) -> Result<Anchor> {
    let err = |m: String| raster_error(path, m);
    if !(2..=3).contains(&scale.len()) {
        return Err(err(format!(
            "ModelPixelScaleTag (33550) holds {} values, not (ScaleX, ScaleY, ScaleZ)",
            scale.len()
        )));
    }
    if tie.is_empty() || tie.len() % 6 != 0 {
        return Err(err(format!(
            "ModelTiepointTag (33922) holds {} values, not a multiple of 6 (I, J, K, X, Y, Z per \
             tie point)",
            tie.len()
        )));
    }
    if tie.len() > 6 {
        return Err(err(format!(
            "ModelTiepointTag (33922) holds {} tie points; ORMP reads one tie point with a pixel \
             scale (several are ground control points: rectify the raster first, e.g. gdalwarp)",
            tie.len() / 6
        )));
    }
    if ![tie[0], tie[1], tie[3], tie[4]]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(err(format!(
            "ModelTiepointTag (33922) ({}, {}) -> ({}, {}) is not finite",
            tie[0], tie[1], tie[3], tie[4]
        )));
    }
    Ok(Anchor {
        i: tie[0],
        j: tie[1],
        x: tie[3],
        y: tie[4],
        sx: scale[0],
        sy: scale[1],
        source: "ModelPixelScaleTag (33550) ScaleX and ScaleY",
    })
}

/// The cell size of a north-up raster with square pixels.
fn check_scale(a: &Anchor, path: &Path) -> Result<f64> {
    let (sx, sy, source) = (a.sx, a.sy, a.source);
    let err = |m: String| raster_error(path, m);
    if !(sx.is_finite() && sx > 0.0) {
        return Err(err(format!(
            "{source}: the pixel width {sx} is not a positive finite number"
        )));
    }
    if !sy.is_finite() || sy == 0.0 {
        return Err(err(format!(
            "{source}: the pixel height {sy} is not a non-zero finite number"
        )));
    }
    if sy < 0.0 {
        return Err(err(format!(
            "{source}: the pixel height {sy} is negative, a south-up raster; ORMP reads \
             north-up rasters (warp it first, e.g. gdalwarp)"
        )));
    }
    if (sx - sy).abs() > SQUARE_TOLERANCE * sx {
        return Err(err(format!(
            "{source}: non-square pixels of {sx} x {sy}; ORMP's grids have square cells \
             (resample first, e.g. gdalwarp -tr {sx} {sx})"
        )));
    }
    Ok(sx)
}
