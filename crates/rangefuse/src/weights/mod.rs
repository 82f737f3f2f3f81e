//! Per-range-map sample weights (docs/design.md section 4; paper sections 4.1 and 4.2):
//! border detection, geodesic distance to the border, sampling quality, and the
//! combined weight `w_i = w_geo(i) * w_den(i) * confidence(i)`.

pub mod border;
pub mod border_points;
pub mod border_topology;
pub mod density;
pub mod geodesic;
pub mod misalignment;
pub mod weights_ply;

use std::time::Instant;

use crate::parallel;
use crate::progress::Progress;
use crate::scan::{RangeMap, ScanSet};
use crate::spatial::{KdTree, KnnGraph};

pub use crate::params::ParamError;
pub use border::{detect_border, Border, BorderMode};
pub use border_points::PointBorderParams;
pub use border_topology::TopologyBorderParams;
pub use density::DensityMode;
pub use geodesic::{geodesic_distance, geodesic_weight, smoothstep};
pub use misalignment::{adaptive_radii, misalignment, MisalignParams, Misalignment};
pub use weights_ply::{write_weights_folder, write_weights_ply, ColorBy, WEIGHT_PROPERTIES};

/// Parameters of the weights. Lengths are multiples of the sample spacing unless
/// stated otherwise.
#[derive(Debug, Clone)]
pub struct WeightParams {
    /// Nearest neighbours per sample in the graph. Default 16.
    pub k: usize,
    /// Radius of the k-epsilon graph's ball, in median spacings of the range map
    /// (0 = plain symmetric kNN). Default 2.
    pub epsilon: f32,
    /// How borders are found. Default [`BorderMode::Auto`].
    pub border: BorderMode,
    /// Point-based border parameters.
    pub point_border: PointBorderParams,
    /// Topological border parameters.
    pub topology_border: TopologyBorderParams,
    /// Blend distance D of the geodesic weight, in median spacings of the range map.
    /// Default 8 (see the note in `bench/results` for how it was chosen on the real
    /// bunny scans).
    pub blend: f32,
    /// Blend distance in world units; overrides `blend` when set.
    pub blend_world: Option<f32>,
    /// Smallest geodesic weight. Default 1e-3.
    pub geodesic_floor: f32,
    /// Density measure in the weight. Default [`DensityMode::Area`]: on the real bunny
    /// the area variant gave a closer surface than the paper's sampling quality
    /// (Chamfer 0.041 against 0.046 mm, `bench/results/reconstruct-2026-12-13.md`), and
    /// both balance the two planes of unequal density.
    pub density: DensityMode,
    /// Kernel width h of the paper's sampling quality, in median spacings of the whole
    /// scan set (the same h for every range map, so that their qualities compare).
    /// Default 2.
    pub density_h: f32,
    /// Multiply by the scanner's per-sample confidence when the file has one. Default true.
    pub use_confidence: bool,
    /// The density weight is clamped to `[median / c, median * c]`. The paper's
    /// sampling quality grows exponentially with the distance to the neighbours, so
    /// isolated and grazing-angle samples would otherwise outweigh whole scans. Default 4.
    pub density_clamp: f32,
}

impl WeightParams {
    /// Checks every parameter before any work is done.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = ParamError::reject;
        if self.k == 0 || self.k > 256 {
            return bad("k", self.k.to_string(), "must be between 1 and 256");
        }
        let finite_nonneg = [
            ("epsilon", self.epsilon),
            ("blend", self.blend),
            ("depth_jump", self.topology_border.depth_jump),
            ("density_h", self.density_h),
        ];
        for (name, v) in finite_nonneg {
            let ok = (v.is_finite() && v >= 0.0) || (name == "depth_jump" && v == f32::INFINITY);
            if !ok {
                return bad(name, v.to_string(), "must be a finite number >= 0");
            }
        }
        if self.density == DensityMode::Paper && self.density_h <= 0.0 {
            return bad(
                "density_h",
                self.density_h.to_string(),
                "must be > 0 for the paper's sampling quality",
            );
        }
        if !(self.density_clamp.is_finite() && self.density_clamp >= 1.0) {
            return bad(
                "density_clamp",
                self.density_clamp.to_string(),
                "must be a finite number >= 1",
            );
        }
        if let Some(b) = self.blend_world {
            if !(b.is_finite() && b > 0.0) {
                return bad("blend_world", b.to_string(), "must be a finite length > 0");
            }
        }
        if !(self.geodesic_floor.is_finite() && (0.0..=1.0).contains(&self.geodesic_floor)) {
            return bad(
                "floor",
                self.geodesic_floor.to_string(),
                "must be between 0 and 1",
            );
        }
        let t = self.point_border.threshold;
        if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
            return bad("border_threshold", t.to_string(), "must be between 0 and 1");
        }
        let cw = self.point_border.criteria_weights;
        if cw.iter().any(|w| !w.is_finite() || *w < 0.0) || cw.iter().sum::<f32>() <= 0.0 {
            return bad(
                "criteria_weights",
                format!("{cw:?}"),
                "must be finite, >= 0, not all 0",
            );
        }
        Ok(())
    }
}

impl Default for WeightParams {
    fn default() -> Self {
        WeightParams {
            k: 16,
            epsilon: 2.0,
            border: BorderMode::Auto,
            point_border: PointBorderParams::default(),
            topology_border: TopologyBorderParams::default(),
            blend: 8.0,
            blend_world: None,
            geodesic_floor: 1e-3,
            density: DensityMode::Area,
            density_h: 2.0,
            use_confidence: true,
            density_clamp: 4.0,
        }
    }
}

/// Wall time of each stage for one range map (the columns of the paper's Table 1).
#[derive(Debug, Clone, Copy, Default)]
pub struct WeightTimings {
    /// Neighbourhood graph (kd-tree and k-epsilon graph), seconds.
    pub graph: f64,
    /// Border detection and Dijkstra, seconds.
    pub geodesic: f64,
    /// Sampling quality, seconds.
    pub sampling: f64,
}

/// The weights of one range map, as a struct of arrays (each `#P`).
#[derive(Debug, Clone)]
pub struct Weights {
    /// Border probability in [0, 1].
    pub border_probability: Vec<f32>,
    /// Border flag.
    pub is_border: Vec<bool>,
    /// Geodesic distance to the border, world units; +inf when the range map has no
    /// border.
    pub geodesic: Vec<f32>,
    /// Geodesic weight in [floor, 1].
    pub geodesic_weight: Vec<f32>,
    /// Raw density measure (the paper's q_s, or the area variant), before normalising.
    pub sampling_quality: Vec<f32>,
    /// Density weight: `sampling_quality` divided by its median over the scan set (1
    /// everywhere for [`DensityMode::None`]).
    pub density_weight: Vec<f32>,
    /// Final sample weight `geodesic_weight * density_weight * confidence`.
    pub weight: Vec<f32>,
    /// The global misalignment measure (world units), empty unless computed
    /// ([`attach_misalignment`]).
    pub misalignment: Vec<f32>,
    /// Median nearest-neighbour spacing of the range map, world units.
    pub spacing: f64,
    /// Blend distance used, world units.
    pub blend: f32,
    /// True when the border came from the grid or faces.
    pub topological_border: bool,
    /// Per-stage wall times.
    pub timings: WeightTimings,
}

/// The graph and spacing of one range map (first phase).
struct Prepared {
    graph: KnnGraph,
    spacing: f64,
    seconds: f64,
}

fn prepare(rm: &RangeMap, params: &WeightParams) -> Prepared {
    let t = Instant::now();
    let tree = KdTree::new(&rm.points);
    let (knn, d2) = tree.knn_of_indexed(&rm.points, params.k);
    // Spacing: median distance to the nearest other (non-coincident) sample.
    let mut nearest: Vec<f32> = (0..rm.len())
        .filter_map(|i| {
            d2[i * params.k..(i + 1) * params.k]
                .iter()
                .copied()
                .find(|d| *d > 0.0 && d.is_finite())
        })
        .collect();
    let spacing = if nearest.is_empty() {
        0.0
    } else {
        let mid = nearest.len() / 2;
        nearest.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        (nearest[mid] as f64).sqrt()
    };
    let eps = if spacing > 0.0 {
        (params.epsilon as f64 * spacing) as f32
    } else {
        0.0
    };
    let graph = KnnGraph::k_epsilon_from_knn(&rm.points, &tree, params.k, eps, &knn, &d2);
    Prepared {
        graph,
        spacing,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// Median of the per-range-map spacings (the scan set's spacing).
fn set_spacing(prep: &[Prepared]) -> f64 {
    let mut s: Vec<f64> = prep
        .iter()
        .map(|p| p.spacing)
        .filter(|s| *s > 0.0)
        .collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(|a, b| a.total_cmp(b));
    s[s.len() / 2]
}

fn finish(rm: &RangeMap, prep: &Prepared, global_spacing: f64, params: &WeightParams) -> Weights {
    let t = Instant::now();
    let border = detect_border(
        rm,
        &prep.graph,
        params.border,
        &params.point_border,
        &params.topology_border,
    );
    let geodesic = geodesic_distance(&prep.graph, &border.is_border);
    let blend = params
        .blend_world
        .unwrap_or((params.blend as f64 * prep.spacing) as f32);
    let geodesic_weight = geodesic_weight(&geodesic, blend, params.geodesic_floor);
    let t_geo = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let sampling_quality = match params.density {
        DensityMode::Paper => density::sampling_quality(
            &prep.graph,
            (params.density_h as f64 * global_spacing) as f32,
        ),
        DensityMode::Area => density::area_quality(&prep.graph),
        DensityMode::None => vec![1.0; rm.len()],
    };
    let t_samp = t.elapsed().as_secs_f64();
    Weights {
        border_probability: border.probability,
        is_border: border.is_border,
        geodesic,
        geodesic_weight,
        density_weight: Vec::new(),
        weight: Vec::new(),
        misalignment: Vec::new(),
        sampling_quality,
        spacing: prep.spacing,
        blend,
        topological_border: border.topological,
        timings: WeightTimings {
            graph: prep.seconds,
            geodesic: t_geo,
            sampling: t_samp,
        },
    }
}

/// Computes the weights of every range map of `set`: range maps in parallel, and each
/// stage parallel within a range map except the Dijkstra of each range map (a priority
/// queue is inherently sequential; it is about 0.01 s per 40K-sample range map). Deterministic
/// for any thread count.
pub fn compute_weights(
    set: &ScanSet,
    params: &WeightParams,
    progress: &dyn Progress,
) -> Vec<Weights> {
    progress.start("graphs", set.range_maps.len() as u64);
    let prep: Vec<Prepared> = parallel::map_slice(&set.range_maps, |rm| {
        let p = prepare(rm, params);
        progress.advance(1);
        p
    });
    progress.finish();
    let global = set_spacing(&prep);
    progress.start("weights", set.range_maps.len() as u64);
    let idx: Vec<usize> = (0..prep.len()).collect();
    let mut out: Vec<Weights> = parallel::map_slice(&idx, |&i| {
        let w = finish(&set.range_maps[i], &prep[i], global, params);
        progress.advance(1);
        w
    });
    progress.finish();
    normalize_density(&mut out, params.density, params.density_clamp);
    for (w, rm) in out.iter_mut().zip(&set.range_maps) {
        let conf = confidence_factors(rm, params);
        w.weight = combine(&w.geodesic_weight, &w.density_weight, &conf);
    }
    out
}

/// The weights of one range map alone, given the scan set's spacing (used only by the
/// paper's sampling quality, [`DensityMode::Paper`]): everything but `density_weight`
/// and `weight`, which need the median density over the whole set
/// ([`density_median`], [`density_weight`], [`combine`]). [`compute_weights`] is this
/// for every range map followed by those steps; the out-of-core path runs it range map
/// by range map.
pub fn map_weights(rm: &RangeMap, set_spacing: f64, params: &WeightParams) -> Weights {
    let p = prepare(rm, params);
    finish(rm, &p, set_spacing, params)
}

/// The median nearest-neighbour spacing of one range map, as [`map_weights`] finds it.
pub fn map_spacing(rm: &RangeMap, params: &WeightParams) -> f64 {
    prepare(rm, params).spacing
}

/// The median of the positive, finite density measures in `values` (1 when there is
/// none or for [`DensityMode::None`]): what the density weights are divided by.
pub fn density_median(mut values: Vec<f32>, mode: DensityMode) -> f32 {
    values.retain(|v| *v > 0.0 && v.is_finite());
    if mode == DensityMode::None || values.is_empty() {
        return 1.0;
    }
    let mid = values.len() / 2;
    values.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    values[mid]
}

/// The density weight of a sample of density measure `q`, for the set's median `med`.
pub fn density_weight(q: f32, med: f32, mode: DensityMode, clamp: f32) -> f32 {
    if mode == DensityMode::None {
        1.0
    } else {
        (q / med).clamp(1.0 / clamp, clamp)
    }
}

/// The scanner confidence factor of each sample of `rm` (`#P`; 1 without confidence or
/// when `params.use_confidence` is off; negative values count as 0).
pub fn confidence_factors(rm: &RangeMap, params: &WeightParams) -> Vec<f32> {
    let conf = if params.use_confidence {
        rm.confidence()
    } else {
        None
    };
    (0..rm.len())
        .map(|i| {
            conf.map(|c| c[i])
                .filter(|c| c.is_finite())
                .map(|c| c.max(0.0))
                .unwrap_or(1.0)
        })
        .collect()
}

/// The final weights `geodesic * density * confidence` (each `#P`).
pub fn combine(geodesic: &[f32], density: &[f32], confidence: &[f32]) -> Vec<f32> {
    geodesic
        .iter()
        .zip(density)
        .zip(confidence)
        .map(|((g, d), c)| g * d * c)
        .collect()
}

/// The scan set's spacing as the weights saw it: the median of the per-range-map
/// spacings (0 when no range map has two distinct samples).
pub fn scan_set_spacing(ws: &[Weights]) -> f64 {
    let mut s: Vec<f64> = ws.iter().map(|w| w.spacing).filter(|s| *s > 0.0).collect();
    s.sort_by(|a, b| a.total_cmp(b));
    s.get(s.len() / 2).copied().unwrap_or(0.0)
}

/// Computes the global misalignment measure of `set` and stores it in each range map's
/// weights (`ws` from [`compute_weights`] on the same set).
pub fn attach_misalignment(
    set: &ScanSet,
    ws: &mut [Weights],
    params: &MisalignParams,
    progress: &dyn Progress,
) -> Result<Misalignment, ParamError> {
    let m = misalignment(set, scan_set_spacing(ws), params, progress)?;
    for (w, v) in ws.iter_mut().zip(&m.values) {
        w.misalignment = v.clone();
    }
    Ok(m)
}

/// Divides the density measure by its median over all samples of the set, so that a
/// typical sample has density weight 1.
fn normalize_density(ws: &mut [Weights], mode: DensityMode, clamp: f32) {
    let all: Vec<f32> = ws
        .iter()
        .flat_map(|w| w.sampling_quality.iter().copied())
        .collect();
    let med = density_median(all, mode);
    for w in ws {
        w.density_weight = w
            .sampling_quality
            .iter()
            .map(|&q| density_weight(q, med, mode, clamp))
            .collect();
    }
}
