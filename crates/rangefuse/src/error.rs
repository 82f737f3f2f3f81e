//! The crate's error type, gathering the errors of each module.

use thiserror::Error;

pub use crate::io::error::{LoadError, WriteError};

/// Any error of rangefuse. Each variant wraps the error of one area; its message is one
/// line naming the file and what is wrong.
#[derive(Debug, Error)]
pub enum Error {
    /// Reading inputs failed.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// Writing an output failed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A reconstruction could not run.
    #[error(transparent)]
    Reconstruct(#[from] crate::pipeline::ReconstructError),
    /// An out-of-core step (plan, tile, merge) failed.
    #[error(transparent)]
    OutOfCore(#[from] crate::pipeline::OutOfCoreError),
    /// A surface comparison could not run.
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    /// A simulation could not run.
    #[error(transparent)]
    Simulate(#[from] crate::simulate::SimulateError),
    /// A registration refinement could not run.
    #[error(transparent)]
    Register(#[from] crate::register::RegisterError),
    /// A weight parameter is out of range.
    #[error(transparent)]
    WeightParam(#[from] crate::params::ParamError),
}

/// Result with [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;
