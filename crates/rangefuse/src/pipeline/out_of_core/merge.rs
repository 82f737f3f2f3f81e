//! The merge step: once every tile of a plan is done, their meshes are welded into the
//! output mesh. Checks first that no tile is missing and that every tile file verifies
//! (its size, the plan's fingerprint, its checksum), so that an unfinished or damaged
//! work folder gives one error naming the tile to run rather than a mesh with holes.

use std::path::Path;

use super::error::bad_tile;
use super::streamed_merge::merge_streamed;
use super::tile_file::verify_tile;
use super::{OutOfCoreError, StoredPlan, WorkDir};
use crate::io::ply::{read_ply, Positions};
use crate::io::{save_mesh, MeshFormat, MeshOutput};
use crate::pipeline::MergeReport;

/// Welds the tiles of `work` into one mesh and writes it to `output` in `format`
/// (world coordinates, normals, quality and colour per vertex where the format holds
/// them).
/// Binary PLY is streamed: the mesh need not fit in memory ([`merge_streamed`];
/// scratch files in `merge/` of the work folder). Any other format is converted from
/// that PLY, written first in the work folder (`merged.ply`, removed after), and holds
/// the welded mesh in memory once, at the end. Every tile must be done.
pub fn merge(
    work: &WorkDir,
    stored: &StoredPlan,
    output: &Path,
    format: MeshFormat,
) -> Result<MergeReport, OutOfCoreError> {
    if format == MeshFormat::default() {
        return merge_ply(work, stored, output);
    }
    let ply = work.merged_ply();
    let report = merge_ply(work, stored, &ply);
    let converted = report.and_then(|r| {
        convert(&ply, output, format, stored.scan_origin == [0.0; 3])?;
        Ok(r)
    });
    let _ = std::fs::remove_file(&ply);
    converted
}

/// Writes the mesh of the binary PLY `ply` to `output` in `format`; its positions as
/// f32 when `narrow` (they were f32 before the merge wrote them as such).
fn convert(
    ply: &Path,
    output: &Path,
    format: MeshFormat,
    narrow: bool,
) -> Result<(), OutOfCoreError> {
    let data = read_ply(ply)?;
    let narrowed: Vec<[f32; 3]>;
    let positions = if narrow {
        narrowed = data.points.iter().map(|p| p.map(|v| v as f32)).collect();
        Positions::F32(&narrowed)
    } else {
        Positions::F64(&data.points)
    };
    let mut mesh = MeshOutput::new(positions, &data.faces);
    mesh.normals = data.normals.as_deref();
    mesh.scalars = data
        .attributes
        .iter()
        .map(|(name, v)| (name.as_str(), v.as_slice()))
        .collect();
    mesh.colors = data.colors.as_deref();
    save_mesh(output, &mesh, format)?;
    Ok(())
}

/// The streamed weld into binary PLY at `output`.
fn merge_ply(
    work: &WorkDir,
    stored: &StoredPlan,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    let marks = stored.plan.setup.marks_features(stored.plan.extractor);
    let mut paths = Vec::with_capacity(stored.plan.tiles.len());
    for i in 0..stored.plan.tiles.len() {
        let path = work.mesh(i);
        if !path.is_file() {
            return Err(OutOfCoreError::TileMissing { index: i, path });
        }
        let l = verify_tile(&path, stored.fingerprint)?;
        if l.vertices > 0 && l.colored != stored.color.is_some() {
            let why = if l.colored {
                "coloured, but the plan has no colour"
            } else {
                "not coloured, but the plan has colour"
            };
            return Err(bad_tile(&path, why));
        }
        if l.vertices > 0 && l.marked != marks {
            let why = if l.marked {
                "has feature marks, but the plan marks no features"
            } else {
                "has no feature marks, but the plan marks features"
            };
            return Err(bad_tile(&path, why));
        }
        paths.push(path);
    }
    merge_streamed(
        &paths,
        &work.merge_scratch(),
        stored.scan_origin,
        stored.plan.min_quality,
        stored.plan.trim,
        stored.color.is_some(),
        marks,
        output,
    )
}
