//! The pinhole camera of the virtual scanner: intrinsics, pose, pixel rays.
//!
//! The scan frame is the camera frame: centre of projection at the origin, `x` to the
//! right of the image, `y` up, looking down `-z` (so `+z` points from the samples toward
//! the scanner, the convention of the Stanford scans that [`crate::io::load()`] assumes
//! for range grids). Row 0 of the grid is the top of the image.

use crate::linalg::{cross, dot, unit};
use crate::scan::Transform;

/// A perspective pinhole range camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Columns of the range grid.
    pub width: usize,
    /// Rows of the range grid.
    pub height: usize,
    /// Focal length in pixels (square pixels).
    pub focal: f64,
    /// Principal point, pixels from the left edge.
    pub cx: f64,
    /// Principal point, pixels from the top edge.
    pub cy: f64,
    /// Camera-to-world pose: `p_world = pose * p_camera` (rigid).
    pub pose: Transform,
}

impl Camera {
    /// A `width x height` camera at `position` looking at `target` with `up` (world
    /// units) toward the top of the image, horizontal field of view `fov` degrees. When
    /// `up` is parallel to the view direction another axis is used.
    pub fn look_at(
        position: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        width: usize,
        height: usize,
        fov: f64,
    ) -> Camera {
        let back = unit([0, 1, 2].map(|k| position[k] - target[k])).unwrap_or([0.0, 0.0, 1.0]);
        let pick_up = |u: [f64; 3]| {
            let x = cross(u, back);
            unit(x)
                .filter(|_| dot(x, x) > 1e-12 * dot(u, u))
                .map(|x| (x, cross(back, x)))
        };
        let (x, y) = pick_up(up)
            .or_else(|| pick_up([0.0, 0.0, 1.0]))
            .or_else(|| pick_up([1.0, 0.0, 0.0]))
            .unwrap_or(([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
        // Columns of the rotation are the camera axes in the world.
        let r = [
            [x[0], y[0], back[0]],
            [x[1], y[1], back[1]],
            [x[2], y[2], back[2]],
        ];
        let focal = 0.5 * width as f64 / (0.5 * fov.to_radians()).tan();
        Camera {
            width,
            height,
            focal,
            cx: 0.5 * width as f64,
            cy: 0.5 * height as f64,
            pose: Transform::from_rotation_translation(r, position),
        }
    }

    /// The same camera with `width x height` pixels and the same field of view.
    pub fn resized(&self, width: usize, height: usize) -> Camera {
        let s = width as f64 / self.width as f64;
        Camera {
            width,
            height,
            focal: self.focal * s,
            cx: 0.5 * width as f64,
            cy: 0.5 * height as f64,
            pose: self.pose,
        }
    }

    /// Unit direction of the ray through the centre of pixel (`col`, `row`), camera
    /// frame.
    #[inline]
    pub fn ray(&self, col: usize, row: usize) -> [f64; 3] {
        let d = [
            (col as f64 + 0.5 - self.cx) / self.focal,
            (self.cy - row as f64 - 0.5) / self.focal,
            -1.0,
        ];
        let l = dot(d, d).sqrt();
        d.map(|v| v / l)
    }

    /// Centre of projection, world frame.
    pub fn position(&self) -> [f64; 3] {
        self.pose.translation()
    }

    /// Horizontal and vertical half fields of view, radians.
    pub fn half_fov(&self) -> (f64, f64) {
        (
            (0.5 * self.width as f64 / self.focal).atan(),
            (0.5 * self.height as f64 / self.focal).atan(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::RigidCheck;

    #[test]
    fn look_at_centre_ray_hits_the_target_and_up_is_up() {
        let c = Camera::look_at(
            [3.0, 1.0, 2.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            640,
            480,
            40.0,
        );
        assert_eq!(c.pose.check_rigid(), Ok(RigidCheck::Rigid));
        assert!(c.pose.det3() > 0.0);
        // The optical axis (-z) points at the target.
        let axis = c.pose.apply_vector([0.0, 0.0, -1.0]);
        let want = unit([-3.0, 0.0, -2.0]).unwrap();
        assert!((0..3).all(|k| (axis[k] - want[k]).abs() < 1e-12));
        // The image's up is the world's up (here perpendicular to the axis).
        let y = c.pose.apply_vector([0.0, 1.0, 0.0]);
        assert!((y[1] - 1.0).abs() < 1e-12);
        // Corner rays span the field of view; row 0 is the top.
        let (h, v) = c.half_fov();
        assert!((h.to_degrees() - 20.0).abs() < 1e-9);
        assert!((v.tan() - 0.75 * h.tan()).abs() < 1e-12);
        let top = c.ray(320, 0);
        assert!(top[1] > 0.0);
        let left = c.ray(0, 240);
        assert!(left[0] < 0.0 && (left[0] / left[2] - (319.5 / c.focal)).abs() < 1e-12);
        // Looking straight down the up axis still gives a rigid pose.
        let d = Camera::look_at([0.0, 5.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0], 4, 4, 30.0);
        assert_eq!(d.pose.check_rigid(), Ok(RigidCheck::Rigid));
        let r = c.resized(320, 240);
        assert_eq!(r.half_fov(), c.half_fov());
    }
}
