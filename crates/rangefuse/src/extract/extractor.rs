//! Which surface extraction turns the corner field into a mesh, and the one place
//! where the choice is made: [`Extractor::extract`] runs Marching Cubes or Extended
//! Marching Cubes, gives the vertices their normals and quality (including the
//! feature vertices Extended Marching Cubes adds) and counts what the extractor did,
//! so that adding an extractor means adding a variant here (and its own file).

use super::emc::{extended_marching_cubes_part, EmcParams, OwnedCells, PART_HALO};
use super::marching_cubes::{marching_cubes_cells, CornerField, VertexKey};
use crate::mesh::TriMesh;
use crate::params::ParamError;

/// Which surface extraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extractor {
    /// Marching Cubes (the default).
    #[default]
    MarchingCubes,
    /// Extended Marching Cubes (Kobbelt et al. 2001): an extra vertex on sharp edges
    /// and corners ([`crate::extract::emc`]).
    Extended,
    /// Extended Marching Cubes' feature vertices only in the cells the feature marking
    /// marks (a corner of the cell marked, [`crate::mls::feature_marks`]), Marching
    /// Cubes' triangles elsewhere.
    Auto,
}

/// What an extractor did besides the mesh: the Extended Marching Cubes figures (all 0
/// with Marching Cubes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FeatureCounts {
    /// Feature vertices: the last `features` vertices of the mesh.
    pub features: usize,
    /// Feature vertices on corners (three plane directions).
    pub corners: usize,
    /// Edges flipped onto feature lines.
    pub flips: usize,
}

/// The mesh of [`Extractor::extract`].
pub struct Extraction {
    /// Mesh with per-vertex normals and quality from the caller's field (`#V` each).
    pub mesh: TriMesh,
    /// `#V` global vertex ids ([`crate::extract::marching_cubes_keyed`]; feature vertices after them).
    pub keys: Vec<VertexKey>,
    /// `#F by 3`: the cell of each triangle, ascending (the triangles follow the
    /// sorted cells, as [`crate::extract::marching_cubes_cells`] gives them).
    pub face_cells: Vec<[i32; 3]>,
    /// What the extractor did besides the mesh.
    pub counts: FeatureCounts,
}

/// Normal and quality of the field at vertex positions (world units): one per
/// position, in their order.
pub type VertexField<'a> = dyn Fn(&[[f32; 3]]) -> Vec<([f32; 3], f32)> + Sync + 'a;

/// The parameters of every extractor, each read by its own kind: what a
/// reconstruction's parameters carry, so that an extractor with parameters of its own
/// adds a field here and nowhere else.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExtractorParams {
    /// Extended Marching Cubes parameters (with [`Extractor::Extended`]).
    pub emc: EmcParams,
}

impl ExtractorParams {
    /// Checks the parameters (all of them, as before: their defaults are valid).
    pub fn validate(&self, _kind: Extractor) -> Result<(), ParamError> {
        self.emc.validate()
    }
}

impl Extractor {
    /// True when the extractor places vertices on sharp features, so that the field's
    /// normals at its vertices should keep the two sides of an edge apart (the robust
    /// operator's gradient rather than the MLS vector field).
    pub fn sharp(self) -> bool {
        self != Extractor::MarchingCubes
    }

    /// True when the tiled and out-of-core paths can use this extractor: both, since
    /// each one's triangles in a cell depend on the lattice within
    /// [`Self::halo_cells`] of the cell only, and its vertices have global ids
    /// (crossings by lattice edge, Extended Marching Cubes' feature vertices by cell),
    /// so tiles that run it over their cells and that halo weld into the in-core mesh.
    pub fn tiles(self) -> bool {
        true
    }

    /// The option's word for the extractor: `mc`, `emc` or `auto`.
    pub fn name(self) -> &'static str {
        match self {
            Extractor::MarchingCubes => "mc",
            Extractor::Extended => "emc",
            Extractor::Auto => "auto",
        }
    }

    /// The cells around a part of the lattice (a tile) that the extractor must also
    /// run over so that the part's own cells get the triangles of the whole lattice:
    /// none for Marching Cubes (a cell's triangles are its corners'), [`PART_HALO`]
    /// for Extended Marching Cubes (its corner points and edge flips look at
    /// neighbouring cells).
    pub fn halo_cells(self) -> i32 {
        match self {
            Extractor::MarchingCubes => 0,
            Extractor::Extended | Extractor::Auto => PART_HALO,
        }
    }

    /// Extracts the zero set of `field` over `cells` (`#C by 3` lattice indices), with
    /// each vertex's normal and quality from `at` (`emc` for Extended Marching Cubes:
    /// its crossings' normals are those of `at` too).
    ///
    /// `owned`, for a part of the lattice (a tile): `cells` are the part's own cells
    /// and those within [`Self::halo_cells`] of them, and only the triangles of the
    /// cells `owned` says are its own are kept (the vertices that only the others' used
    /// stay, unused). Marching Cubes needs no halo: with it, `cells` are the part's own
    /// and `owned` is not read.
    ///
    /// `feature_cells`, with [`Extractor::Auto`]: the cells where Extended Marching
    /// Cubes may place feature vertices (Marching Cubes' triangles in the others);
    /// without it, none.
    pub fn extract(
        self,
        field: &CornerField,
        cells: &[[i32; 3]],
        params: &ExtractorParams,
        owned: Option<&OwnedCells<'_>>,
        feature_cells: Option<&OwnedCells<'_>>,
        at: &VertexField<'_>,
    ) -> Extraction {
        let (mut mesh, keys, face_cells) = marching_cubes_cells(field, cells);
        let at_vertices = at(&mesh.vertices);
        mesh.normals = at_vertices.iter().map(|e| e.0).collect();
        mesh.quality = at_vertices.iter().map(|e| e.1).collect();
        drop(at_vertices);
        match self {
            Extractor::MarchingCubes => Extraction {
                mesh,
                keys,
                face_cells,
                counts: FeatureCounts::default(),
            },
            Extractor::Extended | Extractor::Auto => {
                let none = |_: [i32; 3]| false;
                let only: Option<&OwnedCells<'_>> = match self {
                    Extractor::Auto => Some(feature_cells.unwrap_or(&none)),
                    _ => None,
                };
                drop(face_cells);
                let mut quality = std::mem::take(&mut mesh.quality);
                let normals = std::mem::take(&mut mesh.normals);
                let e = extended_marching_cubes_part(
                    field,
                    cells,
                    mesh,
                    keys,
                    normals,
                    &params.emc,
                    owned,
                    only,
                );
                let counts = FeatureCounts {
                    features: e.num_features(),
                    corners: e.corners,
                    flips: e.flips,
                };
                let mut mesh = e.mesh;
                // The feature vertices are new: their normals and quality from `at`.
                let extra = at(&mesh.vertices[e.feature_start..]);
                mesh.normals.truncate(e.feature_start);
                mesh.normals.extend(extra.iter().map(|x| x.0));
                quality.extend(extra.iter().map(|x| x.1));
                mesh.quality = quality;
                Extraction {
                    mesh,
                    keys: e.keys,
                    face_cells: e.face_cells,
                    counts,
                }
            }
        }
    }
}
