//! Reading and writing scans and meshes: PLY, OFF, OBJ, alignment files, JSON reports,
//! atomic outputs, the `load` entry point.

pub mod align;
pub mod atomic;
pub mod error;
pub mod json;
pub mod load;
pub mod mesh;
pub mod obj;
pub mod off;
pub mod ply;
pub mod weights_ply;

pub use align::{aln_text, conf_text, read_aln, read_conf, read_xf, AlignedScan, Alignment};
pub use atomic::AtomicFile;
pub use error::{LoadError, WriteError};
pub use load::{load, LoadOptions};
pub use mesh::{read_mesh, MeshData};
