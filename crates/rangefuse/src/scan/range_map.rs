//! One scan: its samples in the scan set's frame, and what is known of its structure.

use std::path::PathBuf;

use super::bounds::Aabb;
use super::transform::Transform;

/// The raster of a range map: `width x height` cells in row-major order
/// (`cell = row * width + col`), each holding the index of its sample or
/// [`Grid::HOLE`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Number of columns.
    pub width: usize,
    /// Number of rows.
    pub height: usize,
    /// `width*height` sample indices, [`Grid::HOLE`] where the scanner saw nothing.
    pub cells: Vec<u32>,
}

impl Grid {
    /// Marker of a cell without a sample.
    pub const HOLE: u32 = u32::MAX;

    /// The sample at (`col`, `row`), `None` outside the raster or in a hole.
    pub fn at(&self, col: isize, row: isize) -> Option<u32> {
        if col < 0 || row < 0 || col as usize >= self.width || row as usize >= self.height {
            return None;
        }
        let v = self.cells[row as usize * self.width + col as usize];
        (v != Self::HOLE).then_some(v)
    }

    /// Number of cells holding a sample.
    pub fn valid_cells(&self) -> usize {
        self.cells.iter().filter(|&&c| c != Self::HOLE).count()
    }
}

/// Where the normals of a range map came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalSource {
    /// No normals yet.
    None,
    /// Read from the file (`nx ny nz`).
    File,
    /// Cross products of neighbouring grid cells.
    Grid,
    /// Area-weighted face normals of the range mesh.
    Faces,
    /// PCA of the k nearest samples, oriented toward the scanner.
    PcaViewpoint,
    /// PCA of the k nearest samples, oriented by propagation over a spanning tree.
    PcaPropagated,
}

impl NormalSource {
    /// Short lowercase name, as printed by `rangefuse info`.
    pub fn as_str(&self) -> &'static str {
        match self {
            NormalSource::None => "none",
            NormalSource::File => "file",
            NormalSource::Grid => "grid",
            NormalSource::Faces => "faces",
            NormalSource::PcaViewpoint => "pca+viewpoint",
            NormalSource::PcaPropagated => "pca+propagation",
        }
    }
}

/// Where the scanner was, in the scan set's frame, used to orient normals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Viewpoint {
    /// The scanner's centre of projection (perspective scanners).
    Position([f64; 3]),
    /// Unit direction from the samples toward the scanner (orthographic or distant
    /// scanners, such as the Cyberware scans, which look down the scan frame's -z).
    Direction([f64; 3]),
}

impl Viewpoint {
    /// Direction from the sample at `p` toward the scanner (not normalised).
    pub fn toward(&self, p: [f64; 3]) -> [f64; 3] {
        match *self {
            Viewpoint::Position(c) => [c[0] - p[0], c[1] - p[1], c[2] - p[2]],
            Viewpoint::Direction(d) => d,
        }
    }
}

/// One scan of a campaign.
///
/// Coordinates are in the world frame (the scan's transform applied at load time) minus
/// the scan set's origin, stored as f32; see [`super::ScanSet`].
#[derive(Debug, Clone)]
pub struct RangeMap {
    /// Name (the file stem).
    pub name: String,
    /// File it was read from, if any.
    pub path: Option<PathBuf>,
    /// `#P by 3` sample positions.
    pub points: Vec<[f32; 3]>,
    /// `#P by 3` unit normals, or empty when not known yet.
    pub normals: Vec<[f32; 3]>,
    /// Where `normals` came from.
    pub normal_source: NormalSource,
    /// The raster, when the file has one (PLY `range_grid`).
    pub grid: Option<Grid>,
    /// `#F by 3` triangles of a triangulated range map (empty when none).
    pub faces: Vec<[u32; 3]>,
    /// Per-sample scalars from the file (`confidence`, `quality`, `intensity`), each
    /// `#P` long.
    pub attributes: Vec<(String, Vec<f32>)>,
    /// `#P` RGB colours from the file (8 bits a channel), or empty when it has none.
    pub colors: Vec<[u8; 3]>,
    /// Scan-to-world transform that was applied.
    pub transform: Transform,
    /// The scan's own pose in its file (E57, PTX), which `transform` includes (it is
    /// the alignment's transform after this pose); identity for files without poses.
    pub file_pose: Transform,
    /// The index of the scan in its file (0-based, in the file's order), when the file
    /// holds several scans: an alignment entry naming `file#index` places this one.
    pub scan_in_file: Option<usize>,
    /// Scanner position or direction, in the scan set's frame, when known.
    pub viewpoint: Option<Viewpoint>,
    /// Samples dropped at load time for NaN or infinite coordinates.
    pub dropped_nonfinite: usize,
}

impl RangeMap {
    /// A range map of bare points (no normals, grid or faces), identity transform.
    pub fn from_points(name: impl Into<String>, points: Vec<[f32; 3]>) -> Self {
        RangeMap {
            name: name.into(),
            path: None,
            points,
            normals: Vec::new(),
            normal_source: NormalSource::None,
            grid: None,
            faces: Vec::new(),
            attributes: Vec::new(),
            colors: Vec::new(),
            transform: Transform::identity(),
            file_pose: Transform::identity(),
            scan_in_file: None,
            viewpoint: None,
            dropped_nonfinite: 0,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the range map has no sample.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// True when every sample has a normal.
    pub fn has_normals(&self) -> bool {
        !self.normals.is_empty() && self.normals.len() == self.points.len()
    }

    /// True when every sample has a colour.
    pub fn has_colors(&self) -> bool {
        !self.colors.is_empty() && self.colors.len() == self.points.len()
    }

    /// A per-sample attribute by name.
    pub fn attribute(&self, name: &str) -> Option<&[f32]> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// The scanner's confidence per sample: the `confidence` attribute, else `quality`.
    pub fn confidence(&self) -> Option<&[f32]> {
        self.attribute("confidence")
            .or_else(|| self.attribute("quality"))
    }

    /// Bounding box in the scan set's frame (add the origin for world coordinates).
    pub fn bounds(&self) -> Option<Aabb> {
        Aabb::of_f32(&self.points)
    }
}
