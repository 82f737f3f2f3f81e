//! Reading and writing scans and meshes: the `load` entry point, one reader per scan
//! format (PLY, E57, PTX, LAS/LAZ, XYZ/PTS), mesh readers (PLY, OFF, OBJ), mesh writers
//! chosen by extension (PLY, OBJ, STL, OFF, GLB), alignment files (`.conf`, `.aln`,
//! `.xf`, MeshLab `.mlp`), JSON reports, atomic outputs.

pub mod align;
mod ascii;
pub mod atomic;
pub mod checksum;
mod color;
mod contain;
pub mod e57;
mod e57_vector;
pub mod error;
pub mod glb;
pub mod json;
pub mod kind;
pub mod las;
pub mod load;
pub mod mesh;
pub mod mesh_data;
pub mod mesh_format;
pub mod mesh_output;
mod mesh_text;
pub mod mlp;
pub mod obj;
pub mod obj_write;
pub mod off;
pub mod off_write;
pub mod ply;
pub mod pose_file;
pub mod ptx;
pub mod raw_scan;
pub mod stl;
pub mod xyz;

pub use self::e57::{read_e57, write_e57, E57Scan};
pub use self::las::{read_las, write_las, write_las_colored};
pub use align::{
    aln_text, conf_text, parse_aln, parse_conf, parse_xf, read_aln, read_conf, read_xf,
    AlignedScan, Alignment,
};
pub use atomic::AtomicFile;
pub use error::{LoadError, WriteError};
pub use kind::{detect, InputKind};
pub use load::{from_raw, load, origin_for, scan_list, LoadOptions, ScanList};
pub use mesh::{read_mesh, save_mesh};
pub use mesh_data::MeshData;
pub use mesh_format::{MeshFormat, MESH_OUTPUT_EXTENSIONS};
pub use mesh_output::MeshOutput;
pub use mlp::read_mlp;
pub use ptx::read_ptx;
pub use raw_scan::RawScan;
pub use xyz::read_xyz;
