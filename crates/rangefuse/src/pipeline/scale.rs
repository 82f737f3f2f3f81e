//! The lattice of a reconstruction: voxel, cell dilation, origin, the operator's bounds
//! derived from the voxel and the support radius, and the guard on the grid's size.

use super::error::ReconstructError;
use super::field::FieldSetup;
use super::params::{ReconstructParams, VoxelSize};
use crate::extract::Extractor;
use crate::memory::available_memory;
use crate::mls::{OperatorKind, SupportParams, SurfelParams};

/// Bytes of memory per active cell of the in-core path, an upper estimate: a cell's
/// coordinates in the cell list (12), about one corner per cell in the corner list (12),
/// its value (8) and its entry in the corner hash with its load factor (about 40), plus
/// the brick masks and the mesh.
const BYTES_PER_CELL: u64 = 96;

/// The lattice over samples of bounds `bounds` (`count` of them, largest radius
/// `h_max`) and the operator set-up: voxel, cell dilation, origin, support thresholds,
/// surfel bounds. Shared by the in-core, tiled and out-of-core paths so that they
/// agree to the bit; this entry (the tiled paths') refuses the sharp-feature options.
pub(crate) fn lattice_setup(
    params: &ReconstructParams,
    spacing: f64,
    h_max: f64,
    bounds: &crate::scan::Aabb,
    count: usize,
) -> Result<(FieldSetup, i32), ReconstructError> {
    refuse_sharp(params)?;
    lattice_setup_in_core(params, spacing, h_max, bounds, count)
}

pub(crate) fn lattice_setup_in_core(
    params: &ReconstructParams,
    spacing: f64,
    h_max: f64,
    bounds: &crate::scan::Aabb,
    count: usize,
) -> Result<(FieldSetup, i32), ReconstructError> {
    let h = params.smoothing * spacing;
    let voxel = match params.voxel {
        VoxelSize::Spacings(v) => v * spacing,
        VoxelSize::World(v) => v,
        VoxelSize::Resolution(n) => bounds.extent().iter().cloned().fold(0.0, f64::max) / n as f64,
    };
    // The band of active cells must bridge the gaps between samples: grow the cells
    // holding samples by about one sample spacing (at least one cell).
    let dilate = (spacing / voxel).ceil().clamp(1.0, 8.0) as i32;
    // Guard before allocating: the surface area is at most #samples x spacing^2 (less
    // where scans overlap), so the band holds at most about area / voxel^2 x
    // (2 dilate + 1) cells.
    let estimate = |v: f64| {
        let d = (spacing / v).ceil().clamp(1.0, 8.0);
        count as f64 * (spacing / v).max(1.0).powi(2) * (2.0 * d + 1.0)
    };
    // The limit: the cell budget, or what the memory available holds at about
    // BYTES_PER_CELL per active cell (cell list, corner list, corner values and their
    // hash), whichever is smaller.
    let (limit, reason) = match available_memory() {
        Some(bytes) if (bytes / BYTES_PER_CELL) < params.max_cells as u64 => (
            (bytes / BYTES_PER_CELL) as usize,
            "what the available memory holds",
        ),
        _ => (params.max_cells, "the cell budget"),
    };
    if estimate(voxel) > limit as f64 {
        let mut suggested = voxel;
        while estimate(suggested) > limit as f64 {
            suggested *= 1.25;
        }
        return Err(ReconstructError::TooManyCells {
            reason,
            cells: estimate(voxel).min(usize::MAX as f64) as usize,
            voxel,
            limit,
            suggested,
        });
    }
    let origin = [0, 1, 2].map(|a| bounds.min[a] - 2.0 * voxel);
    // Corners farther than two cells from the surface only need their sign. An iterate
    // that wanders farther than that plus 3 h from its corner has lost the surface;
    // the bound also fixes the halo a tile needs.
    let far = params.surfel.far.min(2.0 * voxel);
    let surfel = SurfelParams {
        far,
        max_travel: params.surfel.max_travel.min(far + 3.0 * h_max),
        ..params.surfel
    };
    let setup = FieldSetup {
        origin,
        voxel,
        support: SupportParams::for_spacing(spacing, h, params.support_fraction),
        operator: params.operator,
        surfel,
        rimls: params.rimls,
    };
    Ok((setup, dilate))
}

/// The tiled and out-of-core paths weld tiles by lattice vertex ids, which the feature
/// vertices and edge flips of Extended Marching Cubes do not have across tile seams,
/// and their halo is sized for the surfel and one-pass operators.
pub(crate) fn refuse_sharp(params: &ReconstructParams) -> Result<(), ReconstructError> {
    if params.operator != OperatorKind::Rimls && params.extractor == Extractor::MarchingCubes {
        Ok(())
    } else {
        Err(ReconstructError::Unsupported(super::error::SHARP_REFUSED))
    }
}
