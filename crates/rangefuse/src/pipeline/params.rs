//! The parameters of a reconstruction ([`super::reconstruct()`]): one struct composed of
//! the stages' own parameter structs, each of which checks itself.

use crate::extract::{Extractor, ExtractorParams};
use crate::mesh::CleanupParams;
use crate::mls::{OperatorKind, OperatorParams};
use crate::params::{check, ParamError};
use crate::weights::{MisalignParams, WeightParams};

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

impl VoxelSize {
    /// The cell edge for the median spacing `spacing` when it does not depend on the
    /// samples' bounds, `None` for a resolution (see `Scale::voxel_size`).
    pub fn without_bounds(&self, spacing: f64) -> Option<f64> {
        match *self {
            VoxelSize::Spacings(v) => Some(v * spacing),
            VoxelSize::World(v) => Some(v),
            VoxelSize::Resolution(_) => None,
        }
    }

    /// Checks the value.
    pub fn validate(&self) -> Result<(), ParamError> {
        match *self {
            VoxelSize::Spacings(v) => check(
                "voxel",
                v,
                v.is_finite() && v > 0.0,
                "must be a finite multiple of the spacing > 0",
            ),
            VoxelSize::World(v) => check(
                "voxel",
                v,
                v.is_finite() && v > 0.0,
                "must be a finite length > 0",
            ),
            VoxelSize::Resolution(n) => check(
                "resolution",
                n as f64,
                (1..=100_000).contains(&n),
                "must be between 1 and 100000 cells",
            ),
        }
    }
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

/// Locally adaptive MLS support (docs/design.md section 5): per-sample radii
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

impl AdaptiveSupport {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "kappa",
            self.kappa,
            self.kappa.is_finite() && self.kappa > 0.0,
            "must be a finite number > 0",
        )?;
        check(
            "max_support",
            self.max_factor,
            self.max_factor.is_finite() && (1.0..=16.0).contains(&self.max_factor),
            "must be between 1 and 16 (multiples of h)",
        )?;
        self.measure.validate()
    }
}

/// Whether a reconstruction checks and refines the registration first
/// ([`crate::pipeline::registration`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlignMode {
    /// The poses as given.
    Off,
    /// The poses refined when the range maps disagree clearly beyond their noise
    /// ([`crate::register::assess_alignment`]).
    #[default]
    Auto,
    /// The poses always refined.
    On,
}

impl AlignMode {
    /// The option's word.
    pub fn name(self) -> &'static str {
        match self {
            AlignMode::Off => "off",
            AlignMode::Auto => "auto",
            AlignMode::On => "on",
        }
    }
}

/// Where the mesh's vertex colours come from ([`crate::mls::vertex_colors`]): the
/// samples' colours or intensities blended with the MLS weights of the geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorSource {
    /// The scanner's RGB when some range map has it, else none.
    #[default]
    Auto,
    /// The scanner's RGB (an error when no range map has colour).
    Rgb,
    /// The `intensity` attribute as grey (an error when no range map has it).
    Intensity,
    /// No colour.
    None,
}

impl ColorSource {
    /// The option's word.
    pub fn name(self) -> &'static str {
        match self {
            ColorSource::Auto => "auto",
            ColorSource::Rgb => "rgb",
            ColorSource::Intensity => "intensity",
            ColorSource::None => "none",
        }
    }

    /// The source of the option's word.
    pub fn from_name(word: &str) -> Option<Self> {
        [
            ColorSource::Auto,
            ColorSource::Rgb,
            ColorSource::Intensity,
            ColorSource::None,
        ]
        .into_iter()
        .find(|c| c.name() == word)
    }
}

/// Parameters of [`reconstruct`].
#[derive(Debug, Clone)]
pub struct ReconstructParams {
    /// Cell size. Default one median sample spacing.
    pub voxel: VoxelSize,
    /// Support radius h, in median sample spacings. Default 1.5 (docs/design.md section
    /// 12): the library's fixed h, and the fallback of `smoothing auto`, the default of
    /// the options builder (the CLI, Python), which sets it from the measured noise
    /// ([`super::BuiltParams::resolved`], docs/design.md section 6).
    /// h is at least `SUPPORT_PER_VOXEL` (0.75) voxel when the voxel is coarser
    /// (docs/design.md section 8).
    pub smoothing: f64,
    /// MLS operator. Default the surfel projection.
    pub operator: OperatorKind,
    /// The operators' parameters, each read by its own kind.
    pub operators: OperatorParams,
    /// Surface extraction. Default Marching Cubes.
    pub extractor: Extractor,
    /// The extractors' parameters, each read by its own kind.
    pub extractors: ExtractorParams,
    /// Which weights. Default all.
    pub weights: WeightUse,
    /// Weight parameters.
    pub weight_params: WeightParams,
    /// The surface is undefined where the kernel weights sum to less than this fraction
    /// of what one scan gives at its nominal spacing. Default 0.2.
    pub support_fraction: f64,
    /// Drop triangles with a vertex of quality (kernel weight sum) below this.
    pub min_quality: Option<f32>,
    /// The clean-up after extraction: the percentile trim (the relative form of
    /// `min_quality`, exclusive with it), small pieces, simplification. Default off.
    pub cleanup: CleanupParams,
    /// Refuse grids with more active cells than this (memory guard). Default 2e8.
    pub max_cells: usize,
    /// Locally adaptive support; `None` (the default) keeps one radius h everywhere.
    pub adaptive: Option<AdaptiveSupport>,
    /// The vertex colours. Default the scanner's RGB when there is some.
    pub color: ColorSource,
}

impl Default for ReconstructParams {
    fn default() -> Self {
        ReconstructParams {
            voxel: VoxelSize::Spacings(1.0),
            smoothing: 1.5,
            operator: OperatorKind::Surfel,
            operators: OperatorParams::default(),
            extractor: Extractor::MarchingCubes,
            extractors: ExtractorParams::default(),
            weights: WeightUse::All,
            weight_params: WeightParams::default(),
            support_fraction: 0.2,
            min_quality: None,
            cleanup: CleanupParams::default(),
            max_cells: 200_000_000,
            adaptive: None,
            color: ColorSource::Auto,
        }
    }
}

impl ReconstructParams {
    /// Checks every parameter before any work is done: each stage's own parameters
    /// (those of the operator and extractor chosen, the weights, the adaptive support)
    /// and the reconstruction's.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.weight_params.validate()?;
        self.voxel.validate()?;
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
        self.cleanup.validate()?;
        self.operators.validate(self.operator)?;
        self.extractors.validate(self.extractor)?;
        if let Some(a) = &self.adaptive {
            a.validate()?;
        }
        Ok(())
    }
}
