//! Why a reconstruction could not run.

use std::path::Path;

use thiserror::Error;

use crate::options::{spell, LibraryNames, Piece, Setting, Spelling};
use crate::params::ParamError;

use super::OutOfCoreError;

/// Why a reconstruction could not run. The message is one line with what to change,
/// naming parameters by their library names; [`ReconstructError::describe`] spells them
/// as a front end does.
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
    #[error("{}", self.describe(&LibraryNames))]
    MemoryLimit {
        /// The limit, bytes.
        limit: u64,
        /// Estimated bytes of the largest tile at the smallest tile size.
        needed: u64,
    },
    /// An option the chosen path does not support: the message, naming parameters.
    #[error("{}", spell(.0, &LibraryNames))]
    Unsupported(&'static [Piece]),
    /// A colour source no range map has: the message, naming parameters.
    #[error("{}", spell(.0, &LibraryNames))]
    NoColor(&'static [Piece]),
}

/// Why the tiled path refuses an operator or an extractor that it cannot run
/// ([`crate::pipeline::scale`]'s check; every operator and extractor runs there today).
pub const UNTILED_REFUSED: &[Piece] = &[
    Piece::Text("this operator or extractor is not available in the tiled path; run without "),
    Piece::Param(Setting::given("memory_limit")),
];

impl ReconstructError {
    /// The message with its parameters spelt by `s` (one line).
    pub fn describe(&self, s: &dyn Spelling) -> String {
        match self {
            ReconstructError::MemoryLimit { limit, needed } => format!(
                "the memory limit of {limit} bytes is too small: the smallest tiles need about {needed} bytes each; raise {} or use a coarser {}",
                s.name("memory_limit"),
                s.name("voxel")
            ),
            ReconstructError::Unsupported(pieces) | ReconstructError::NoColor(pieces) => {
                spell(pieces, s)
            }
            e => e.to_string(),
        }
    }
}

/// The message of [`OutOfCoreError::RangeMapTooLarge`], spelt by `s`.
pub(crate) fn range_map_too_large(
    path: &Path,
    samples: usize,
    needed: u64,
    limit: u64,
    s: &dyn Spelling,
) -> String {
    format!(
        "{}: range map of {samples} samples needs about {} MiB for its weights, more than the memory limit of {} MiB (range maps are processed whole); raise {} to at least {} MiB or split the range map",
        path.display(),
        needed >> 20,
        limit >> 20,
        s.name("memory_limit"),
        needed.div_ceil(1 << 20)
    )
}

impl OutOfCoreError {
    /// The message with its parameters spelt by `s` (one line).
    pub fn describe(&self, s: &dyn Spelling) -> String {
        match self {
            OutOfCoreError::Reconstruct(e) => e.describe(s),
            OutOfCoreError::Options(e) => e.describe(s),
            OutOfCoreError::RangeMapTooLarge {
                path,
                samples,
                needed,
                limit,
            } => range_map_too_large(path, *samples, *needed, *limit, s),
            e => e.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::Flags;
    use crate::pipeline::tiles::MIN_COMPONENT_REFUSED;

    #[test]
    fn messages_name_parameters_not_flags() {
        let e = ReconstructError::MemoryLimit {
            limit: 10,
            needed: 20,
        };
        assert!(
            e.to_string()
                .ends_with("raise memory_limit or use a coarser voxel"),
            "{e}"
        );
        assert!(e
            .describe(&Flags)
            .ends_with("raise --memory-limit or use a coarser --voxel"));
        let e = ReconstructError::Unsupported(MIN_COMPONENT_REFUSED);
        let m = e.to_string();
        assert!(m.starts_with("min_component is not available"), "{m}");
        assert!(m.contains("(without memory_limit) to use it"), "{m}");
        assert!(!m.contains("--"), "{m}");
        let f = e.describe(&Flags);
        assert!(f.starts_with("--min-component is not"), "{f}");
        assert!(f.contains("(without --memory-limit) to use it"), "{f}");
        let e = ReconstructError::Unsupported(UNTILED_REFUSED);
        assert!(e.to_string().ends_with("run without memory_limit"), "{e}");
        let e = OutOfCoreError::RangeMapTooLarge {
            path: "a.ply".into(),
            samples: 5,
            needed: 16 << 20,
            limit: 5 << 20,
        };
        assert!(
            e.to_string()
                .contains("raise memory_limit to at least 16 MiB"),
            "{e}"
        );
        assert!(e
            .describe(&Flags)
            .contains("raise --memory-limit to at least 16 MiB"));
    }
}
