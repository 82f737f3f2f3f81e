//! The full comparison of a mesh with a reference, as `rangefuse compare` reports it: the
//! two-way distances ([`Comparison`]), each also relative to the reference's bounding
//! box diagonal, and the topology of the mesh ([`MeshReport`]).

use super::mesh_checks::MeshReport;
use super::stats::DistanceStats;
use super::surface::{faces_diagonal, Surface};
use super::surface_compare::{CompareParams, Comparer, Comparison};
use super::MetricsError;
use crate::io::json::Json;
use crate::progress::Progress;

/// What [`compare_meshes`] finds. Lengths in world units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshComparison {
    /// Distances, F-score, normal consistency.
    pub comparison: Comparison,
    /// Diagonal of the reference's bounding box (of the vertices used by faces): the
    /// unit of the relative figures.
    pub diagonal: f64,
    /// Random samples drawn on each surface.
    pub samples: usize,
    /// Whether the vertices were measured too.
    pub vertices: bool,
    /// Seed of the samples.
    pub seed: u64,
    /// Topology of the mesh (not of the reference).
    pub topology: MeshReport,
}

/// Compares `mesh` with `reference` both ways and checks the topology of `mesh`.
///
/// # Errors
/// As [`Comparer::new`] and [`Comparer::compare`], or [`MeshReport::new`].
pub fn compare_meshes<A: Surface + ?Sized, B: Surface + ?Sized>(
    mesh: &A,
    reference: &B,
    params: &CompareParams,
    progress: &dyn Progress,
) -> Result<MeshComparison, MetricsError> {
    progress.start("comparing", 3);
    // The topology check is mostly sequential: it runs beside the comparison.
    let (comparison, topology) = crate::parallel::join(
        || -> Result<Comparison, MetricsError> {
            let comparer = Comparer::new(reference, params)?;
            progress.advance(1);
            let c = comparer.compare(mesh)?;
            progress.advance(1);
            Ok(c)
        },
        || {
            let t = MeshReport::new(mesh);
            progress.advance(1);
            t
        },
    );
    let (comparison, topology) = (comparison?, topology?);
    progress.finish();
    Ok(MeshComparison {
        comparison,
        diagonal: faces_diagonal(reference),
        samples: params.samples,
        vertices: params.vertices,
        seed: params.seed,
        topology,
    })
}

impl MeshComparison {
    /// `x` divided by the reference's diagonal (NaN when it is 0).
    pub fn relative(&self, x: f64) -> f64 {
        if self.diagonal > 0.0 {
            x / self.diagonal
        } else {
            f64::NAN
        }
    }

    /// The report as JSON: every distance statistic absolute and under `relative`, the
    /// F-score, the normal consistency and the topology.
    pub fn to_json(&self) -> Json {
        let c = &self.comparison;
        let t = &self.topology;
        Json::object()
            .with("samples", self.samples)
            .with("vertices", self.vertices)
            .with("seed", self.seed)
            .with("reference_diagonal", self.diagonal)
            .with("accuracy", self.stats_json(&c.accuracy))
            .with("completeness", self.stats_json(&c.completeness))
            .with("chamfer", c.chamfer)
            .with("hausdorff", c.hausdorff)
            .with(
                "relative",
                Json::object()
                    .with("chamfer", self.relative(c.chamfer))
                    .with("hausdorff", self.relative(c.hausdorff))
                    .with("threshold", self.relative(c.threshold)),
            )
            .with("normal_consistency", c.normal_consistency)
            .with(
                "fscore",
                Json::object()
                    .with("threshold", c.threshold)
                    .with("precision", c.precision)
                    .with("recall", c.recall)
                    .with("fscore", c.fscore),
            )
            .with(
                "topology",
                Json::object()
                    .with("vertices", t.vertices)
                    .with("faces", t.faces)
                    .with("boundary_edges", t.boundary_edges)
                    .with("boundary_loops", t.boundary_loops)
                    .with("non_manifold_edges", t.non_manifold_edges)
                    .with("non_manifold_vertices", t.non_manifold_vertices)
                    .with("components", t.components)
                    .with("euler_characteristic", t.euler_characteristic)
                    .with("duplicated_vertices", t.duplicated_vertices)
                    .with("unreferenced_vertices", t.unreferenced_vertices)
                    .with("degenerate_faces", t.degenerate_faces)
                    .with(
                        "inconsistently_oriented_edges",
                        t.inconsistently_oriented_edges,
                    )
                    .with("watertight", t.is_watertight()),
            )
    }

    fn stats_json(&self, s: &DistanceStats) -> Json {
        let fields = |f: &dyn Fn(f64) -> f64| {
            Json::object()
                .with("mean", f(s.mean))
                .with("median", f(s.median))
                .with("p90", f(s.p90))
                .with("p95", f(s.p95))
                .with("p99", f(s.p99))
                .with("max", f(s.max))
        };
        let mut j = fields(&|x| x);
        j.insert("count", s.count);
        j.insert("within_threshold", 1.0 - s.far_fraction);
        j.insert("relative", fields(&|x| self.relative(x)));
        j
    }
}
