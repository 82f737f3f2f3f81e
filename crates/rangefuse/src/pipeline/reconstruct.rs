//! The main job: aligned range maps to one mesh through the weighted MLS surface
//! (DESIGN.md sections 3 to 6): per-range-map weights, the MLS signed distance at the
//! corners of a sparse grid near the samples, Marching Cubes, and per-vertex normals
//! and quality from the field.

use std::time::Instant;

use thiserror::Error;

use crate::extract::{
    extended_marching_cubes_from, marching_cubes_keyed, CornerField, EmcParams, VertexKey,
};
use crate::mesh::TriMesh;
use crate::mls::{
    Imls, MlsOperator, MlsSamples, OperatorKind, Rimls, RimlsParams, SupportParams, Surfel,
    SurfelParams,
};
use crate::parallel;
use crate::progress::Progress;
use crate::scan::ScanSet;
use crate::spatial::BrickGrid;
use crate::weights::{
    adaptive_radii, compute_weights, misalignment, scan_set_spacing, MisalignParams, ParamError,
    WeightParams,
};

/// How the cell size is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VoxelSize {
    /// A multiple of the scan set's median sample spacing.
    Spacings(f64),
    /// World units.
    World(f64),
    /// Cells along the longest side of the bounding box.
    Resolution(usize),
}

/// Which per-sample weights the MLS kernel uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightUse {
    /// All samples weigh 1 (plain MLS).
    None,
    /// The geodesic weight only.
    Geodesic,
    /// The density weight only.
    Sampling,
    /// The full weight (geodesic x density x confidence).
    All,
}

/// Locally adaptive MLS support (DESIGN.md section 4): per-sample radii
/// `h_i = clamp(kappa * m_i, h, max_factor * h)` from the misalignment measure `m_i`,
/// wide where range maps disagree so that one surface passes through both sheets.
#[derive(Debug, Clone)]
pub struct AdaptiveSupport {
    /// Radius per unit of misalignment. Default 6, with `max_factor` 2: chosen on the
    /// real bunny scans perturbed by 0.2 degrees and 0.3 mm, whose measure is about the
    /// scanner noise (median 0.13 mm) even where they agree, so that a larger kappa
    /// widens most of the surface and smooths it (`bench/results/misalignment-2026-12-13.md`).
    /// Noise-free synthetic sheets take a larger value (the two-plane test uses 8 and 3).
    pub kappa: f64,
    /// Largest radius, in multiples of h. Default 2.
    pub max_factor: f64,
    /// The misalignment measure.
    pub measure: MisalignParams,
}

impl Default for AdaptiveSupport {
    fn default() -> Self {
        AdaptiveSupport {
            kappa: 6.0,
            max_factor: 2.0,
            measure: MisalignParams::default(),
        }
    }
}

/// Which surface extraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extractor {
    /// Marching Cubes (the default).
    #[default]
    MarchingCubes,
    /// Extended Marching Cubes (Kobbelt et al. 2001): an extra vertex on sharp edges
    /// and corners ([`crate::extract::emc`]). In-core only.
    Extended,
}

/// The sharp-feature options of a reconstruction: the extractor and the robust
/// operator. Both are available on the in-core path only.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SharpOptions {
    /// Surface extraction. Default Marching Cubes.
    pub extractor: Extractor,
    /// Extended Marching Cubes parameters.
    pub emc: EmcParams,
    /// The robust implicit MLS (Oztireli et al. 2009, [`crate::mls::rimls`]) with these
    /// parameters instead of [`ReconstructParams::operator`]; `None` (the default)
    /// keeps that operator.
    pub rimls: Option<RimlsParams>,
}

impl SharpOptions {
    /// True when nothing differs from Marching Cubes over the chosen operator.
    pub fn is_default(&self) -> bool {
        self.extractor == Extractor::MarchingCubes && self.rimls.is_none()
    }
}

/// Parameters of [`reconstruct`].
#[derive(Debug, Clone)]
pub struct ReconstructParams {
    /// Cell size. Default one median sample spacing.
    pub voxel: VoxelSize,
    /// Support radius h, in median sample spacings. Default 1.5 (DESIGN.md section 10).
    pub smoothing: f64,
    /// MLS operator. Default the surfel projection.
    pub operator: OperatorKind,
    /// Surfel projection parameters.
    pub surfel: SurfelParams,
    /// Which weights. Default all.
    pub weights: WeightUse,
    /// Weight parameters.
    pub weight_params: WeightParams,
    /// The surface is undefined where the kernel weights sum to less than this fraction
    /// of what one scan gives at its nominal spacing. Default 0.2.
    pub support_fraction: f64,
    /// Drop triangles with a vertex of quality (kernel weight sum) below this.
    pub min_quality: Option<f32>,
    /// Refuse grids with more active cells than this (memory guard). Default 2e8.
    pub max_cells: usize,
    /// Locally adaptive support; `None` (the default) keeps one radius h everywhere.
    pub adaptive: Option<AdaptiveSupport>,
    /// Sharp features: Extended Marching Cubes and the robust operator. Default none.
    pub sharp: SharpOptions,
}

impl Default for ReconstructParams {
    fn default() -> Self {
        ReconstructParams {
            voxel: VoxelSize::Spacings(1.0),
            smoothing: 1.5,
            operator: OperatorKind::Surfel,
            surfel: SurfelParams::default(),
            weights: WeightUse::All,
            weight_params: WeightParams::default(),
            support_fraction: 0.2,
            min_quality: None,
            max_cells: 200_000_000,
            adaptive: None,
            sharp: SharpOptions::default(),
        }
    }
}

/// Why a reconstruction could not run. The message is one line with what to change.
#[derive(Debug, Error)]
pub enum ReconstructError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No sample with a normal and a positive weight.
    #[error("no usable samples (none with a normal and a positive weight)")]
    NoSamples,
    /// The grid would be too large.
    #[error("the grid would have about {cells} active cells at voxel {voxel:e} (limit {limit}, {reason}); use a voxel of at least {suggested:.6}")]
    TooManyCells {
        /// What sets the limit: the cell budget or the memory available.
        reason: &'static str,
        /// Estimated active cells.
        cells: usize,
        /// Voxel asked for.
        voxel: f64,
        /// The limit.
        limit: usize,
        /// A voxel that fits.
        suggested: f64,
    },
    /// The tiled path cannot fit one tile in the memory limit.
    #[error("the memory limit of {limit} bytes is too small: the smallest tiles need about {needed} bytes each; raise --memory-limit or use a coarser --voxel")]
    MemoryLimit {
        /// The limit, bytes.
        limit: u64,
        /// Estimated bytes of the largest tile at the smallest tile size.
        needed: u64,
    },
    /// An option the chosen path does not support.
    #[error("{0}")]
    Unsupported(&'static str),
}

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
    /// Largest support radius used, world units (h without adaptive support).
    pub h_max: f64,
    /// Samples whose radius is larger than h (adaptive support).
    pub widened: usize,
    /// Wall time of each stage, seconds.
    pub stages: Vec<(String, f64)>,
    /// Extended Marching Cubes: the feature vertices, the last `features` vertices of
    /// the mesh (0 with Marching Cubes).
    pub features: usize,
    /// Extended Marching Cubes: feature vertices on corners (three plane directions).
    pub feature_corners: usize,
    /// Extended Marching Cubes: edges flipped onto feature lines.
    pub flips: usize,
}

fn check(name: &'static str, v: f64, ok: bool, expected: &'static str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value: v.to_string(),
            expected,
        })
    }
}

impl ReconstructParams {
    /// Checks every parameter before any work is done.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.weight_params.validate()?;
        match self.voxel {
            VoxelSize::Spacings(v) => check(
                "voxel",
                v,
                v.is_finite() && v > 0.0,
                "must be a finite multiple of the spacing > 0",
            )?,
            VoxelSize::World(v) => check(
                "voxel",
                v,
                v.is_finite() && v > 0.0,
                "must be a finite length > 0",
            )?,
            VoxelSize::Resolution(n) => check(
                "resolution",
                n as f64,
                (1..=100_000).contains(&n),
                "must be between 1 and 100000 cells",
            )?,
        }
        check(
            "smoothing",
            self.smoothing,
            self.smoothing.is_finite() && self.smoothing > 0.0,
            "must be a finite multiple of the spacing > 0",
        )?;
        check(
            "support_fraction",
            self.support_fraction,
            self.support_fraction.is_finite() && self.support_fraction >= 0.0,
            "must be a finite number >= 0",
        )?;
        if let Some(q) = self.min_quality {
            check(
                "min_quality",
                q as f64,
                q.is_finite() && q >= 0.0,
                "must be a finite number >= 0",
            )?;
        }
        check(
            "surfel c",
            self.surfel.c,
            (0.0..=1.0).contains(&self.surfel.c),
            "must be between 0 and 1",
        )?;
        if let Some(r) = &self.sharp.rimls {
            check(
                "sigma_r",
                r.sigma_r,
                r.sigma_r.is_finite() && r.sigma_r > 0.0,
                "must be a finite number > 0 (multiples of the support radius)",
            )?;
            check(
                "sigma_n",
                r.sigma_n,
                r.sigma_n.is_finite() && r.sigma_n > 0.0,
                "must be a finite number > 0",
            )?;
            check(
                "rimls_iterations",
                r.iterations as f64,
                r.iterations <= 100,
                "must be between 0 and 100",
            )?;
            check(
                "rimls tolerance",
                r.tolerance,
                r.tolerance.is_finite() && r.tolerance >= 0.0,
                "must be a finite number >= 0",
            )?;
        }
        let e = &self.sharp.emc;
        check(
            "feature_angle",
            e.feature_angle,
            e.feature_angle.is_finite() && e.feature_angle > 0.0 && e.feature_angle < 180.0,
            "must be between 0 and 180 degrees (exclusive)",
        )?;
        check(
            "singular_threshold",
            e.singular_threshold,
            e.singular_threshold.is_finite() && (0.0..1.0).contains(&e.singular_threshold),
            "must be in [0, 1)",
        )?;
        check(
            "feature margin",
            e.margin,
            e.margin.is_finite() && (0.0..0.5).contains(&e.margin),
            "must be in [0, 0.5)",
        )?;
        if let Some(a) = &self.adaptive {
            check(
                "kappa",
                a.kappa,
                a.kappa.is_finite() && a.kappa > 0.0,
                "must be a finite number > 0",
            )?;
            check(
                "max_support",
                a.max_factor,
                a.max_factor.is_finite() && (1.0..=16.0).contains(&a.max_factor),
                "must be between 1 and 16 (multiples of h)",
            )?;
            a.measure.validate()?;
        }
        Ok(())
    }
}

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

    let ex = setup.extract_sharp(&samples, &cells, &corners, &params.sharp, progress);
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

/// The tiled and out-of-core paths weld tiles by lattice vertex ids, which the feature
/// vertices and edge flips of Extended Marching Cubes do not have across tile seams,
/// and their halo is sized for the surfel and one-pass operators.
fn refuse_sharp(params: &ReconstructParams) -> Result<(), ReconstructError> {
    if params.sharp.is_default() {
        Ok(())
    } else {
        Err(ReconstructError::Unsupported(
            "the rimls operator and the emc extractor are not available in the tiled path yet; run without --memory-limit",
        ))
    }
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

fn lattice_setup_in_core(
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
    };
    Ok((setup, dilate))
}

/// The lattice and the MLS operator: everything that decides the field's value at a
/// lattice corner besides the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSetup {
    /// World position (scan set frame) of lattice point (0, 0, 0).
    pub origin: [f64; 3],
    /// Cell edge, world units.
    pub voxel: f64,
    /// Where the surface is defined.
    pub support: SupportParams,
    /// Which operator.
    pub operator: OperatorKind,
    /// Surfel projection parameters (with `far` and `max_travel` set for the lattice).
    pub surfel: SurfelParams,
}

/// The mesh of some cells, from [`FieldSetup::extract`].
pub struct Extracted {
    /// Mesh with per-vertex normals and quality from the field (zero normals where no
    /// sample reaches).
    pub mesh: TriMesh,
    /// `#V` global vertex ids.
    pub keys: Vec<VertexKey>,
    /// Corners where the surface is undefined.
    pub undefined: usize,
    /// Seconds of the field and of the extraction.
    pub seconds: (f64, f64),
    /// Extended Marching Cubes: feature vertices, the last ones of `mesh` (0 with
    /// Marching Cubes).
    pub features: usize,
    /// Extended Marching Cubes: feature vertices on corners.
    pub feature_corners: usize,
    /// Extended Marching Cubes: edges flipped onto feature lines.
    pub flips: usize,
}

impl FieldSetup {
    /// Evaluates the field at `corners` (`#K by 3` lattice points, those of `cells`)
    /// over `samples`, and extracts the zero set over `cells` with normals and quality
    /// at the vertices.
    pub fn extract(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        progress: &dyn Progress,
    ) -> Extracted {
        self.extract_sharp(samples, cells, corners, &SharpOptions::default(), progress)
    }

    /// [`Self::extract`] with the sharp-feature options: the robust operator instead
    /// of [`FieldSetup::operator`] when `sharp.rimls` is set, and Extended Marching
    /// Cubes when asked, whose crossings take their normals (and the mesh its vertex
    /// normals) from the operator's field: the robust gradient for the robust
    /// operator, the MLS vector field otherwise.
    pub fn extract_sharp(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        sharp: &SharpOptions,
        progress: &dyn Progress,
    ) -> Extracted {
        let (origin, voxel) = (self.origin, self.voxel);
        let imls;
        let surfel;
        let rimls;
        let op: &dyn MlsOperator = match (sharp.rimls, self.operator) {
            (Some(r), _) => {
                rimls = Rimls::new(samples, self.support, r);
                &rimls
            }
            (None, OperatorKind::Imls) => {
                imls = Imls::new(samples, self.support);
                &imls
            }
            (None, OperatorKind::Surfel) => {
                surfel = Surfel::new(samples, self.support, self.surfel);
                &surfel
            }
        };
        let t = Instant::now();
        progress.start("field", corners.len() as u64);
        let chunk = 4096;
        let chunks: Vec<usize> = (0..corners.len().div_ceil(chunk)).collect();
        let values: Vec<Vec<Option<f32>>> = parallel::map_slice(&chunks, |&c| {
            let part = &corners[c * chunk..((c + 1) * chunk).min(corners.len())];
            let v = part
                .iter()
                .map(|k| {
                    op.evaluate(lattice_at(origin, voxel, *k))
                        .map(|e| e.distance as f32)
                })
                .collect();
            progress.advance(part.len() as u64);
            v
        });
        progress.finish();
        let mut field = CornerField::new(origin, voxel);
        field.values.reserve(corners.len());
        let mut undefined = 0;
        for (k, v) in corners.iter().zip(values.into_iter().flatten()) {
            match v {
                Some(d) if d.is_finite() => {
                    field.values.insert(*k, d);
                }
                _ => undefined += 1,
            }
        }
        let t_field = t.elapsed().as_secs_f64();

        let t = Instant::now();
        let (mut mesh, mut keys) = marching_cubes_keyed(&field, cells);
        // Normals and quality from the field at the vertices: the MLS vector field
        // n(v) = normalize(sum phi_i n_i) (the vertices lie on the surface, where n(p*) is
        // the operator's normal) and the sum of kernel weights phi_i; with the robust
        // operator and Extended Marching Cubes, its normalised gradient.
        let robust = match (sharp.extractor, sharp.rimls) {
            (Extractor::Extended, Some(r)) => Some(Rimls::new(samples, self.support, r)),
            _ => None,
        };
        let at = |v: &[f32; 3]| match &robust {
            Some(r) => robust_normal(r, samples, *v),
            None => field_normal(samples, *v),
        };
        let at_vertices = parallel::map_slice(&mesh.vertices, at);
        mesh.normals = at_vertices.iter().map(|e| e.0).collect();
        mesh.quality = at_vertices.iter().map(|e| e.1).collect();
        let (mut features, mut feature_corners, mut flips) = (0, 0, 0);
        if sharp.extractor == Extractor::Extended {
            let quality = std::mem::take(&mut mesh.quality);
            let normals = std::mem::take(&mut mesh.normals);
            let emc = extended_marching_cubes_from(&field, cells, mesh, keys, normals, &sharp.emc);
            features = emc.num_features();
            feature_corners = emc.corners;
            flips = emc.flips;
            mesh = emc.mesh;
            keys = emc.keys;
            let extra = parallel::map_slice(&mesh.vertices[emc.feature_start..], at);
            mesh.normals.truncate(emc.feature_start);
            mesh.normals.extend(extra.iter().map(|e| e.0));
            mesh.quality = quality;
            mesh.quality.extend(extra.iter().map(|e| e.1));
        }
        drop(field);
        Extracted {
            mesh,
            keys,
            undefined,
            seconds: (t_field, t.elapsed().as_secs_f64()),
            features,
            feature_corners,
            flips,
        }
    }
}

/// The MLS vector field `normalize(sum phi_i n_i)` at `v` (zero where no sample
/// reaches) and the sum of kernel weights `phi_i` there.
fn field_normal(samples: &MlsSamples, v: [f32; 3]) -> ([f32; 3], f32) {
    let nb = crate::mls::neighborhood(samples, [v[0] as f64, v[1] as f64, v[2] as f64]);
    let mut n = [0.0f64; 3];
    for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
        let ni = samples.normals[i as usize];
        for a in 0..3 {
            n[a] += phi * ni[a] as f64;
        }
    }
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let normal = if l > 0.0 {
        n.map(|x| (x / l) as f32)
    } else {
        [0.0; 3]
    };
    (normal, nb.sum as f32)
}

/// The robust operator's normalised gradient at `v` (zero where it is undefined) and
/// the sum of kernel weights there.
fn robust_normal(op: &Rimls<'_>, samples: &MlsSamples, v: [f32; 3]) -> ([f32; 3], f32) {
    let q = [v[0] as f64, v[1] as f64, v[2] as f64];
    let nb = crate::mls::neighborhood(samples, q);
    let sum = nb.sum as f32;
    let normal = match op.fit(q, &nb) {
        Some(f) => {
            let g = f.gradient;
            let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if l > 0.0 {
                g.map(|x| (x / l) as f32)
            } else {
                [0.0; 3]
            }
        }
        None => [0.0; 3],
    };
    (normal, sum)
}

/// Bytes of memory per active cell of the in-core path, an upper estimate: a cell's
/// coordinates in the cell list (12), about one corner per cell in the corner list (12),
/// its value (8) and its entry in the corner hash with its load factor (about 40), plus
/// the brick masks and the mesh.
const BYTES_PER_CELL: u64 = 96;

/// Memory the system can give without swapping (`MemAvailable` of `/proc/meminfo`);
/// `None` where that is not known (other systems: then only the cell budget applies).
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_mem_available(&text)
}

fn parse_mem_available(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line.split_whitespace().skip(1);
    let value: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => value.checked_mul(1024),
        _ => None,
    }
}

fn report_stage(name: &str, t: Instant) -> (String, f64) {
    (name.to_string(), t.elapsed().as_secs_f64())
}

fn lattice_at(origin: [f64; 3], voxel: f64, k: [i32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|a| origin[a] + voxel * k[a] as f64)
}

/// Vertices the field gave no normal to get the area-weighted normal of their faces.
pub(crate) fn fill_missing_normals(mesh: &mut TriMesh) {
    if !mesh.normals.contains(&[0.0; 3]) {
        return;
    }
    let fallback = crate::normals::faces::face_normals(&mesh.vertices, &mesh.faces);
    for (n, f) in mesh.normals.iter_mut().zip(fallback) {
        if *n == [0.0; 3] {
            *n = f;
        }
    }
}

/// Drops the triangles with a vertex of quality below `q`, then the unused vertices.
pub fn trim_by_quality(mesh: &mut TriMesh, q: f32) {
    trim_by_quality_kept(mesh, q);
}

/// [`trim_by_quality`], returning for each vertex before the trim whether it was kept
/// (the kept ones keep their order).
pub fn trim_by_quality_kept(mesh: &mut TriMesh, q: f32) -> Vec<bool> {
    mesh.faces
        .retain(|f| f.iter().all(|&i| mesh.quality[i as usize] >= q));
    let mut used = vec![false; mesh.vertices.len()];
    for f in &mesh.faces {
        for &i in f {
            used[i as usize] = true;
        }
    }
    let mut remap = vec![u32::MAX; mesh.vertices.len()];
    let mut next = 0u32;
    for (i, u) in used.iter().enumerate() {
        if *u {
            remap[i] = next;
            next += 1;
        }
    }
    let keep = |v: &Vec<[f32; 3]>| -> Vec<[f32; 3]> {
        v.iter()
            .zip(&used)
            .filter(|(_, u)| **u)
            .map(|(x, _)| *x)
            .collect()
    };
    mesh.vertices = keep(&mesh.vertices);
    mesh.normals = keep(&mesh.normals);
    mesh.quality = mesh
        .quality
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(x, _)| *x)
        .collect();
    for f in mesh.faces.iter_mut() {
        *f = f.map(|i| remap[i as usize]);
    }
    used
}

#[cfg(test)]
mod memory_tests {
    use super::*;

    #[test]
    fn mem_available_is_read_in_bytes() {
        let text = "MemTotal:       24576000 kB\nMemFree:  100 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(parse_mem_available(text), Some(20_000_000 * 1024));
        assert_eq!(parse_mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(parse_mem_available("MemAvailable: x kB\n"), None);
        if cfg!(target_os = "linux") {
            assert!(available_memory().is_some_and(|b| b > 0));
        }
    }
}
