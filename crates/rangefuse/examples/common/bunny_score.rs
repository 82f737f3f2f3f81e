//! Reconstruct a scan set and score it against Stanford's `bun_zipper.ply`, as the
//! reconstruction benchmark does: shared by the bunny examples.

// Each example is its own crate and reads a part of the scores.
#![allow(dead_code)]

use std::path::Path;
use std::time::Instant;

use rangefuse::metrics::{CompareParams, Comparer, Comparison, MeshDistance, MeshView};
use rangefuse::pipeline::{reconstruct, ReconstructParams, ReconstructReport};
use rangefuse::{NoProgress, ScanSet};

/// The reference surface, ready to score meshes against.
pub struct Reference {
    comparer: Comparer,
    distance: MeshDistance,
}

/// One reconstruction and its scores.
pub struct Scored {
    pub secs: f64,
    pub triangles: usize,
    pub report: ReconstructReport,
    pub comparison: Comparison,
    /// Vertices farther than 0.5 mm from the reference.
    pub far05: usize,
}

impl Reference {
    /// Reads `path`; compares from the vertices too (as the recorded figures were).
    pub fn read(path: &Path) -> Reference {
        let reference = rangefuse::io::ply::read_ply(path).expect("reference");
        let comparer = Comparer::new(
            &reference,
            &CompareParams {
                far: Some(1e-3),
                vertices: true,
                ..Default::default()
            },
        )
        .expect("comparer");
        let distance = MeshDistance::new(&reference).expect("reference");
        Reference { comparer, distance }
    }

    /// Reconstructs `set` with `params` (timed) and scores the mesh.
    pub fn score(&self, set: &ScanSet, params: &ReconstructParams) -> Scored {
        let t = Instant::now();
        let (mesh, report) = reconstruct(set, params, &NoProgress).expect("reconstruct");
        let secs = t.elapsed().as_secs_f64();
        let view = MeshView::new(&mesh.vertices, &mesh.faces).with_origin(set.origin);
        let comparison = self.comparer.compare(&view).expect("compare");
        let world: Vec<[f64; 3]> = mesh.vertices.iter().map(|v| set.to_world(*v)).collect();
        let far05 = self
            .distance
            .distances(&world)
            .iter()
            .filter(|d| **d > 0.0005)
            .count();
        Scored {
            secs,
            triangles: mesh.faces.len(),
            report,
            comparison,
            far05,
        }
    }
}
