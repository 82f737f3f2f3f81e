//! One range map prepared for matching: its kd-tree, normals, the samples usable for
//! matching, and a seeded subset of them; and the rigid motions that move it.

use crate::linalg::distance;
use crate::random::Stream;
use crate::scan::{Aabb, RangeMap, Transform};
use crate::spatial::KdTree;

const SUBSET_STREAM: u64 = 0x7265_6773_7562_7365;

/// A rigid motion of the scan set's stored frame (world minus origin):
/// `x -> r x + t`, `r` row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Rotation, row-major.
    pub r: [[f64; 3]; 3],
    /// Translation, world units.
    pub t: [f64; 3],
}

impl Default for Motion {
    fn default() -> Self {
        Self::identity()
    }
}

impl Motion {
    /// The identity.
    pub fn identity() -> Self {
        Motion {
            r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            t: [0.0; 3],
        }
    }

    /// The rotation `r` about the point `c` followed by the translation `t`:
    /// `x -> r (x - c) + c + t`.
    pub fn about(r: [[f64; 3]; 3], c: [f64; 3], t: [f64; 3]) -> Self {
        let rc = mul(&r, c);
        Motion {
            r,
            t: [0, 1, 2].map(|i| c[i] - rc[i] + t[i]),
        }
    }

    /// Applies the motion to a point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let q = mul(&self.r, p);
        [0, 1, 2].map(|i| q[i] + self.t[i])
    }

    /// Applies the rotation to a direction.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        mul(&self.r, v)
    }

    /// `self` after `first`.
    pub fn after(&self, first: &Motion) -> Motion {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| self.r[i][k] * first.r[k][j]).sum();
            }
        }
        Motion {
            r,
            t: self.apply(first.t),
        }
    }

    /// The inverse motion.
    pub fn inverse(&self) -> Motion {
        let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| self.r[j][i]));
        let t = mul(&r, self.t);
        Motion {
            r,
            t: t.map(|v| -v),
        }
    }

    /// Rotation angle, radians.
    pub fn angle(&self) -> f64 {
        let tr = self.r[0][0] + self.r[1][1] + self.r[2][2];
        ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    }

    /// Largest distance by which the motion moves a corner of `b` (a rigid motion
    /// moves no point of a box farther than its farthest corner).
    pub fn displacement(&self, b: &Aabb) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 0..8 {
            let p = [0, 1, 2].map(|a| if k >> a & 1 == 0 { b.min[a] } else { b.max[a] });
            let q = self.apply(p);
            worst = worst.max(distance(p, q));
        }
        worst
    }

    /// The same motion as a world-frame transform, for a stored frame at `origin`:
    /// `w -> r (w - o) + t + o`.
    pub fn to_world(&self, origin: [f64; 3]) -> Transform {
        let ro = mul(&self.r, origin);
        let t = [0, 1, 2].map(|i| self.t[i] + origin[i] - ro[i]);
        Transform::from_rotation_translation(self.r, t)
    }
}

fn mul(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// One range map prepared for matching (stored frame, f64 where it is computed with).
pub struct ScanSurface {
    /// `#P by 3` sample positions.
    pub points: Vec<[f32; 3]>,
    /// `#P by 3` unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Per sample: usable for matching (geodesic weight at least the threshold).
    pub usable: Vec<bool>,
    /// The drawn subset of usable samples (indices, increasing).
    pub subset: Vec<u32>,
    /// Bounding box of the samples.
    pub bounds: Option<Aabb>,
    tree: KdTree,
}

impl ScanSurface {
    /// Prepares range map number `index` (normals required) with its geodesic weights
    /// (`#P`): the samples of weight at least `min_weight` are usable, and about
    /// `samples` of them are drawn from `(seed, index)`.
    pub fn new(
        rm: &RangeMap,
        index: usize,
        geodesic_weight: &[f32],
        min_weight: f32,
        samples: usize,
        seed: u64,
    ) -> Self {
        Self::from_parts(
            rm.points.clone(),
            rm.normals.clone(),
            index,
            geodesic_weight,
            min_weight,
            samples,
            seed,
        )
    }

    /// [`Self::new`] of a range map given as its `#P by 3` positions and normals
    /// (stored frame), taken over.
    pub fn from_parts(
        points: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        index: usize,
        geodesic_weight: &[f32],
        min_weight: f32,
        samples: usize,
        seed: u64,
    ) -> Self {
        let n = points.len();
        let usable: Vec<bool> = (0..n)
            .map(|i| geodesic_weight.get(i).is_some_and(|w| *w >= min_weight))
            .collect();
        let n_usable = usable.iter().filter(|u| **u).count();
        let keep = if n_usable == 0 {
            0.0
        } else {
            (samples as f64 / n_usable as f64).min(1.0)
        };
        let stream = Stream::new(seed, &[SUBSET_STREAM, index as u64]);
        let subset: Vec<u32> = (0..n)
            .filter(|&i| usable[i] && stream.unit(i as u64) < keep)
            .map(|i| i as u32)
            .collect();
        ScanSurface {
            bounds: Aabb::of_f32(&points),
            tree: KdTree::new(&points),
            points,
            normals,
            usable,
            subset,
        }
    }

    /// Position of sample `i`, f64.
    pub fn point(&self, i: u32) -> [f64; 3] {
        self.points[i as usize].map(f64::from)
    }

    /// Normal of sample `i`, f64.
    pub fn normal(&self, i: u32) -> [f64; 3] {
        self.normals[i as usize].map(f64::from)
    }

    /// The nearest sample of this range map to its own sample `i` other than `i`, if it
    /// lies within `radius` and is usable (the self-match of [`super::assess`]).
    pub fn nearest_other_usable(&self, i: u32, radius: f64) -> Option<(u32, f64)> {
        let q = self.points[i as usize];
        let n = self
            .tree
            .nearest(&q, 2)
            .into_iter()
            .find(|n| n.index != i)?;
        let d = distance(self.point(i), self.point(n.index));
        (d <= radius && self.usable[n.index as usize]).then_some((n.index, d))
    }

    /// The nearest sample to `q` and its distance, if it lies within `radius` and is
    /// usable for matching (a nearest sample that is not usable means `q` faces this
    /// range map's border region: no match).
    pub fn nearest_usable(&self, q: [f64; 3], radius: f64) -> Option<(u32, f64)> {
        self.nearest_within(q, radius)
            .filter(|&(j, _)| self.usable[j as usize])
    }

    /// The nearest sample to `q` and its distance, if it lies within `radius`, usable
    /// or not. The tree's search is bounded by the radius (in `f32`, a little wider),
    /// the distance then checked in `f64`.
    pub fn nearest_within(&self, q: [f64; 3], radius: f64) -> Option<(u32, f64)> {
        let n = self
            .tree
            .nearest_within(&q.map(|v| v as f32), (radius * (1.0 + 1e-5)) as f32)?;
        let d = distance(q, self.point(n.index));
        (d <= radius).then_some((n.index, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motions_compose_and_measure() {
        let r = crate::linalg::rotation_from_vector([0.0, 0.0, 0.1]);
        let m = Motion::about(r, [1.0, 2.0, 3.0], [0.5, 0.0, 0.0]);
        // The centre moves by the translation only.
        let c = m.apply([1.0, 2.0, 3.0]);
        assert!(distance(c, [1.5, 2.0, 3.0]) < 1e-15);
        assert!((m.angle() - 0.1).abs() < 1e-12);
        let back = Motion::about(
            crate::linalg::rotation_from_vector([0.0, 0.0, -0.1]),
            [1.5, 2.0, 3.0],
            [-0.5, 0.0, 0.0],
        );
        let id = back.after(&m);
        assert!(
            id.angle() < 1e-12 && distance(id.apply([7.0, -3.0, 2.0]), [7.0, -3.0, 2.0]) < 1e-12
        );
        // The world transform agrees with the stored-frame motion.
        let o = [1000.0, -20.0, 5.0];
        let p = [0.3, 0.4, -0.2];
        let w = m
            .to_world(o)
            .apply_point([p[0] + o[0], p[1] + o[1], p[2] + o[2]]);
        let s = m.apply(p);
        assert!(distance(w, [s[0] + o[0], s[1] + o[1], s[2] + o[2]]) < 1e-9);
        let b = Aabb {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        let shift = Motion {
            t: [0.0, 0.3, 0.4],
            ..Motion::identity()
        };
        assert!((shift.displacement(&b) - 0.5).abs() < 1e-15);
    }
}
