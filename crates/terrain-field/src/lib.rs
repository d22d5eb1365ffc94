//! # terrain-field
//!
//! The bottom layer of ORMP: georeferenced rasters ([`Grid`]), the soil and slope statistics of
//! the dissertation ([`tables`]), correlation kernels ([`kernel`]), Gaussian random fields by
//! Karhunen-Loeve expansion (Eqs. 2.2, 3.6, 5.6; [`kl`]), exact scalable sampling on large
//! regular grids ([`sampler`]), piecewise fields per slope/soil ID (Eqs. 3.10-3.16;
//! [`piecewise`]), conditional fields given observations (Eqs. 3.36-3.38; [`conditional`]),
//! slope from a height map (Fig. 1.3, Sec. 5.2.4.2; [`slope`]), raster I/O (ESRI ASCII grids,
//! [`asc`]; single-band GeoTIFFs, [`geotiff`]; either by extension, [`raster`]) and building
//! blocks of seeded synthetic maps ([`synth`]).
//!
//! ```
//! use terrain_field::{Grid, GeoRef};
//! let g = Grid::from_fn(4, 3, GeoRef::with_cellsize(2.0), |c, r| (c + 10 * r) as f64).unwrap();
//! assert_eq!(g.cell_center(1, 2), [3.0, 5.0]);
//! // Halfway between the centres of cells (0,0) and (1,0):
//! assert_eq!(g.sample_bilinear(2.0, 1.0), Some(0.5));
//! ```

pub mod asc;
pub mod conditional;
pub mod error;
pub mod geotiff;
pub mod grid;
pub mod kernel;
pub mod kl;
pub mod piecewise;
pub mod raster;
pub mod sampler;
pub mod slope;
pub mod spec;
pub mod synth;
pub mod table_fields;
pub mod tables;

pub use error::{FieldError, Result};
pub use grid::{GeoRef, Grid};
