//! The field stage: the MLS operator's signed distance at the corners of the lattice,
//! then the surface extraction over those corners with normals and quality at the
//! vertices.

use std::time::Instant;

use crate::extract::{
    extended_marching_cubes_from, marching_cubes_keyed, CornerField, EmcParams, Extractor,
    VertexKey,
};
use crate::mesh::TriMesh;
use crate::mls::vertex_normals::{field_normal, robust_normal};
use crate::mls::{
    Imls, MlsOperator, MlsSamples, OperatorKind, Rimls, RimlsParams, SupportParams, Surfel,
    SurfelParams,
};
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
    /// Surfel projection parameters (with `far` and `max_travel` set for the lattice).
    pub surfel: SurfelParams,
    /// Robust implicit MLS parameters (with [`OperatorKind::Rimls`]).
    pub rimls: RimlsParams,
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
            &EmcParams::default(),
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
        emc_params: &EmcParams,
        progress: &dyn Progress,
    ) -> Extracted {
        let (origin, voxel) = (self.origin, self.voxel);
        let imls;
        let surfel;
        let rimls;
        let op: &dyn MlsOperator = match self.operator {
            OperatorKind::Rimls => {
                rimls = Rimls::new(samples, self.support, self.rimls);
                &rimls
            }
            OperatorKind::Imls => {
                imls = Imls::new(samples, self.support);
                &imls
            }
            OperatorKind::Surfel => {
                surfel = Surfel::new(samples, self.support, self.surfel);
                &surfel
            }
        };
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
        let (mut mesh, mut keys) = marching_cubes_keyed(&field, cells);
        // Normals and quality from the field at the vertices: the MLS vector field
        // n(v) = normalize(sum phi_i n_i) (the vertices lie on the surface, where n(p*) is
        // the operator's normal) and the sum of kernel weights phi_i; with the robust
        // operator and Extended Marching Cubes, its normalised gradient.
        let robust = match (extractor, self.operator) {
            (Extractor::Extended, OperatorKind::Rimls) => {
                Some(Rimls::new(samples, self.support, self.rimls))
            }
            _ => None,
        };
        let at = |v: &[f32; 3]| match &robust {
            Some(r) => robust_normal(r, samples, *v),
            None => field_normal(samples, *v),
        };
        let at_vertices = parallel::map_slice(&mesh.vertices, at);
        mesh.normals = at_vertices.iter().map(|e| e.0).collect();
        mesh.quality = at_vertices.iter().map(|e| e.1).collect();
        let (mut features, mut feature_corners, mut flips) = (0, 0, 0);
        if extractor == Extractor::Extended {
            let quality = std::mem::take(&mut mesh.quality);
            let normals = std::mem::take(&mut mesh.normals);
            let emc = extended_marching_cubes_from(&field, cells, mesh, keys, normals, emc_params);
            features = emc.num_features();
            feature_corners = emc.corners;
            flips = emc.flips;
            mesh = emc.mesh;
            keys = emc.keys;
            let extra = parallel::map_slice(&mesh.vertices[emc.feature_start..], at);
            mesh.normals.truncate(emc.feature_start);
            mesh.normals.extend(extra.iter().map(|e| e.0));
            mesh.quality = quality;
            mesh.quality.extend(extra.iter().map(|e| e.1));
        }
        drop(field);
        Extracted {
            mesh,
            keys,
            undefined,
            seconds: (t_field, t.elapsed().as_secs_f64()),
            features,
            feature_corners,
            flips,
        }
    }
}

fn lattice_at(origin: [f64; 3], voxel: f64, k: [i32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|a| origin[a] + voxel * k[a] as f64)
}
