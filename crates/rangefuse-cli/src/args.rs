//! Command-line arguments.

use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, Parser, Subcommand, ValueEnum};

/// rangefuse: one triangle mesh from the aligned range maps of a 3D scanning campaign.
#[derive(Debug, Parser)]
#[command(name = "rangefuse", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads (default: one per core).
    #[arg(long, global = true, value_parser = clap::value_parser!(usize))]
    pub threads: Option<usize>,
    /// No progress bars, no warnings; results and errors only.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe range maps: samples, grid, normals, bounds, spacing, transform.
    Info(InfoArgs),
    /// Reconstruct one mesh from the range maps (weighted MLS surface + Marching Cubes).
    Reconstruct(ReconstructArgs),
    /// Tiled reconstruction, step 1: stream the range maps into the tile files of a
    /// work folder and write its plan.txt (for running the tiles on any scheduler).
    Plan(PlanArgs),
    /// Tiled reconstruction, step 2: reconstruct one tile of a plan (idempotent: a
    /// finished tile is reused).
    Tile(TileArgs),
    /// Tiled reconstruction, step 3: weld the finished tiles of a plan into one mesh.
    Merge(MergeArgs),
    /// Per-sample weights of each range map (border, geodesic distance, sampling
    /// quality, misalignment), written as one PLY per range map with named properties
    /// and colours.
    Weights(WeightsArgs),
    /// Move each range map by a small seeded rigid motion and write the misaligned
    /// poses (.aln or .conf), for testing how a reconstruction copes with
    /// registration errors.
    Perturb(PerturbArgs),
    /// Refine the registration: robust pairwise ICP of the overlapping range maps and
    /// a global solve of all poses (one held fixed); writes the refined poses as .aln
    /// and .conf and prints the pairs' residuals before and after.
    Align(AlignArgs),
    /// Virtual range scanner: scan a mesh from several viewpoints into range maps (PLY
    /// with range grids), their .conf/.aln alignments, the ground truth and a JSON report.
    Simulate(SimulateArgs),
    /// Compare a mesh with a reference: accuracy, completeness, Chamfer, Hausdorff,
    /// F-score, normal consistency, and the mesh's topology.
    Compare(CompareArgs),
    /// Picture of a point cloud or mesh (PNG): points splatted or triangles shaded,
    /// coloured by a vertex attribute with a legend, from one or several views.
    Render(RenderArgs),
}

/// Triangle shading of `rangefuse render`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ShadingArg {
    /// Normals interpolated from the vertices.
    Smooth,
    /// One normal per triangle.
    Flat,
}

/// Colour ramps of `rangefuse render`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RampArg {
    /// Viridis: dark blue to yellow, perceptually uniform.
    Viridis,
    /// Grey, dark to light.
    Grey,
}

/// Arguments of `rangefuse render`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RenderArgs {
    /// Point cloud or mesh: PLY (any scalar vertex property can colour it; faces make a
    /// mesh), OFF or OBJ.
    pub input: PathBuf,
    /// Output picture (.png).
    #[arg(short, long)]
    pub output: PathBuf,
    /// What the picture shows and how.
    #[command(flatten)]
    pub picture: PictureArgs,
}

/// The picture's options of `rangefuse render` (those of `rangefuse.render` in Python,
/// which builds this from its keywords).
#[derive(Debug, Clone, Args)]
pub struct PictureArgs {
    /// Vertex property that colours the picture (geodesic_weight, sampling_quality,
    /// misalignment, quality, ...), through the ramp with a legend.
    #[arg(long)]
    pub attribute: Option<String>,
    /// View: front, back, left, side (right), top, bottom or 'azimuth,elevation' in degrees.
    #[arg(long, default_value = "front", allow_hyphen_values = true)]
    pub view: String,
    /// Pictures in one image: 1 is --view; 2 to 4 are front, side, top and a
    /// three-quarter view; more go evenly around the object.
    #[arg(long, default_value_t = 1)]
    pub views: usize,
    /// Image size, pixels: WxH (or one number for a square).
    #[arg(long, default_value = "1024x1024")]
    pub size: String,
    /// Triangle shading.
    #[arg(long, value_enum, default_value = "smooth")]
    pub shading: ShadingArg,
    /// Draw a mesh's vertices as points.
    #[arg(long)]
    pub points: bool,
    /// Radius of the point splats, pixels [default: from the point density].
    #[arg(long)]
    pub point_size: Option<f64>,
    /// Attribute range mapped onto the ramp, 'low,high' [default: 2nd to 98th percentile].
    #[arg(long, allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Colour ramp [default: viridis].
    #[arg(long, value_enum)]
    pub ramp: Option<RampArg>,
    /// Supersampling per axis (1 to 4) for anti-aliasing.
    #[arg(long, default_value_t = 2)]
    pub supersample: usize,
    /// Up axis of the views: x, y, z, -x, -y, -z or 'ux,uy,uz'.
    #[arg(long, default_value = "y", allow_hyphen_values = true)]
    pub up: String,
    /// No legend.
    #[arg(long)]
    pub no_legend: bool,
}

/// Parameters of the misalignment measure (unset: the library's defaults).
#[derive(Debug, Args)]
pub struct MisalignArgs {
    /// Fraction of the samples projected by the misalignment measure [default: 0.1].
    #[arg(long)]
    pub misalign_fraction: Option<f64>,
    /// Seed of the measure's random subset [default: 0].
    #[arg(long)]
    pub misalign_seed: Option<u64>,
    /// Neighbourhood size n of the measure's MLS projection [default: 32].
    #[arg(long)]
    pub misalign_neighbors: Option<usize>,
    /// Spreading sweeps k of the measure [default: 3].
    #[arg(long)]
    pub misalign_iterations: Option<usize>,
}

impl MisalignArgs {
    /// The library's parameters.
    pub fn params(&self) -> rangefuse::weights::MisalignParams {
        let mut p = rangefuse::weights::MisalignParams::default();
        if let Some(v) = self.misalign_fraction {
            p.fraction = v;
        }
        if let Some(v) = self.misalign_seed {
            p.seed = v;
        }
        if let Some(v) = self.misalign_neighbors {
            p.neighbors = v;
        }
        if let Some(v) = self.misalign_iterations {
            p.iterations = v;
        }
        p
    }
}

/// Arguments of `rangefuse perturb`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct PerturbArgs {
    /// PLY files, Stanford .conf or MeshLab .aln files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output alignment file: .aln (MeshLab) or .conf (Stanford), naming the input
    /// scan files with their perturbed poses.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Rotation of each range map about its centroid, degrees.
    #[arg(long)]
    pub rotation: f64,
    /// Translation of each range map, world units.
    #[arg(long)]
    pub translation: f64,
    /// Seed of the axes and directions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Leave the first range map where it is (as the reference of a registration,
    /// which `rangefuse align` holds fixed), moving only the others.
    #[arg(long)]
    pub keep_first: bool,
}

/// Parameters of the registration refinement (unset: the library's defaults; lengths
/// in sample spacings of the scan set).
#[derive(Debug, Args)]
pub struct AlignOptions {
    /// Rounds of pairwise ICP and global solve [default: 3].
    #[arg(long)]
    pub align_rounds: Option<usize>,
    /// Samples drawn per range map for matching [default: 4000].
    #[arg(long)]
    pub align_samples: Option<usize>,
    /// Largest motion of a range map from its input pose, in spacings; one that would
    /// move farther is held at its input pose and reported [default: 6].
    #[arg(long)]
    pub max_motion: Option<f64>,
    /// Largest match distance in the first ICP iteration, in spacings [default: 8].
    #[arg(long)]
    pub align_max_distance: Option<f64>,
    /// Smallest overlap of a pair (fraction of either range map's drawn samples
    /// matched) [default: 0.05].
    #[arg(long)]
    pub min_overlap: Option<f64>,
    /// Smallest geodesic weight of a sample used for matching (keeps away from scan
    /// borders) [default: 0.5].
    #[arg(long)]
    pub align_min_weight: Option<f32>,
    /// The range map held fixed, by its position in the input (0 = the first)
    /// [default: 0].
    #[arg(long)]
    pub fixed: Option<usize>,
    /// Seed of the drawn samples [default: 1].
    #[arg(long)]
    pub align_seed: Option<u64>,
}

/// Arguments of `rangefuse align`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct AlignArgs {
    /// Scan files and alignment files (.conf, .aln, .mlp) with the starting poses.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output alignment: `x.aln` writes `x.aln` (MeshLab) and `x.conf` (Stanford),
    /// and `x.conf` the same two.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the report as JSON on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Refinement parameters.
    #[command(flatten)]
    pub align: AlignOptions,
}

/// Viewpoint layouts of `rangefuse simulate`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum LayoutArg {
    /// Evenly over a sphere around the mesh (Fibonacci lattice).
    Sphere,
    /// A ring around the up axis plus a few views from above.
    Turntable,
}

/// Arguments of `rangefuse simulate`. Unset numbers take the library's defaults; lengths
/// are in the mesh's units.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// The mesh to scan (.ply, .off or .obj).
    pub mesh: PathBuf,
    /// Output folder (created when missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Number of views [default: 10].
    #[arg(long)]
    pub views: Option<usize>,
    /// Where the views are.
    #[arg(long, value_enum, default_value = "sphere")]
    pub layout: LayoutArg,
    /// Viewpoint file, one view per line: 'px py pz [tx ty tz [ux uy uz]]' (overrides
    /// --layout and --views).
    #[arg(long)]
    pub viewpoints: Option<PathBuf>,
    /// Turntable: elevation of the ring, degrees [default: 15].
    #[arg(long)]
    pub elevation: Option<f64>,
    /// Turntable: views from above [default: 2, at most the number of views].
    #[arg(long)]
    pub top: Option<usize>,
    /// Turntable: elevation of the views from above, degrees [default: 60].
    #[arg(long)]
    pub top_elevation: Option<f64>,
    /// Up axis of the images and of the turntable: x, y, z, -x, -y, -z or 'ux,uy,uz'
    /// [default: y].
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Columns of each range grid [default: 640].
    #[arg(long)]
    pub width: Option<usize>,
    /// Rows of each range grid [default: 480].
    #[arg(long)]
    pub height: Option<usize>,
    /// Horizontal field of view, degrees [default: 40].
    #[arg(long)]
    pub fov: Option<f64>,
    /// Distance from the viewpoints to the mesh's centre [default: the mesh just fits].
    #[arg(long)]
    pub distance: Option<f64>,
    /// Range noise standard deviation [default: 1e-4 of the bounding box diagonal].
    #[arg(long)]
    pub noise: Option<f64>,
    /// Noise growth with the range: sigma times (range / distance)^p [default: 0].
    #[arg(long)]
    pub noise_distance_power: Option<f64>,
    /// Noise growth at grazing angles: sigma times (1 + g (theta / (90 - theta))^2)
    /// [default: 0].
    #[arg(long)]
    pub noise_grazing: Option<f64>,
    /// Drop samples seen at more than this angle from the surface normal, degrees
    /// [default: 75].
    #[arg(long)]
    pub max_angle: Option<f64>,
    /// Mask pixels at range jumps larger than this many pixel footprints (0: off)
    /// [default: 8].
    #[arg(long)]
    pub discontinuity: Option<f64>,
    /// Pixels masked on each side of a range jump [default: 1].
    #[arg(long)]
    pub discontinuity_width: Option<usize>,
    /// Misalignment: standard deviation of each view's rotation about its centroid,
    /// degrees [default: 0.02].
    #[arg(long)]
    pub rotation: Option<f64>,
    /// Misalignment: standard deviation of each component of each view's translation
    /// [default: 1e-4 of the diagonal].
    #[arg(long)]
    pub translation: Option<f64>,
    /// Misalign the first view too (by default it keeps its true pose, as the anchor of
    /// a registration).
    #[arg(long)]
    pub no_anchor: bool,
    /// Per-view resolution: scale each view's grid by a factor in [1 - s, 1 + s]
    /// [default: 0].
    #[arg(long)]
    pub resolution_spread: Option<f64>,
    /// Per-view noise: multiply each view's noise by F^(u - 1/2), u uniform per view
    /// (seeded), so the views' noises differ by up to the factor F [default: 1].
    #[arg(long)]
    pub noise_spread: Option<f64>,
    /// Fraction of samples replaced by outliers along their ray [default: 0].
    #[arg(long)]
    pub outliers: Option<f64>,
    /// Outliers lie within this distance of the surface [default: 0.02 of the diagonal].
    #[arg(long)]
    pub outlier_range: Option<f64>,
    /// Scale the mesh (about the origin) before scanning [default: 1].
    #[arg(long)]
    pub scale: Option<f64>,
    /// Seed of every random draw [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Arguments of `rangefuse compare`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// The mesh to score (.ply, .off or .obj).
    pub mesh: PathBuf,
    /// The reference (ground truth) mesh, in the same frame.
    pub reference: PathBuf,
    /// Area-uniform random points drawn on each surface [default: 200000].
    #[arg(long)]
    pub samples: Option<usize>,
    /// Measure from the mesh vertices too, besides the random points: every part of
    /// a surface is then measured however small (a stray sliver shows in the
    /// Hausdorff distance), but finely tessellated regions weigh more.
    #[arg(long, overrides_with = "no_vertices")]
    pub vertices: bool,
    /// Measure from the random points only (the default).
    #[arg(long, overrides_with = "vertices")]
    pub no_vertices: bool,
    /// F-score threshold, world units [default: 1 % of the reference's bounding box
    /// diagonal].
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Seed of the random points [default: 24301].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also write the mesh with the distance of each vertex to the reference surface:
    /// format by extension, .ply (binary, `--ascii` for ASCII) with the float vertex
    /// property `distance` (an error map for `rangefuse render --attribute distance`)
    /// and colours, or .obj, .off, .glb with the distances as vertex colours (viridis
    /// from 0 to the 98th percentile), or .stl (geometry only).
    #[arg(long, value_name = "MESH")]
    pub distances: Option<PathBuf>,
    /// Write the --distances .ply as ASCII instead of binary (refused with another
    /// extension).
    #[arg(long, requires = "distances")]
    pub ascii: bool,
    /// Score the mesh after moving it rigidly onto the reference (robust point-to-plane
    /// ICP of the mesh's vertices onto points drawn on the reference's faces), and
    /// report that motion: the gauge-free score of a registered result, whose frame is
    /// that of the range map the registration held fixed.
    #[arg(long)]
    pub rigid: bool,
}

/// The MLS operators' names, each with its summary: the choices of `--operator` come
/// from the core's list ([`rangefuse::mls::OperatorKind::ALL`]), so that a new operator
/// needs no change here.
fn operator_names() -> PossibleValuesParser {
    PossibleValuesParser::new(
        rangefuse::mls::OperatorKind::ALL.map(|k| PossibleValue::new(k.name()).help(k.summary())),
    )
}

/// Surface extraction.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ExtractorArg {
    /// Marching Cubes.
    Mc,
    /// Extended Marching Cubes (Kobbelt et al. 2001): a vertex on sharp edges and
    /// corners.
    Emc,
    /// Extended Marching Cubes' feature vertices only where the samples' normals say
    /// there is a sharp edge or corner (their spread), Marching Cubes elsewhere.
    Auto,
}

/// Which weights the MLS kernel uses.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum WeightUseArg {
    /// Plain MLS: every sample weighs 1.
    None,
    /// Geodesic weight (distance to the scan border) only.
    Geodesic,
    /// Sampling-density weight only.
    Sampling,
    /// Geodesic x density x confidence.
    All,
}

/// Arguments of `rangefuse reconstruct`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ReconstructArgs {
    /// Scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) and alignment files (.conf, .aln,
    /// .mlp).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output mesh, format by extension: .ply (binary, with normals and quality; `--ascii`
    /// for ASCII), .obj (with normals), .stl (binary), .off, .glb (glTF binary with
    /// normals). Any other extension is refused before any work.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the .ply output as ASCII instead of binary (refused with another
    /// extension: OBJ and OFF are text already, STL and GLB are binary).
    #[arg(long)]
    pub ascii: bool,
    /// Work in tiles within this memory budget (e.g. 2GB, 512MB): the range maps are
    /// streamed one at a time into tile files, each tile is reconstructed alone, and
    /// the tiles are welded (same mesh as without). Without it the whole set is held
    /// in memory.
    #[arg(long, value_parser = parse_size)]
    pub memory_limit: Option<u64>,
    /// Tiled path: tile edge in bricks of 8 cells, instead of the largest that fits
    /// the memory limit (the limit still bounds each range map).
    #[arg(long, requires = "memory_limit", value_parser = clap::value_parser!(i32).range(1..=4096))]
    pub tile_bricks: Option<i32>,
    /// Work folder of the tiled path (tile files, finished tiles); a rerun with the
    /// same arguments reuses what it holds [default: a temporary folder, removed at the
    /// end].
    #[arg(long, requires = "memory_limit")]
    pub work_dir: Option<PathBuf>,
    /// Registration before merging: `auto` checks the poses against each range map's
    /// own noise and refines them (as `rangefuse align` does) only when overlapping
    /// range maps disagree clearly beyond it; `on` always refines, `off` never checks.
    /// `--align` alone means `on`. With `--memory-limit` too (the plan registers the
    /// spooled range maps pair by pair: the same poses). [default: auto]
    #[arg(long, value_name = "MODE", num_args = 0..=1, default_missing_value = "on",
          value_parser = ["off", "auto", "on"])]
    pub align: Option<String>,
    /// Write the poses the merge used here too (.aln or .conf; both are written): the
    /// refined ones, or the input ones when `auto` kept them.
    #[arg(long)]
    pub aligned_poses: Option<PathBuf>,
    /// Registration parameters (of the check and the refinement).
    #[command(flatten)]
    pub align_options: AlignOptions,
    /// Also write a self-contained HTML report: inputs, parameters, per-range-map
    /// weight timings and pictures, the result from several views, vertex quality,
    /// per-stage timings and memory. With --memory-limit: the result, the tiles, the
    /// parameters, vertex quality and timings (no per-range-map sections).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Reference mesh (PLY, OFF or OBJ, world frame) to compare the result with in the
    /// report (accuracy, completeness, F-score, a picture of the distances).
    #[arg(long, requires = "report")]
    pub reference: Option<PathBuf>,
    /// Reconstruction parameters.
    #[command(flatten)]
    pub params: ParamArgs,
}

/// Arguments of `rangefuse plan`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct PlanArgs {
    /// PLY files, Stanford .conf or MeshLab .aln files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Work folder (created when missing; shared storage when tiles run on other
    /// machines): gets plan.txt and the tiles' sample files.
    #[arg(short, long)]
    pub work_dir: PathBuf,
    /// Memory budget of one tile (e.g. 2GB, 512MB).
    #[arg(long, value_parser = parse_size, default_value = "2GB")]
    pub memory_limit: u64,
    /// Tile edge in bricks of 8 cells, instead of the largest that fits the memory
    /// limit (the limit still bounds each range map).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=4096))]
    pub tile_bricks: Option<i32>,
    /// Registration before the binning, as `reconstruct --align` (the plan records the
    /// refined motions and the decision). [default: auto]
    #[arg(long, value_name = "MODE", num_args = 0..=1, default_missing_value = "on",
          value_parser = ["off", "auto", "on"])]
    pub align: Option<String>,
    /// Registration parameters (of the check and the refinement).
    #[command(flatten)]
    pub align_options: AlignOptions,
    /// Reconstruction parameters.
    #[command(flatten)]
    pub params: ParamArgs,
}

/// Arguments of `rangefuse tile`.
#[derive(Debug, Args)]
pub struct TileArgs {
    /// The plan: a work folder's plan.txt, or the folder.
    pub plan: PathBuf,
    /// Tile index, 0 to the plan's tile count - 1.
    pub index: usize,
}

/// Arguments of `rangefuse merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The plan: a work folder's plan.txt, or the folder.
    pub plan: PathBuf,
    /// Output mesh, format by extension: .ply (binary, with normals and quality; `--ascii`
    /// for ASCII), .obj (with normals), .stl (binary), .off, .glb (glTF binary with
    /// normals). Binary PLY is streamed; the other formats hold the mesh
    /// in memory once, at the end.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the .ply output as ASCII instead of binary (refused with another
    /// extension: OBJ and OFF are text already, STL and GLB are binary).
    #[arg(long)]
    pub ascii: bool,
}

/// A byte count: a number with an optional unit B, KB, MB, GB, TB (powers of 1000) or
/// KiB, MiB, GiB, TiB (powers of 1024), case-insensitive: `2GB`, `512MiB`, `1.5G`.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let v: f64 = num
        .parse()
        .map_err(|_| format!("'{s}' is not a size (examples: 2GB, 512MB, 1.5GiB)"))?;
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "m" | "mb" => 1e6,
        "g" | "gb" => 1e9,
        "t" | "tb" => 1e12,
        "kib" => 1024.0,
        "mib" => 1024.0 * 1024.0,
        "gib" => 1024.0 * 1024.0 * 1024.0,
        "tib" => 1024.0f64.powi(4),
        u => {
            return Err(format!(
                "unknown size unit '{u}' (use B, KB, MB, GB, TB, KiB, MiB, GiB)"
            ))
        }
    };
    let bytes = v * scale;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("'{s}' is out of range"));
    }
    Ok(bytes as u64)
}

/// Parameters of the reconstruction, shared by `reconstruct` and `plan`.
#[derive(Debug, Args)]
pub struct ParamArgs {
    /// Cell size in world units [default: the median sample spacing].
    #[arg(long)]
    pub voxel: Option<f64>,
    /// Cells along the longest side of the bounding box (instead of --voxel).
    #[arg(long)]
    pub resolution: Option<usize>,
    /// Support radius h as a multiple of the sample spacing, or `auto`: from the
    /// scanner noise that overlapping range maps show once each pair is aligned on its
    /// own (the registration check, run with --align off too; 1.5 without an
    /// overlapping pair) [default: auto]; h is at least 0.75 voxel when the voxel is
    /// coarser.
    #[arg(long, allow_negative_numbers = true)]
    pub smoothing: Option<String>,
    /// MLS operator.
    #[arg(long, default_value = "surfel", value_parser = operator_names())]
    pub operator: String,
    /// Which per-sample weights the kernel uses.
    #[arg(long, value_enum, default_value = "all")]
    pub weights: WeightUseArg,
    /// Drop triangles with a vertex whose quality (kernel weight sum) is below this.
    #[arg(long)]
    pub min_quality: Option<f32>,
    /// Support threshold: fraction of one scan's weight sum below which the surface is
    /// undefined [default: 0.2].
    #[arg(long)]
    pub support: Option<f64>,
    /// Widen the MLS support where range maps disagree (misalignment measure).
    #[arg(long)]
    pub adaptive: bool,
    /// Adaptive support: radius per unit of misalignment [default: 6].
    #[arg(long)]
    pub kappa: Option<f64>,
    /// Adaptive support: largest radius, in multiples of h [default: 2].
    #[arg(long)]
    pub max_support: Option<f64>,
    /// Misalignment measure parameters.
    #[command(flatten)]
    pub misalign: MisalignArgs,
    /// Surface extraction.
    #[arg(long, value_enum, default_value = "mc")]
    pub extractor: ExtractorArg,
    /// Extended Marching Cubes: a cell holds a sharp feature when its crossings'
    /// normals differ by more than this angle, degrees [default: 30].
    #[arg(long)]
    pub feature_angle: Option<f64>,
    /// Robust MLS: residual scale, in multiples of the support radius [default: 0.5].
    #[arg(long)]
    pub sigma_r: Option<f64>,
    /// Robust MLS: normal scale (difference of unit normals) [default: 0.75].
    #[arg(long)]
    pub sigma_n: Option<f64>,
    /// Robust MLS: largest number of refits [default: 4].
    #[arg(long)]
    pub rimls_iterations: Option<usize>,
    /// `--operator auto`, `--extractor auto`: a lattice corner is a feature where the
    /// samples' normals spread by more than this, `1 - |sum phi n| / sum phi`
    /// [default: 0.03].
    #[arg(long)]
    pub feature_spread: Option<f64>,
    /// `--operator auto`, `--extractor auto`: a corner above the spread threshold is a
    /// feature only when splitting its normals into two planes leaves at most this
    /// share of the spread within them (an edge leaves the noise only, a curved part
    /// a quarter or more) [default: 0.15].
    #[arg(long)]
    pub feature_split: Option<f64>,
    /// `--operator auto`, `--extractor auto`: ... and when each plane's samples lie on
    /// it, within this RMS residual in support radii (stray normals on a smooth part
    /// do not) [default: 0.2].
    #[arg(long)]
    pub feature_residual: Option<f64>,
    /// `--operator auto`, `--extractor auto`: the feature corners are dilated by this
    /// many cells [default: 2].
    #[arg(long)]
    pub feature_dilation: Option<usize>,
    /// Parameters of the per-sample weights (those of `rangefuse weights`).
    #[command(flatten)]
    pub weight_args: WeightParamArgs,
    /// Clean-up of the mesh (with --memory-limit: the percentile trim only).
    #[command(flatten)]
    pub cleanup: CleanupArgs,
    /// Vertex colours, blended from the samples with the weights of the geometry:
    /// auto is the scanner's RGB when some range map has it.
    #[arg(long, value_enum, default_value = "auto")]
    pub color: VertexColorArg,
}

/// Where the mesh's vertex colours come from.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum VertexColorArg {
    /// The scanner's RGB when some range map has it, else none.
    Auto,
    /// The scanner's RGB (an error when no range map has colour).
    Rgb,
    /// The scanner's intensity as grey (an error when no range map has it).
    Intensity,
    /// No colour.
    None,
}

/// The weights' parameters of `reconstruct` and `plan`: the flags of `rangefuse
/// weights` with the same names and defaults (unset: the library's defaults).
#[derive(Debug, Args)]
pub struct WeightParamArgs {
    /// How borders are found [default: auto].
    #[arg(long, value_enum)]
    pub border: Option<BorderArg>,
    /// Nearest neighbours per sample in the graph [default: 16].
    #[arg(long)]
    pub k: Option<usize>,
    /// Radius of the k-epsilon graph's ball, in sample spacings (0: plain kNN) [default: 2].
    #[arg(long)]
    pub epsilon: Option<f32>,
    /// Border probability threshold of the point criteria [default: 0.5].
    #[arg(long)]
    pub border_threshold: Option<f32>,
    /// Skip the point border's coherence pass.
    #[arg(long)]
    pub no_coherence: bool,
    /// Grid depth jump, in local spacings, that counts as border [default: 4].
    #[arg(long)]
    pub depth_jump: Option<f32>,
    /// Blend distance of the geodesic weight, in sample spacings [default: 8].
    #[arg(long)]
    pub blend: Option<f32>,
    /// Blend distance in world units (instead of --blend).
    #[arg(long)]
    pub blend_world: Option<f32>,
    /// Smallest geodesic weight [default: 0.001].
    #[arg(long)]
    pub floor: Option<f32>,
    /// Density measure in the weight (area: per unit area; paper: the sampling
    /// quality) [default: area].
    #[arg(long, value_enum)]
    pub density: Option<DensityArg>,
    /// Kernel width of the sampling quality, in scan-set spacings [default: 2].
    #[arg(long)]
    pub density_h: Option<f32>,
    /// Ignore the scanner's per-sample confidence.
    #[arg(long)]
    pub no_confidence: bool,
}

/// Clean-up of the reconstructed mesh, in this order: trim, small pieces,
/// simplification (whole-mesh steps: refused with --memory-limit).
#[derive(Debug, Args)]
pub struct CleanupArgs {
    /// Drop triangles with a vertex whose support (quality, the kernel weight sum) is
    /// below this percentile (0 to <100) of the mesh vertices' support: the relative
    /// form of --min-quality, which it cannot be used with.
    #[arg(long, value_name = "PERCENT")]
    pub trim: Option<f64>,
    /// Drop connected pieces whose area is below this fraction (0 to 1) of the largest
    /// piece's area.
    #[arg(long, value_name = "FRACTION")]
    pub min_component: Option<f64>,
    /// Simplify to this many triangles (quadric error, boundaries kept, manifold).
    #[arg(long, value_name = "N")]
    pub target_faces: Option<usize>,
}

/// Attribute shown by the vertex colours of `rangefuse weights`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ColorArg {
    /// Geodesic distance to the scan border.
    Geodesic,
    /// Sampling quality.
    Sampling,
    /// Border probability.
    Border,
    /// Final sample weight.
    Weight,
    /// Misalignment measure.
    Misalignment,
}

/// How borders are found.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BorderArg {
    /// Topology (grid or faces) when present, else points.
    Auto,
    /// Grid or mesh border.
    Topology,
    /// Point-based criteria (Bendels et al. 2006).
    Points,
}

/// Density measure.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum DensityArg {
    /// The paper's sampling quality.
    Paper,
    /// Squared median neighbour spacing (weight per unit area).
    Area,
    /// No density term.
    None,
}

/// Arguments of `rangefuse weights`. Unset numbers take the library's defaults.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct WeightsArgs {
    /// Scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) and alignment files (.conf, .aln,
    /// .mlp).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder (created when missing): one <range map>.ply each.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Attribute shown by the vertex colours.
    #[arg(long, value_enum, default_value = "geodesic")]
    pub color: ColorArg,
    /// How borders are found.
    #[arg(long, value_enum, default_value = "auto")]
    pub border: BorderArg,
    /// Nearest neighbours per sample in the graph [default: 16].
    #[arg(long)]
    pub k: Option<usize>,
    /// Radius of the k-epsilon graph's ball, in sample spacings (0: plain kNN) [default: 2].
    #[arg(long)]
    pub epsilon: Option<f32>,
    /// Border probability threshold of the point criteria [default: 0.5].
    #[arg(long)]
    pub border_threshold: Option<f32>,
    /// Skip the point border's coherence pass.
    #[arg(long)]
    pub no_coherence: bool,
    /// Grid depth jump, in local spacings, that counts as border [default: 4].
    #[arg(long)]
    pub depth_jump: Option<f32>,
    /// Blend distance of the geodesic weight, in sample spacings [default: 8].
    #[arg(long)]
    pub blend: Option<f32>,
    /// Blend distance in world units (instead of --blend).
    #[arg(long)]
    pub blend_world: Option<f32>,
    /// Smallest geodesic weight [default: 0.001].
    #[arg(long)]
    pub floor: Option<f32>,
    /// Density measure in the weight (area: per unit area; paper: the sampling quality).
    #[arg(long, value_enum, default_value = "area")]
    pub density: DensityArg,
    /// Kernel width of the sampling quality, in scan-set spacings [default: 2].
    #[arg(long)]
    pub density_h: Option<f32>,
    /// Ignore the scanner's per-sample confidence.
    #[arg(long)]
    pub no_confidence: bool,
    /// Skip the misalignment measure (global, over all range maps).
    #[arg(long)]
    pub no_misalignment: bool,
    /// Misalignment measure parameters.
    #[command(flatten)]
    pub misalign: MisalignArgs,
}

/// Arguments of `rangefuse info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) and alignment files (.conf, .aln,
    /// .mlp), mixed freely.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Skip the median neighbour spacing (faster on very large sets).
    #[arg(long)]
    pub no_spacing: bool,
}
