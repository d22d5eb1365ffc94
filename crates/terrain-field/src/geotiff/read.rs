//! Reading a single-band GeoTIFF into a [`Grid`]: layout checks, size checks before
//! decoding, decoding through the `tiff` crate, row flip and NODATA (see the module docs of
//! [`crate::geotiff`]).

use std::io::Cursor;
use std::path::Path;

use ormp_core::budget;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use super::georef::{GeoTags, placement};
use super::{NODATA_FOR_NAN, max_expansion, raster_error, scan};
use crate::asc::{IdFault, ids_of};
use crate::error::{FieldError, Result};
use crate::grid::{GeoRef, Grid};

type TiffDecoder<'a> = Decoder<Cursor<&'a [u8]>>;

/// Reads a single-band GeoTIFF of heights (or any real-valued raster) from `path`. The
/// file's size is checked against the memory budget before it is read, and the raster's
/// against the budget and the file's size before it is decoded (see [`parse_geotiff`]).
pub fn read_geotiff(path: impl AsRef<Path>) -> Result<Grid<f64>> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    parse_geotiff(&bytes, path)
}

/// Reads a single-band GeoTIFF ID map (soil or slope IDs) from `path`, as
/// [`crate::asc::read_id_map`] reads a `.asc`: NODATA cells keep the file's NODATA value,
/// which must be an integer, and every other cell must hold an integer in `i32`'s range.
pub fn read_geotiff_ids(path: impl AsRef<Path>) -> Result<Grid<i32>> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    parse_geotiff_ids(&bytes, path)
}

/// Parses GeoTIFF bytes into a grid; `path` only labels error messages. Everything the
/// module docs list is checked before the raster is decoded, so that malformed, hostile
/// or oversized input is an error and never an allocation beyond the budget.
pub fn parse_geotiff(bytes: &[u8], path: &Path) -> Result<Grid<f64>> {
    scan::check_first_directory(bytes, path)?;
    let file_len = bytes.len();
    let tiff_err = |e: tiff::TiffError| raster_error(path, format!("cannot decode the TIFF: {e}"));
    // Every tag declares at most `file_len` bytes (checked above), so this limit only stops
    // the decoder from reserving more than the file could fill.
    let mut dec = Decoder::new(Cursor::new(bytes))
        .map_err(tiff_err)?
        .with_limits(limits(file_len, file_len));
    let sample = sample_type(&mut dec, path)?;
    let compression = compression(&mut dec, path)?;
    let (width, height) = dec.dimensions().map_err(tiff_err)?;
    let (ncols, nrows) = (width as usize, height as usize);
    let decoded = check_size(ncols, nrows, sample, compression, file_len, path)?;
    let tags = geo_tags(&mut dec, path)?;
    let place = placement(&tags, ncols, nrows, path)?;
    let nodata = read_nodata(&mut dec, path)?;
    let mut dec = dec.with_limits(limits(decoded, file_len));
    let raw = dec.read_image().map_err(tiff_err)?;
    let mut data = south_first(raw, ncols, nrows, path)?;
    let nodata = apply_nodata(&mut data, ncols, nrows, nodata, sample, path)?;
    let geo = GeoRef {
        xll: place.xll,
        yll: place.yll,
        cellsize: place.cellsize,
        nodata,
    };
    Grid::from_vec(ncols, nrows, geo, data)
}

/// Parses GeoTIFF bytes into an ID map, as [`read_geotiff_ids`] reads a file; `path` only
/// labels error messages.
pub fn parse_geotiff_ids(bytes: &[u8], path: &Path) -> Result<Grid<i32>> {
    let g = parse_geotiff(bytes, path)?;
    ids_of(&g, None).map_err(|fault| {
        let message = match fault {
            IdFault::NodataNotInteger(nodata) => {
                format!("GDAL_NODATA {nodata} is not an integer; an ID map needs an integer NODATA")
            }
            IdFault::NotAnId { col, row, value } => format!(
                "cell (col {col}, row {} from the north) holds {value}, not an integer ID",
                g.nrows() - 1 - row
            ),
        };
        raster_error(path, message)
    })
}

/// The file's bytes, after checking its size against the memory budget.
fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let io = |source| -> FieldError {
        ormp_core::CoreError::Io {
            path: path.to_path_buf(),
            source,
        }
        .into()
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    budget::check(format!("reading the raster {}", path.display()), Some(len))?;
    std::fs::read(path).map_err(io)
}

/// Decoder limits: the decoded image at most `image` bytes, compressed chunks at most the
/// file's `file_len` bytes, tag values at most `file_len` values (the decoder counts a tag's
/// values in its own value type, of `size_of::<Value>()` bytes each, against the same limit
/// as the image).
fn limits(image: usize, file_len: usize) -> Limits {
    let value = std::mem::size_of::<tiff::decoder::ifd::Value>().max(8);
    let mut l = Limits::default();
    l.decoding_buffer_size = image.max(file_len.saturating_mul(value));
    l.ifd_value_size = file_len;
    l.intermediate_buffer_size = file_len;
    l
}

/// A sample type that is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Sample {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl Sample {
    fn bytes(self) -> u64 {
        match self {
            Sample::U8 | Sample::I8 => 1,
            Sample::U16 | Sample::I16 => 2,
            Sample::U32 | Sample::I32 | Sample::F32 => 4,
            Sample::F64 => 8,
        }
    }
}

/// An unsigned tag's value, or `default` when absent.
fn tag_u64(dec: &mut TiffDecoder, tag: Tag, name: &str, default: u64, path: &Path) -> Result<u64> {
    let v = dec
        .find_tag_unsigned_vec::<u64>(tag)
        .map_err(|e| raster_error(path, format!("cannot read the {name} tag: {e}")))?;
    match v.as_deref() {
        None => Ok(default),
        Some([first, rest @ ..]) if rest.iter().all(|r| r == first) => Ok(*first),
        Some(vals) => Err(raster_error(
            path,
            format!("the {name} tag holds {vals:?}; ORMP reads one band of one sample type"),
        )),
    }
}

/// The sample type, refusing several samples per pixel and unsupported formats.
fn sample_type(dec: &mut TiffDecoder, path: &Path) -> Result<Sample> {
    let samples = tag_u64(dec, Tag::SamplesPerPixel, "SamplesPerPixel", 1, path)?;
    if samples != 1 {
        return Err(raster_error(
            path,
            format!(
                "SamplesPerPixel = {samples}: ORMP reads single-band rasters (one sample per \
                 pixel); extract one band first (e.g. gdal_translate -b 1)"
            ),
        ));
    }
    let photometric = tag_u64(
        dec,
        Tag::PhotometricInterpretation,
        "PhotometricInterpretation",
        1,
        path,
    )?;
    match photometric {
        1 | 3 => {}
        0 => {
            return Err(raster_error(
                path,
                "PhotometricInterpretation WhiteIsZero (0): the decoder would invert the values; \
                 write the raster as BlackIsZero (1), as GDAL does",
            ));
        }
        p => {
            return Err(raster_error(
                path,
                format!(
                    "PhotometricInterpretation {p} is not a single-band data raster \
                     (BlackIsZero 1 or a palette index 3)"
                ),
            ));
        }
    }
    let bits = tag_u64(dec, Tag::BitsPerSample, "BitsPerSample", 1, path)?;
    let format = tag_u64(dec, Tag::SampleFormat, "SampleFormat", 1, path)?;
    let sample = match (format, bits) {
        (1, 8) => Sample::U8,
        (1, 16) => Sample::U16,
        (1, 32) => Sample::U32,
        (2, 8) => Sample::I8,
        (2, 16) => Sample::I16,
        (2, 32) => Sample::I32,
        (3, 32) => Sample::F32,
        (3, 64) => Sample::F64,
        _ => {
            let kind = match format {
                1 => "unsigned integer".to_string(),
                2 => "signed integer".to_string(),
                3 => "floating-point".to_string(),
                f => format!("SampleFormat {f}"),
            };
            return Err(raster_error(
                path,
                format!(
                    "unsupported sample format: {kind} of {bits} bits; ORMP reads unsigned and \
                     signed integers of 8, 16 or 32 bits and floating-point numbers of 32 or 64 \
                     bits"
                ),
            ));
        }
    };
    Ok(sample)
}

/// The `Compression` tag, refusing compressions that are not read.
fn compression(dec: &mut TiffDecoder, path: &Path) -> Result<u16> {
    let c = tag_u64(dec, Tag::Compression, "Compression", 1, path)?;
    match u16::try_from(c)
        .ok()
        .filter(|&c| max_expansion(c).is_some())
    {
        Some(c) => Ok(c),
        None => Err(raster_error(
            path,
            format!(
                "compression {c} is not supported: ORMP reads uncompressed (1), LZW (5), Deflate \
                 (8, 32946) and PackBits (32773) GeoTIFFs (e.g. gdal_translate -co \
                 COMPRESS=DEFLATE)"
            ),
        )),
    }
}

/// Refuses a raster over the memory budget or larger than the file's bytes can decode to;
/// returns the decoded size in bytes.
fn check_size(
    ncols: usize,
    nrows: usize,
    sample: Sample,
    compression: u16,
    file_len: usize,
    path: &Path,
) -> Result<usize> {
    let cells = (ncols as u64).saturating_mul(nrows as u64);
    let decoded = cells.checked_mul(sample.bytes());
    let total =
        budget::bytes_for::<f64>(&[ncols, nrows]).and_then(|grid| grid.checked_add(decoded?));
    budget::check(
        format!(
            "{}: a GeoTIFF raster of {ncols} x {nrows} cells (its f64 grid and decoded samples)",
            path.display()
        ),
        total,
    )?;
    let ratio = max_expansion(compression).unwrap_or(1);
    let most = (file_len as u64).saturating_mul(ratio);
    match decoded.and_then(|d| usize::try_from(d).ok()) {
        Some(d) if d as u64 <= most => Ok(d),
        _ => Err(raster_error(
            path,
            format!(
                "the header claims {ncols} x {nrows} cells of {}-byte samples, more than the \
                 file's {file_len} bytes can decode to with compression {compression} (at most \
                 {ratio} decoded bytes per byte)",
                sample.bytes()
            ),
        )),
    }
}

/// A tag of `f64` values, `None` when absent.
fn f64_tag(dec: &mut TiffDecoder, tag: Tag, name: &str, path: &Path) -> Result<Option<Vec<f64>>> {
    let bad = |e: tiff::TiffError| raster_error(path, format!("cannot read {name}: {e}"));
    match dec.find_tag(tag).map_err(bad)? {
        None => Ok(None),
        Some(v) => v
            .into_f64_vec()
            .map(Some)
            .map_err(|_| raster_error(path, format!("{name} does not hold DOUBLE values"))),
    }
}

/// The georeferencing tags.
fn geo_tags(dec: &mut TiffDecoder, path: &Path) -> Result<GeoTags> {
    let scale = f64_tag(
        dec,
        Tag::ModelPixelScaleTag,
        "ModelPixelScaleTag (33550)",
        path,
    )?;
    let tiepoints = f64_tag(dec, Tag::ModelTiepointTag, "ModelTiepointTag (33922)", path)?;
    let transform = f64_tag(
        dec,
        Tag::ModelTransformationTag,
        "ModelTransformationTag (34264)",
        path,
    )?;
    let bad = |m: String| raster_error(path, format!("GeoKeyDirectoryTag (34735): {m}"));
    let keys = match dec
        .find_tag(Tag::GeoKeyDirectoryTag)
        .map_err(|e| bad(e.to_string()))?
    {
        None => None,
        Some(v) => Some(
            v.into_u16_vec()
                .map_err(|_| bad("does not hold SHORT values".into()))?,
        ),
    };
    Ok(GeoTags {
        scale,
        tiepoints,
        transform,
        keys,
    })
}

/// `GDAL_NODATA` as a number (NaN and infinities included), -9999 when absent.
fn read_nodata(dec: &mut TiffDecoder, path: &Path) -> Result<f64> {
    let bad = |m: String| raster_error(path, format!("GDAL_NODATA (42113): {m}"));
    let Some(v) = dec
        .find_tag(Tag::GdalNodata)
        .map_err(|e| bad(e.to_string()))?
    else {
        return Ok(-9999.0);
    };
    let text = v
        .into_string()
        .map_err(|_| bad("is not ASCII text".into()))?;
    let t = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
    t.parse::<f64>()
        .map_err(|_| bad(format!("`{t}` is not a number (nor nan)")))
}

/// The decoded samples as `f64`, row 0 at the south.
fn south_first(raw: DecodingResult, ncols: usize, nrows: usize, path: &Path) -> Result<Vec<f64>> {
    fn flip<T: Copy>(v: &[T], ncols: usize, f: impl Fn(T) -> f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(v.len());
        for row in v.chunks_exact(ncols).rev() {
            out.extend(row.iter().map(|&x| f(x)));
        }
        out
    }
    let cells = ncols * nrows;
    let wrong = |got: usize| {
        raster_error(
            path,
            format!("the decoder returned {got} samples for {ncols} x {nrows} cells"),
        )
    };
    macro_rules! flipped {
        ($v:expr, $f:expr) => {{
            if $v.len() != cells {
                return Err(wrong($v.len()));
            }
            flip(&$v, ncols, $f)
        }};
    }
    Ok(match raw {
        DecodingResult::U8(v) => flipped!(v, f64::from),
        DecodingResult::I8(v) => flipped!(v, f64::from),
        DecodingResult::U16(v) => flipped!(v, f64::from),
        DecodingResult::I16(v) => flipped!(v, f64::from),
        DecodingResult::U32(v) => flipped!(v, f64::from),
        DecodingResult::I32(v) => flipped!(v, f64::from),
        DecodingResult::F32(v) => flipped!(v, f64::from),
        DecodingResult::F64(v) => flipped!(v, |x| x),
        _ => {
            return Err(raster_error(
                path,
                "the decoder returned a sample type that is not read",
            ));
        }
    })
}

/// Marks NODATA cells and refuses other non-finite ones; returns the grid's NODATA value.
fn apply_nodata(
    data: &mut [f64],
    ncols: usize,
    nrows: usize,
    nodata: f64,
    sample: Sample,
    path: &Path,
) -> Result<f64> {
    // A non-finite GDAL_NODATA stands for NODATA_FOR_NAN in the grid; f32 samples are
    // compared in f32 (a decimal GDAL_NODATA need not be an f32 exactly).
    let marker = if nodata.is_finite() {
        nodata
    } else {
        NODATA_FOR_NAN
    };
    let nodata_f32 = nodata as f32;
    let is_nodata = |v: f64| {
        if sample == Sample::F32 && nodata_f32.is_finite() {
            v as f32 == nodata_f32
        } else {
            v == nodata || (v.is_nan() && nodata.is_nan())
        }
    };
    let cell = |k: usize| {
        let (col, row) = (k % ncols, k / ncols);
        format!("cell (col {col}, row {} from the north)", nrows - 1 - row)
    };
    for (k, v) in data.iter_mut().enumerate() {
        if is_nodata(*v) {
            *v = marker;
        } else if !v.is_finite() {
            return Err(raster_error(
                path,
                format!(
                    "{} is {v}, not a finite number; mark missing cells with GDAL_NODATA \
                     (this file's is {nodata})",
                    cell(k)
                ),
            ));
        } else if !nodata.is_finite() && *v == NODATA_FOR_NAN {
            return Err(raster_error(
                path,
                format!(
                    "{} holds {NODATA_FOR_NAN}, the value that stands for the file's \
                     GDAL_NODATA {nodata} in ORMP grids; choose another GDAL_NODATA",
                    cell(k)
                ),
            ));
        }
    }
    Ok(marker)
}
