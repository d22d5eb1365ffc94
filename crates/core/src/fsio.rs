//! Output files that are never left half-written: [`AtomicFile`] writes to a temporary file
//! beside the target and renames it over the target on [`AtomicFile::commit`]; dropped
//! without a commit (an error, a panic), it removes the temporary and the target is
//! untouched. Every writer of an output (rasters, CSVs, figures, JSON) goes through it.
//!
//! ```
//! use std::io::Write;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("out.csv");
//! let mut f = ormp_core::fsio::AtomicFile::create(&path).unwrap();
//! writeln!(f, "a,b").unwrap();
//! assert!(!path.exists(), "nothing at the target before the commit");
//! f.commit().unwrap();
//! assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n");
//! ```

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{CoreError, Result};

/// A file being written; see the module docs.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    /// `None` when the target is a device or a pipe (`/dev/null`, `/dev/stdout`), written
    /// in place: renaming over it would replace the device with a regular file.
    temp: Option<PathBuf>,
    out: Option<BufWriter<File>>,
}

fn io_err(path: &Path, source: std::io::Error) -> CoreError {
    CoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl AtomicFile {
    /// Starts writing `target`. Errors (naming the path) if its directory does not exist or
    /// is not writable, or if `target` is a directory.
    pub fn create(target: impl AsRef<Path>) -> Result<Self> {
        let target = target.as_ref().to_path_buf();
        if target.is_dir() {
            return Err(io_err(
                &target,
                std::io::Error::other("is a directory, not a file name"),
            ));
        }
        if std::fs::metadata(&target).is_ok_and(|m| !m.is_file()) {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| io_err(&target, e))?;
            return Ok(AtomicFile {
                target,
                temp: None,
                out: Some(BufWriter::new(file)),
            });
        }
        let name = target
            .file_name()
            .ok_or_else(|| io_err(&target, std::io::Error::other("has no file name")))?;
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".tmp{}", std::process::id()));
        let temp = target.with_file_name(temp_name);
        let file = File::create(&temp).map_err(|e| io_err(&target, e))?;
        Ok(AtomicFile {
            target,
            temp: Some(temp),
            out: Some(BufWriter::new(file)),
        })
    }

    /// The path that [`AtomicFile::commit`] will write.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the temporary over the target.
    pub fn commit(mut self) -> Result<()> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let file = out
            .into_inner()
            .map_err(|e| io_err(&self.target, e.into_error()))?;
        let Some(temp) = &self.temp else {
            return Ok(()); // a device or a pipe: written in place
        };
        file.sync_all().map_err(|e| io_err(&self.target, e))?;
        drop(file);
        std::fs::rename(temp, &self.target).map_err(|e| io_err(&self.target, e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.out.as_mut() {
            Some(w) => w.write(buf),
            None => Err(std::io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.out.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some()
            && let Some(temp) = &self.temp
        {
            // Not committed: the partial output goes; the target keeps what it had.
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    let target = f.target().to_path_buf();
    f.write_all(bytes).map_err(|e| io_err(&target, e))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_uncommitted_file_leaves_the_target_as_it_was() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("table.csv");
        std::fs::write(&path, "old\n").expect("write");
        {
            let mut f = AtomicFile::create(&path).expect("create");
            f.write_all(b"half a ro").expect("write");
            // dropped: an error happened mid-way
        }
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "old\n");
        let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert_eq!(left.len(), 1, "no temporary left behind");
        write_atomic(&path, b"new\n").expect("write");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "new\n");
    }

    #[test]
    #[cfg(unix)]
    fn devices_are_written_in_place_not_replaced() {
        let mut f = AtomicFile::create("/dev/null").expect("create");
        f.write_all(b"discarded").expect("write");
        f.commit().expect("commit");
        let m = std::fs::metadata("/dev/null").expect("meta");
        assert!(!m.is_file(), "/dev/null is still a device");
    }

    #[test]
    fn unwritable_places_are_errors_naming_the_path() {
        let dir = tempfile::tempdir().expect("tmp");
        let e = AtomicFile::create(dir.path().join("no/such/dir/x.csv")).expect_err("refused");
        assert!(e.to_string().contains("no/such/dir/x.csv"), "{e}");
        let e = AtomicFile::create(dir.path()).expect_err("refused");
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
}
