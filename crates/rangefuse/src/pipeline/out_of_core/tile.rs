//! The tile step: one tile of a plan reconstructed from its sample file into its mesh
//! file. Idempotent (a tile whose mesh file is there and verifies is not run again), so
//! that any number of processes or machines can share the tiles of one work folder. A
//! mesh file that does not verify (cut short, damaged, or made by another plan) is
//! reported in the outcome and reconstructed anew.

use super::tile_file::{encode_tile, read_tile_samples, verify_tile};
use super::{OutOfCoreError, StoredPlan, WorkDir};
use crate::io::AtomicFile;
use crate::mls::vertex_colors::SampleColors;
use crate::mls::MlsSamples;
use crate::pipeline::tiles::reconstruct_tile;
use crate::progress::Progress;

/// What [`run_tile`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TileOutcome {
    /// True when the tile's mesh was there already.
    pub reused: bool,
    /// Why a mesh file found there was not reused (it did not verify: the one-line
    /// error), when the tile was reconstructed over it.
    pub replaced: Option<String>,
    /// Samples the tile read (0 when reused).
    pub samples: usize,
    /// Vertices of the tile's mesh (before the merge welds the seams).
    pub vertices: usize,
    /// Triangles of the tile.
    pub faces: usize,
}

/// Reconstructs tile `index` of the plan in `work`, or reuses its mesh when present.
pub fn run_tile(
    work: &WorkDir,
    stored: &StoredPlan,
    index: usize,
    progress: &dyn Progress,
) -> Result<TileOutcome, OutOfCoreError> {
    let count = stored.plan.tiles.len();
    if index >= count {
        return Err(OutOfCoreError::NoTile { index, count });
    }
    let out = work.mesh(index);
    let mut replaced = None;
    if out.is_file() {
        match verify_tile(&out, stored.fingerprint) {
            Ok(l) => {
                return Ok(TileOutcome {
                    reused: true,
                    replaced: None,
                    samples: 0,
                    vertices: l.vertices as usize,
                    faces: l.faces as usize,
                })
            }
            Err(OutOfCoreError::BadTile { path, message }) => {
                replaced = Some(format!("{}: {message}", path.display()));
            }
            Err(e) => return Err(e),
        }
    }
    let s = read_tile_samples(&work.samples(index), stored.fingerprint)?;
    let colors = stored.color.map(|_| SampleColors {
        colors: s.colors.iter().map(|c| c.get()).collect(),
    });
    let samples = MlsSamples::from_normalized(s.points, s.normals, s.weights, s.radii)
        .with_radius_range(stored.h_min, stored.h_max);
    let key = stored.plan.tiles[index].key;
    let mesh = reconstruct_tile(&stored.plan, key, &samples, colors.as_ref(), progress);
    let (vertices, faces) = (mesh.mesh.vertices.len(), mesh.mesh.faces.len());
    let mut a = AtomicFile::create(&out)?;
    a.write_all(&encode_tile(&mesh, stored.fingerprint))?;
    a.commit()?;
    Ok(TileOutcome {
        reused: false,
        replaced,
        samples: samples.len(),
        vertices,
        faces,
    })
}
