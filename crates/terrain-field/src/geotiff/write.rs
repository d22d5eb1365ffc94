//! Writing a [`Grid`] as a single-band GeoTIFF with `ModelPixelScaleTag`,
//! `ModelTiepointTag`, a GeoKey directory saying `PixelIsArea` and `GDAL_NODATA`, readable
//! by GDAL, QGIS and [`super::read_geotiff`].

use std::io::Cursor;
use std::path::Path;

use ormp_core::fsio::write_atomic;
use tiff::encoder::colortype::{
    ColorType, Gray8, Gray16, Gray32, Gray32Float, Gray64Float, GrayI16, GrayI32,
};
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, TiffValue};
use tiff::tags::Tag;

use super::raster_error;
use crate::error::Result;
use crate::grid::Grid;

/// The type of a written GeoTIFF's samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleType {
    /// Unsigned 8-bit integers (ID maps of up to 256 IDs).
    U8,
    /// Unsigned 16-bit integers.
    U16,
    /// Signed 16-bit integers (heights in whole metres, as many DEMs are).
    I16,
    /// Unsigned 32-bit integers.
    U32,
    /// Signed 32-bit integers (any ID map).
    I32,
    /// 32-bit floats: each value is rounded to the nearest `f32`.
    F32,
    /// 64-bit floats: every value is kept exactly.
    F64,
}

/// The compression of a written GeoTIFF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TiffCompression {
    /// Uncompressed samples.
    None,
    /// LZW (TIFF compression 5).
    Lzw,
    /// Deflate (TIFF compression 8), GDAL's usual choice.
    Deflate,
    /// PackBits (TIFF compression 32773).
    PackBits,
}

/// How [`write_geotiff_with`] writes a raster.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeoTiffOptions {
    /// The sample type. Integer types need every cell (NODATA cells as the grid's NODATA
    /// value) to be an integer in the type's range.
    pub sample: SampleType,
    /// The compression.
    pub compression: TiffCompression,
}

impl Default for GeoTiffOptions {
    /// `f64` samples (exact), Deflate.
    fn default() -> Self {
        GeoTiffOptions {
            sample: SampleType::F64,
            compression: TiffCompression::Deflate,
        }
    }
}

/// Writes `grid` to `path` as a GeoTIFF of `f64` samples, Deflate-compressed
/// ([`GeoTiffOptions::default`]), atomically (nothing is left at `path` on an error).
pub fn write_geotiff(path: impl AsRef<Path>, grid: &Grid<f64>) -> Result<()> {
    write_geotiff_with(path, grid, &GeoTiffOptions::default())
}

/// Writes `grid` to `path` as a GeoTIFF with the sample type and compression of `options`,
/// atomically.
pub fn write_geotiff_with(
    path: impl AsRef<Path>,
    grid: &Grid<f64>,
    options: &GeoTiffOptions,
) -> Result<()> {
    let path = path.as_ref();
    let bytes = encode(grid, options, path)?;
    write_atomic(path, &bytes)?;
    Ok(())
}

/// The GeoTIFF bytes of `grid` (what [`write_geotiff_with`] writes).
pub fn format_geotiff(grid: &Grid<f64>, options: &GeoTiffOptions) -> Result<Vec<u8>> {
    encode(grid, options, Path::new("<memory>"))
}

fn encode(grid: &Grid<f64>, options: &GeoTiffOptions, path: &Path) -> Result<Vec<u8>> {
    let (Ok(width), Ok(height)) = (u32::try_from(grid.ncols()), u32::try_from(grid.nrows())) else {
        return Err(raster_error(
            path,
            format!(
                "a grid of {} x {} cells is too large for a TIFF (at most 2^32 - 1 a side)",
                grid.ncols(),
                grid.nrows()
            ),
        ));
    };
    let dims = (width, height);
    let int = |lo: f64, hi: f64, name| int_samples(grid, lo, hi, name, path);
    match options.sample {
        SampleType::U8 => {
            let v = int(0.0, 255.0, "u8")?;
            encode_as::<Gray8>(grid, dims, options, &cast(&v, |x| x as u8), path)
        }
        SampleType::U16 => {
            let v = int(0.0, 65535.0, "u16")?;
            encode_as::<Gray16>(grid, dims, options, &cast(&v, |x| x as u16), path)
        }
        SampleType::I16 => {
            let v = int(-32768.0, 32767.0, "i16")?;
            encode_as::<GrayI16>(grid, dims, options, &cast(&v, |x| x as i16), path)
        }
        SampleType::U32 => {
            let v = int(0.0, u32::MAX as f64, "u32")?;
            encode_as::<Gray32>(grid, dims, options, &cast(&v, |x| x as u32), path)
        }
        SampleType::I32 => {
            let v = int(i32::MIN as f64, i32::MAX as f64, "i32")?;
            encode_as::<GrayI32>(grid, dims, options, &cast(&v, |x| x as i32), path)
        }
        SampleType::F32 => {
            let v = north_first(grid);
            if let Some(k) = v.iter().position(|x| !(*x as f32).is_finite()) {
                return Err(raster_error(
                    path,
                    format!(
                        "{} = {} overflows f32 samples; write f64 samples",
                        cell_name(grid, k),
                        v[k]
                    ),
                ));
            }
            encode_as::<Gray32Float>(grid, dims, options, &cast(&v, |x| x as f32), path)
        }
        SampleType::F64 => encode_as::<Gray64Float>(grid, dims, options, &north_first(grid), path),
    }
}

/// The cells in file order (northern row first), non-finite ones as the NODATA value (the
/// reader refuses non-finite cells, as `write_asc` does).
fn north_first(grid: &Grid<f64>) -> Vec<f64> {
    let nodata = grid.geo().nodata;
    let mut out = Vec::with_capacity(grid.len());
    for row in grid.data().chunks_exact(grid.ncols()).rev() {
        out.extend(row.iter().map(|&v| if v.is_finite() { v } else { nodata }));
    }
    out
}

/// The name of the `k`-th cell in file order, for messages.
fn cell_name(grid: &Grid<f64>, k: usize) -> String {
    let (col, row) = (k % grid.ncols(), k / grid.ncols());
    format!(
        "cell (col {col}, row {} from the south)",
        grid.nrows() - 1 - row
    )
}

/// The cells in file order, each checked to be an integer in `lo..=hi`.
fn int_samples(grid: &Grid<f64>, lo: f64, hi: f64, name: &str, path: &Path) -> Result<Vec<f64>> {
    let v = north_first(grid);
    if let Some(k) = v
        .iter()
        .position(|&x| !(x.fract() == 0.0 && (lo..=hi).contains(&x)))
    {
        return Err(raster_error(
            path,
            format!(
                "{} = {} is not an integer in {name}'s range {lo}..={hi}; choose another sample \
                 type (or a NODATA value in range)",
                cell_name(grid, k),
                v[k]
            ),
        ));
    }
    Ok(v)
}

fn cast<T>(v: &[f64], f: impl Fn(f64) -> T) -> Vec<T> {
    v.iter().map(|&x| f(x)).collect()
}

/// Encodes `data` (file order) as one image of colour type `C` with the geo tags of `grid`.
fn encode_as<C: ColorType>(
    grid: &Grid<f64>,
    (width, height): (u32, u32),
    options: &GeoTiffOptions,
    data: &[C::Inner],
    path: &Path,
) -> Result<Vec<u8>>
where
    [C::Inner]: TiffValue,
{
    let tiff_err = |e: tiff::TiffError| raster_error(path, format!("cannot encode the TIFF: {e}"));
    let compression = match options.compression {
        TiffCompression::None => Compression::Uncompressed,
        TiffCompression::Lzw => Compression::Lzw,
        TiffCompression::Deflate => Compression::Deflate(DeflateLevel::Balanced),
        TiffCompression::PackBits => Compression::Packbits,
    };
    let g = grid.geo();
    let cs = g.cellsize;
    // The tie point goes at the upper-left corner, as GDAL writes it, unless the reader's
    // `yll = Y - nrows * cellsize` would not give `yll` back bit for bit; then at the
    // lower-left corner (raster row `nrows`), which any GeoTIFF reader places the same.
    let top = g.yll + grid.nrows() as f64 * cs;
    let tie = if top - grid.nrows() as f64 * cs == g.yll {
        [0.0, 0.0, 0.0, g.xll, top, 0.0]
    } else {
        [0.0, grid.nrows() as f64, 0.0, g.xll, g.yll, 0.0]
    };
    let nodata = format!("{}", g.nodata);
    let mut out = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut out)
        .map_err(tiff_err)?
        .with_compression(compression);
    let mut image = enc.new_image::<C>(width, height).map_err(tiff_err)?;
    let dir = image.encoder();
    dir.write_tag(Tag::ModelPixelScaleTag, &[cs, cs, 0.0][..])
        .map_err(tiff_err)?;
    dir.write_tag(Tag::ModelTiepointTag, &tie[..])
        .map_err(tiff_err)?;
    // Version 1.1.0, one key: GTRasterTypeGeoKey = RasterPixelIsArea.
    dir.write_tag(Tag::GeoKeyDirectoryTag, &[1u16, 1, 0, 1, 1025, 0, 1, 1][..])
        .map_err(tiff_err)?;
    dir.write_tag(Tag::GdalNodata, nodata.as_str())
        .map_err(tiff_err)?;
    image.write_data(data).map_err(tiff_err)?;
    Ok(out.into_inner())
}
