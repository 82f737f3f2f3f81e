//! Outputs written to a temporary name in the target folder and renamed when complete,
//! so that an interrupted run never leaves a truncated file that looks finished. The
//! one place that touches the `tempfile` crate outside tests.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::error::WriteError;

/// Temporaries of the [`AtomicFile`]s being written, for [`remove_unfinished`].
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// A registered temporary; unregisters it when dropped (after a commit, or when the
/// output is abandoned and `tempfile` removes the file).
struct Registered(PathBuf);

impl Registered {
    fn new(tmp: &Path) -> Self {
        live().push(tmp.to_path_buf());
        Registered(tmp.to_path_buf())
    }
}

impl Drop for Registered {
    fn drop(&mut self) {
        let mut l = live();
        if let Some(i) = l.iter().position(|p| *p == self.0) {
            l.swap_remove(i);
        }
    }
}

/// Removes the temporaries of every output still being written and returns how many
/// there were. For signal handlers: a process about to exit on SIGINT or SIGTERM calls
/// this so that it leaves no `.partial` files behind (destructors do not run then).
pub fn remove_unfinished() -> usize {
    let mut l = live();
    let n = l.len();
    for p in l.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    n
}

/// A hidden temporary file `.rangefuse-*<suffix>` in the folder of `path`, for writers
/// that need a seekable file (E57, LAS) and persist it over `path` themselves when done.
///
/// # Errors
/// [`WriteError::Io`] naming `path` when the folder cannot hold a new file.
pub(crate) fn temp_beside(
    path: &Path,
    suffix: &str,
) -> Result<tempfile::NamedTempFile, WriteError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    tempfile::Builder::new()
        .prefix(".rangefuse-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(|e| creation_error(path, dir, e))
}

/// The error of a temporary file that could not be created beside `path` (in `dir`):
/// the folder named when it is missing, and the system's reason without the
/// temporary's own name (which the user never asked for).
fn creation_error(path: &Path, dir: &Path, e: std::io::Error) -> WriteError {
    let source = if !dir.is_dir() {
        std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("no folder {}", dir.display()),
        )
    } else {
        reason(e)
    };
    WriteError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The system's reason of a failed write to a temporary file, without the temporary's
/// name (which `tempfile` appends and the user never asked for).
fn reason(e: std::io::Error) -> std::io::Error {
    let text = e.to_string();
    match text.split_once(" at path ") {
        Some((r, _)) => std::io::Error::new(e.kind(), r.to_string()),
        None => e,
    }
}

/// Checks before a long job that `path` can be written: a temporary file is created
/// beside it and removed again (the folder exists and takes new files).
pub fn check_writable(path: &Path) -> Result<(), WriteError> {
    AtomicFile::create(path).map(drop)
}

/// A file being written: bytes go to a hidden temporary file beside `path`; `commit`
/// renames it over `path`. Dropping it without `commit` removes the temporary.
pub struct AtomicFile {
    path: PathBuf,
    writer: BufWriter<tempfile::NamedTempFile>,
    _live: Registered,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self, WriteError> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".partial");
        // Temporary files are private (0600) by default; a finished output is an
        // ordinary file.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o644));
        }
        let tmp = builder
            .tempfile_in(&dir)
            .map_err(|e| creation_error(path, &dir, e))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            _live: Registered::new(tmp.path()),
            writer: BufWriter::with_capacity(1 << 20, tmp),
        })
    }

    /// The target path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes bytes.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), WriteError> {
        self.writer.write_all(bytes).map_err(|e| WriteError::Io {
            path: self.path.clone(),
            source: reason(e),
        })
    }

    /// Flushes, syncs and renames the temporary over the target.
    pub fn commit(self) -> Result<(), WriteError> {
        let path = self.path;
        let err = |e| WriteError::Io {
            path: path.clone(),
            source: reason(e),
        };
        let tmp = self.writer.into_inner().map_err(|e| err(e.into_error()))?;
        tmp.as_file().sync_all().map_err(err)?;
        tmp.persist(&path).map_err(|e| err(e.error))?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_at_target_until_commit_and_no_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.ply");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"partial").unwrap();
        assert!(!target.exists());
        drop(f);
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"done").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"done");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn missing_folder_is_an_error_naming_the_target() {
        let e = AtomicFile::create(Path::new("/nonexistent-folder-rf/x.ply"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("/nonexistent-folder-rf/x.ply"));
    }
}
