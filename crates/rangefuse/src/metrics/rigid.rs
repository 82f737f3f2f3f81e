//! The rigid motion that best puts a mesh onto a reference, for scores that do not
//! depend on the frame a registration chose (gauge-free scores).
//!
//! A registration keeps one range map fixed, so a registered result is off by that
//! range map's own error as a whole; the score of its *shape* is taken after moving it
//! rigidly onto the truth. The motion is the robust point-to-plane ICP of the
//! registration ([`crate::register::icp_pair`]), run from the mesh's vertices (with
//! area-weighted normals) onto points drawn on the reference's faces (with their faces'
//! normals), with the mesh's median edge length as the spacing; the motion found is
//! reported beside the scores.
//!
//! The reference is sampled rather than taken by its vertices because a reference is
//! often a coarse model (a CAD part, a procedural facade) whose vertices lie far apart
//! and only at the corners of flat faces, where a vertex normal is the mean of faces
//! meeting at an angle: matching a dense mesh to those vertices with those normals
//! pulls it sideways (1.8 mm along a facade whose reconstruction was within 0.2 mm).
//! Points drawn uniformly on the faces, about one per mesh edge length squared
//! (at most [`REFERENCE_POINTS`]), each with its own face's normal, are the
//! reference's surface as the ICP needs it.

use super::sampling::sample_surface_with_faces;
use crate::io::MeshData;
use crate::linalg::{cross, distance, dot, sub};
use crate::register::{icp_pair, AlignParams, Motion, ScanSurface};
use crate::scan::{Aabb, RangeMap};

/// A rigid fit of a mesh onto a reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidFit {
    /// The motion, world coordinates (`x -> R x + t`).
    pub motion: Motion,
    /// Length of the translation of the mesh's bounding-box centre, world units.
    pub translation: f64,
    /// Rotation angle, degrees.
    pub rotation_deg: f64,
    /// Largest displacement of the mesh's bounding-box corners, world units.
    pub displacement: f64,
    /// ICP iterations.
    pub iterations: usize,
    /// Why the fit failed, if it did (then the motion is the identity).
    pub failure: Option<String>,
}

/// Area-weighted vertex normals of `m`, relative positions in `f32` about `origin`.
fn surface_of(m: &MeshData, origin: [f64; 3], index: usize, samples: usize) -> ScanSurface {
    let mut n = vec![[0.0f64; 3]; m.vertices.len()];
    for f in &m.faces {
        let [a, b, c] = f.map(|i| m.vertices[i as usize]);
        let fn_ = cross(sub(b, a), sub(c, a));
        for &i in f {
            for k in 0..3 {
                n[i as usize][k] += fn_[k];
            }
        }
    }
    let points = m
        .vertices
        .iter()
        .map(|v| [0, 1, 2].map(|k| (v[k] - origin[k]) as f32))
        .collect();
    let mut rm = RangeMap::from_points(format!("mesh {index}"), points);
    rm.normals = n
        .iter()
        .map(|v| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
                .sqrt()
                .max(f64::MIN_POSITIVE);
            v.map(|c| (c / l) as f32)
        })
        .collect();
    let ones = vec![1.0f32; rm.points.len()];
    ScanSurface::new(&rm, index, &ones, 0.0, samples, 1, false)
}

/// At most this many points are drawn on the reference (module docs): 96 MiB of
/// points and normals with their k-d tree.
pub const REFERENCE_POINTS: usize = 4_000_000;

/// The seed of the points drawn on the reference.
const REFERENCE_SEED: u64 = 0x5249_4749_44;

/// Points drawn uniformly on the faces of `m` (about one per `spacing^2` of area, at
/// most [`REFERENCE_POINTS`], at least one per face's worth of the mesh's vertices),
/// each with its face's normal, relative to `origin` in `f32`.
fn sampled_surface_of(
    m: &MeshData,
    origin: [f64; 3],
    spacing: f64,
    index: usize,
    samples: usize,
) -> ScanSurface {
    let area: f64 = m
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| m.vertices[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            0.5 * dot(n, n).sqrt()
        })
        .sum();
    let wanted = if spacing > 0.0 && area.is_finite() {
        (area / (spacing * spacing)).ceil()
    } else {
        0.0
    };
    let count =
        (wanted.min(REFERENCE_POINTS as f64) as usize).max(m.vertices.len().min(REFERENCE_POINTS));
    // A malformed reference (a face index out of range, a NaN) gives no points: the
    // fit then fails with a reason, and the scores were computed without it.
    let drawn = sample_surface_with_faces(m, count, REFERENCE_SEED).unwrap_or_default();
    let mut points = Vec::with_capacity(drawn.len());
    let mut normals = Vec::with_capacity(drawn.len());
    for (p, f) in drawn {
        let [a, b, c] = m.faces[f as usize].map(|i| m.vertices[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let l = dot(n, n).sqrt().max(f64::MIN_POSITIVE);
        points.push([0, 1, 2].map(|k| (p[k] - origin[k]) as f32));
        normals.push(n.map(|c| (c / l) as f32));
    }
    let ones = vec![1.0f32; points.len()];
    ScanSurface::from_parts(points, normals, index, &ones, 0.0, samples, 1, false)
}

/// The median edge length of `m`'s faces (0 without faces).
fn median_edge(m: &MeshData) -> f64 {
    let mut e: Vec<f64> = m
        .faces
        .iter()
        .flat_map(|f| (0..3).map(move |k| (f[k], f[(k + 1) % 3])))
        .map(|(a, b)| distance(m.vertices[a as usize], m.vertices[b as usize]))
        .collect();
    if e.is_empty() {
        return 0.0;
    }
    let mid = e.len() / 2;
    e.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    e[mid]
}

/// The rigid motion of `mesh` onto `reference` (module docs). Deterministic.
pub fn fit_rigid(mesh: &MeshData, reference: &MeshData) -> RigidFit {
    let bounds = Aabb::of_f64(&reference.vertices);
    let origin = bounds.as_ref().map_or([0.0; 3], centre);
    let spacing = median_edge(mesh);
    let params = AlignParams {
        samples: 20_000,
        iterations: 60,
        ..AlignParams::default()
    };
    let src = surface_of(mesh, origin, 0, params.samples);
    let dst = sampled_surface_of(reference, origin, spacing, 1, params.samples);
    let r = icp_pair(&src, &dst, spacing, &params);
    let local = if r.failure.is_some() {
        Motion::identity()
    } else {
        r.motion
    };
    // x_world -> R (x - o) + t + o.
    let ro = local.rotate(origin);
    let motion = Motion {
        r: local.r,
        t: [0, 1, 2].map(|k| local.t[k] + origin[k] - ro[k]),
    };
    let mb = Aabb::of_f64(&mesh.vertices);
    let (translation, displacement) = match &mb {
        Some(b) => {
            let c = centre(b);
            (distance(c, motion.apply(c)), motion.displacement(b))
        }
        None => (0.0, 0.0),
    };
    RigidFit {
        motion,
        translation,
        rotation_deg: motion.angle().to_degrees(),
        displacement,
        iterations: r.iterations,
        failure: r.failure,
    }
}

/// `mesh` moved by `fit`'s motion.
pub fn moved(mesh: &MeshData, fit: &RigidFit) -> MeshData {
    MeshData {
        vertices: mesh.vertices.iter().map(|v| fit.motion.apply(*v)).collect(),
        faces: mesh.faces.clone(),
        degenerate_faces: mesh.degenerate_faces,
    }
}

fn centre(b: &Aabb) -> [f64; 3] {
    [0, 1, 2].map(|k| 0.5 * (b.min[k] + b.max[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::rotation_from_vector;
    use crate::shapes::cuboid;

    /// A box of 12 triangles as the reference (vertices only at its corners, where a
    /// vertex normal is the diagonal), and the same box finely cut as the mesh.
    fn boxes() -> (MeshData, MeshData) {
        let h = [1.0, 0.6, 0.4];
        (cuboid(h, 60), cuboid(h, 1))
    }

    #[test]
    fn a_mesh_on_its_coarse_reference_stays_put() {
        let (mesh, reference) = boxes();
        let fit = fit_rigid(&mesh, &reference);
        assert!(fit.failure.is_none(), "{:?}", fit.failure);
        // The mesh's edge is 1/30 of the box's smallest side; the fit is exact to far
        // below it (matched to the coarse box's 8 vertices, it was moved by 1.4).
        assert!(fit.displacement < 1e-6, "moved by {}", fit.displacement);
    }

    #[test]
    fn a_moved_mesh_is_brought_back() {
        let (mesh, reference) = boxes();
        let m = Motion::about(
            rotation_from_vector([0.004, -0.006, 0.003]),
            [0.0; 3],
            [0.01, -0.005, 0.008],
        );
        let moved_mesh = MeshData {
            vertices: mesh.vertices.iter().map(|v| m.apply(*v)).collect(),
            ..mesh.clone()
        };
        let fit = fit_rigid(&moved_mesh, &reference);
        assert!(fit.failure.is_none(), "{:?}", fit.failure);
        let worst = mesh
            .vertices
            .iter()
            .zip(&moved_mesh.vertices)
            .map(|(v, w)| distance(fit.motion.apply(*w), *v))
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-5, "left {worst} from the truth");
        // It undid the rotation: the same angle (|w| of the rotation vector).
        let angle = (0.004f64.powi(2) + 0.006f64.powi(2) + 0.003f64.powi(2)).sqrt();
        assert!(
            (fit.rotation_deg - angle.to_degrees()).abs() < 1e-4,
            "{}",
            fit.rotation_deg
        );
    }
}
