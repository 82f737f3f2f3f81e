//! Writing a simulated campaign to a folder, laid out like a real one.
//!
//! - `scan_000.ply`, ...: one binary PLY per view with the samples in the scan (camera)
//!   frame, the `range_grid` raster with `obj_info num_cols/num_rows` (as in the
//!   Stanford scans) and a VCG `camera` element at the origin (the scanner);
//! - `scans.conf` (Stanford) and `scans.aln` (MeshLab): the registered poses, true pose
//!   composed with the injected misalignment, as a registration would give them;
//! - `true_poses.conf`: the true poses (loading it places every sample on the surface,
//!   up to the noise);
//! - `truth.ply`: the scanned mesh in its own frame (scaled when asked);
//! - `simulation.json`: every parameter, resolved, and per view its camera, true and
//!   registered poses, misalignment and pixel counts.
//!
//! Every file is written to a temporary name and renamed when complete.

use std::path::{Path, PathBuf};

use super::names;
use super::report::simulation_json;
use super::scanner::{SimulatedScan, Simulation};
use crate::io::align::{aln_text, conf_text};
use crate::io::atomic::AtomicFile;
use crate::io::error::WriteError;
use crate::io::ply::{write_ply, Encoding, PlyCamera, PlyOutput, Positions};
use crate::metrics::Surface;
use crate::parallel;
use crate::progress::Progress;

/// The files written by [`write_simulation`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationFiles {
    /// One PLY per view, in order.
    pub scans: Vec<PathBuf>,
    /// `scans.conf`.
    pub conf: PathBuf,
    /// `scans.aln`.
    pub aln: PathBuf,
    /// `true_poses.conf`.
    pub true_conf: PathBuf,
    /// `truth.ply`.
    pub truth: PathBuf,
    /// `simulation.json`.
    pub json: PathBuf,
}

/// Writes `sim` into `folder` (created when missing): the layout of the module docs.
/// `mesh` is the mesh that was scanned, before `sim.params.scale`; `source` names its
/// file in the JSON.
///
/// # Errors
/// [`WriteError::Io`] naming the file that could not be written (the folder cannot be
/// created, the disk is full).
pub fn write_simulation<S: Surface + ?Sized>(
    folder: &Path,
    sim: &Simulation,
    mesh: &S,
    source: Option<&Path>,
    progress: &dyn Progress,
) -> Result<SimulationFiles, WriteError> {
    std::fs::create_dir_all(folder).map_err(|source| WriteError::Io {
        path: folder.to_path_buf(),
        source,
    })?;
    let files = SimulationFiles {
        scans: sim
            .scans
            .iter()
            .map(|s| folder.join(format!("{}.ply", s.name)))
            .collect(),
        conf: folder.join(names::CONF),
        aln: folder.join(names::ALN),
        true_conf: folder.join(names::TRUE_CONF),
        truth: folder.join(names::TRUTH),
        json: folder.join(names::JSON),
    };
    progress.start("writing", sim.scans.len() as u64 + 1);
    let written: Vec<Result<(), WriteError>> = parallel::map_indexed(sim.scans.len(), |i| {
        let r = write_scan(
            &files.scans[i],
            &sim.scans[i],
            i,
            sim.scans.len(),
            sim.params.seed,
        );
        progress.advance(1);
        r
    });
    written.into_iter().collect::<Result<Vec<()>, _>>()?;
    write_truth(&files.truth, mesh, sim.params.scale)?;
    progress.advance(1);
    progress.finish();

    let file = |s: &SimulatedScan| format!("{}.ply", s.name);
    let registered: Vec<_> = sim
        .scans
        .iter()
        .map(|s| (file(s), s.registered_pose))
        .collect();
    let truth: Vec<_> = sim.scans.iter().map(|s| (file(s), s.camera.pose)).collect();
    write_text(&files.conf, &conf_text(&registered))?;
    write_text(&files.aln, &aln_text(&registered))?;
    write_text(&files.true_conf, &conf_text(&truth))?;
    let json = simulation_json(sim, source, mesh.num_vertices(), mesh.faces().len());
    write_text(&files.json, &(json.pretty() + "\n"))?;
    Ok(files)
}

/// Writes one view's PLY: f32 samples in the scan frame, its grid and camera.
fn write_scan(
    path: &Path,
    s: &SimulatedScan,
    i: usize,
    n: usize,
    seed: u64,
) -> Result<(), WriteError> {
    let mut out = PlyOutput::points(Positions::F32(&s.points));
    out.grid = Some(&s.grid);
    out.camera = Some(PlyCamera::at_origin(
        s.camera.focal,
        [s.camera.cx, s.camera.cy],
        [s.camera.width as u32, s.camera.height as u32],
    ));
    out.obj_info = vec!["is_mesh 0".into()];
    out.comments.push(format!(
        "simulated range scan: view {i} of {n}, seed {seed}; samples in the scanner's frame (looking down -z); poses in {} and {}",
        names::CONF,
        names::JSON
    ));
    write_ply(path, &out, Encoding::BinaryLittleEndian)
}

/// Writes the mesh scaled by `scale`, as f32 when every coordinate is exactly an f32
/// (the usual case), else as f64.
fn write_truth<S: Surface + ?Sized>(path: &Path, mesh: &S, scale: f64) -> Result<(), WriteError> {
    let v: Vec<[f64; 3]> = (0..mesh.num_vertices())
        .map(|i| mesh.vertex(i).map(|c| c * scale))
        .collect();
    let exact = v.iter().flatten().all(|&c| (c as f32) as f64 == c);
    let v32: Vec<[f32; 3]>;
    let positions = if exact {
        v32 = v.iter().map(|p| p.map(|c| c as f32)).collect();
        Positions::F32(&v32)
    } else {
        Positions::F64(&v)
    };
    let mut out = PlyOutput::points(positions);
    out.faces = mesh.faces();
    out.comments
        .push("ground truth of a simulated scanning campaign".into());
    write_ply(path, &out, Encoding::BinaryLittleEndian)
}

fn write_text(path: &Path, text: &str) -> Result<(), WriteError> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(text.as_bytes())?;
    f.commit()
}
