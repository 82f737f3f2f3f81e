//! Outputs written to a temporary name in the target folder and renamed when complete,
//! so that an interrupted run never leaves a truncated file that looks finished. The
//! one place that touches the `tempfile` crate outside tests.
//!
//! Every temporary a run makes is in one registry: the temporaries of [`AtomicFile`]s
//! and of the seekable writers' files ([`temp_beside`], E57 and LAS), and the
//! temporary folders ([`TemporaryFolder`], the tiled path's work folder when the user
//! gave none). A signal handler calls [`remove_unfinished`], which removes them all,
//! because destructors do not run when the process exits from a handler.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::error::WriteError;

/// Temporaries of the [`AtomicFile`]s being written, for [`remove_unfinished`].
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Temporary folders, for [`remove_unfinished`].
static LIVE_FOLDERS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

fn live_folders() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE_FOLDERS.lock().unwrap_or_else(|e| e.into_inner())
}

/// A registered temporary file; unregisters it when dropped (after a commit, or when
/// the output is abandoned and `tempfile` removes the file). For a writer that makes
/// its own temporary file (the tiled plan's `.partial` sample files): registered before
/// the file is created, so that [`remove_unfinished`] removes it on a signal.
#[derive(Debug)]
pub struct Registered(PathBuf);

impl Registered {
    /// Registers the temporary file `tmp`.
    pub fn new(tmp: &Path) -> Self {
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

/// Removes the temporaries of every output still being written and every temporary
/// folder, and returns how many there were. For signal handlers: a process about to
/// exit on SIGINT or SIGTERM calls this so that it leaves no `.partial` file and no
/// work folder behind (destructors do not run then). Other threads may still be
/// writing into a folder while it goes: its removal is tried again a few times.
pub fn remove_unfinished() -> usize {
    let mut l = live();
    let mut n = l.len();
    for p in l.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    let mut folders = live_folders();
    n += folders.len();
    for p in folders.drain(..) {
        remove_folder(&p);
    }
    n
}

/// Removes the folder `p` and everything in it, trying again when files appear in it
/// meanwhile.
fn remove_folder(p: &Path) {
    for _ in 0..20 {
        if std::fs::remove_dir_all(p).is_ok() || !p.exists() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// Whether `path` is a registered temporary (a file or a folder) now.
pub fn is_registered(path: &Path) -> bool {
    live().iter().any(|p| p == path) || live_folders().iter().any(|p| p == path)
}

/// A temporary folder of a run (created by [`TemporaryFolder::create`]), removed with
/// all it holds when dropped, or by [`remove_unfinished`] on a signal.
#[derive(Debug)]
pub struct TemporaryFolder {
    path: PathBuf,
}

impl TemporaryFolder {
    /// Creates the folder `path` (and its parents) and registers it.
    ///
    /// # Errors
    /// The system's error when the folder cannot be created.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        // Registered first, so that a signal between the two steps removes it too.
        live_folders().push(path.to_path_buf());
        let folder = TemporaryFolder {
            path: path.to_path_buf(),
        };
        std::fs::create_dir_all(path)?;
        Ok(folder)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TemporaryFolder {
    fn drop(&mut self) {
        let mut l = live_folders();
        if let Some(i) = l.iter().position(|p| *p == self.path) {
            l.swap_remove(i);
        }
        drop(l);
        remove_folder(&self.path);
    }
}

/// A hidden temporary file being written by a writer that needs to seek (E57, LAS),
/// registered for [`remove_unfinished`]; removed when dropped unless persisted.
pub(crate) struct SeekableTemp {
    file: tempfile::NamedTempFile,
    _live: Registered,
}

impl SeekableTemp {
    /// A second handle on the file, for the writer.
    pub(crate) fn reopen(&self) -> std::io::Result<std::fs::File> {
        self.file.reopen()
    }

    /// Renames the finished file over `path`.
    pub(crate) fn persist(self, path: &Path) -> Result<(), WriteError> {
        self.file
            .persist(path)
            .map(drop)
            .map_err(|e| WriteError::Io {
                path: path.to_path_buf(),
                source: reason(e.error),
            })
    }
}

/// A hidden temporary file `.rangefuse-*<suffix>` in the folder of `path`, for writers
/// that need a seekable file (E57, LAS) and persist it over `path` themselves when done.
///
/// # Errors
/// [`WriteError::Io`] naming `path` when the folder cannot hold a new file.
pub(crate) fn temp_beside(path: &Path, suffix: &str) -> Result<SeekableTemp, WriteError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let file = tempfile::Builder::new()
        .prefix(".rangefuse-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(|e| creation_error(path, dir, e))?;
    Ok(SeekableTemp {
        _live: Registered::new(file.path()),
        file,
    })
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
    fn every_temporary_is_registered_while_it_lives() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.e57");
        let t = temp_beside(&target, ".e57.part").unwrap();
        let tmp = t.file.path().to_path_buf();
        assert!(is_registered(&tmp));
        t.persist(&target).unwrap();
        assert!(!is_registered(&tmp) && target.is_file() && !tmp.exists());
        let t = temp_beside(&target, ".e57.part").unwrap();
        let tmp = t.file.path().to_path_buf();
        drop(t);
        assert!(!is_registered(&tmp) && !tmp.exists());

        let f = AtomicFile::create(&dir.path().join("m.ply")).unwrap();
        let tmp = f.writer.get_ref().path().to_path_buf();
        assert!(is_registered(&tmp));
        drop(f);
        assert!(!is_registered(&tmp));

        let work = dir.path().join("work/deep");
        let w = TemporaryFolder::create(&work).unwrap();
        std::fs::write(work.join("a.bin"), b"x").unwrap();
        assert!(is_registered(&work) && work.is_dir());
        drop(w);
        assert!(!is_registered(&work) && !work.exists());
    }

    #[test]
    fn missing_folder_is_an_error_naming_the_target() {
        let e = AtomicFile::create(Path::new("/nonexistent-folder-rf/x.ply"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("/nonexistent-folder-rf/x.ply"));
    }
}
