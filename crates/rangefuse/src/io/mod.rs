//! Reading and writing scans: PLY, alignment files, atomic outputs, the `load` entry
//! point.

pub mod align;
pub mod atomic;
pub mod error;
pub mod load;
pub mod ply;
pub mod weights_ply;

pub use align::{aln_text, conf_text, read_aln, read_conf, read_xf, AlignedScan, Alignment};
pub use atomic::AtomicFile;
pub use error::{LoadError, WriteError};
pub use load::{load, origin_for, scan_list, LoadOptions, ScanList};
