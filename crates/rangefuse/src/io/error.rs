//! Errors of reading and writing files.

use std::path::PathBuf;

use thiserror::Error;

/// Why an input could not be loaded. Every variant names the file, and the line or
/// element where it applies; the message is one line, fit to show a user as it is.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The file could not be opened or read (missing, permissions, a directory).
    /// Check the path.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file's content does not follow its format (bad header, truncated data,
    /// unparsable number, index out of range). `location` is for example
    /// `header line 3`, `line 812` or `element vertex 40255`.
    #[error("{path}: {location}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Where in the file.
        location: String,
        /// What is wrong.
        message: String,
    },
    /// An alignment file names a scan that does not exist.
    #[error("{list}: line {line}: {missing} does not exist")]
    MissingFile {
        /// The `.conf` or `.aln` file.
        list: PathBuf,
        /// Line that names the missing file.
        line: usize,
        /// The missing file, resolved against the list's folder.
        missing: PathBuf,
    },
    /// A transform cannot place a range map (singular, not affine, not finite).
    #[error("{path}: {location}: {message}")]
    Transform {
        /// The file holding the transform.
        path: PathBuf,
        /// Where in the file.
        location: String,
        /// What is wrong.
        message: String,
    },
    /// A range map has no usable sample.
    #[error("{path}: range map has no valid samples{}", if *.dropped > 0 { format!(" ({} NaN or infinite dropped)", .dropped) } else { String::new() })]
    Empty {
        /// The file.
        path: PathBuf,
        /// Samples dropped for non-finite coordinates.
        dropped: usize,
    },
    /// The input's kind is known neither by its extension nor by its content.
    #[error("{path}: unsupported input (expected .ply, .e57, .ptx, .las, .laz, .xyz, .pts, .conf, .aln or .mlp)")]
    Unsupported {
        /// The file.
        path: PathBuf,
    },
    /// A mesh file's kind is not known by its extension.
    #[error("{path}: unsupported mesh (expected .ply, .off or .obj)")]
    UnsupportedMesh {
        /// The file.
        path: PathBuf,
    },
    /// No input was given.
    #[error("no input files given")]
    NoInput,
}

impl LoadError {
    pub(crate) fn format(
        path: &std::path::Path,
        location: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        LoadError::Format {
            path: path.to_path_buf(),
            location: location.into(),
            message: message.into(),
        }
    }
}

/// Why an output could not be written. Nothing is left at the target path when this
/// happens (outputs are written to a temporary name and renamed when complete).
#[derive(Debug, Error)]
pub enum WriteError {
    /// The operating system refused (folder missing, disk full, permissions).
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The target file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The data handed to the writer is inconsistent (array lengths differ, an index
    /// points past the vertices). A bug of the caller.
    #[error("{path}: cannot write: {message}")]
    Invalid {
        /// The target file.
        path: PathBuf,
        /// What is inconsistent.
        message: String,
    },
    /// A mesh output's extension names no format that rangefuse writes. Raised before
    /// any work; choose one of the extensions listed.
    #[error("{path}: unsupported mesh output (expected .ply, .obj, .stl, .off or .glb)")]
    UnsupportedMesh {
        /// The target file.
        path: PathBuf,
    },
    /// ASCII output was asked for a mesh format other than PLY (OBJ and OFF are text
    /// already, STL and GLB are written binary). Raised before any work.
    #[error("{path}: ascii applies to .ply outputs only (this one is {format})")]
    AsciiNotPly {
        /// The target file.
        path: PathBuf,
        /// The format of its extension (`"OBJ"`, `"STL"`, ...).
        format: &'static str,
    },
}
