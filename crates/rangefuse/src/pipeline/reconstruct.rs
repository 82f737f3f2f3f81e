//! The main job: aligned range maps to one mesh through the weighted MLS surface
//! (docs/design.md sections 4 to 7): per-range-map weights, the MLS signed distance at the
//! corners of a sparse grid near the samples, Marching Cubes, and per-vertex normals
//! and quality from the field.

use std::time::Instant;

use super::error::ReconstructError;
use super::field::FieldSetup;
use super::params::{ReconstructParams, WeightUse};
use super::report::ReconstructReport;
use super::scale::{lattice_setup_in_core, refuse_sharp};
use crate::mesh::{trim_by_quality_kept, TriMesh};
use crate::mls::vertex_normals::fill_missing_normals;
use crate::mls::MlsSamples;
use crate::progress::Progress;
use crate::scan::ScanSet;
use crate::spatial::BrickGrid;
use crate::weights::{adaptive_radii, compute_weights, misalignment, scan_set_spacing};

/// Reconstructs one mesh from `set`, whose range maps must have normals
/// ([`crate::normals::estimate_all`]). The mesh is in the scan set's frame.
pub fn reconstruct(
    set: &ScanSet,
    params: &ReconstructParams,
    progress: &dyn Progress,
) -> Result<(TriMesh, ReconstructReport), ReconstructError> {
    let prep = prepare_in_core(set, params, progress)?;
    let Prepared {
        samples,
        spacing,
        h,
        dilate,
        setup,
        mut stages,
    } = prep;
    let t = Instant::now();
    let (origin, voxel) = (setup.origin, setup.voxel);
    let grid = if samples.h_max as f64 > 1.0001 * h {
        // Where the support is wider the surface may lie farther from the samples
        // (between misaligned sheets): reach farther there.
        let per: Vec<i32> = samples
            .radii
            .iter()
            .map(|&r| {
                (((r as f64 - h).max(0.0) + spacing) / voxel)
                    .ceil()
                    .clamp(1.0, 8.0) as i32
            })
            .collect();
        BrickGrid::around_points_dilated(&samples.points, origin, voxel, &per)
    } else {
        BrickGrid::around_points(&samples.points, origin, voxel, dilate)
    };
    let cells = grid.cells();
    let corners = grid.corners();
    stages.push(report_stage("grid", t));

    let ex = setup.extract_with(
        &samples,
        &cells,
        &corners,
        params.extractor,
        &params.emc,
        progress,
    );
    stages.push(("field".to_string(), ex.seconds.0));
    let t = Instant::now();
    let mut mesh = ex.mesh;
    fill_missing_normals(&mut mesh);
    let first_feature = mesh.vertices.len() - ex.features;
    let mut features = ex.features;
    if let Some(q) = params.min_quality {
        let kept = trim_by_quality_kept(&mut mesh, q);
        features = kept[first_feature..].iter().filter(|&&k| k).count();
    }
    stages.push((
        "extraction".to_string(),
        ex.seconds.1 + t.elapsed().as_secs_f64(),
    ));
    let report = ReconstructReport {
        spacing,
        voxel,
        h,
        samples: samples.len(),
        bricks: grid.num_bricks(),
        cells: cells.len(),
        corners: corners.len(),
        undefined_corners: ex.undefined,
        h_max: samples.h_max as f64,
        widened: samples
            .radii
            .iter()
            .filter(|&&r| r as f64 > 1.0001 * h)
            .count(),
        stages,
        features,
        feature_corners: ex.feature_corners,
        flips: ex.flips,
    };
    Ok((mesh, report))
}

/// The weighted samples and the lattice set-up, shared by the in-core and the tiled
/// paths.
pub(crate) struct Prepared {
    /// Every usable sample, in scan set order (range map, then sample).
    pub samples: MlsSamples,
    /// Median sample spacing, world units.
    pub spacing: f64,
    /// Support radius h, world units.
    pub h: f64,
    /// Cells of dilation around the cells holding samples.
    pub dilate: i32,
    /// Lattice and operator.
    pub setup: FieldSetup,
    /// Stages so far.
    pub stages: Vec<(String, f64)>,
}

/// Weights, samples, voxel and lattice origin, operator parameters, for the tiled
/// path: refuses the options only the in-core path has.
pub(crate) fn prepare(
    set: &ScanSet,
    params: &ReconstructParams,
    progress: &dyn Progress,
) -> Result<Prepared, ReconstructError> {
    refuse_sharp(params)?;
    prepare_in_core(set, params, progress)
}

/// [`prepare`] for the in-core path.
fn prepare_in_core(
    set: &ScanSet,
    params: &ReconstructParams,
    progress: &dyn Progress,
) -> Result<Prepared, ReconstructError> {
    params.validate()?;
    let t = Instant::now();
    let ws = compute_weights(set, &params.weight_params, progress);
    let spacing = scan_set_spacing(&ws);
    let per_map: Option<Vec<Vec<f32>>> = match params.weights {
        WeightUse::None => None,
        WeightUse::Geodesic => Some(ws.iter().map(|w| w.geodesic_weight.clone()).collect()),
        WeightUse::Sampling => Some(ws.iter().map(|w| w.density_weight.clone()).collect()),
        WeightUse::All => Some(ws.iter().map(|w| w.weight.clone()).collect()),
    };
    drop(ws);
    let mut stages = vec![report_stage("weights", t)];
    if spacing <= 0.0 {
        return Err(ReconstructError::NoSamples);
    }
    let h = params.smoothing * spacing;
    let radii = match &params.adaptive {
        Some(a) => {
            let t = Instant::now();
            let m = misalignment(set, spacing, &a.measure, progress)?;
            let r: Vec<Vec<f32>> = m
                .values
                .iter()
                .map(|v| adaptive_radii(v, a.kappa, h, a.max_factor * h))
                .collect();
            stages.push(report_stage("misalignment", t));
            Some(r)
        }
        None => None,
    };
    let t = Instant::now();
    let samples = MlsSamples::from_scan_set(set, per_map.as_deref(), radii.as_deref(), h as f32);
    drop(radii);
    if samples.is_empty() {
        return Err(ReconstructError::NoSamples);
    }
    let bounds = crate::scan::Aabb::of_f32(&samples.points).expect("samples");
    let (setup, dilate) = lattice_setup_in_core(
        params,
        spacing,
        samples.h_max as f64,
        &bounds,
        samples.len(),
    )?;
    stages.push(report_stage("samples", t));
    Ok(Prepared {
        samples,
        spacing,
        h,
        dilate,
        setup,
        stages,
    })
}

fn report_stage(name: &str, t: Instant) -> (String, f64) {
    (name.to_string(), t.elapsed().as_secs_f64())
}
