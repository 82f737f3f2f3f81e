//! The rigid motion that best puts a mesh onto a reference, for scores that do not
//! depend on the frame a registration chose (gauge-free scores).
//!
//! A registration keeps one range map fixed, so a registered result is off by that
//! range map's own error as a whole; the score of its *shape* is taken after moving it
//! rigidly onto the truth. The motion is the robust point-to-plane ICP of the
//! registration ([`crate::register::icp_pair`]), run from the mesh's vertices (with
//! area-weighted normals) onto the reference's, with the reference's median edge length
//! as the spacing; the motion found is reported beside the scores.

use crate::io::MeshData;
use crate::linalg::{cross, distance, sub};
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
    ScanSurface::new(&rm, index, &ones, 0.0, samples, 1)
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
    let spacing = median_edge(reference).max(median_edge(mesh));
    let params = AlignParams {
        samples: 20_000,
        iterations: 60,
        ..AlignParams::default()
    };
    let src = surface_of(mesh, origin, 0, params.samples);
    let dst = surface_of(reference, origin, 1, params.samples);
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
