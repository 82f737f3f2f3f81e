//! What a reconstruction did: the scales it used, the grid, the work counted, the time
//! of each stage, and what it computed on the way (the per-range-map weights, the
//! misalignment measure) so that reports need not compute them again.

use crate::weights::{Misalignment, Weights};

/// What a reconstruction did, for reports.
#[derive(Debug, Clone, Default)]
pub struct ReconstructReport {
    /// Median sample spacing of the scan set, world units.
    pub spacing: f64,
    /// Cell size used, world units.
    pub voxel: f64,
    /// Support radius h used, world units.
    pub h: f64,
    /// Samples used.
    pub samples: usize,
    /// Bricks and active cells of the sparse grid, and corners evaluated.
    pub bricks: usize,
    /// Active cells.
    pub cells: usize,
    /// Corners evaluated.
    pub corners: usize,
    /// Corners where the surface is undefined.
    pub undefined_corners: usize,
    /// The field's work: tree queries, selections, kernel sums and evaluations.
    pub field_work: crate::mls::FieldWork,
    /// Largest support radius used, world units (h without adaptive support).
    pub h_max: f64,
    /// Samples whose radius is larger than h (adaptive support).
    pub widened: usize,
    /// Wall time of each stage, seconds.
    pub stages: Vec<(String, f64)>,
    /// Extended Marching Cubes: the feature vertices, the `features` vertices of the
    /// mesh before the copies of [`Self::split`] (0 with Marching Cubes).
    pub features: usize,
    /// Extended Marching Cubes: feature vertices on corners (three plane directions).
    pub feature_corners: usize,
    /// Extended Marching Cubes: edges flipped onto feature lines.
    pub flips: usize,
    /// What the feature marking did (`operator auto` or `extractor auto`): the
    /// threshold, the corners and cells marked, the spread's distribution, the step
    /// between the fields, the marked lattice points.
    pub feature_marks: Option<crate::mls::FeatureReport>,
    /// The non-manifold vertices split into one vertex per fan, and the copies that
    /// made, the last vertices of the mesh ([`crate::mesh::split_non_manifold`]). With
    /// `min_component` or `target_faces` those steps run after it (some copies may go
    /// with their piece, and the simplification's own split appends its copies after
    /// them: [`crate::mesh::Simplification::split`]).
    pub split: crate::mesh::ManifoldSplit,
    /// What the clean-up did (percentile trim, small pieces, simplification), step by
    /// step; all `None` without clean-up.
    pub cleanup: crate::mesh::CleanupReport,
    /// The weights of each range map, in scan set order, as
    /// [`crate::weights::compute_weights`] gave them (with their per-stage times;
    /// `misalignment` empty: the measure is in [`Self::misalignment`]).
    pub weights: Vec<Weights>,
    /// The global misalignment measure (values per range map, figures and time) when
    /// adaptive support computed it.
    pub misalignment: Option<Misalignment>,
    /// The vertex colours' source and figures, when the mesh has colours.
    pub color: Option<ColorReport>,
}

/// Where a reconstruction's vertex colours came from ([`crate::mls::vertex_colors`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ColorReport {
    /// RGB or intensity.
    pub source: crate::pipeline::ColorSource,
    /// Range maps that have it.
    pub range_maps: usize,
    /// Samples that have it.
    pub samples: usize,
    /// Vertices no coloured sample reaches (mid grey).
    pub uncoloured_vertices: usize,
    /// The intensities stretched onto 0 to 255 (the 0.5th and 99.5th percentiles).
    pub intensity_range: Option<(f32, f32)>,
}
