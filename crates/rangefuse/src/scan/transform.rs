//! Rigid transforms of range maps (4x4 homogeneous matrices in f64).

use std::fmt;

/// A 4x4 homogeneous transform, row-major, applied to column vectors:
/// `p_world = M * [p_scan, 1]`. Double precision so that composing and applying keeps
/// sub-millimetre precision far from the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Row-major 4x4 matrix.
    pub m: [[f64; 4]; 4],
}

/// What [`Transform::check_rigid`] found wrong with a matrix that can still be used.
#[derive(Debug, Clone, PartialEq)]
pub enum RigidCheck {
    /// A rotation and a translation, within tolerance.
    Rigid,
    /// Invertible and affine but not a pure rotation: it scales (the factors are the
    /// column norms of the 3x3 part), shears or mirrors. Usable, but likely a mistake.
    NotRigid(String),
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        let mut m = [[0.0; 4]; 4];
        for (i, row) in m.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Transform { m }
    }

    /// From 16 numbers in row-major order (as in `.aln` and `.xf` files).
    pub fn from_row_major(v: &[f64; 16]) -> Self {
        let mut m = [[0.0; 4]; 4];
        for r in 0..4 {
            for c in 0..4 {
                m[r][c] = v[r * 4 + c];
            }
        }
        Transform { m }
    }

    /// The 16 numbers in row-major order.
    pub fn to_row_major(&self) -> [f64; 16] {
        let mut v = [0.0; 16];
        for r in 0..4 {
            for c in 0..4 {
                v[r * 4 + c] = self.m[r][c];
            }
        }
        v
    }

    /// From a rotation (row-major 3x3) and a translation.
    pub fn from_rotation_translation(r: [[f64; 3]; 3], t: [f64; 3]) -> Self {
        let mut m = Self::identity().m;
        for i in 0..3 {
            m[i][..3].copy_from_slice(&r[i]);
            m[i][3] = t[i];
        }
        Transform { m }
    }

    /// The rotation matrix of the unit quaternion `(qx, qy, qz, qw)` in the usual
    /// (Hamilton, active) convention. The quaternion is normalised first.
    pub fn quaternion_matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let (x, y, z, w) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// The pose of a Stanford `.conf` line `bmesh <file> tx ty tz qx qy qz qw`.
    ///
    /// Established on the real Stanford bunny scans against Stanford's own
    /// reconstruction (test `conf_convention_matches_reference_reconstruction`): the
    /// scan-to-world map is `p_world = R(q)^T p_scan + t`, i.e. the rotation of the
    /// *conjugate* quaternion followed by the translation. The obvious reading
    /// `R(q) p + t` puts the scans tens of millimetres off.
    pub fn from_conf(t: [f64; 3], q: [f64; 4]) -> Self {
        let r = Self::quaternion_matrix(q);
        let rt = [
            [r[0][0], r[1][0], r[2][0]],
            [r[0][1], r[1][1], r[2][1]],
            [r[0][2], r[1][2], r[2][2]],
        ];
        Self::from_rotation_translation(rt, t)
    }

    /// The `.conf` pose `(t, q)` of a rigid transform: the inverse of
    /// [`Transform::from_conf`], so that `from_conf(to_conf(M)) == M` up to rounding.
    /// The quaternion is that of `R^T` (unit, `qw >= 0`), found by Shepperd's method
    /// ("Quaternion from rotation matrix", J. Guidance and Control 1978), which picks
    /// the best-conditioned of the four formulas. Only the rotation part of a
    /// non-rigid matrix is meaningful.
    pub fn to_conf(&self) -> ([f64; 3], [f64; 4]) {
        let m = &self.m;
        // R(q) = R^T, so read the entries of the transpose.
        let r = |i: usize, j: usize| m[j][i];
        let trace = r(0, 0) + r(1, 1) + r(2, 2);
        let q = if trace > 0.0 {
            let s = 2.0 * (1.0 + trace).sqrt();
            [
                (r(2, 1) - r(1, 2)) / s,
                (r(0, 2) - r(2, 0)) / s,
                (r(1, 0) - r(0, 1)) / s,
                0.25 * s,
            ]
        } else if r(0, 0) > r(1, 1) && r(0, 0) > r(2, 2) {
            let s = 2.0 * (1.0 + r(0, 0) - r(1, 1) - r(2, 2)).sqrt();
            [
                0.25 * s,
                (r(0, 1) + r(1, 0)) / s,
                (r(0, 2) + r(2, 0)) / s,
                (r(2, 1) - r(1, 2)) / s,
            ]
        } else if r(1, 1) > r(2, 2) {
            let s = 2.0 * (1.0 + r(1, 1) - r(0, 0) - r(2, 2)).sqrt();
            [
                (r(0, 1) + r(1, 0)) / s,
                0.25 * s,
                (r(1, 2) + r(2, 1)) / s,
                (r(0, 2) - r(2, 0)) / s,
            ]
        } else {
            let s = 2.0 * (1.0 + r(2, 2) - r(0, 0) - r(1, 1)).sqrt();
            [
                (r(0, 2) + r(2, 0)) / s,
                (r(1, 2) + r(2, 1)) / s,
                0.25 * s,
                (r(1, 0) - r(0, 1)) / s,
            ]
        };
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
        (self.translation(), q.map(|v| sign * v / n))
    }

    /// The inverse of an affine transform (a rigid one, a pose), or `None` when its
    /// linear part is singular.
    pub fn affine_inverse(&self) -> Option<Transform> {
        let a = &self.m;
        let det = self.det3();
        if !det.is_finite() || det.abs() < 1e-300 {
            return None;
        }
        // The inverse of the 3 by 3 part by its adjugate.
        let c = |r0: usize, r1: usize, c0: usize, c1: usize| {
            a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
        };
        let inv3 = [
            [c(1, 2, 1, 2), -c(0, 2, 1, 2), c(0, 1, 1, 2)],
            [-c(1, 2, 0, 2), c(0, 2, 0, 2), -c(0, 1, 0, 2)],
            [c(1, 2, 0, 1), -c(0, 2, 0, 1), c(0, 1, 0, 1)],
        ]
        .map(|row| row.map(|v| v / det));
        let t = self.translation();
        let t_inv = [0, 1, 2].map(|r| -(0..3).map(|k| inv3[r][k] * t[k]).sum::<f64>());
        Some(Transform::from_rotation_translation(inv3, t_inv))
    }

    /// `self * other`: first `other`, then `self`.
    pub fn compose(&self, other: &Transform) -> Transform {
        let mut m = [[0.0; 4]; 4];
        for r in 0..4 {
            for c in 0..4 {
                m[r][c] = (0..4).map(|k| self.m[r][k] * other.m[k][c]).sum();
            }
        }
        Transform { m }
    }

    /// Applies the transform to a point.
    pub fn apply_point(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3],
            m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3],
            m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3],
        ]
    }

    /// Applies the linear part to a direction (normals of rigid transforms).
    pub fn apply_vector(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }

    /// The translation column.
    pub fn translation(&self) -> [f64; 3] {
        [self.m[0][3], self.m[1][3], self.m[2][3]]
    }

    /// True when equal to the identity.
    pub fn is_identity(&self) -> bool {
        *self == Self::identity()
    }

    /// Determinant of the 3x3 linear part.
    pub fn det3(&self) -> f64 {
        let m = &self.m;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }

    /// Checks that the matrix can place a range map: finite, affine (last row
    /// `0 0 0 1`), invertible. `Err` names the first problem; `Ok(NotRigid)` tells that
    /// it scales, shears or mirrors (to be reported as a warning).
    pub fn check_rigid(&self) -> Result<RigidCheck, String> {
        if self.m.iter().flatten().any(|v| !v.is_finite()) {
            return Err("matrix has a NaN or infinite entry".into());
        }
        let last = self.m[3];
        if last[0].abs() > 1e-9 || last[1].abs() > 1e-9 || last[2].abs() > 1e-9 {
            return Err(format!(
                "last row is {} {} {} {}, expected 0 0 0 1 (not an affine transform)",
                last[0], last[1], last[2], last[3]
            ));
        }
        if (last[3] - 1.0).abs() > 1e-9 {
            return Err(format!(
                "last row ends in {}, expected 1 (homogeneous scale)",
                last[3]
            ));
        }
        let det = self.det3();
        let scale: Vec<f64> = (0..3)
            .map(|c| {
                (0..3)
                    .map(|r| self.m[r][c] * self.m[r][c])
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let max_scale = scale.iter().cloned().fold(0.0, f64::max);
        if det.abs() <= 1e-12 * max_scale.powi(3).max(1e-300) || max_scale == 0.0 {
            return Err("matrix is singular (determinant 0)".into());
        }
        // Orthonormality of the 3x3 part: R^T R = I within 1e-4.
        let mut worst: f64 = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|r| self.m[r][a] * self.m[r][b]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                worst = worst.max((dot - want).abs());
            }
        }
        if worst > 1e-4 || det < 0.0 {
            let what = if det < 0.0 {
                "mirrors"
            } else {
                "is not a pure rotation"
            };
            return Ok(RigidCheck::NotRigid(format!(
                "matrix {what} (column scales {:.6} {:.6} {:.6}, determinant {:.6}); applied as given",
                scale[0], scale[1], scale[2], det
            )));
        }
        Ok(RigidCheck::Rigid)
    }
}

impl fmt::Display for Transform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, row) in self.m.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(
                f,
                "{:>12.8} {:>12.8} {:>12.8} {:>12.8}",
                row[0], row[1], row[2], row[3]
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_inverse_undoes_the_transform() {
        let r = Transform::quaternion_matrix([0.1, -0.4, 0.3, 0.85]);
        let mut t = Transform::from_rotation_translation(r, [0.5, -2.0, 3.25]);
        t.m[0][0] *= 1.5; // not rigid: an affine inverse still
        let i = t.affine_inverse().unwrap();
        for (a, b) in [
            (t.compose(&i), Transform::identity()),
            (i.compose(&t), Transform::identity()),
        ] {
            for r in 0..4 {
                for c in 0..4 {
                    assert!((a.m[r][c] - b.m[r][c]).abs() < 1e-12, "{a:?}");
                }
            }
        }
        let mut flat = Transform::identity();
        flat.m[2][2] = 0.0;
        assert!(flat.affine_inverse().is_none());
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn quaternion_about_z_rotates_x_to_y() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let r = Transform::from_rotation_translation(
            Transform::quaternion_matrix([0.0, 0.0, h, h]),
            [0.0; 3],
        );
        assert!(close(r.apply_point([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        // .conf uses the conjugate: x goes to -y, then the translation is added.
        let c = Transform::from_conf([1.0, 2.0, 3.0], [0.0, 0.0, h, h]);
        assert!(close(c.apply_point([1.0, 0.0, 0.0]), [1.0, 1.0, 3.0]));
        assert_eq!(c.check_rigid(), Ok(RigidCheck::Rigid));
    }

    #[test]
    fn conf_pose_round_trip_for_every_branch() {
        // Rotations near 0 and 180 degrees about each axis, and generic ones.
        let qs = [
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 1e-9],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.01],
            [0.1, 0.7, 0.2, 0.6],
            [-0.3, 0.2, -0.9, 0.1],
            [0.908911, -0.0569874, 0.154429, 0.383126],
        ];
        for q in qs {
            let a = Transform::from_conf([0.5, -1.0, 2.0], q);
            let (t, q2) = a.to_conf();
            let b = Transform::from_conf(t, q2);
            for (x, y) in a.to_row_major().iter().zip(b.to_row_major()) {
                assert!((x - y).abs() < 1e-12, "{q:?}: {a} vs {b}");
            }
            assert!((q2.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(q2[3] >= 0.0);
        }
    }

    #[test]
    fn compose_and_row_major_round_trip() {
        let a = Transform::from_conf([0.1, 0.2, 0.3], [0.1, 0.7, 0.2, 0.6]);
        let b = Transform::from_row_major(&a.to_row_major());
        assert_eq!(a, b);
        let p = [0.3, -0.2, 0.9];
        let ab = a.compose(&b);
        let q = ab.apply_point(p);
        assert!(close(q, a.apply_point(a.apply_point(p))));
    }

    #[test]
    fn rejects_singular_and_non_affine_warns_on_scale() {
        let mut s = Transform::identity();
        s.m[2][2] = 0.0;
        assert!(s.check_rigid().unwrap_err().contains("singular"));
        let mut p = Transform::identity();
        p.m[3][0] = 0.5;
        assert!(p.check_rigid().unwrap_err().contains("last row"));
        let mut n = Transform::identity();
        n.m[0][1] = f64::NAN;
        assert!(n.check_rigid().unwrap_err().contains("NaN"));
        let mut k = Transform::identity();
        k.m[0][0] = 2.0;
        k.m[1][1] = 2.0;
        k.m[2][2] = 2.0;
        match k.check_rigid() {
            Ok(RigidCheck::NotRigid(msg)) => assert!(msg.contains("2.000000"), "{msg}"),
            other => panic!("{other:?}"),
        }
    }
}

#[cfg(test)]
mod conf_tests {
    use super::*;

    #[test]
    fn conf_pose_round_trips() {
        for q in [
            [0.0, 0.0, 0.0, 1.0],
            [0.1, -0.3, 0.2, 0.9],
            [0.7, 0.7, 0.1, 0.01],
            [0.0, 0.0, 1.0, 0.0],
            [-0.2, 0.9, -0.3, 0.1],
        ] {
            let t = Transform::from_conf([1.0, -2.0, 0.5], q);
            let (tt, qq) = t.to_conf();
            let back = Transform::from_conf(tt, qq);
            for i in 0..3 {
                for j in 0..4 {
                    assert!((back.m[i][j] - t.m[i][j]).abs() < 1e-12, "{q:?}");
                }
            }
        }
    }
}
