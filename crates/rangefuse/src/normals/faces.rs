//! Normals from the triangles of a range mesh: area-weighted average of face normals.

use crate::linalg::{cross, sub_widened, unit_f32};

/// `#P by 3` unit normals, the sum of the normals of the incident triangles weighted by
/// their area (the unnormalised cross product), following the triangles' winding;
/// `[0, 0, 0]` for vertices without a non-degenerate triangle.
pub fn face_normals(points: &[[f32; 3]], faces: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut acc = vec![[0.0f64; 3]; points.len()];
    for f in faces {
        let [a, b, c] = f.map(|i| points[i as usize]);
        let n = cross(sub_widened(b, a), sub_widened(c, a));
        for &i in f {
            for k in 0..3 {
                acc[i as usize][k] += n[k];
            }
        }
    }
    acc.into_iter()
        .map(|v| unit_f32(v).unwrap_or([0.0; 3]))
        .collect()
}
