//! RON loading and saving shared by every crate: a file's text into a typed value, with
//! errors that name the file, line and column.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::{CoreError, Result};

/// Reads and deserialises a RON file.
pub fn read_ron<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<T> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ron(&text, path)
}

/// Deserialises RON text; `path` only labels error messages.
pub fn parse_ron<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    ron::from_str(text).map_err(|e| CoreError::Ron {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })
}

/// [`parse_ron`] with RON's `implicit_some` extension: an optional field may be written as
/// its value (`height: "h.asc"`) as well as `Some(..)` or `None`.
pub fn parse_ron_implicit_some<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .map_err(|e| CoreError::Ron {
            path: path.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
}

/// Serialises `value` as pretty RON.
pub fn to_ron_string<T: serde::Serialize>(value: &T) -> Result<String> {
    ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default()).map_err(|e| {
        CoreError::Serialize {
            what: std::any::type_name::<T>().to_string(),
            message: e.to_string(),
        }
    })
}

/// Writes `value` as pretty RON to `path`.
pub fn write_ron<T: serde::Serialize>(path: impl AsRef<Path>, value: &T) -> Result<()> {
    let path = path.as_ref();
    let text = to_ron_string(value)?;
    std::fs::write(path, text + "\n").map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize, serde::Serialize, PartialEq)]
    struct P {
        a: f64,
        b: Vec<u32>,
    }

    #[test]
    fn good_and_bad_ron() {
        let p: P = parse_ron("(a: 1.5, b: [1, 2])", Path::new("x.ron")).expect("valid");
        assert_eq!(
            p,
            P {
                a: 1.5,
                b: vec![1, 2]
            }
        );
        let e =
            parse_ron::<P>("(\n  a: 1.5,\n  b: [1, x],\n)", Path::new("x.ron")).expect_err("bad");
        match e {
            CoreError::Ron { line, path, .. } => {
                assert_eq!(line, 3);
                assert_eq!(path, Path::new("x.ron"));
            }
            other => panic!("{other:?}"),
        }
        let e = parse_ron::<P>("(a: 1.5)", Path::new("y.ron")).expect_err("missing field");
        assert!(
            e.to_string().contains("y.ron") && e.to_string().contains('b'),
            "{e}"
        );
    }

    #[test]
    fn write_then_read_round_trips_and_missing_files_are_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("p.ron");
        let p = P {
            a: 0.1 + 0.2,
            b: vec![7],
        };
        write_ron(&path, &p).expect("write");
        let q: P = read_ron(&path).expect("read");
        assert_eq!(p, q);
        let e = read_ron::<P>(dir.path().join("nope.ron")).expect_err("missing");
        assert!(e.to_string().contains("nope.ron"), "{e}");
    }
}
