//! Per-sample normals of range maps (docs/design.md section 3).
//!
//! In order of preference: from the file; from the grid (cross product of neighbouring
//! cells); from the triangles (area-weighted); else PCA of the k nearest samples,
//! oriented toward the scanner when its position or direction is known, else
//! consistently by propagation over a minimum spanning tree (Hoppe et al. 1992).

pub mod faces;
pub mod grid;
pub mod orient;
pub mod pca;

use crate::parallel;
use crate::progress::Progress;
use crate::scan::{NormalSource, RangeMap, ScanSet};
use crate::spatial::{KdTree, KnnGraph};

pub use orient::{orient_by_propagation, orient_toward};
pub use pca::pca_normals;

/// Parameters of normal estimation.
#[derive(Debug, Clone)]
pub struct NormalParams {
    /// Neighbours used by PCA and by propagation. Default 16.
    pub k: usize,
    /// Recompute even when the file has normals. Default false.
    pub recompute: bool,
    /// Grid neighbours farther than this many median grid steps are treated as missing
    /// (a depth jump), so that normals are not bent across silhouettes. Default 4.
    pub max_grid_step: f32,
}

impl Default for NormalParams {
    fn default() -> Self {
        NormalParams {
            k: 16,
            recompute: false,
            max_grid_step: 4.0,
        }
    }
}

/// Gives `rm` unit normals, choosing the source as the module docs say. Returns the
/// source used. Samples the grid or faces give no normal to (isolated cells, vertices
/// without faces) get a PCA normal oriented like the rest.
pub fn estimate(rm: &mut RangeMap, params: &NormalParams) -> NormalSource {
    if rm.has_normals() && !params.recompute && rm.normal_source != NormalSource::None {
        return rm.normal_source;
    }
    let n = rm.len();
    let mut missing: Option<Vec<[f32; 3]>> = None;
    let (normals, source) = if let Some(g) = &rm.grid {
        (
            grid::grid_normals(&rm.points, g, params.max_grid_step),
            NormalSource::Grid,
        )
    } else if !rm.faces.is_empty() {
        (
            faces::face_normals(&rm.points, &rm.faces),
            NormalSource::Faces,
        )
    } else {
        (vec![[0.0; 3]; n], NormalSource::None)
    };
    let holes: Vec<usize> = (0..n).filter(|&i| normals[i] == [0.0; 3]).collect();
    let mut normals = normals;
    if !holes.is_empty() {
        let tree = KdTree::new(&rm.points);
        let filled = pca::pca_normals_of(&rm.points, &tree, params.k, &holes);
        for (&i, v) in holes.iter().zip(filled) {
            normals[i] = v;
        }
        if source == NormalSource::None {
            missing = Some(Vec::new());
            if rm.viewpoint.is_none() {
                let graph = KnnGraph::build_with_tree(&rm.points, &tree, params.k);
                orient_by_propagation(&rm.points, &mut normals, &graph);
            }
        } else if rm.viewpoint.is_none() {
            // Orient the filled-in normals like their neighbours that had one.
            orient::orient_like_neighbors(&rm.points, &mut normals, &tree, params.k, &holes);
        }
    }
    if let Some(vp) = rm.viewpoint {
        orient_toward(&rm.points, &mut normals, &vp);
    }
    let source = match (source, missing.is_some(), rm.viewpoint.is_some()) {
        (NormalSource::None, _, true) => NormalSource::PcaViewpoint,
        (NormalSource::None, _, false) => NormalSource::PcaPropagated,
        (s, _, _) => s,
    };
    rm.normals = normals;
    rm.normal_source = source;
    source
}

/// [`estimate`] for every range map of `set`, range maps in parallel.
pub fn estimate_all(set: &mut ScanSet, params: &NormalParams, progress: &dyn Progress) {
    progress.start("normals", set.range_maps.len() as u64);
    parallel::for_each_mut(&mut set.range_maps, |rm| {
        estimate(rm, params);
        progress.advance(1);
    });
    progress.finish();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::dot32;
    use crate::scan::{Grid, Viewpoint};

    /// A grid scan of the sphere of radius 1 seen from +z (orthographic).
    fn sphere_cap_scan(with_grid: bool) -> RangeMap {
        let (w, h) = (40usize, 40usize);
        let mut pts = Vec::new();
        let mut cells = vec![Grid::HOLE; w * h];
        for r in 0..h {
            for c in 0..w {
                let x = (c as f64 - 19.5) / 30.0;
                let y = (19.5 - r as f64) / 30.0;
                let z2 = 1.0 - x * x - y * y;
                if z2 > 0.05 {
                    cells[r * w + c] = pts.len() as u32;
                    pts.push([x as f32, y as f32, z2.sqrt() as f32]);
                }
            }
        }
        let mut rm = RangeMap::from_points("cap", pts);
        if with_grid {
            rm.grid = Some(Grid {
                width: w,
                height: h,
                cells,
            });
        }
        rm
    }

    fn check_outward(rm: &RangeMap, tol_deg: f32) {
        let mut worst = 1.0f32;
        for (p, n) in rm.points.iter().zip(&rm.normals) {
            let l = dot32(*p, *p).sqrt();
            let d = dot32(*p, *n) / l;
            worst = worst.min(d);
            assert!((dot32(*n, *n) - 1.0).abs() < 1e-4);
        }
        assert!(worst > tol_deg.to_radians().cos(), "worst cos {worst}");
    }

    #[test]
    fn grid_normals_face_the_scanner() {
        let mut rm = sphere_cap_scan(true);
        rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
        assert_eq!(
            estimate(&mut rm, &NormalParams::default()),
            NormalSource::Grid
        );
        check_outward(&rm, 12.0);
        // Seen from below instead: every normal flips to face that scanner.
        rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, -1.0]));
        let p = NormalParams {
            recompute: true,
            ..Default::default()
        };
        estimate(&mut rm, &p);
        assert!(rm.normals.iter().all(|n| n[2] < 0.0));
    }

    #[test]
    fn pca_normals_with_viewpoint_and_with_propagation() {
        let mut rm = sphere_cap_scan(false);
        rm.viewpoint = Some(Viewpoint::Position([0.0, 0.0, 5.0]));
        assert_eq!(
            estimate(&mut rm, &NormalParams::default()),
            NormalSource::PcaViewpoint
        );
        check_outward(&rm, 12.0);
        let mut rm = sphere_cap_scan(false);
        assert_eq!(
            estimate(&mut rm, &NormalParams::default()),
            NormalSource::PcaPropagated
        );
        // Propagation gives one consistent side; its seed (highest sample) faces +z.
        check_outward(&rm, 12.0);
    }

    #[test]
    fn face_normals_are_area_weighted_and_follow_winding() {
        let pts = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let mut rm = RangeMap::from_points("quad", pts);
        rm.faces = vec![[0, 1, 2], [1, 3, 2]];
        assert_eq!(
            estimate(&mut rm, &NormalParams::default()),
            NormalSource::Faces
        );
        for n in &rm.normals {
            assert!((n[2] - 1.0).abs() < 1e-6);
        }
    }
}
