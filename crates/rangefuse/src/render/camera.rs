//! Views and the orthographic camera that frames an object in them.
//!
//! Orthographic, because the pictures are for judging shape and attribute fields:
//! lengths read the same everywhere in the image. A view is a direction from the
//! object to the camera; named views are relative to an up axis (default +y, the
//! Stanford scans' frame) and a front direction perpendicular to it.

use super::error::RenderError;
use crate::linalg::{cross, dot, normalize};
use crate::scan::Aabb;

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// From the front (azimuth 0, elevation 0).
    Front,
    /// From behind (azimuth 180).
    Back,
    /// From the object's left (azimuth -90).
    Left,
    /// From the object's right (azimuth 90), also called `side`.
    Right,
    /// From above (elevation 90); the front is at the bottom of the picture.
    Top,
    /// From below (elevation -90).
    Bottom,
    /// Azimuth about the up axis from the front towards the right, and elevation above
    /// the horizontal, degrees.
    Angles {
        /// Degrees from the front towards the right.
        azimuth: f64,
        /// Degrees above the horizontal.
        elevation: f64,
    },
    /// From this world direction (object to camera; need not be unit length), for
    /// example the mean normal of a range map, which faces its scanner.
    Direction([f64; 3]),
}

impl View {
    /// Parses `front`, `back`, `left`, `right` / `side`, `top`, `bottom` or
    /// `azimuth,elevation` (degrees).
    pub fn parse(s: &str) -> Result<View, RenderError> {
        let t = s.trim().to_ascii_lowercase();
        Ok(match t.as_str() {
            "front" => View::Front,
            "back" => View::Back,
            "left" => View::Left,
            "right" | "side" => View::Right,
            "top" => View::Top,
            "bottom" => View::Bottom,
            _ => {
                let parts: Vec<&str> = t.split(',').map(str::trim).collect();
                let nums: Vec<f64> = parts.iter().filter_map(|p| p.parse().ok()).collect();
                if parts.len() != 2 || nums.len() != 2 || nums.iter().any(|v| !v.is_finite()) {
                    return Err(RenderError::View(s.to_string()));
                }
                View::Angles {
                    azimuth: nums[0],
                    elevation: nums[1],
                }
            }
        })
    }

    /// A short name for labels: `front`, `side`, `az 45 el 30`, ...
    pub fn label(&self) -> String {
        match self {
            View::Front => "front".into(),
            View::Back => "back".into(),
            View::Left => "left".into(),
            View::Right => "side".into(),
            View::Top => "top".into(),
            View::Bottom => "bottom".into(),
            View::Angles { azimuth, elevation } => format!("az {azimuth:.0} el {elevation:.0}"),
            View::Direction(_) => "scanner".into(),
        }
    }

    /// The views of a grid of `n` pictures: 1 is `first`; 2 to 4 are front, side, top and
    /// a three-quarter view from azimuth 45 and elevation 30; more are `n` azimuths
    /// evenly around the object at elevation 20.
    pub fn grid(n: usize, first: View) -> Vec<View> {
        let three_quarter = View::Angles {
            azimuth: 45.0,
            elevation: 30.0,
        };
        match n {
            0 | 1 => vec![first],
            2..=4 => [View::Front, View::Right, View::Top, three_quarter][..n].to_vec(),
            _ => (0..n)
                .map(|i| View::Angles {
                    azimuth: 360.0 * i as f64 / n as f64,
                    elevation: 20.0,
                })
                .collect(),
        }
    }
}

/// An up axis and the front direction perpendicular to it, both unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientation {
    /// World up (appears as up in front and side views).
    pub up: [f64; 3],
    /// World direction from the object to a camera in front of it.
    pub front: [f64; 3],
}

impl Orientation {
    /// The orientation with up `up` (any non-zero vector) and front the world axis
    /// closest to perpendicular to it among +z, -y, +x (so +y up looks from +z, and +z
    /// up looks from -y, as CAD programs do).
    pub fn with_up(up: [f64; 3]) -> Result<Orientation, RenderError> {
        let n = dot(up, up).sqrt();
        if !(n.is_finite() && n > 0.0) {
            return Err(RenderError::Param {
                name: "up",
                value: format!("{up:?}"),
                expected: "must be a non-zero finite vector",
            });
        }
        let u = up.map(|c| c / n);
        let candidates = [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]];
        let mut best = candidates[0];
        for c in candidates {
            if dot(c, u).abs() < dot(best, u).abs() - 1e-9 {
                best = c;
            }
        }
        let d = dot(best, u);
        let f = normalize([best[0] - d * u[0], best[1] - d * u[1], best[2] - d * u[2]]);
        Ok(Orientation { up: u, front: f })
    }
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation {
            up: [0.0, 1.0, 0.0],
            front: [0.0, 0.0, 1.0],
        }
    }
}

/// An orthographic camera over a `width x height` pixel viewport. A world point `p`
/// lands at column `w/2 + scale * (p - center).right`, row `h/2 - scale * (p -
/// center).up`, with depth `(p - center).forward` (smaller is nearer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Screen right, world unit vector.
    pub right: [f64; 3],
    /// Screen up, world unit vector.
    pub up: [f64; 3],
    /// Viewing direction (from the camera into the scene), world unit vector.
    pub forward: [f64; 3],
    /// World point at the centre of the viewport.
    pub center: [f64; 3],
    /// Pixels per world unit.
    pub scale: f64,
    /// Viewport width, pixels.
    pub width: usize,
    /// Viewport height, pixels.
    pub height: usize,
}

impl Camera {
    /// The camera looking at `bounds` from `view`, scaled so that the projection of the
    /// box's eight corners fills the viewport but for a `margin` (fraction of each side).
    pub fn fit(
        view: View,
        orientation: &Orientation,
        bounds: &Aabb,
        width: usize,
        height: usize,
        margin: f64,
    ) -> Camera {
        let (right, up, forward) = basis(view, orientation);
        let corners = (0..8).map(|k| {
            [
                if k & 1 == 0 {
                    bounds.min[0]
                } else {
                    bounds.max[0]
                },
                if k & 2 == 0 {
                    bounds.min[1]
                } else {
                    bounds.max[1]
                },
                if k & 4 == 0 {
                    bounds.min[2]
                } else {
                    bounds.max[2]
                },
            ]
        });
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for c in corners {
            let s = [dot(c, right), dot(c, up)];
            for a in 0..2 {
                lo[a] = lo[a].min(s[a]);
                hi[a] = hi[a].max(s[a]);
            }
        }
        let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let c = bounds.center();
        let along = dot(c, forward);
        let center = [0, 1, 2].map(|a| mid[0] * right[a] + mid[1] * up[a] + along * forward[a]);
        let ext = [(hi[0] - lo[0]).max(1e-300), (hi[1] - lo[1]).max(1e-300)];
        let m = (1.0 - 2.0 * margin.clamp(0.0, 0.45)).max(0.1);
        let scale = (width as f64 * m / ext[0]).min(height as f64 * m / ext[1]);
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            1.0
        };
        Camera {
            right,
            up,
            forward,
            center,
            scale,
            width,
            height,
        }
    }

    /// Column, row (pixel units, pixel centres at half-integers) and depth of `p`.
    #[inline]
    pub fn project(&self, p: [f64; 3]) -> [f32; 3] {
        let d = [
            p[0] - self.center[0],
            p[1] - self.center[1],
            p[2] - self.center[2],
        ];
        [
            (self.width as f64 / 2.0 + self.scale * dot(d, self.right)) as f32,
            (self.height as f64 / 2.0 - self.scale * dot(d, self.up)) as f32,
            dot(d, self.forward) as f32,
        ]
    }

    /// The same camera over a viewport `factor` times larger each way (supersampling).
    pub fn scaled(&self, factor: usize) -> Camera {
        Camera {
            scale: self.scale * factor as f64,
            width: self.width * factor,
            height: self.height * factor,
            ..*self
        }
    }
}

/// Screen right, screen up and forward for `view`.
fn basis(view: View, o: &Orientation) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let u = o.up;
    let f = o.front;
    let r = cross(u, f);
    let dir = |az: f64, el: f64| {
        let (az, el) = (az.to_radians(), el.to_radians());
        [0, 1, 2].map(|a| el.cos() * (az.cos() * f[a] + az.sin() * r[a]) + el.sin() * u[a])
    };
    let to_camera = match view {
        View::Front => f,
        View::Back => f.map(|c| -c),
        View::Left => r.map(|c| -c),
        View::Right => r,
        View::Top => u,
        View::Bottom => u.map(|c| -c),
        View::Angles { azimuth, elevation } => dir(azimuth, elevation),
        View::Direction(d) => {
            let n = dot(d, d).sqrt();
            if n.is_finite() && n > 0.0 {
                d.map(|c| c / n)
            } else {
                f
            }
        }
    };
    // Screen up follows the world up, except looking along it (top and bottom views),
    // where the front direction points down (top) or up (bottom) the picture.
    let hint = if dot(to_camera, u).abs() > 0.999 {
        if dot(to_camera, u) > 0.0 {
            f.map(|c| -c)
        } else {
            f
        }
    } else {
        u
    };
    let right = normalize(cross(hint, to_camera));
    let up = cross(to_camera, right);
    (right, up, to_camera.map(|c| -c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: [-1.0; 3],
            max: [1.0; 3],
        }
    }

    #[test]
    fn named_views_look_along_the_axes() {
        let o = Orientation::default();
        let c = Camera::fit(View::Front, &o, &unit_box(), 100, 100, 0.0);
        assert_eq!(c.forward, [0.0, 0.0, -1.0]);
        assert_eq!(c.right, [1.0, 0.0, 0.0]);
        assert!((c.scale - 50.0).abs() < 1e-9);
        let p = c.project([1.0, 1.0, 0.5]);
        assert!((p[0] - 100.0).abs() < 1e-4 && p[1].abs() < 1e-4);
        let near = c.project([0.0, 0.0, 1.0])[2];
        let far = c.project([0.0, 0.0, -1.0])[2];
        assert!(near < far);
        let s = Camera::fit(View::Right, &o, &unit_box(), 100, 100, 0.0);
        assert!((s.forward[0] + 1.0).abs() < 1e-12);
        let t = Camera::fit(View::Top, &o, &unit_box(), 100, 100, 0.0);
        assert!((t.forward[1] + 1.0).abs() < 1e-12);
        // The front (+z) is at the bottom of the top view.
        assert!(t.project([0.0, 0.0, 1.0])[1] > 50.0);
    }

    #[test]
    fn parse_views_and_orientations() {
        assert_eq!(View::parse("Side").unwrap(), View::Right);
        assert_eq!(
            View::parse("45, 30").unwrap(),
            View::Angles {
                azimuth: 45.0,
                elevation: 30.0
            }
        );
        assert!(View::parse("diagonal").is_err());
        assert!(View::parse("1,2,3").is_err());
        let z = Orientation::with_up([0.0, 0.0, 2.0]).unwrap();
        assert_eq!(z.front, [0.0, -1.0, 0.0]);
        assert!(Orientation::with_up([0.0; 3]).is_err());
        assert_eq!(View::grid(4, View::Front).len(), 4);
        assert_eq!(View::grid(1, View::Top), vec![View::Top]);
        assert_eq!(View::grid(6, View::Front).len(), 6);
    }
}
