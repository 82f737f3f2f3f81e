//! The field stage: the MLS operator's signed distance at the corners of the lattice,
//! then the surface extraction over those corners with normals and quality at the
//! vertices.

use std::time::Instant;

use crate::extract::{CornerField, Extractor, ExtractorParams, VertexKey};
use crate::mesh::TriMesh;
use crate::mls::{MlsOperator, MlsSamples, Operator, OperatorKind, OperatorParams, SupportParams};
use crate::parallel;
use crate::progress::Progress;

/// The lattice and the MLS operator: everything that decides the field's value at a
/// lattice corner besides the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSetup {
    /// World position (scan set frame) of lattice point (0, 0, 0).
    pub origin: [f64; 3],
    /// Cell edge, world units.
    pub voxel: f64,
    /// Where the surface is defined.
    pub support: SupportParams,
    /// Which operator.
    pub operator: OperatorKind,
    /// The operators' parameters (the surfel bounds `far` and `max_travel` set for the
    /// lattice).
    pub operators: OperatorParams,
}

/// The mesh of some cells, from [`FieldSetup::extract`].
pub struct Extracted {
    /// Mesh with per-vertex normals and quality from the field (zero normals where no
    /// sample reaches).
    pub mesh: TriMesh,
    /// `#V` global vertex ids.
    pub keys: Vec<VertexKey>,
    /// Corners where the surface is undefined.
    pub undefined: usize,
    /// Seconds of the field and of the extraction.
    pub seconds: (f64, f64),
    /// Extended Marching Cubes: feature vertices, the last ones of `mesh` (0 with
    /// Marching Cubes).
    pub features: usize,
    /// Extended Marching Cubes: feature vertices on corners.
    pub feature_corners: usize,
    /// Extended Marching Cubes: edges flipped onto feature lines.
    pub flips: usize,
}

impl FieldSetup {
    /// Evaluates the field at `corners` (`#K by 3` lattice points, those of `cells`)
    /// over `samples`, and extracts the zero set over `cells` with Marching Cubes, with
    /// normals and quality at the vertices.
    pub fn extract(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        progress: &dyn Progress,
    ) -> Extracted {
        self.extract_with(
            samples,
            cells,
            corners,
            Extractor::MarchingCubes,
            &ExtractorParams::default(),
            progress,
        )
    }

    /// [`Self::extract`] with the extractor chosen: Extended Marching Cubes' crossings
    /// take their normals (and the mesh its vertex normals) from the operator's field:
    /// the robust gradient for the robust operator, the MLS vector field otherwise.
    pub fn extract_with(
        &self,
        samples: &MlsSamples,
        cells: &[[i32; 3]],
        corners: &[[i32; 3]],
        extractor: Extractor,
        extractors: &ExtractorParams,
        progress: &dyn Progress,
    ) -> Extracted {
        let (origin, voxel) = (self.origin, self.voxel);
        let op = Operator::new(self.operator, samples, self.support, &self.operators);
        let t = Instant::now();
        progress.start("field", corners.len() as u64);
        let chunk = 4096;
        let chunks: Vec<usize> = (0..corners.len().div_ceil(chunk)).collect();
        let values: Vec<Vec<Option<f32>>> = parallel::map_slice(&chunks, |&c| {
            let part = &corners[c * chunk..((c + 1) * chunk).min(corners.len())];
            let v = part
                .iter()
                .map(|k| {
                    op.evaluate(lattice_at(origin, voxel, *k))
                        .map(|e| e.distance as f32)
                })
                .collect();
            progress.advance(part.len() as u64);
            v
        });
        progress.finish();
        let mut field = CornerField::new(origin, voxel);
        field.values.reserve(corners.len());
        let mut undefined = 0;
        for (k, v) in corners.iter().zip(values.into_iter().flatten()) {
            match v {
                Some(d) if d.is_finite() => {
                    field.values.insert(*k, d);
                }
                _ => undefined += 1,
            }
        }
        let t_field = t.elapsed().as_secs_f64();

        let t = Instant::now();
        // Normals and quality from the field at the vertices: the operator's normal
        // there (the vertices lie on the surface) and the sum of kernel weights.
        let sharp = extractor.sharp();
        let at = |v: &[f32; 3]| op.vertex_normal(samples, *v, sharp);
        let ex = extractor.extract(&field, cells, extractors, &at);
        drop(field);
        Extracted {
            mesh: ex.mesh,
            keys: ex.keys,
            undefined,
            seconds: (t_field, t.elapsed().as_secs_f64()),
            features: ex.counts.features,
            feature_corners: ex.counts.corners,
            flips: ex.counts.flips,
        }
    }
}

fn lattice_at(origin: [f64; 3], voxel: f64, k: [i32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|a| origin[a] + voxel * k[a] as f64)
}
