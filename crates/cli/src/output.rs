//! Writing a command's outputs: JSON to `--out` when given, else to stdout; CSV tables
//! through `ormp_core::fsio::AtomicFile`, so a failed run never leaves half a file.

use std::path::Path;

use anyhow::Context as _;

/// Writes `value` as pretty JSON to `out`, or to stdout when `out` is `None`.
pub fn emit_json(value: &serde_json::Value, out: Option<&Path>) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    match out {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
            }
            ormp_core::fsio::write_atomic(path, (text + "\n").as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))
        }
        None => {
            use std::io::Write as _;
            // A closed pipe (`ormp ... | head`) is the reader's choice, not an error.
            match writeln!(std::io::stdout().lock(), "{text}") {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
                _ => Ok(()),
            }
        }
    }
}

/// Creates `dir` (and parents), naming it on failure.
pub fn ensure_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create directory {}", dir.display()))
}

/// A CSV writer on `path` (parent directories created) that writes to a temporary file;
/// [`finish_csv`] renames it into place.
pub fn csv_out(path: &Path) -> anyhow::Result<csv::Writer<ormp_core::fsio::AtomicFile>> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let f = ormp_core::fsio::AtomicFile::create(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(csv::Writer::from_writer(f))
}

/// Flushes a [`csv_out`] writer and renames its file into place.
pub fn finish_csv(w: csv::Writer<ormp_core::fsio::AtomicFile>) -> anyhow::Result<()> {
    let f = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("cannot write CSV: {}", e.error()))?;
    let target = f.target().display().to_string();
    f.commit().with_context(|| format!("cannot write {target}"))
}
