//! Errors of the registration refinement.

/// Why a registration refinement could not run. Fix the input or the parameter named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegisterError {
    /// A parameter is out of its range.
    #[error("parameter {name} = {value}: {expected}")]
    Param {
        /// The parameter, as its CLI flag / Python keyword is called.
        name: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// Fewer than two range maps: there is nothing to register.
    #[error("registration needs at least two range maps, got {0}")]
    TooFewRangeMaps(usize),
    /// A range map has no normals (point-to-plane ICP needs them).
    #[error("range map {0} has no normals: estimate them before registering")]
    NoNormals(String),
    /// The fixed range map named does not exist.
    #[error("fixed range map {index} does not exist: the set has {count} range maps")]
    NoSuchFixed {
        /// The index asked for.
        index: usize,
        /// Range maps in the set.
        count: usize,
    },
}
