//! Measuring surfaces: exact point-to-triangle and point-to-mesh distances, two-way
//! surface comparison (accuracy, completeness, Chamfer, Hausdorff, F-score, normal
//! consistency), and mesh consistency checks. Lengths are in the world units of the inputs.

pub mod brute;
pub mod error;
pub mod mesh_checks;
pub mod mesh_compare;
pub mod mesh_distance;
pub mod point_triangle;
pub mod rigid;
pub mod sampling;
pub mod stats;
pub mod surface;
pub mod surface_compare;

pub use error::MetricsError;
pub use mesh_checks::{check_mesh, MeshReport};
pub use mesh_compare::{compare_meshes, MeshComparison};
pub use mesh_distance::{point_surface_distances, MeshClosest, MeshDistance};
pub use point_triangle::{
    closest_point_segment, closest_point_triangle, point_triangle_distance,
    point_triangle_distance_squared, TriangleClosest,
};
pub use rigid::{fit_rigid, RigidFit};
pub use sampling::{referenced_vertices, sample_surface, sample_surface_with_faces};
pub use stats::{percentile, DistanceStats};
pub use surface::{faces_diagonal, MeshView, Position, Surface};
pub use surface_compare::{compare, compare_points, CompareParams, Comparer, Comparison};
