//! What a report is made of: the inputs, the parameters, the mesh and what the
//! reconstruction computed, as the command that wrote the mesh holds them.

use std::path::Path;
use std::time::Duration;

use rangefuse::io::MeshData;
use rangefuse::mesh::TriMesh;
use rangefuse::pipeline::{
    AlignMode, NoiseSupport, ReconstructParams, ReconstructReport, Registration,
};
use rangefuse::ScanSet;

/// What the report is made of.
pub struct ReportInput<'a> {
    /// The command line's inputs (scan and alignment files), for the header.
    pub inputs: &'a [std::path::PathBuf],
    /// The mesh file written.
    pub output: &'a Path,
    /// The range maps, with normals.
    pub set: &'a ScanSet,
    /// The parameters used.
    pub params: &'a ReconstructParams,
    /// The mesh, in the scan set's frame.
    pub mesh: &'a TriMesh,
    /// What the reconstruction did.
    pub report: &'a ReconstructReport,
    /// Per-stage wall times of the command so far.
    pub stages: &'a [(String, Duration)],
    /// Peak resident memory of the reconstruction, MiB.
    pub peak_mib: Option<f64>,
    /// The reference mesh (world frame) and its path, when given.
    pub reference: Option<(&'a Path, &'a MeshData)>,
    /// The registration step's mode and what it found and did.
    pub registration: (AlignMode, &'a Registration),
    /// What `smoothing auto` measured and chose (`None` with a fixed smoothing).
    pub support: Option<&'a NoiseSupport>,
}
