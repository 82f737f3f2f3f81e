//! rangefuse: one triangle mesh from the aligned range maps of a 3D scanning campaign,
//! through a Moving Least Squares surface whose samples are weighted by the structure
//! of their own range map (Fiorin, Cignoni, Scopigno 2008).
//!
//! This crate is the core library; the `rangefuse` binary and the Python package are
//! thin layers over it. Start with [`load()`], which turns scan files (PLY, E57, PTX,
//! LAS/LAZ, XYZ/PTS) and alignment files (`.conf`, `.aln`, `.mlp`) into a [`ScanSet`], then [`normals::estimate_all`], [`weights::compute_weights`]
//! and [`pipeline::reconstruct()`], which returns a [`mesh::TriMesh`].

#![warn(missing_docs)]
// Index loops over x, y, z read closer to the formulas than iterator chains.
#![allow(clippy::needless_range_loop)]

pub mod color;
pub mod error;
pub mod extract;
pub mod io;
pub mod linalg;
pub mod memory;
pub mod mesh;
pub mod metrics;
pub mod mls;
pub mod normals;
pub mod options;
pub mod parallel;
pub mod params;
pub mod pipeline;
pub mod progress;
pub mod random;
pub mod register;
pub mod render;
pub mod scan;
pub mod shapes;
pub mod simulate;
pub mod spatial;
pub mod weights;

pub use error::{Error, Result};
pub use io::{load, LoadError, LoadOptions, WriteError};
pub use progress::{NoProgress, Progress};
pub use scan::{Aabb, Grid, NormalSource, RangeMap, ScanSet, Transform, Viewpoint};
