//! One PLY per range map with its weights as named vertex properties and colours, so
//! that MeshLab or CloudCompare show the pictures of the paper's Figures 1, 4 and 8.
//!
//! It maps [`Weights`] onto the generic named-float-property PLY writer of
//! [`crate::io::ply`]; the mapping lives here so that `io` knows nothing of the weights.

use std::path::Path;

use super::Weights;
use crate::color::{colorize, robust_range};
use crate::io::ply::{write_ply, Encoding, PlyOutput, Positions};
use crate::io::WriteError;
use crate::scan::{RangeMap, ScanSet};

/// The attribute shown by the vertex colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorBy {
    /// Geodesic distance to the border (the paper's Figure 1, second picture).
    Geodesic,
    /// Sampling quality (Figure 1, third picture).
    Sampling,
    /// Border probability.
    Border,
    /// Final sample weight.
    Weight,
    /// The misalignment measure (when computed).
    Misalignment,
}

impl ColorBy {
    /// Parses `geodesic`, `sampling`, `border` or `weight`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "geodesic" => Some(ColorBy::Geodesic),
            "sampling" => Some(ColorBy::Sampling),
            "border" => Some(ColorBy::Border),
            "weight" => Some(ColorBy::Weight),
            "misalignment" => Some(ColorBy::Misalignment),
            _ => None,
        }
    }
}

/// Names of the float vertex properties written, in order (then `misalignment` when
/// the weights carry it).
pub const WEIGHT_PROPERTIES: [&str; 7] = [
    "border_probability",
    "is_border",
    "geodesic",
    "geodesic_weight",
    "sampling_quality",
    "density_weight",
    "weight",
];

/// Writes `rm` in world coordinates (f64 when the scan set has a non-zero origin) with
/// its normals when known, the properties of [`WEIGHT_PROPERTIES`] (`geodesic` is -1
/// where the range map has no border: PLY viewers do not take infinities) and vertex
/// colours of `color`, as binary little-endian PLY.
pub fn write_weights_ply(
    path: &Path,
    set: &ScanSet,
    rm: &RangeMap,
    w: &Weights,
    color: ColorBy,
) -> Result<(), WriteError> {
    let is_border: Vec<f32> = w
        .is_border
        .iter()
        .map(|&b| if b { 1.0 } else { 0.0 })
        .collect();
    let geodesic: Vec<f32> = w
        .geodesic
        .iter()
        .map(|&g| if g.is_finite() { g } else { -1.0 })
        .collect();
    let shown: &[f32] = match color {
        ColorBy::Geodesic => &w.geodesic,
        ColorBy::Sampling => &w.sampling_quality,
        ColorBy::Border => &w.border_probability,
        ColorBy::Weight => &w.weight,
        ColorBy::Misalignment if !w.misalignment.is_empty() => &w.misalignment,
        ColorBy::Misalignment => &w.weight,
    };
    let (lo, hi) = match color {
        ColorBy::Border => (0.0, 1.0),
        ColorBy::Geodesic => (0.0, robust_range(shown).1),
        _ => robust_range(shown),
    };
    let colors = colorize(shown, lo, hi);
    let world: Vec<[f64; 3]>;
    let positions = if set.origin == [0.0; 3] {
        Positions::F32(&rm.points)
    } else {
        world = rm.points.iter().map(|p| set.to_world(*p)).collect();
        Positions::F64(&world)
    };
    let mut out = PlyOutput::points(positions);
    out.normals = rm.has_normals().then_some(rm.normals.as_slice());
    let cols: [&[f32]; 7] = [
        &w.border_probability,
        &is_border,
        &geodesic,
        &w.geodesic_weight,
        &w.sampling_quality,
        &w.density_weight,
        &w.weight,
    ];
    out.scalars = WEIGHT_PROPERTIES.iter().copied().zip(cols).collect();
    if w.misalignment.len() == rm.len() {
        out.scalars.push(("misalignment", &w.misalignment));
    }
    out.colors = Some(&colors);
    out.comments.push(format!(
        "range map {}: per-sample weights; colours show {color:?} from {lo} to {hi}",
        rm.name
    ));
    write_ply(path, &out, Encoding::BinaryLittleEndian)
}

/// Writes one weights PLY per range map of `set` into the folder `dir` (created when
/// missing), named after the range map (`name.ply`, `name-i.ply` when two share a
/// name), colours of `color`, with a `writing` stage on `progress`; returns the files
/// written, in order.
///
/// # Errors
/// [`WriteError`] naming the folder or the file that could not be written; files
/// written before it stay (each is whole).
pub fn write_weights_folder(
    dir: &Path,
    set: &ScanSet,
    weights: &[Weights],
    color: ColorBy,
    progress: &dyn crate::progress::Progress,
) -> Result<Vec<std::path::PathBuf>, WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    if color == ColorBy::Misalignment && weights.iter().any(|w| w.misalignment.is_empty()) {
        return Err(WriteError::Invalid {
            path: dir.to_path_buf(),
            message: "colour by misalignment needs the misalignment measure".into(),
        });
    }
    let mut used = std::collections::HashSet::new();
    let mut written = Vec::with_capacity(weights.len());
    progress.start("writing", weights.len() as u64);
    for (i, (rm, w)) in set.range_maps.iter().zip(weights).enumerate() {
        let mut name = format!("{}.ply", rm.name);
        if !used.insert(name.clone()) {
            name = format!("{}-{i}.ply", rm.name);
            used.insert(name.clone());
        }
        let path = dir.join(&name);
        write_weights_ply(&path, set, rm, w, color)?;
        written.push(path);
        progress.advance(1);
    }
    progress.finish();
    Ok(written)
}
