//! Misalignment injection: a small seeded rigid motion per range map, the registration
//! error that tests and benchmarks of the adaptive support need.
//!
//! Range map `r` is rotated by exactly `rotation_deg` degrees about an axis through its
//! centroid and translated by exactly `translation` world units; the axis and the
//! direction of translation are uniform random unit vectors drawn from `(seed, r)`, so
//! the motion of a range map depends only on the seed and its position in the set.

use super::{RangeMap, ScanSet, Transform, Viewpoint};
use crate::linalg::rotation_about_axis;
use crate::random::Stream;

const AXIS_STREAM: u64 = 0x7065_7274_6178_6973;
const SHIFT_STREAM: u64 = 0x7065_7274_7368_6674;

/// How much to move each range map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Rotation angle about the range map's centroid, degrees.
    pub rotation_deg: f64,
    /// Length of the translation, world units.
    pub translation: f64,
    /// Seed of the axes and directions.
    pub seed: u64,
}

impl Perturbation {
    /// The world-frame motion of range map number `index` whose centroid (world
    /// coordinates) is `centroid`: `x -> R (x - c) + c + t`.
    pub fn motion(&self, index: usize, centroid: [f64; 3]) -> Transform {
        let axis = Stream::new(self.seed, &[AXIS_STREAM]).direction(index as u64);
        let dir = Stream::new(self.seed, &[SHIFT_STREAM]).direction(index as u64);
        let r = rotation_about_axis(axis, self.rotation_deg.to_radians());
        let mut t = [0.0; 3];
        for i in 0..3 {
            let rc: f64 = (0..3).map(|k| r[i][k] * centroid[k]).sum();
            t[i] = centroid[i] - rc + self.translation * dir[i];
        }
        Transform::from_rotation_translation(r, t)
    }

    /// Checks the values: finite, angle within +-180 degrees.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rotation_deg.is_finite() && self.rotation_deg.abs() <= 180.0) {
            return Err(format!(
                "rotation {} degrees: must be a finite angle within [-180, 180]",
                self.rotation_deg
            ));
        }
        if !self.translation.is_finite() {
            return Err(format!(
                "translation {}: must be a finite length",
                self.translation
            ));
        }
        Ok(())
    }
}

/// Moves one range map by the world-frame rigid motion `m`: its points and normals
/// (stored relative to `origin`), its viewpoint, and its `transform` (composed with `m`
/// on the left, so that writing the poses gives the moved registration).
pub fn move_range_map(rm: &mut RangeMap, origin: [f64; 3], m: &Transform) {
    let move_point = |q: [f64; 3]| -> [f64; 3] {
        let w = [0, 1, 2].map(|a| q[a] + origin[a]);
        let v = m.apply_point(w);
        [0, 1, 2].map(|a| v[a] - origin[a])
    };
    for q in rm.points.iter_mut() {
        *q = move_point(q.map(f64::from)).map(|v| v as f32);
    }
    for nr in rm.normals.iter_mut() {
        *nr = m.apply_vector(nr.map(f64::from)).map(|v| v as f32);
    }
    rm.viewpoint = rm.viewpoint.map(|vp| match vp {
        Viewpoint::Position(q) => Viewpoint::Position(move_point(q)),
        Viewpoint::Direction(d) => Viewpoint::Direction(m.apply_vector(d)),
    });
    rm.transform = m.compose(&rm.transform);
}

/// Moves every range map of `set` by its motion (points, normals, viewpoint), composes
/// the motion into its `transform` (so that writing the poses gives the misaligned
/// registration), and returns the motions (world frame), one per range map.
pub fn perturb(set: &mut ScanSet, p: &Perturbation) -> Vec<Transform> {
    let origin = set.origin;
    let mut motions = Vec::with_capacity(set.range_maps.len());
    for (index, rm) in set.range_maps.iter_mut().enumerate() {
        let mut c = [0.0f64; 3];
        for q in &rm.points {
            for a in 0..3 {
                c[a] += q[a] as f64;
            }
        }
        let n = rm.points.len().max(1) as f64;
        let world_c = [0, 1, 2].map(|a| c[a] / n + origin[a]);
        let m = p.motion(index, world_c);
        move_range_map(rm, origin, &m);
        motions.push(m);
    }
    motions
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::RangeMap;

    #[test]
    fn each_range_map_moves_by_the_asked_angle_and_distance_about_its_centroid() {
        let pts: Vec<[f32; 3]> = (0..100)
            .map(|i| [1000.0 + (i % 10) as f32, 5.0 + (i / 10) as f32, 2.0])
            .collect();
        let mut set = ScanSet::default();
        for k in 0..3 {
            let mut rm = RangeMap::from_points(format!("s{k}"), pts.clone());
            rm.normals = vec![[0.0, 0.0, 1.0]; pts.len()];
            set.range_maps.push(rm);
        }
        let before = set.clone();
        let p = Perturbation {
            rotation_deg: 0.5,
            translation: 0.3,
            seed: 9,
        };
        let motions = perturb(&mut set, &p);
        assert_eq!(motions.len(), 3);
        for (k, rm) in set.range_maps.iter().enumerate() {
            let m = &motions[k].m;
            let trace = m[0][0] + m[1][1] + m[2][2];
            let angle = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
            assert!((angle - 0.5).abs() < 1e-6, "angle {angle}");
            // The centroid moves by exactly the translation.
            let mean = |r: &RangeMap| {
                let mut c = [0.0f64; 3];
                for q in &r.points {
                    for a in 0..3 {
                        c[a] += q[a] as f64 / r.len() as f64;
                    }
                }
                c
            };
            let (a, b) = (mean(&before.range_maps[k]), mean(rm));
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!((d - 0.3).abs() < 1e-3, "centroid moved {d}");
            let n = rm.normals[0];
            let tilt = (n[2] as f64).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(tilt <= 0.5 + 1e-3);
            assert_eq!(rm.transform.m, motions[k].m);
        }
        // Different range maps get different motions; the same seed the same ones.
        assert_ne!(motions[0].m, motions[1].m);
        let mut again = before.clone();
        assert_eq!(perturb(&mut again, &p)[2].m, motions[2].m);
        assert!(Perturbation {
            rotation_deg: f64::NAN,
            ..p
        }
        .validate()
        .is_err());
    }
}
