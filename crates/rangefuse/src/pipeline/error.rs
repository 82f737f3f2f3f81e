//! Why a reconstruction could not run.

use thiserror::Error;

use crate::params::ParamError;

/// Why a reconstruction could not run. The message is one line with what to change.
#[derive(Debug, Error)]
pub enum ReconstructError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No sample with a normal and a positive weight.
    #[error("no usable samples (none with a normal and a positive weight)")]
    NoSamples,
    /// The grid would be too large.
    #[error("the grid would have about {cells} active cells at voxel {voxel:e} (limit {limit}, {reason}); use a voxel of at least {suggested:.6}")]
    TooManyCells {
        /// What sets the limit: the cell budget or the memory available.
        reason: &'static str,
        /// Estimated active cells.
        cells: usize,
        /// Voxel asked for.
        voxel: f64,
        /// The limit.
        limit: usize,
        /// A voxel that fits.
        suggested: f64,
    },
    /// The tiled path cannot fit one tile in the memory limit.
    #[error("the memory limit of {limit} bytes is too small: the smallest tiles need about {needed} bytes each; raise --memory-limit or use a coarser --voxel")]
    MemoryLimit {
        /// The limit, bytes.
        limit: u64,
        /// Estimated bytes of the largest tile at the smallest tile size.
        needed: u64,
    },
    /// An option the chosen path does not support.
    #[error("{0}")]
    Unsupported(&'static str),
}
