//! ESRI ASCII grid (`.asc`) reading and writing, readable by GDAL and QGIS.
//!
//! The header has the keys `ncols`, `nrows`, `xllcorner` (or `xllcenter`), `yllcorner` (or
//! `yllcenter`), `cellsize` and an optional `NODATA_value`, in any order and any letter case;
//! the data follow with the **northern** row first. Every parse error names the file and the
//! 1-based line at fault.

use std::path::{Path, PathBuf};

use ormp_core::budget;
use ormp_core::fsio::AtomicFile;

use crate::error::{FieldError, Result};
use crate::grid::{GeoRef, Grid};

fn io_error(path: &Path, source: std::io::Error) -> FieldError {
    ormp_core::CoreError::Io {
        path: path.to_path_buf(),
        source,
    }
    .into()
}

/// Reads an ESRI ASCII grid from `path`. The file's size is checked against the memory
/// budget ([`ormp_core::budget`]) before it is read, and the header against the file's size
/// before the grid is allocated (see [`parse_asc`]).
pub fn read_asc(path: impl AsRef<Path>) -> Result<Grid<f64>> {
    let path = path.as_ref();
    let len = std::fs::metadata(path)
        .map_err(|e| io_error(path, e))?
        .len();
    budget::check(format!("reading the raster {}", path.display()), Some(len))?;
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    parse_asc(&text, path)
}

/// Writes `grid` to `path` as an ESRI ASCII grid, atomically: the text goes to a temporary
/// file beside `path` that replaces it only once complete ([`AtomicFile`]), so an error
/// never leaves a half-written raster.
pub fn write_asc(path: impl AsRef<Path>, grid: &Grid<f64>) -> Result<()> {
    let mut f = AtomicFile::create(path.as_ref())?;
    let target = f.target().to_path_buf();
    write_asc_to(&mut f, grid).map_err(|e| io_error(&target, e))?;
    f.commit()?;
    Ok(())
}

/// Writes `grid` as ESRI ASCII text (northern row first) to `w`.
fn write_asc_to(w: &mut impl std::io::Write, grid: &Grid<f64>) -> std::io::Result<()> {
    let g = grid.geo();
    writeln!(w, "ncols {}", grid.ncols())?;
    writeln!(w, "nrows {}", grid.nrows())?;
    writeln!(w, "xllcorner {}", g.xll)?;
    writeln!(w, "yllcorner {}", g.yll)?;
    writeln!(w, "cellsize {}", g.cellsize)?;
    writeln!(w, "NODATA_value {}", g.nodata)?;
    for row in (0..grid.nrows()).rev() {
        let cells = &grid.data()[grid.index(0, row)..][..grid.ncols()];
        for (col, &v) in cells.iter().enumerate() {
            if col > 0 {
                w.write_all(b" ")?;
            }
            // NaN and infinities are written as NODATA: the reader refuses non-finite cells.
            let v = if v.is_finite() { v } else { g.nodata };
            write!(w, "{v}")?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Formats `grid` as ESRI ASCII text (northern row first). Values use Rust's shortest
/// round-trip representation, so reading the text back gives the same bits.
pub fn format_asc(grid: &Grid<f64>) -> String {
    let mut out = Vec::with_capacity(grid.len().saturating_mul(10).saturating_add(200));
    // Writing to a Vec cannot fail, and every byte written is ASCII.
    let _ = write_asc_to(&mut out, grid);
    String::from_utf8_lossy(&out).into_owned()
}

/// Parses ESRI ASCII grid text; `path` only labels error messages.
///
/// The header is checked before anything is allocated: `ncols x nrows` must not overflow,
/// the text after the header must be long enough for that many cells (at least a digit and
/// a separator each) and the grid must fit the memory budget ([`ormp_core::budget`]). Cells
/// must be finite numbers (`inf` and `nan` are errors naming the cell).
pub fn parse_asc(text: &str, path: &Path) -> Result<Grid<f64>> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    let header = parse_header(&mut lines, path)?;
    // Byte offset of the first data line (its slice points into `text`).
    let data_start = lines.peek().map_or(text.len(), |&(_, l)| {
        l.as_ptr() as usize - text.as_ptr() as usize
    });
    check_size(&header, text.len() - data_start, text.len(), path)?;
    let data = parse_data(lines, &header, text, path)?;
    Grid::from_vec(header.ncols, header.nrows, header.geo, data)
}

/// A parse error of `path` at 1-based `line`.
fn parse_error(path: &Path, line: usize, message: String) -> FieldError {
    FieldError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// A parsed header: shape, georeference and the line of the `ncols` key.
struct Header {
    ncols: usize,
    nrows: usize,
    geo: GeoRef,
    size_line: usize,
}

/// Refuses a header whose cell count overflows, exceeds what `data_bytes` of text can hold
/// (each cell needs at least two bytes: a digit and a separator; the last may end the file)
/// by more than one row, or whose grid would exceed the memory budget. A file short of less
/// than one row is left to [`parse_data`], which names the short row's line; the grid it
/// allocates is then at most about four times the file's size.
fn check_size(h: &Header, data_bytes: usize, file_bytes: usize, path: &Path) -> Result<()> {
    let (ncols, nrows) = (h.ncols, h.nrows);
    let Some(cells) = ncols.checked_mul(nrows) else {
        return Err(parse_error(
            path,
            h.size_line,
            format!("header ncols {ncols} x nrows {nrows}: the number of cells overflows"),
        ));
    };
    let need = cells.saturating_mul(2) - 1;
    let row = ncols.saturating_mul(2);
    let short_by_less_than_a_row =
        row <= data_bytes.saturating_add(1) && need.saturating_sub(data_bytes) < row;
    if need > data_bytes && !short_by_less_than_a_row {
        return Err(parse_error(
            path,
            h.size_line,
            format!(
                "header ncols {ncols} x nrows {nrows} = {cells} cells needs at least {need} bytes \
                 of data (a digit and a separator per cell), but the file is only {file_bytes} \
                 bytes, {data_bytes} of them after the header"
            ),
        ));
    }
    budget::check(
        format!(
            "{}: a raster of ncols {ncols} x nrows {nrows} cells",
            path.display()
        ),
        budget::bytes_for::<f64>(&[ncols, nrows]),
    )?;
    Ok(())
}

/// Reads the header lines (numbered from 1) up to the first data row, which is left in
/// `lines`.
fn parse_header<'a, I: Iterator<Item = (usize, &'a str)>>(
    lines: &mut std::iter::Peekable<I>,
    path: &Path,
) -> Result<Header> {
    let err = |line, message| parse_error(path, line, message);
    let mut ncols = None;
    let mut nrows = None;
    let mut xll = None;
    let mut yll = None;
    let mut center = (false, false);
    let mut cellsize = None;
    let mut nodata = None;
    let mut last_header_line = 0;
    let mut size_line = 0;
    while let Some(&(lineno, line)) = lines.peek() {
        let trimmed = line.trim();
        if trimmed.is_empty() {
            lines.next();
            continue;
        }
        let mut parts = trimmed.split_whitespace();
        let key = parts.next().unwrap_or_default();
        // The first data row: a line that does not start with a word, or whose first word is
        // a number (`nan`, `inf`: the data check then names the cell).
        if !key.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            || key.parse::<f64>().is_ok()
        {
            break;
        }
        let value = parts
            .next()
            .ok_or_else(|| err(lineno, format!("header key `{key}` has no value")))?;
        if let Some(extra) = parts.next() {
            return Err(err(
                lineno,
                format!("header line has an unexpected extra field `{extra}`"),
            ));
        }
        let num = |what: &str| -> Result<f64> {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(
                        lineno,
                        format!("`{what}` value `{value}` is not a finite number"),
                    )
                })
        };
        let count = |what: &str| -> Result<usize> {
            value
                .parse::<usize>()
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(|| {
                    err(
                        lineno,
                        format!(
                            "`{what}` value `{value}` is not a positive integer (a cell count, \
                             at least 1)"
                        ),
                    )
                })
        };
        match key.to_ascii_lowercase().as_str() {
            "ncols" => ncols = Some(count("ncols")?),
            "nrows" => nrows = Some(count("nrows")?),
            "xllcorner" => xll = Some(num("xllcorner")?),
            "yllcorner" => yll = Some(num("yllcorner")?),
            "xllcenter" => {
                xll = Some(num("xllcenter")?);
                center.0 = true;
            }
            "yllcenter" => {
                yll = Some(num("yllcenter")?);
                center.1 = true;
            }
            "cellsize" => {
                let v = num("cellsize")?;
                if v <= 0.0 {
                    return Err(err(lineno, format!("`cellsize` must be positive, got {v}")));
                }
                cellsize = Some(v);
            }
            "nodata_value" => nodata = Some(num("NODATA_value")?),
            other => return Err(err(lineno, format!("unknown header key `{other}`"))),
        }
        if matches!(key.to_ascii_lowercase().as_str(), "ncols" | "nrows") {
            size_line = size_line.max(lineno);
        }
        last_header_line = lineno;
        lines.next();
    }
    let missing = |k: &str| err(last_header_line.max(1), format!("header is missing `{k}`"));
    let ncols = ncols.ok_or_else(|| missing("ncols"))?;
    let nrows = nrows.ok_or_else(|| missing("nrows"))?;
    let cellsize = cellsize.ok_or_else(|| missing("cellsize"))?;
    let mut xll = xll.ok_or_else(|| missing("xllcorner"))?;
    let mut yll = yll.ok_or_else(|| missing("yllcorner"))?;
    if center.0 {
        xll -= 0.5 * cellsize;
    }
    if center.1 {
        yll -= 0.5 * cellsize;
    }
    let (xmax, ymax) = (xll + ncols as f64 * cellsize, yll + nrows as f64 * cellsize);
    if !(xll.is_finite() && yll.is_finite() && xmax.is_finite() && ymax.is_finite()) {
        return Err(err(
            last_header_line,
            format!(
                "the raster's extent is not finite: corner ({xll}, {yll}) plus ncols {ncols} x \
                 nrows {nrows} cells of {cellsize} overflows"
            ),
        ));
    }
    let nodata = nodata.unwrap_or(-9999.0);
    let geo = GeoRef {
        xll,
        yll,
        cellsize,
        nodata,
    };
    Ok(Header {
        ncols,
        nrows,
        geo,
        size_line,
    })
}

/// Reads the `nrows` data rows of `ncols` values (northern row first) from the numbered
/// `lines` after the header, into row-major data with row 0 at the south; `text` is the
/// whole file, for the line number of a missing row. The caller has checked the size.
fn parse_data<'a>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    h: &Header,
    text: &str,
    path: &Path,
) -> Result<Vec<f64>> {
    let (ncols, nrows) = (h.ncols, h.nrows);
    let err = |line, message| parse_error(path, line, message);
    let mut data = vec![0.0; ncols * nrows];
    let mut file_row = 0usize;
    for (lineno, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        if file_row >= nrows {
            return Err(err(lineno, format!("more data rows than nrows = {nrows}")));
        }
        let row = nrows - 1 - file_row;
        let mut n = 0usize;
        for tok in line.split_whitespace() {
            if n >= ncols {
                return Err(err(
                    lineno,
                    format!(
                        "data row {} has more than ncols = {ncols} values",
                        file_row + 1
                    ),
                ));
            }
            let cell = || {
                format!(
                    "data row {} (from the north), column {}",
                    file_row + 1,
                    n + 1
                )
            };
            let v: f64 = tok
                .parse()
                .map_err(|_| err(lineno, format!("{}: `{tok}` is not a number", cell())))?;
            if !v.is_finite() {
                return Err(err(
                    lineno,
                    format!(
                        "{}: `{tok}` is not a finite number; mark a missing cell with the \
                         NODATA_value ({})",
                        cell(),
                        h.geo.nodata
                    ),
                ));
            }
            data[row * ncols + n] = v;
            n += 1;
        }
        if n < ncols {
            return Err(err(
                lineno,
                format!(
                    "data row {} has {n} values, expected ncols = {ncols}",
                    file_row + 1
                ),
            ));
        }
        file_row += 1;
    }
    if file_row < nrows {
        let line = text.lines().count().max(1);
        return Err(err(
            line,
            format!("file ends after {file_row} data rows, expected nrows = {nrows}"),
        ));
    }
    Ok(data)
}

/// Reads an integer ID map (soil or slope IDs) from an `.asc` file; NODATA cells become
/// `nodata_id`. Non-integer cells are an error naming the cell.
pub fn read_id_asc(path: impl AsRef<Path>, nodata_id: i32) -> Result<Grid<i32>> {
    let path = path.as_ref();
    let g = read_asc(path)?;
    ids_from_grid(&g, nodata_id, path)
}

/// Reads an integer ID map whose NODATA cells keep the file's own `NODATA_value` (which
/// must then be an integer), so that an ID grid and the `f64` grids computed from it share
/// one NODATA value and [`Grid::is_nodata`] recognises it. This is the reader every front end
/// uses for slope- and soil-ID maps.
pub fn read_id_map(path: impl AsRef<Path>) -> Result<Grid<i32>> {
    let path = path.as_ref();
    let g = read_asc(path)?;
    id_map_of(&g, path)
}

/// Parses ESRI ASCII text as an ID map, as [`read_id_map`] reads a file; `path` only labels
/// error messages.
pub fn parse_id_map(text: &str, path: &Path) -> Result<Grid<i32>> {
    let g = parse_asc(text, path)?;
    id_map_of(&g, path)
}

/// The ID map of a parsed `.asc` grid, keeping its NODATA value; errors name the line.
fn id_map_of(g: &Grid<f64>, path: &Path) -> Result<Grid<i32>> {
    ids_of(g, None).map_err(|fault| id_fault_error(fault, g, path))
}

fn ids_from_grid(g: &Grid<f64>, nodata_id: i32, path: &Path) -> Result<Grid<i32>> {
    ids_of(g, Some(nodata_id)).map_err(|fault| id_fault_error(fault, g, path))
}

/// A [`FieldError::Parse`] naming the `.asc` line of an ID fault. The line numbers assume
/// the six-line header that [`write_asc`] writes.
fn id_fault_error(fault: IdFault, g: &Grid<f64>, path: &Path) -> FieldError {
    let line = match fault {
        IdFault::NodataNotInteger(_) => 6,
        IdFault::NotAnId { row, .. } => 6 + (g.nrows() - row),
    };
    FieldError::Parse {
        path: PathBuf::from(path),
        line,
        message: fault.to_string(),
    }
}

/// Why a grid of numbers is not an ID map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum IdFault {
    /// The grid's NODATA value, which an ID map keeps, is not an integer.
    NodataNotInteger(f64),
    /// A cell that is not NODATA holds a value that is no `i32`.
    NotAnId {
        /// Column of the cell.
        col: usize,
        /// Row of the cell, from the south.
        row: usize,
        /// Its value.
        value: f64,
    },
}

impl std::fmt::Display for IdFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            IdFault::NodataNotInteger(nodata) => write!(
                f,
                "NODATA_value {nodata} is not an integer; an ID map needs an integer NODATA"
            ),
            IdFault::NotAnId { col, row, value } => write!(
                f,
                "cell (col {col}, row {row} from the south) holds {value}, not an integer ID"
            ),
        }
    }
}

/// The integer IDs of `g`: NODATA cells become `nodata_id`, or with `None` keep the grid's
/// own NODATA value, which must then be an integer (the `f64` grid and the ID grid then
/// share one NODATA value).
pub(crate) fn ids_of(
    g: &Grid<f64>,
    nodata_id: Option<i32>,
) -> std::result::Result<Grid<i32>, IdFault> {
    let as_id = |v: f64| (v.fract() == 0.0 && v.abs() < i32::MAX as f64).then_some(v as i32);
    let nodata_id = match nodata_id {
        Some(id) => id,
        None => {
            let nodata = g.geo().nodata;
            as_id(nodata).ok_or(IdFault::NodataNotInteger(nodata))?
        }
    };
    for (col, row, &value) in g.iter_cells() {
        if !g.is_nodata(value) && as_id(value).is_none() {
            return Err(IdFault::NotAnId { col, row, value });
        }
    }
    // Every cell is NODATA or an exact `i32` (checked above), so the casts are exact.
    Ok(g.map(|&v| if g.is_nodata(v) { nodata_id } else { v as i32 }))
}

/// Converts an ID grid to `f64` for writing as `.asc`.
pub fn id_grid_to_f64(ids: &Grid<i32>) -> Grid<f64> {
    ids.map(|&v| v as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("test.asc")
    }

    const GOOD: &str = "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 5\nNODATA_value -9999\n1 2 3\n4 5 -9999\n";

    #[test]
    fn parses_and_flips_rows() {
        let g = parse_asc(GOOD, p()).expect("valid");
        assert_eq!((g.ncols(), g.nrows()), (3, 2));
        // Row 0 is the south row = the last line in the file.
        assert_eq!(g.get(0, 0), Some(&4.0));
        assert_eq!(g.get(2, 1), Some(&3.0));
        assert!(g.is_nodata(*g.get(2, 0).expect("cell")));
        assert_eq!(g.cell_center(0, 0), [102.5, 202.5]);
    }

    #[test]
    fn a_data_row_starting_with_nan_or_inf_names_the_cell() {
        for tok in ["nan", "NaN", "inf", "-inf", "infinity"] {
            let text = GOOD.replace("1 2 3", &format!("{tok} 2 3"));
            let e = parse_asc(&text, p()).expect_err("not finite").to_string();
            assert!(
                e.contains(&format!("`{tok}` is not a finite number")),
                "{tok}: {e}"
            );
            assert!(e.contains("test.asc:7"), "{tok}: {e}");
        }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let geo = GeoRef {
            xll: -3.25,
            yll: 7.0,
            cellsize: 0.1,
            nodata: -1.0,
        };
        let g = Grid::from_fn(7, 4, geo, |c, r| (c as f64).sin() * 1e-3 + r as f64 / 3.0)
            .expect("grid");
        let back = parse_asc(&format_asc(&g), p()).expect("round trip");
        assert_eq!(g, back);
    }

    #[test]
    fn center_keys_shift_origin() {
        let t = "NCOLS 1\nNROWS 1\nXLLCENTER 10\nYLLCENTER 20\nCELLSIZE 2\n7\n";
        let g = parse_asc(t, p()).expect("valid");
        assert_eq!(g.geo().xll, 9.0);
        assert_eq!(g.geo().yll, 19.0);
    }

    fn parse_err(text: &str) -> (usize, String) {
        match parse_asc(text, p()) {
            Err(FieldError::Parse {
                line,
                message,
                path,
            }) => {
                assert_eq!(path, p());
                (line, message)
            }
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn bad_header_names_the_line() {
        let (line, msg) = parse_err("ncols 3\nnrows two\nxllcorner 0\n");
        assert_eq!(line, 2);
        assert!(msg.contains("nrows"), "{msg}");
        let (line, msg) = parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n");
        assert_eq!(line, 5);
        assert!(msg.contains("cellsize"), "{msg}");
        let (_, msg) = parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3\n4 5 6\n");
        assert!(msg.contains("missing `cellsize`"), "{msg}");
        let (line, msg) = parse_err("ncols 3\nbogus 2\n");
        assert_eq!(line, 2);
        assert!(msg.contains("unknown header key"), "{msg}");
    }

    #[test]
    fn short_and_long_rows_name_the_line() {
        let (line, msg) =
            parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n");
        assert_eq!(line, 7);
        assert!(msg.contains("has 2 values"), "{msg}");
        let (line, _) =
            parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3 4\n4 5 6\n");
        assert_eq!(line, 6);
        let (_, msg) = parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n");
        assert!(msg.contains("after 1 data rows"), "{msg}");
        let (line, msg) =
            parse_err("ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n2\n");
        assert_eq!(line, 7);
        assert!(msg.contains("more data rows"), "{msg}");
    }

    #[test]
    fn non_numeric_cell_names_line_and_cell() {
        let (line, msg) =
            parse_err("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 x5 6\n");
        assert_eq!(line, 7);
        assert!(
            msg.contains("data row 2 (from the north), column 2") && msg.contains("x5"),
            "{msg}"
        );
    }

    #[test]
    fn id_maps_reject_fractions() {
        let g = parse_asc(
            "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2.5\n",
            p(),
        )
        .expect("valid");
        let e = ids_from_grid(&g, 0, p()).expect_err("fraction");
        assert!(e.to_string().contains("2.5"), "{e}");
        let g = parse_asc(GOOD, p()).expect("valid");
        let ids = ids_from_grid(&g, -1, p()).expect("ints");
        assert_eq!(ids.get(2, 0), Some(&-1));
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = read_asc("/nonexistent/dir/x.asc").expect_err("missing");
        assert!(e.to_string().contains("/nonexistent/dir/x.asc"), "{e}");
    }

    #[test]
    fn id_maps_keep_the_files_integer_nodata() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("ids.asc");
        std::fs::write(&path, GOOD).expect("write");
        let ids = read_id_map(&path).expect("ids");
        assert_eq!(ids.data(), &[4, 5, -9999, 1, 2, 3]);
        assert_eq!(f64::from(ids.data()[2]), ids.geo().nodata);
        std::fs::write(&path, GOOD.replace("-9999", "-0.5")).expect("write");
        let e = read_id_map(&path).expect_err("fractional NODATA");
        assert!(e.to_string().contains("not an integer"), "{e}");
    }
}
