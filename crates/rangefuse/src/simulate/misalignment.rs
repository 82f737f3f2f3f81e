//! The registration error injected into each view's pose: a small rotation about the
//! centroid of the view's samples and a translation.

use crate::linalg::rotation_about_axis;
use crate::random::Stream;
use crate::scan::Transform;

/// A rigid motion `p -> R (p - c) + c + t` in the world frame (the input mesh's):
/// rotation `R` by `angle` degrees about `axis` through the point `c`, then the
/// translation `t`. A view's registered pose is this motion composed after its true
/// pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Misalignment {
    /// Unit rotation axis.
    pub axis: [f64; 3],
    /// Rotation angle, degrees (right-handed about `axis`).
    pub angle: f64,
    /// Centre of the rotation: the centroid of the view's samples, world units.
    pub center: [f64; 3],
    /// Translation, world units.
    pub translation: [f64; 3],
}

impl Misalignment {
    /// No motion (about `center`).
    pub fn none(center: [f64; 3]) -> Self {
        Misalignment {
            axis: [0.0, 0.0, 1.0],
            angle: 0.0,
            center,
            translation: [0.0; 3],
        }
    }

    /// Draws a misalignment from `stream`: an axis uniform on the sphere, an angle
    /// normal with standard deviation `rotation` degrees, a translation with normal
    /// components of standard deviation `translation` world units.
    pub fn draw(stream: &Stream, center: [f64; 3], rotation: f64, translation: f64) -> Self {
        Misalignment {
            axis: stream.direction(0),
            angle: rotation * stream.normal(1),
            center,
            translation: [2, 3, 4].map(|n| translation * stream.normal(n)),
        }
    }

    /// The motion as a transform (`p_moved = M p`).
    pub fn transform(&self) -> Transform {
        let r = rotation_about_axis(self.axis, self.angle.to_radians());
        let c = self.center;
        // R (p - c) + c + t = R p + (c + t - R c).
        let rc = [0, 1, 2].map(|i| (0..3).map(|j| r[i][j] * c[j]).sum::<f64>());
        let t = [0, 1, 2].map(|i| c[i] + self.translation[i] - rc[i]);
        Transform::from_rotation_translation(r, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::RigidCheck;

    #[test]
    fn fixes_its_centre_and_draws_reproducibly() {
        let s = Stream::new(1, &[2]);
        let m = Misalignment::draw(&s, [1.0, 2.0, 3.0], 5.0, 0.0);
        assert_eq!(m, Misalignment::draw(&s, [1.0, 2.0, 3.0], 5.0, 0.0));
        let t = m.transform();
        assert_eq!(t.check_rigid(), Ok(RigidCheck::Rigid));
        let c = t.apply_point([1.0, 2.0, 3.0]);
        assert!((0..3).all(|k| (c[k] - [1.0, 2.0, 3.0][k]).abs() < 1e-12));
        // A point on the axis stays; a point 1 away from it moves by 2 sin(angle / 2).
        let on = t.apply_point([0, 1, 2].map(|k| m.center[k] + 0.7 * m.axis[k]));
        assert!((0..3).all(|k| (on[k] - m.center[k] - 0.7 * m.axis[k]).abs() < 1e-12));
        let q = Misalignment {
            axis: [0.0, 0.0, 1.0],
            angle: 90.0,
            center: [0.0; 3],
            translation: [1.0, 0.0, 0.0],
        }
        .transform()
        .apply_point([1.0, 0.0, 0.0]);
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 1.0).abs() < 1e-12);
        assert!(
            Misalignment::none([0.0; 3])
                .transform()
                .apply_point([3.0, 4.0, 5.0])
                == [3.0, 4.0, 5.0]
        );
    }
}
