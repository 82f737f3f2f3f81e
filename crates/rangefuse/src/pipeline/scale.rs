//! The scales of a reconstruction, computed once from the parameters, the scan set's
//! spacing, the samples' bounds, count and largest radius: support radius, voxel, cell
//! dilation, lattice origin, the operator's bounds, the support thresholds, the halo a
//! tile needs and the guard on the grid's size. Every path (in-core, tiled, out of
//! core) derives its lattice from [`Scale`], so that they agree to the bit.

use super::error::ReconstructError;
use super::field::{group_reach, FieldSetup};
use super::params::{ReconstructParams, VoxelSize};
use crate::extract::Extractor;
use crate::memory::available_memory;
use crate::mls::{
    FeatureParams, MlsSamples, OperatorKind, OperatorParams, SupportParams, SurfelParams, CUTOFF,
};
use crate::scan::Aabb;
use crate::spatial::BrickGrid;

/// Bytes of memory per active cell of the in-core path, an upper estimate: a cell's
/// coordinates in the cell list (12), about one corner per cell in the corner list (12),
/// its value (8) and its entry in the corner hash with its load factor (about 40), plus
/// the brick masks and the mesh.
const BYTES_PER_CELL: u64 = 96;

/// Radii within this factor of h count as h (adaptive support leaves most samples at
/// h; `f32` radii round).
const WIDE: f64 = 1.0001;

/// The support radius is at least this many cell edges, so that a voxel coarser than
/// the spacing still gives every corner of the cells the surface crosses a value
/// (docs/design.md section 8). Measured on the real bunny and on two simulated
/// campaigns at 50, 100 and 200 cells: 0.5 left 190 to 1,900 boundary loops (a corner
/// farther than about 1.27 h from the surface has less than the support threshold's
/// coverage), 0.6 was sound; 0.75 keeps a margin of 1.5 over the failure for 2 to 17 %
/// of the Chamfer distance against 0.6; 1.0 and 1.5 smoothed more (Chamfer 1.6 and 2.7
/// times 0.6's at 50 cells on the bunny) for 1.7 and 3.7 times the kernel evaluations.
pub const SUPPORT_PER_VOXEL: f64 = 0.75;

/// The scales of one reconstruction (world units unless stated).
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    /// Median sample spacing of the scan set.
    pub spacing: f64,
    /// Cell edge.
    pub voxel: f64,
    /// Support radius h ([`Scale::support_radius`]).
    pub h: f64,
    /// Largest per-sample support radius (h without adaptive support).
    pub h_max: f64,
    /// Cells of dilation around the cells holding samples (radius h), in cells.
    pub dilate: i32,
    /// World position of lattice point (0, 0, 0): two cells below the samples' bounds.
    pub origin: [f64; 3],
    /// Corners farther than this from the surface only need their sign (the surfel
    /// projection's `far`, at most two cells).
    pub far: f64,
    /// Farthest a surfel iterate may wander from its corner (at most `far + 3 h_max`).
    pub max_travel: f64,
    /// Where the surface is defined.
    pub support: SupportParams,
    /// The halo a tile needs around its region ([`tile_halo`], grown by the
    /// extractor's halo cells, [`extraction_halo`]).
    pub halo: f64,
}

impl Scale {
    /// The cell edge for the scan set's median spacing `spacing` and the bounds of the
    /// samples `bounds` (which only `--resolution` reads).
    pub fn voxel_size(params: &ReconstructParams, spacing: f64, bounds: &Aabb) -> f64 {
        match params.voxel {
            VoxelSize::Resolution(n) => {
                bounds.extent().iter().cloned().fold(0.0, f64::max) / n as f64
            }
            v => v.without_bounds(spacing).expect("not a resolution"),
        }
    }

    /// The support radius h for the scan set's median spacing `spacing` and the cell
    /// edge `voxel`: `smoothing` spacings, and at least [`SUPPORT_PER_VOXEL`] cells, so
    /// that the corners of the cells the surface crosses have support however coarse
    /// the voxel. Needed before the samples (their default radius).
    pub fn support_radius(params: &ReconstructParams, spacing: f64, voxel: f64) -> f64 {
        (params.smoothing * spacing).max(SUPPORT_PER_VOXEL * voxel)
    }

    /// The scales over `count` samples of bounds `bounds` and largest radius `h_max`,
    /// with `spacing` the scan set's median spacing; refuses grids larger than the cell
    /// budget or than what the available memory holds.
    pub fn new(
        params: &ReconstructParams,
        spacing: f64,
        h_max: f64,
        bounds: &Aabb,
        count: usize,
    ) -> Result<Self, ReconstructError> {
        let voxel = Self::voxel_size(params, spacing, bounds);
        let h = Self::support_radius(params, spacing, voxel);
        // The band of active cells must bridge the gaps between samples: grow the cells
        // holding samples by about one sample spacing (at least one cell).
        let dilate = (spacing / voxel).ceil().clamp(1.0, 8.0) as i32;
        check_cells(params, spacing, voxel, count)?;
        let origin = [0, 1, 2].map(|a| bounds.min[a] - 2.0 * voxel);
        // Corners farther than two cells from the surface only need their sign. An
        // iterate that wanders farther than that plus 3 h from its corner has lost the
        // surface; the bound also fixes the halo a tile needs.
        let far = params.operators.surfel.far.min(2.0 * voxel);
        let max_travel = params.operators.surfel.max_travel.min(far + 3.0 * h_max);
        // With wide radii the band reaches farther around the widest samples.
        let band = WideBand::for_radii(h, spacing, voxel, h_max)
            .map_or(dilate, |w| w.dilation_of(h_max).max(dilate));
        Ok(Scale {
            spacing,
            voxel,
            h,
            h_max,
            dilate,
            origin,
            far,
            max_travel,
            support: SupportParams::for_spacing(spacing, h, params.support_fraction),
            halo: extraction_halo(
                tile_halo(params.operator, max_travel, h_max, band, voxel),
                halo_cells(
                    params.operator,
                    params.extractor,
                    &params.operators.features,
                ),
                voxel,
            ),
        })
    }

    /// The lattice and operator set-up of the field stage.
    pub fn field_setup(&self, params: &ReconstructParams) -> FieldSetup {
        FieldSetup {
            origin: self.origin,
            voxel: self.voxel,
            support: self.support,
            operator: params.operator,
            operators: OperatorParams {
                surfel: SurfelParams {
                    far: self.far,
                    max_travel: self.max_travel,
                    ..params.operators.surfel
                },
                ..params.operators
            },
        }
    }

    /// True when a sample of radius `r` has a wider support than h.
    pub fn is_wide(&self, r: f64) -> bool {
        r > WIDE * self.h
    }

    /// The band's rule for wide radii, when some radius is wide ([`WideBand`]).
    pub fn wide_band(&self) -> Option<WideBand> {
        WideBand::for_radii(self.h, self.spacing, self.voxel, self.h_max)
    }

    /// The dilation (cells) around a sample of radius `r`: where the support is wider
    /// the surface may lie farther from the samples (between misaligned sheets), so
    /// the band reaches farther there.
    pub fn dilation_of(&self, r: f64) -> i32 {
        WideBand {
            h: self.h,
            spacing: self.spacing,
            voxel: self.voxel,
        }
        .dilation_of(r)
    }

    /// The sparse grid of active cells around `samples`: [`Self::dilate`] cells around
    /// each, or [`Self::dilation_of`] its radius when some radius is wide.
    pub fn grid(&self, samples: &MlsSamples) -> BrickGrid {
        band_grid(
            samples,
            self.origin,
            self.voxel,
            self.dilate,
            self.wide_band(),
        )
    }
}

/// The band of active cells around samples of which some have a support radius wider
/// than h (adaptive support): each sample's own dilation, from its radius. What the
/// tiles need of [`Scale`] to make the in-core band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WideBand {
    /// Support radius h, world units.
    pub h: f64,
    /// Median sample spacing, world units.
    pub spacing: f64,
    /// Cell edge, world units.
    pub voxel: f64,
}

impl WideBand {
    /// The rule when the largest radius `h_max` is wide (more than h by more than
    /// the factor `f32` radii round to), else `None`: every sample then takes the
    /// set's dilation.
    pub fn for_radii(h: f64, spacing: f64, voxel: f64, h_max: f64) -> Option<Self> {
        (h_max > WIDE * h).then_some(WideBand { h, spacing, voxel })
    }

    /// The dilation (cells) around a sample of radius `r`: one spacing plus what `r`
    /// exceeds h by, in cells, 1 to 8.
    pub fn dilation_of(&self, r: f64) -> i32 {
        (((r - self.h).max(0.0) + self.spacing) / self.voxel)
            .ceil()
            .clamp(1.0, 8.0) as i32
    }
}

/// The active cells around `samples` on the lattice `origin + voxel * ijk`: `dilate`
/// cells around each, or with `wide` each sample's own dilation.
pub fn band_grid(
    samples: &MlsSamples,
    origin: [f64; 3],
    voxel: f64,
    dilate: i32,
    wide: Option<WideBand>,
) -> BrickGrid {
    match wide {
        Some(w) => {
            let per: Vec<i32> = samples
                .radii
                .iter()
                .map(|&r| w.dilation_of(r as f64))
                .collect();
            BrickGrid::around_points_dilated(&samples.points, origin, voxel, &per)
        }
        None => BrickGrid::around_points(&samples.points, origin, voxel, dilate),
    }
}

/// The halo a tile needs around its region (world units): the farthest a sample can
/// be from a corner of the region and still change the corner's value (the kernel
/// reach `CUTOFF h_max` plus how far `operator` travels, [`OperatorKind::travel`], with
/// the surfel bound `max_travel`), the mesh vertices' normals, or whether a cell is
/// active (`dilate + 1` cells of `voxel`, `dilate` the widest sample's dilation),
/// plus one cell against rounding.
pub fn tile_halo(
    operator: OperatorKind,
    max_travel: f64,
    h_max: f64,
    dilate: i32,
    voxel: f64,
) -> f64 {
    let kernel = CUTOFF as f64 * h_max;
    let travel = operator.travel(max_travel, kernel, h_max);
    let active = f64::from(dilate + 1) * voxel;
    (kernel + travel.max(group_reach(voxel, h_max))).max(active) + voxel
}

/// The halo a tile needs with `cells` halo cells ([`halo_cells`]; world units):
/// `field_halo` ([`tile_halo`], what a corner or a vertex of the tile's own cells
/// needs) plus those cells (Extended Marching Cubes runs over the cells that far
/// around the tile's own, and the feature marking reads the spreads of the corners
/// around those, whose values need as much again, and whose activity needs the band
/// around them), along each axis.
pub fn extraction_halo(field_halo: f64, cells: i32, voxel: f64) -> f64 {
    field_halo + f64::from(cells) * voxel
}

/// The cells around a tile's own that it runs the field stage over: the extractor's
/// halo ([`Extractor::halo_cells`]) and, with the feature marking (`operator auto` or
/// `extractor auto`), the marks' halo beyond it ([`FeatureParams::halo_cells`]).
pub fn halo_cells(operator: OperatorKind, extractor: Extractor, features: &FeatureParams) -> i32 {
    let marking = operator == OperatorKind::Auto || extractor == Extractor::Auto;
    extractor.halo_cells() + if marking { features.halo_cells() } else { 0 }
}

/// Guard before allocating: the surface area is at most #samples x spacing^2 (less
/// where scans overlap), so the band holds at most about area / voxel^2 x
/// (2 dilate + 1) cells; the limit is the cell budget, or what the memory available
/// holds at about [`BYTES_PER_CELL`] per active cell (cell list, corner list, corner
/// values and their hash), whichever is smaller.
fn check_cells(
    params: &ReconstructParams,
    spacing: f64,
    voxel: f64,
    count: usize,
) -> Result<(), ReconstructError> {
    let estimate = |v: f64| {
        let d = (spacing / v).ceil().clamp(1.0, 8.0);
        count as f64 * (spacing / v).max(1.0).powi(2) * (2.0 * d + 1.0)
    };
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
    Ok(())
}

/// Refuses an operator or an extractor the tiled and out-of-core paths cannot run
/// ([`OperatorKind::tiles`], [`Extractor::tiles`]): none today, since every operator's
/// reach is bounded and every extractor's cells depend on a bounded halo of cells.
pub(crate) fn refuse_sharp(params: &ReconstructParams) -> Result<(), ReconstructError> {
    if params.operator.tiles() && params.extractor.tiles() {
        Ok(())
    } else {
        Err(ReconstructError::Unsupported(super::error::UNTILED_REFUSED))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Aabb {
        Aabb {
            min: [0.0, -0.1, 0.2],
            max: [0.3, 0.1, 0.25],
        }
    }

    /// h is `smoothing` spacings until the voxel is coarser than `smoothing /
    /// SUPPORT_PER_VOXEL` = 2 spacings, then 0.75 voxel; the default (a voxel of one
    /// spacing) keeps exactly `smoothing * spacing`.
    #[test]
    fn the_support_follows_a_coarse_voxel() {
        let spacing = 0.001;
        let default = ReconstructParams::default();
        let s = Scale::new(&default, spacing, 1.5 * spacing, &bounds(), 1000).unwrap();
        assert_eq!(s.voxel, spacing);
        assert_eq!(s.h, default.smoothing * spacing);
        for (voxel, h) in [(0.5, 1.5), (1.0, 1.5), (2.0, 1.5), (3.0, 2.25), (8.0, 6.0)] {
            let params = ReconstructParams {
                voxel: VoxelSize::Spacings(voxel),
                ..Default::default()
            };
            let got = Scale::support_radius(&params, spacing, voxel * spacing);
            assert!((got - h * spacing).abs() <= 1e-15, "voxel {voxel}: h {got}");
        }
        // A resolution: 50 cells along the longest side (0.3) is a voxel of 0.006, 6
        // spacings, so h = 0.0045; the support thresholds and the halo follow h.
        let params = ReconstructParams {
            voxel: VoxelSize::Resolution(50),
            ..Default::default()
        };
        let h0 = Scale::support_radius(&params, spacing, spacing);
        assert_eq!(h0, 1.5 * spacing);
        let voxel = Scale::voxel_size(&params, spacing, &bounds());
        let h = Scale::support_radius(&params, spacing, voxel);
        let s = Scale::new(&params, spacing, h, &bounds(), 1000).unwrap();
        assert_eq!(s.voxel, 0.3 / 50.0);
        assert_eq!(s.h, SUPPORT_PER_VOXEL * s.voxel);
        assert_eq!(s.support, SupportParams::for_spacing(spacing, s.h, 0.2));
        assert_eq!(s.dilate, 1);
        assert!(s.halo >= CUTOFF as f64 * s.h + s.max_travel);
    }

    /// A corner up to 0.9 cells from a plane scanned once at spacing s has the support
    /// threshold's coverage and a sample within 2 h for any voxel (so every edge the
    /// surface crosses has two values): the Gaussian kernel cut at 3 h summed over the
    /// plane's samples, as the field's coverage is. With h fixed at 1.5 s, such a corner
    /// of a voxel of 4 s had none.
    #[test]
    fn corners_a_cell_from_the_surface_have_support_at_any_voxel() {
        let spacing = 1.0;
        let coverage = |h: f64, d: f64| {
            let n = (CUTOFF as f64 * h / spacing).ceil() as i64 + 1;
            let mut sum = 0.0;
            for i in -n..=n {
                for j in -n..=n {
                    let r2 = (i * i + j * j) as f64 * spacing * spacing + d * d;
                    if r2 < (CUTOFF as f64 * h).powi(2) {
                        sum += (-r2 / (h * h)).exp();
                    }
                }
            }
            sum
        };
        for voxel in [1.0, 2.0, 3.0, 4.0, 8.0, 16.0] {
            let params = ReconstructParams {
                voxel: VoxelSize::Spacings(voxel),
                ..Default::default()
            };
            let h = Scale::support_radius(&params, spacing, voxel * spacing);
            let s = Scale::new(&params, spacing, h, &bounds(), 1000).unwrap();
            let d = 0.9 * s.voxel;
            let c = coverage(s.h, d);
            assert!(c >= s.support.min_weight_sum, "voxel {voxel}: coverage {c}");
            assert!(d <= s.support.max_nearest, "voxel {voxel}");
        }
        let old = SupportParams::for_spacing(spacing, 1.5 * spacing, 0.2);
        assert!(coverage(1.5 * spacing, 0.9 * 4.0 * spacing) < old.min_weight_sum);
    }

    /// The halo is the kernel reach 3 h_max plus how far the operator travels (the
    /// surfel bound for the surfel projection, the kernel reach for the one-pass
    /// operators), at least the active band, plus one cell: for every operator and with
    /// or without wide radii.
    #[test]
    fn the_halo_covers_the_kernel_the_travel_and_the_band() {
        let bounds = bounds();
        for operator in OperatorKind::ALL {
            for (spacing, h_max_factor) in [(0.001, 1.0), (0.0005, 2.0), (0.002, 3.5)] {
                let params = ReconstructParams {
                    operator,
                    ..Default::default()
                };
                let h_max = h_max_factor * Scale::support_radius(&params, spacing, spacing);
                let s = Scale::new(&params, spacing, h_max, &bounds, 1000).unwrap();
                let kernel = 3.0 * h_max;
                // The surfel's iterates gather their candidates 0.75 h around them;
                // the field's groups of corners read up to group_reach beyond the
                // kernel.
                // `auto` runs both (the surfel's bound and the kernel reach), and
                // its feature marking's dilation + 1 cells on top.
                let (travel, marks) = match operator {
                    OperatorKind::Surfel => (s.max_travel + 0.75 * h_max, 0.0),
                    OperatorKind::Auto => (
                        (s.max_travel + 0.75 * h_max).max(kernel),
                        f64::from(params.operators.features.dilation + 1) * s.voxel,
                    ),
                    _ => (kernel, 0.0),
                };
                let group = 2.0 * 3f64.sqrt() * s.voxel + h_max;
                let band = f64::from(s.dilate + 1) * s.voxel;
                assert_eq!(
                    s.halo,
                    (kernel + travel.max(group)).max(band) + s.voxel + marks
                );
                assert_eq!(s.far, 2.0 * s.voxel);
                assert_eq!(s.max_travel, s.far + 3.0 * h_max);
            }
        }
    }
}
