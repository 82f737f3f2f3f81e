//! The main job: aligned range maps to one mesh through the weighted MLS surface
//! (docs/design.md sections 4 to 7): per-range-map weights, the MLS signed distance at the
//! corners of a sparse grid near the samples, Marching Cubes, and per-vertex normals
//! and quality from the field.

use std::time::Instant;

use super::error::ReconstructError;
use super::field::FieldSetup;
use super::params::{ColorSource, ReconstructParams, WeightUse};
use super::report::{ColorReport, ReconstructReport};
use super::scale::{refuse_sharp, Scale};
use crate::mesh::{
    clean_up_split, split_non_manifold, trim_by_percentile, trim_by_quality_kept, CleanupReport,
    TriMesh,
};
use crate::mls::samples::along_samples;
use crate::mls::vertex_colors::{blend, SampleColors};
use crate::mls::vertex_normals::fill_missing_normals;
use crate::mls::{usable_bounds, MlsSamples};
use crate::options::{Piece, Setting};
use crate::progress::Progress;
use crate::scan::{Aabb, ScanSet};
use crate::weights::misalignment::measure_misalignment;
use crate::weights::{adaptive_radii, compute_weights, scan_set_spacing, Misalignment, Weights};

/// Reconstructs one mesh from `set`, whose range maps must have normals
/// ([`crate::normals::estimate_all`]). The mesh is in the scan set's frame.
pub fn reconstruct(
    set: &ScanSet,
    params: &ReconstructParams,
    progress: &dyn Progress,
) -> Result<(TriMesh, ReconstructReport), ReconstructError> {
    reconstruct_with_weights(set, params, None, progress)
}

/// [`reconstruct`] with the range maps' weights already computed (with
/// `params.weight_params`, at any poses: a weight is a property of one range map's
/// grid), as the registration step hands them on ([`super::registration`]); `None`
/// computes them.
pub fn reconstruct_with_weights(
    set: &ScanSet,
    params: &ReconstructParams,
    weights: Option<Vec<Weights>>,
    progress: &dyn Progress,
) -> Result<(TriMesh, ReconstructReport), ReconstructError> {
    params.validate()?;
    let Prepared {
        samples,
        scale,
        setup,
        mut stages,
        weights,
        misalignment,
        colors,
    } = prepare_checked(set, params, weights, true, progress)?;
    let t = Instant::now();
    let grid = scale.grid(&samples);
    let cells = grid.cells();
    let corners = grid.corners();
    stages.push(report_stage("grid", t));

    let ex = setup.extract_with(
        &samples,
        &cells,
        &corners,
        params.extractor,
        &params.extractors,
        progress,
    );
    stages.push(("field".to_string(), ex.seconds.0));
    let t = Instant::now();
    let mut mesh = ex.mesh;
    // The triangles' cells order the tiles' triangles only.
    drop(ex.face_cells);
    fill_missing_normals(&mut mesh);
    let first_feature = mesh.vertices.len() - ex.features;
    let mut features = ex.features;
    let mut cleanup = CleanupReport::default();
    // `min_quality` and `trim` cannot be given together (the options builder refuses
    // it; `validate` does not see front ends, so the absolute one wins here).
    let kept = if let Some(q) = params.min_quality {
        Some(trim_by_quality_kept(&mut mesh, q))
    } else if let Some(p) = params.cleanup.trim {
        let (r, kept) = trim_by_percentile(&mut mesh, p);
        cleanup.trim = Some(r);
        Some(kept)
    } else {
        None
    };
    if let Some(kept) = kept {
        features = kept[first_feature..].iter().filter(|&&k| k).count();
    }
    // After the trim, so that the trim's pinches are split too; the copies come after
    // the feature vertices.
    let split = split_non_manifold(&mut mesh);
    stages.push((
        "extraction".to_string(),
        ex.seconds.1 + t.elapsed().as_secs_f64(),
    ));
    if params.cleanup.min_component.is_some() || params.cleanup.target_faces.is_some() {
        // The feature vertices (Extended Marching Cubes) stay through the
        // simplification; they and the split's copies keep their places at the end.
        let first_feature = mesh.vertices.len() - split.copies - features;
        let locked: Vec<bool> = (0..mesh.vertices.len())
            .map(|i| i >= first_feature && i < first_feature + features)
            .collect();
        let kept = clean_up_split(&mut mesh, &params.cleanup, &locked, &mut cleanup);
        features = kept[first_feature..first_feature + features]
            .iter()
            .filter(|&&k| k)
            .count();
        if let Some((_, s)) = cleanup.components {
            stages.push(("components".to_string(), s));
        }
        if let Some(s) = &cleanup.simplify {
            stages.push(("simplification".to_string(), s.seconds));
        }
    }
    // Last, at the vertices that stay: nothing after it moves or copies them.
    let color = colors.map(|c| {
        let t = Instant::now();
        let b = blend(&samples, &c.colors, &mesh.vertices);
        mesh.colors = b.colors;
        stages.push(report_stage("colour", t));
        ColorReport {
            source: c.source,
            range_maps: c.range_maps,
            samples: c.colors.coloured(),
            uncoloured_vertices: b.uncoloured,
            intensity_range: c.intensity_range,
        }
    });
    let report = ReconstructReport {
        spacing: scale.spacing,
        voxel: scale.voxel,
        h: scale.h,
        samples: samples.len(),
        bricks: grid.num_bricks(),
        cells: cells.len(),
        corners: corners.len(),
        undefined_corners: ex.undefined,
        field_work: ex.work,
        h_max: scale.h_max,
        widened: samples
            .radii
            .iter()
            .filter(|&&r| scale.is_wide(r as f64))
            .count(),
        stages,
        features,
        feature_corners: ex.feature_corners,
        flips: ex.flips,
        feature_marks: ex.feature_marks,
        split,
        cleanup,
        weights,
        misalignment,
        color,
    };
    Ok((mesh, report))
}

/// The weighted samples and the lattice set-up, shared by the in-core and the tiled
/// paths (and the field's benchmark, which starts where the field starts).
pub struct Prepared {
    /// Every usable sample, in scan set order (range map, then sample).
    pub samples: MlsSamples,
    /// The scales, computed once.
    pub scale: Scale,
    /// Lattice and operator.
    pub setup: FieldSetup,
    /// Stages so far.
    pub stages: Vec<(String, f64)>,
    /// The weights of each range map (empty in the tiled path, which does not report
    /// them).
    pub weights: Vec<Weights>,
    /// The misalignment measure, when adaptive support computed it.
    pub misalignment: Option<Misalignment>,
    /// The samples' colours, when the mesh gets vertex colours.
    pub colors: Option<PreparedColors>,
}

/// The samples' colours a reconstruction blends onto its vertices.
pub struct PreparedColors {
    /// RGB or intensity.
    pub source: ColorSource,
    /// Range maps that have it.
    pub range_maps: usize,
    /// One per sample of [`Prepared::samples`].
    pub colors: SampleColors,
    /// The intensities stretched onto grey ([`SampleColors::intensity`]).
    pub intensity_range: Option<(f32, f32)>,
}

/// Weights, samples (with their colours when `params.color` gives the mesh some), voxel
/// and lattice origin, operator parameters, for the tiled path: checks the parameters
/// and refuses the options only the in-core path has.
pub fn prepare(
    set: &ScanSet,
    params: &ReconstructParams,
    progress: &dyn Progress,
) -> Result<Prepared, ReconstructError> {
    refuse_sharp(params)?;
    params.validate()?;
    let mut prep = prepare_checked(set, params, None, true, progress)?;
    prep.weights = Vec::new();
    Ok(prep)
}

/// [`prepare`] for parameters already checked, with any operator and extractor; the
/// samples' colours too when `with_colors` (and `params.color` asks for them).
fn prepare_checked(
    set: &ScanSet,
    params: &ReconstructParams,
    weights: Option<Vec<Weights>>,
    with_colors: bool,
    progress: &dyn Progress,
) -> Result<Prepared, ReconstructError> {
    // Before the long work: a colour source the range maps do not have.
    let color_source = if with_colors {
        color_source(set, params.color)?
    } else {
        None
    };
    let t = Instant::now();
    let computed = weights.is_none();
    let ws = match weights {
        Some(w) => {
            assert_eq!(w.len(), set.range_maps.len(), "one Weights per range map");
            w
        }
        None => compute_weights(set, &params.weight_params, progress),
    };
    let spacing = scan_set_spacing(&ws);
    let per_map: Option<Vec<&[f32]>> = match params.weights {
        WeightUse::None => None,
        WeightUse::Geodesic => Some(ws.iter().map(|w| &w.geodesic_weight[..]).collect()),
        WeightUse::Sampling => Some(ws.iter().map(|w| &w.density_weight[..]).collect()),
        WeightUse::All => Some(ws.iter().map(|w| &w.weight[..]).collect()),
    };
    // Weights handed on were timed where they were computed.
    let mut stages = if computed {
        vec![report_stage("weights", t)]
    } else {
        Vec::new()
    };
    if spacing <= 0.0 {
        return Err(ReconstructError::NoSamples);
    }
    // The voxel of a resolution is measured on the samples' bounds, and h follows the
    // voxel: both are needed before the samples (their radii).
    let bounds = usable_bounds(set, per_map.as_deref()).ok_or(ReconstructError::NoSamples)?;
    let h = Scale::support_radius(params, spacing, Scale::voxel_size(params, spacing, &bounds));
    let (misalignment, radii) = match &params.adaptive {
        Some(a) => {
            let t = Instant::now();
            let m = measure_misalignment(set, spacing, &a.measure, progress);
            let r: Vec<Vec<f32>> = m
                .values
                .iter()
                .map(|v| adaptive_radii(v, a.kappa, h, a.max_factor * h))
                .collect();
            stages.push(report_stage("misalignment", t));
            (Some(m), Some(r))
        }
        None => (None, None),
    };
    let t = Instant::now();
    let radii_per_map: Option<Vec<&[f32]>> =
        radii.as_ref().map(|r| r.iter().map(|v| &v[..]).collect());
    let samples =
        MlsSamples::from_scan_set(set, per_map.as_deref(), radii_per_map.as_deref(), h as f32);
    let colors = color_source.map(|source| {
        sample_colors(
            set,
            source,
            per_map.as_deref(),
            radii_per_map.as_deref(),
            h as f32,
        )
    });
    drop(per_map);
    drop(radii_per_map);
    drop(radii);
    if samples.is_empty() {
        return Err(ReconstructError::NoSamples);
    }
    debug_assert_eq!(Aabb::of_f32(&samples.points), Some(bounds));
    let scale = Scale::new(
        params,
        spacing,
        samples.h_max as f64,
        &bounds,
        samples.len(),
    )?;
    let setup = scale.field_setup(params);
    stages.push(report_stage("samples", t));
    Ok(Prepared {
        samples,
        scale,
        setup,
        stages,
        weights: ws,
        misalignment,
        colors,
    })
}

/// The source `asked` resolves to on `set`: `auto` is RGB when some range map has
/// colour, else none; `rgb` and `intensity` need some range map that has it.
pub fn color_source(
    set: &ScanSet,
    asked: ColorSource,
) -> Result<Option<ColorSource>, ReconstructError> {
    let rgb = set.range_maps.iter().any(|rm| rm.has_colors());
    let intensity = set
        .range_maps
        .iter()
        .any(|rm| rm.attribute("intensity").is_some());
    resolve_color(asked, rgb, intensity)
}

/// The source `asked` resolves to when some range map has RGB (`rgb`) or an intensity
/// (`intensity`): the rule of [`color_source`], for the out-of-core plan, which learns
/// them range map by range map.
pub(crate) fn resolve_color(
    asked: ColorSource,
    rgb: bool,
    intensity: bool,
) -> Result<Option<ColorSource>, ReconstructError> {
    match asked {
        ColorSource::None => Ok(None),
        ColorSource::Auto => Ok(rgb.then_some(ColorSource::Rgb)),
        ColorSource::Rgb if !rgb => Err(ReconstructError::NoColor(NO_RGB)),
        ColorSource::Intensity if !intensity => Err(ReconstructError::NoColor(NO_INTENSITY)),
        c => Ok(Some(c)),
    }
}

/// Why `color rgb` cannot run.
const NO_RGB: &[Piece] = &[
    Piece::Param(Setting::to("color", "rgb")),
    Piece::Text(": no range map has colour (PLY red, green and blue, E57 colorRed, colorGreen and colorBlue, PTX and PTS RGB columns, LAS RGB); use "),
    Piece::Param(Setting::to("color", "intensity")),
    Piece::Text(" for the scanner's intensity as grey, or leave it out"),
];

/// Why `color intensity` cannot run.
const NO_INTENSITY: &[Piece] = &[
    Piece::Param(Setting::to("color", "intensity")),
    Piece::Text(": no range map has an intensity (E57 intensity, PTX and PTS intensity columns, LAS intensity, a PLY intensity property)"),
];

/// The colour of each sample `MlsSamples::from_scan_set` keeps with these weights,
/// radii and `h`, from `source` (RGB or intensity, which [`color_source`] chose).
fn sample_colors(
    set: &ScanSet,
    source: ColorSource,
    weights: Option<&[&[f32]]>,
    radii: Option<&[&[f32]]>,
    h: f32,
) -> PreparedColors {
    if source == ColorSource::Intensity {
        let per_map: Vec<Option<&[f32]>> = set
            .range_maps
            .iter()
            .map(|rm| rm.attribute("intensity"))
            .collect();
        let values = along_samples(set, weights, radii, h, &per_map);
        let (colors, range) = SampleColors::intensity(&values);
        return PreparedColors {
            source,
            range_maps: per_map.iter().flatten().count(),
            colors,
            intensity_range: range,
        };
    }
    let per_map: Vec<Option<&[[u8; 3]]>> = set
        .range_maps
        .iter()
        .map(|rm| rm.has_colors().then_some(&rm.colors[..]))
        .collect();
    PreparedColors {
        source,
        range_maps: per_map.iter().flatten().count(),
        colors: SampleColors {
            colors: along_samples(set, weights, radii, h, &per_map),
        },
        intensity_range: None,
    }
}

fn report_stage(name: &str, t: Instant) -> (String, f64) {
    (name.to_string(), t.elapsed().as_secs_f64())
}
