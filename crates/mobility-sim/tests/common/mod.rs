//! Helpers shared by the ride integration tests.

use terrain_field::GeoRef;

/// A georeference with lower-left corner `(xll, yll)`, square cells of `cellsize` and the
/// usual NODATA value.
pub fn geo(xll: f64, yll: f64, cellsize: f64) -> GeoRef {
    GeoRef {
        xll,
        yll,
        cellsize,
        nodata: -9999.0,
    }
}
