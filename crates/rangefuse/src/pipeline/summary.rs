//! What a scan set holds, per range map and in all: `rangefuse info`'s figures, and
//! Python's `rangefuse.info` dict, from one place.

use crate::io::json::Json;
use crate::parallel;
use crate::progress::Progress;
use crate::scan::{Aabb, NormalSource, RangeMap, ScanSet};
use crate::spatial::{median_spacing, KdTree};

/// One range map's figures.
#[derive(Debug, Clone)]
pub struct RangeMapSummary {
    /// Name.
    pub name: String,
    /// File it was read from (empty when none).
    pub path: String,
    /// Samples kept.
    pub samples: usize,
    /// Samples dropped at load for NaN or infinite coordinates.
    pub dropped_nonfinite: usize,
    /// `(width, height, valid cells)` of the raster, when there is one.
    pub grid: Option<(usize, usize, usize)>,
    /// Where the normals come from, in words.
    pub normals: String,
    /// Triangles of a triangulated range map.
    pub faces: usize,
    /// Whether the scanner gave a confidence per sample.
    pub confidence: bool,
    /// Whether every sample has an RGB colour from the file.
    pub colors: bool,
    /// Names of the per-sample attributes.
    pub attributes: Vec<String>,
    /// World-frame bounds.
    pub bounds: Option<Aabb>,
    /// Median nearest-neighbour distance, when measured.
    pub spacing: Option<f64>,
    /// Scan-to-world transform, row-major.
    pub transform: [[f64; 4]; 4],
}

/// A scan set's figures.
#[derive(Debug, Clone)]
pub struct ScanSetSummary {
    /// Each range map's.
    pub range_maps: Vec<RangeMapSummary>,
    /// Samples in all.
    pub samples: usize,
    /// World-frame bounds of all samples.
    pub bounds: Option<Aabb>,
    /// Median over the range maps of their spacing, when measured.
    pub spacing: Option<f64>,
    /// World position of the stored frame's zero.
    pub origin: [f64; 3],
}

/// Where the normals of `rm` come from, in words.
pub fn normals_text(rm: &RangeMap) -> String {
    match rm.normal_source {
        NormalSource::File => "from file".to_string(),
        NormalSource::None => {
            let from = if rm.grid.is_some() {
                "grid"
            } else if !rm.faces.is_empty() {
                "faces"
            } else if rm.viewpoint.is_some() {
                "PCA, oriented toward the scanner"
            } else {
                "PCA, oriented by propagation"
            };
            format!("none in file (estimated from {from})")
        }
        s => s.as_str().to_string(),
    }
}

/// The figures of `set`; `spacing` measures each range map's (a k-d tree per range
/// map, in parallel).
pub fn summarize(set: &ScanSet, spacing: bool, progress: &dyn Progress) -> ScanSetSummary {
    let spacings: Vec<Option<f64>> = if spacing {
        progress.start("spacing", set.range_maps.len() as u64);
        let s = parallel::map_slice(&set.range_maps, |rm| {
            let tree = KdTree::new(&rm.points);
            let s = median_spacing(&rm.points, &tree);
            progress.advance(1);
            s
        });
        progress.finish();
        s
    } else {
        vec![None; set.range_maps.len()]
    };
    let range_maps = set
        .range_maps
        .iter()
        .zip(&spacings)
        .map(|(rm, &spacing)| RangeMapSummary {
            name: rm.name.clone(),
            path: rm
                .path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            samples: rm.len(),
            dropped_nonfinite: rm.dropped_nonfinite,
            grid: rm
                .grid
                .as_ref()
                .map(|g| (g.width, g.height, g.valid_cells())),
            normals: normals_text(rm),
            faces: rm.faces.len(),
            confidence: rm.confidence().is_some(),
            colors: rm.has_colors(),
            attributes: rm.attributes.iter().map(|(n, _)| n.clone()).collect(),
            bounds: rm.bounds().map(|b| b.translated(set.origin)),
            spacing,
            transform: rm.transform.m,
        })
        .collect();
    let mut s: Vec<f64> = spacings.iter().flatten().copied().collect();
    s.sort_by(|a, b| a.total_cmp(b));
    ScanSetSummary {
        range_maps,
        samples: set.num_samples(),
        bounds: set.world_bounds(),
        spacing: s.get(s.len() / 2).copied(),
        origin: set.origin,
    }
}

fn bounds_json(b: &Option<Aabb>) -> Json {
    match b {
        Some(b) => Json::object().with("min", b.min).with("max", b.max),
        None => Json::Null,
    }
}

impl ScanSetSummary {
    /// As JSON: `{"range_maps": [...], "samples", "bounds", "diagonal", "spacing",
    /// "origin"}`.
    pub fn to_json(&self) -> Json {
        let maps: Vec<Json> = self
            .range_maps
            .iter()
            .map(|r| {
                let grid = match r.grid {
                    Some((w, h, valid)) => Json::object()
                        .with("width", w)
                        .with("height", h)
                        .with("valid_cells", valid),
                    None => Json::Null,
                };
                Json::object()
                    .with("name", r.name.as_str())
                    .with("path", r.path.as_str())
                    .with("samples", r.samples)
                    .with("dropped_nonfinite", r.dropped_nonfinite)
                    .with("grid", grid)
                    .with("normals", r.normals.as_str())
                    .with("faces", r.faces)
                    .with("confidence", r.confidence)
                    .with("colors", r.colors)
                    .with("attributes", r.attributes.clone())
                    .with("bounds", bounds_json(&r.bounds))
                    .with("spacing", r.spacing)
                    .with("transform", r.transform.map(Json::from).to_vec())
            })
            .collect();
        Json::object()
            .with("range_maps", maps)
            .with("samples", self.samples)
            .with("bounds", bounds_json(&self.bounds))
            .with("diagonal", self.bounds.map(|b| b.diagonal()))
            .with("spacing", self.spacing)
            .with("origin", self.origin)
    }
}
