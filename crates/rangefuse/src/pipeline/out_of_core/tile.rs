//! The tile step: one tile of a plan reconstructed from its sample file into its mesh
//! file. Idempotent (a tile whose mesh file is there and reads back is not run again),
//! so that any number of processes or machines can share the tiles of one work folder.

use super::tile_file::{decode_tile, encode_tile, read_samples};
use super::{OutOfCoreError, StoredPlan, WorkDir};
use crate::io::AtomicFile;
use crate::mls::MlsSamples;
use crate::pipeline::tiles::reconstruct_tile;
use crate::progress::Progress;

/// What [`run_tile`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileOutcome {
    /// True when the tile's mesh was there already.
    pub reused: bool,
    /// Samples the tile read (0 when reused).
    pub samples: usize,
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
    if out.is_file() {
        if let Ok(m) = decode_tile(&out) {
            return Ok(TileOutcome {
                reused: true,
                samples: 0,
                faces: m.mesh.faces.len(),
            });
        }
    }
    let (p, n, w, r) = read_samples(&work.samples(index))?;
    let samples =
        MlsSamples::from_normalized(p, n, w, r).with_radius_range(stored.h_min, stored.h_max);
    let key = stored.plan.tiles[index].key;
    let mesh = reconstruct_tile(&stored.plan, key, &samples, progress);
    let faces = mesh.mesh.faces.len();
    let mut a = AtomicFile::create(&out)?;
    a.write_all(&encode_tile(&mesh))?;
    a.commit()?;
    Ok(TileOutcome {
        reused: false,
        samples: samples.len(),
        faces,
    })
}
