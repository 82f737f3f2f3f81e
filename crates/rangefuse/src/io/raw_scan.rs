//! One scan as a file reader returns it: in its own frame, before [`super::load`]
//! places it in the world and turns it into a [`crate::RangeMap`].
//!
//! Every reader (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) produces `RawScan`s, so that placing
//! (transform, origin, non-finite samples, grid remapping, viewpoint) is written once.

use crate::scan::{Grid, Transform, Viewpoint};

/// One scan read from a file, in the scan's own frame.
#[derive(Debug, Clone)]
pub struct RawScan {
    /// Name of the scan inside a file that holds several (E57 `name`, PTX block
    /// number); `None` for single-scan files, named after the file.
    pub name: Option<String>,
    /// `#P by 3` positions in the scan frame (f64 whatever the file stores).
    pub points: Vec<[f64; 3]>,
    /// `#P by 3` normals in the scan frame, when the file has them.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Per-sample scalars (`confidence`, `quality`, `intensity`), each `#P` long.
    pub attributes: Vec<(String, Vec<f32>)>,
    /// `#P` RGB colours, 8 bits a channel (a reader scales wider channels), when the
    /// file has them.
    pub colors: Option<Vec<[u8; 3]>>,
    /// `#F by 3` triangles.
    pub faces: Vec<[u32; 3]>,
    /// The raster, when the file has one (cells index `points`).
    pub grid: Option<Grid>,
    /// Scan-to-file transform stored in the file itself (E57 `pose`, PTX header
    /// matrix); identity when the file has none. An alignment file's transform is
    /// applied after it.
    pub pose: Transform,
    /// Where `pose` is written, for messages (`data3D 1 pose`, `line 7`).
    pub pose_location: String,
    /// Where the scanner is, in the scan frame, when known.
    pub viewpoint: Option<Viewpoint>,
    /// Problems found that did not stop the reading, one line each, naming the file.
    pub warnings: Vec<String>,
}

impl RawScan {
    /// A scan of bare points: identity pose, nothing else known.
    pub fn from_points(points: Vec<[f64; 3]>) -> Self {
        RawScan {
            name: None,
            points,
            normals: None,
            attributes: Vec::new(),
            colors: None,
            faces: Vec::new(),
            grid: None,
            pose: Transform::identity(),
            pose_location: "transform".into(),
            viewpoint: None,
            warnings: Vec::new(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the scan has no sample.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}
