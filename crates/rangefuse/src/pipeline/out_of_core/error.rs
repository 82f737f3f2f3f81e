//! The out-of-core path's error: one enum for the plan, tile and merge steps, because
//! the steps share the work folder and a caller (the CLI, the Dask driver) handles
//! them alike: print the one-line message, which names the file.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::io::{LoadError, WriteError};
use crate::options::OptionError;
use crate::pipeline::ReconstructError;
use crate::register::RegisterError;

/// Why an out-of-core step failed. Messages are one line naming the file.
#[derive(Debug, Error)]
pub enum OutOfCoreError {
    /// An input could not be read.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The parameters or the data do not allow a reconstruction.
    #[error(transparent)]
    Reconstruct(#[from] ReconstructError),
    /// The reconstruction options do not build into parameters.
    #[error(transparent)]
    Options(#[from] OptionError),
    /// An output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The registration step refused the range maps or its parameters.
    #[error(transparent)]
    Register(#[from] RegisterError),
    /// A work-folder file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The plan file is not one this version wrote.
    #[error("{}: line {line}: {message}", path.display())]
    BadPlan {
        /// The plan.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An option line of the plan file that the options builder refuses (an unknown
    /// option, a bad value, an option without effect with the others): the options
    /// builder's error, with the line.
    #[error("{}: line {line}: {error}", path.display())]
    PlanOption {
        /// The plan.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The builder's error, naming the option by its library name, as the plan
        /// file spells it. In the message, not a `source`: a front end that joins the
        /// causes would write it twice, and spell it its own way the second time.
        error: OptionError,
    },
    /// A tile file is truncated or not a tile file.
    #[error("{}: {message}; delete it and run the tile again", path.display())]
    BadTile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A tile's sample file (written by the plan) is cut short, damaged or another
    /// plan's: the plan must be made again.
    #[error("{}: {message}; make the plan again (delete plan.txt in the work folder and rerun)", path.display())]
    BadSamples {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A tile index out of range.
    #[error("tile {index} does not exist: the plan has {count} tiles (0 to {})", count.saturating_sub(1))]
    NoTile {
        /// Index asked for.
        index: usize,
        /// Tiles in the plan.
        count: usize,
    },
    /// One range map alone needs more memory than the budget allows: range maps are
    /// processed whole (their weights need the whole map), so the budget must hold the
    /// largest one. Raise the budget or split the range map.
    #[error("{}", crate::pipeline::error::range_map_too_large(path, *samples, *needed, *limit, &crate::options::LibraryNames))]
    RangeMapTooLarge {
        /// The range map's file.
        path: PathBuf,
        /// Its samples.
        samples: usize,
        /// Estimated bytes of its weights pass ([`super::BYTES_PER_MAP_SAMPLE`] per
        /// sample).
        needed: u64,
        /// The memory limit, bytes.
        limit: u64,
    },
    /// A range map index out of range ([`super::plan_range_map`]).
    #[error("range map {index} does not exist: the inputs have {count} range maps (0 to {})", count.saturating_sub(1))]
    NoRangeMap {
        /// Index asked for.
        index: usize,
        /// Range maps of the inputs.
        count: usize,
    },
    /// [`super::plan_finish`] was given the passes of fewer or more range maps than
    /// the inputs have: every range map's pass must be done first.
    #[error("{given} range map passes given for {count} range maps: the plan is finished once every range map's pass is done")]
    MapPasses {
        /// Passes given.
        given: usize,
        /// Range maps of the inputs.
        count: usize,
    },
    /// [`super::merge`] found a tile not done.
    #[error("tile {index} is not done ({} is missing); run `rangefuse tile` for it first", path.display())]
    TileMissing {
        /// The tile.
        index: usize,
        /// Its mesh file.
        path: PathBuf,
    },
}

/// Maps an I/O error on `path` to [`OutOfCoreError::Io`].
pub(super) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutOfCoreError + '_ {
    move |source| OutOfCoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// [`OutOfCoreError::BadTile`] for `path`.
pub(super) fn bad_tile(path: &Path, message: &str) -> OutOfCoreError {
    OutOfCoreError::BadTile {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}
