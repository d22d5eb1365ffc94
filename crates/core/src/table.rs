//! One reader for CSV tables of numbers, used by every command that reads one (training
//! tables, query points, populations, paths): a header row of distinct names, then data
//! rows; cells are parsed only for the columns asked for, so other (text) columns may sit
//! beside them. Every fault is named by file, line and column.

use std::path::{Path, PathBuf};

use crate::error::{CoreError, Result};

/// A CSV table with a header row, held as text until columns are asked for.
#[derive(Debug, Clone)]
pub struct NumTable {
    path: PathBuf,
    headers: Vec<String>,
    /// `(line, cells)` per data row, `line` 1-based in the file.
    rows: Vec<(u64, csv::StringRecord)>,
}

impl NumTable {
    /// Reads `path`: the header must be non-empty with distinct, non-empty names; rows must
    /// have as many cells as the header; an empty table (header only) is an error.
    pub fn read(path: impl AsRef<Path>) -> Result<NumTable> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|source| CoreError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(std::io::BufReader::new(file), path)
    }

    /// Parses CSV bytes as [`NumTable::read`] reads a file; `path` only labels error
    /// messages. Bytes that are not UTF-8 are an error naming the line.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<NumTable> {
        Self::from_reader(bytes, path)
    }

    fn from_reader(reader: impl std::io::Read, path: &Path) -> Result<NumTable> {
        let at = |line: u64, column: usize, message: String| CoreError::Csv {
            path: path.to_path_buf(),
            line,
            column,
            message,
        };
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers: Vec<String> = r
            .headers()
            .map_err(|e| at(1, 0, format!("cannot read the header row: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.iter().all(String::is_empty) {
            return Err(at(1, 0, "no header row (the file is empty)".into()));
        }
        // A set, not a scan of the names before each: a header of many thousand columns
        // (a hostile or mangled file) would otherwise take quadratic time.
        let mut seen = std::collections::HashSet::with_capacity(headers.len());
        for (k, h) in headers.iter().enumerate() {
            if h.is_empty() {
                return Err(at(1, k + 1, "a column has an empty name".into()));
            }
            if !seen.insert(h.as_str()) {
                return Err(at(1, k + 1, format!("column `{h}` appears twice")));
            }
        }
        let mut rows = Vec::new();
        for (k, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(k as u64 + 2, csv::Position::line);
                at(line, 0, format!("malformed row: {}", csv_reason(&e)))
            })?;
            let line = rec.position().map_or(k as u64 + 2, csv::Position::line);
            rows.push((line, rec));
        }
        if rows.is_empty() {
            return Err(at(1, 0, "no data rows below the header".into()));
        }
        Ok(NumTable {
            path: path.to_path_buf(),
            headers,
            rows,
        })
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Column names, in file order.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows (never, for a table that was read).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Index of column `name`, or an error listing the header.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.headers.iter().position(|h| h == name).ok_or_else(|| {
            let list: Vec<String> = self.headers.iter().map(|h| format!("`{h}`")).collect();
            CoreError::Csv {
                path: self.path.clone(),
                line: 1,
                column: 0,
                message: format!("no column `{name}` (the header has {})", list.join(", ")),
            }
        })
    }

    /// Indices of the columns `names`, in that order.
    pub fn columns(&self, names: &[&str]) -> Result<Vec<usize>> {
        names.iter().map(|n| self.column(n)).collect()
    }

    /// The columns `cols` of every row, row-major, as finite numbers.
    pub fn numbers(&self, cols: &[usize]) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.rows.len() * cols.len());
        for (line, rec) in &self.rows {
            for &c in cols {
                let t = rec.get(c).unwrap_or("");
                let v: f64 = t
                    .parse()
                    .map_err(|_| self.cell_error(*line, c, t, "a number"))?;
                if !v.is_finite() {
                    return Err(self.cell_error(*line, c, t, "a finite number"));
                }
                out.push(v);
            }
        }
        Ok(out)
    }

    /// Whether no cell of column `c` reads as a number (an empty or text column, such as a
    /// sweep's `immobility` reasons): such a column is not data for a numeric model.
    pub fn is_text_column(&self, c: usize) -> bool {
        self.rows
            .iter()
            .all(|(_, rec)| rec.get(c).is_none_or(|t| t.parse::<f64>().is_err()))
    }

    /// The columns named `names`, row-major, as finite numbers.
    pub fn select(&self, names: &[&str]) -> Result<Vec<f64>> {
        self.numbers(&self.columns(names)?)
    }

    fn cell_error(&self, line: u64, c: usize, text: &str, what: &str) -> CoreError {
        CoreError::Csv {
            path: self.path.clone(),
            line,
            column: c + 1,
            message: format!(
                "column `{}`: `{text}` is not {what}",
                self.headers.get(c).map_or("?", String::as_str)
            ),
        }
    }
}

/// The csv crate's error without its own position prefix.
fn csv_reason(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} cells where the header has {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("t.csv");
        std::fs::write(&p, text).expect("write");
        (dir, p)
    }

    #[test]
    fn selected_columns_are_parsed_and_others_may_be_text() {
        let (_d, p) = table("a, note ,b\n1,x,2.5\n3,,4e-1\n");
        let t = NumTable::read(&p).expect("read");
        assert_eq!(t.headers(), ["a", "note", "b"]);
        assert_eq!(t.len(), 2);
        assert_eq!(
            t.select(&["b", "a"]).expect("numbers"),
            vec![2.5, 1.0, 0.4, 3.0]
        );
    }

    #[test]
    fn bytes_parse_as_a_file_reads() {
        let t = NumTable::parse(b"x,y\n1,2\n3,4\n", Path::new("mem.csv")).expect("parse");
        assert_eq!(t.path(), Path::new("mem.csv"));
        assert_eq!(
            t.select(&["y", "x"]).expect("numbers"),
            vec![2.0, 1.0, 4.0, 3.0]
        );
        // Many distinct columns are checked in linear time; a repeat is still found.
        let mut wide: Vec<String> = (0..50_000).map(|k| format!("c{k}")).collect();
        let row = vec!["0"; wide.len()].join(",");
        let text = format!("{}\n{row}\n", wide.join(","));
        let t = NumTable::parse(text.as_bytes(), Path::new("w.csv")).expect("wide");
        assert_eq!(t.headers().len(), 50_000);
        wide.push("c17".into());
        let e = NumTable::parse(wide.join(",").as_bytes(), Path::new("w.csv")).expect_err("dup");
        assert_eq!(e.to_string(), "w.csv:1:50001: column `c17` appears twice");
    }

    #[test]
    fn faults_name_file_line_and_column() {
        let msg = |text: &str| -> String {
            let (_d, p) = table(text);
            match NumTable::read(&p).and_then(|t| t.select(&["a", "b"])) {
                Ok(v) => panic!("accepted {v:?}"),
                Err(e) => e.to_string(),
            }
        };
        let m = msg("a,b\n1,2\n3,zz\n");
        assert!(
            m.contains("t.csv:3:2") && m.contains("`zz` is not a number"),
            "{m}"
        );
        let m = msg("a,b\n1,inf\n");
        assert!(m.contains("t.csv:2:2") && m.contains("finite"), "{m}");
        let m = msg("a,b\n1,2,3\n");
        assert!(m.contains("t.csv:2") && m.contains("3 cells"), "{m}");
        let m = msg("a,a\n1,2\n");
        assert!(m.contains("t.csv:1:2") && m.contains("twice"), "{m}");
        let m = msg("a,c\n1,2\n");
        assert!(m.contains("no column `b`") && m.contains("`c`"), "{m}");
        let m = msg("a,b\n");
        assert!(m.contains("no data rows"), "{m}");
        let m = msg("");
        assert!(m.contains("empty"), "{m}");
        let e = NumTable::parse(b"a,b\n1,\xff\n", Path::new("m.csv")).expect_err("utf-8");
        assert_eq!(e.to_string(), "m.csv:2: malformed row: not valid UTF-8");
        let e = NumTable::read("/nonexistent/x.csv").expect_err("missing");
        assert!(e.to_string().contains("/nonexistent/x.csv"), "{e}");
    }
}
