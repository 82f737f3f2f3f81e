//! Parameters of the virtual range scanner, with their defaults and checks.

use crate::linalg::unit;
use crate::params::ParamError;

/// One viewpoint given explicitly (world units, the input mesh's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewSpec {
    /// Centre of projection.
    pub position: [f64; 3],
    /// Point the optical axis goes through; `None`: the centre of the mesh's bounding
    /// box.
    pub target: Option<[f64; 3]>,
    /// Up direction of the image; `None`: [`SimulateParams::up`].
    pub up: Option<[f64; 3]>,
}

/// Where the scanner stands.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// [`SimulateParams::views`] viewpoints spread evenly over a sphere around the mesh
    /// (a Fibonacci lattice, poles on the up axis), all looking at its centre.
    Sphere,
    /// A turntable: `views - top` viewpoints evenly around the up axis at `elevation`
    /// degrees above the horizontal, and `top` more at `top_elevation` degrees, between
    /// them in azimuth; all looking at the mesh's centre.
    Turntable {
        /// Elevation of the ring, degrees (-90 to 90).
        elevation: f64,
        /// Number of views taken from above (at most `views`).
        top: usize,
        /// Elevation of the top views, degrees.
        top_elevation: f64,
    },
    /// The viewpoints listed (for example read by
    /// [`read_viewpoints`](super::read_viewpoints)); [`SimulateParams::views`] is
    /// ignored.
    Given(Vec<ViewSpec>),
}

impl Layout {
    /// The turntable of `views` views with the default elevations
    /// ([`DEFAULT_ELEVATION`], [`DEFAULT_TOP_ELEVATION`]) and [`DEFAULT_TOP`] views from
    /// above (fewer when there are fewer views).
    pub fn turntable(views: usize) -> Layout {
        Layout::Turntable {
            elevation: DEFAULT_ELEVATION,
            top: DEFAULT_TOP.min(views.saturating_sub(1)),
            top_elevation: DEFAULT_TOP_ELEVATION,
        }
    }
}

/// Default elevation of a turntable's ring, degrees.
pub const DEFAULT_ELEVATION: f64 = 15.0;
/// Default number of a turntable's views from above.
pub const DEFAULT_TOP: usize = 2;
/// Default elevation of a turntable's views from above, degrees.
pub const DEFAULT_TOP_ELEVATION: f64 = 60.0;

/// Parameters of [`simulate`](super::simulate). Lengths are world units (those of the
/// input mesh); where a length defaults to `None` it is then a fraction of the diagonal
/// `D` of the mesh's bounding box, resolved and recorded in the output's JSON.
///
/// The noise model: the range measured along a pixel's ray is the true distance `t` plus
/// a normal deviate of standard deviation
/// `sigma = noise * (t / d)^noise_distance_power * (1 + noise_grazing * (theta / (pi/2 - theta))^2)`,
/// where `d` is the view's distance to its target and `theta` the angle between the ray
/// and the surface normal; the grazing term is the one Nguyen, Izadi and Lovell fitted
/// to a structured-light sensor ("Modeling Kinect sensor noise for improved 3D
/// reconstruction and tracking", 3DIMPVT 2012, eq. 2), and a power of 2 is the
/// triangulation law (Khoshelham and Elberink, Sensors 2012).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateParams {
    /// Number of views of the [`Layout::Sphere`] and [`Layout::Turntable`] layouts.
    /// Default 10.
    pub views: usize,
    /// Viewpoints. Default [`Layout::Sphere`].
    pub layout: Layout,
    /// Up direction of the images and axis of the turntable (need not be unit).
    /// Default `+y` (the Stanford models' up).
    pub up: [f64; 3],
    /// Columns of the range grid. Default 640.
    pub width: usize,
    /// Rows of the range grid. Default 480.
    pub height: usize,
    /// Horizontal field of view, degrees (square pixels, principal point at the image
    /// centre). Default 40.
    pub fov: f64,
    /// Distance from each generated viewpoint to the mesh's centre; `None` (default):
    /// the distance at which the bounding sphere of the mesh's box just fits the
    /// narrower field of view.
    pub distance: Option<f64>,
    /// Standard deviation of the range noise at the view's target distance, facing the
    /// scanner; `None` (default): `1e-4 D`. 0 gives exact samples.
    pub noise: Option<f64>,
    /// Exponent of the noise's growth with the range (see above). Default 0 (constant).
    pub noise_distance_power: f64,
    /// Gain of the noise's growth at grazing angles (see above). Default 0 (none).
    pub noise_grazing: f64,
    /// Samples whose ray meets the surface at more than this angle from its normal,
    /// degrees, are dropped, as a triangulation scanner loses them. Default 75.
    pub max_angle: f64,
    /// Depth discontinuity threshold: neighbouring pixels whose ranges differ by more
    /// than this many pixel footprints (`t / focal`) are both dropped, with the pixels
    /// within `discontinuity_width` of them (the missing data of shadowed and mixed
    /// pixels along silhouettes). Default 8 (a slope of 83 degrees); 0 turns it off.
    pub discontinuity: f64,
    /// Pixels masked on each side of a discontinuity. Default 1.
    pub discontinuity_width: usize,
    /// Misalignment: each view's registered pose is rotated about the centroid of its
    /// samples by an angle drawn from a normal distribution with this standard
    /// deviation, degrees, about a uniformly random axis. Default 0.02.
    pub rotation: f64,
    /// Misalignment: each view's registered pose is moved by a vector whose components
    /// are normal with this standard deviation; `None` (default): `1e-4 D`.
    pub translation: Option<f64>,
    /// The first view keeps its true pose (the anchor of a registration). Default true.
    pub anchor_first: bool,
    /// Per-view resolution: each view's width and height are scaled by a factor drawn
    /// uniformly from `[1 - s, 1 + s]` (same field of view). Default 0.
    pub resolution_spread: f64,
    /// Per-view noise: each view's noise (`noise`, at its target distance) is
    /// multiplied by `F^(u - 1/2)` with `u` drawn uniformly from `[0, 1)` per view, so
    /// that the views' noises lie between `noise / sqrt(F)` and `noise sqrt(F)` and
    /// differ by up to the factor `F`. Default 1 (every view the same).
    pub noise_spread: f64,
    /// Fraction of the samples replaced by outliers (0 to 1). Default 0.
    pub outliers: f64,
    /// Outliers lie on their pixel's ray, uniformly within this distance of the
    /// surface; `None` (default): `0.02 D`.
    pub outlier_range: Option<f64>,
    /// Scale applied to the mesh (about the origin) before scanning; `truth.ply` is
    /// the scaled mesh. Default 1.
    pub scale: f64,
    /// Seed of every random draw (noise, misalignment, resolutions, outliers).
    /// Default 0.
    pub seed: u64,
}

impl Default for SimulateParams {
    fn default() -> Self {
        SimulateParams {
            views: 10,
            layout: Layout::Sphere,
            up: [0.0, 1.0, 0.0],
            width: 640,
            height: 480,
            fov: 40.0,
            distance: None,
            noise: None,
            noise_distance_power: 0.0,
            noise_grazing: 0.0,
            max_angle: 75.0,
            discontinuity: 8.0,
            discontinuity_width: 1,
            rotation: 0.02,
            translation: None,
            anchor_first: true,
            resolution_spread: 0.0,
            noise_spread: 1.0,
            outliers: 0.0,
            outlier_range: None,
            scale: 1.0,
            seed: 0,
        }
    }
}

/// Default noise, as a fraction of the bounding box diagonal.
pub const DEFAULT_NOISE: f64 = 1e-4;
/// Default misalignment translation, as a fraction of the diagonal.
pub const DEFAULT_TRANSLATION: f64 = 1e-4;
/// Default outlier range, as a fraction of the diagonal.
pub const DEFAULT_OUTLIER_RANGE: f64 = 0.02;
/// Most views accepted.
pub const MAX_VIEWS: usize = 10_000;
/// Largest width or height of a range grid.
pub const MAX_SIDE: usize = 16_384;
/// Most pixels in one range grid (its buffers take about 40 bytes per pixel).
pub const MAX_PIXELS: usize = 1 << 26;

impl SimulateParams {
    /// Checks every parameter before any work is done.
    ///
    /// # Errors
    /// [`ParamError`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = ParamError::reject;
        let views = match &self.layout {
            Layout::Given(v) => v.len(),
            _ => self.views,
        };
        if views == 0 || views > MAX_VIEWS {
            return bad("views", views.to_string(), "must be between 1 and 10000");
        }
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !(2..=MAX_SIDE).contains(&v) {
                return bad(name, v.to_string(), "must be between 2 and 16384");
            }
        }
        // The largest view after the resolution spread, and its per-pixel buffers.
        let pixels = (self.width as f64 * (1.0 + self.resolution_spread.clamp(0.0, 1.0)))
            * (self.height as f64 * (1.0 + self.resolution_spread.clamp(0.0, 1.0)));
        if pixels > MAX_PIXELS as f64 {
            return bad(
                "width",
                format!("{} (height {})", self.width, self.height),
                "width x height (times the resolution spread) must be at most 67108864 pixels",
            );
        }
        if !(self.fov > 0.0 && self.fov < 170.0) {
            return bad(
                "fov",
                self.fov.to_string(),
                "must be between 0 and 170 degrees",
            );
        }
        let positive = [("distance", self.distance), ("scale", Some(self.scale))];
        for (name, v) in positive {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return bad(name, v.to_string(), "must be a finite number > 0");
                }
            }
        }
        let nonneg = [
            ("noise", self.noise),
            ("noise_distance_power", Some(self.noise_distance_power)),
            ("noise_grazing", Some(self.noise_grazing)),
            ("discontinuity", Some(self.discontinuity)),
            ("rotation", Some(self.rotation)),
            ("translation", self.translation),
            ("outlier_range", self.outlier_range),
        ];
        for (name, v) in nonneg {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(name, v.to_string(), "must be a finite number >= 0");
                }
            }
        }
        if !(self.max_angle > 0.0 && self.max_angle <= 90.0) {
            return bad(
                "max_angle",
                self.max_angle.to_string(),
                "must be between 0 (excluded) and 90 degrees",
            );
        }
        if self.discontinuity_width > 64 {
            return bad(
                "discontinuity_width",
                self.discontinuity_width.to_string(),
                "must be between 0 and 64 pixels",
            );
        }
        if !(self.noise_spread.is_finite() && (1.0..=1e6).contains(&self.noise_spread)) {
            return bad(
                "noise_spread",
                self.noise_spread.to_string(),
                "must be between 1 and 1e6 (a factor)",
            );
        }
        if !(0.0..1.0).contains(&self.resolution_spread) {
            return bad(
                "resolution_spread",
                self.resolution_spread.to_string(),
                "must be >= 0 and < 1",
            );
        }
        if !(0.0..=1.0).contains(&self.outliers) {
            return bad(
                "outliers",
                self.outliers.to_string(),
                "must be between 0 and 1",
            );
        }
        if unit(self.up).is_none() {
            return bad(
                "up",
                format!("{:?}", self.up),
                "must be a finite, non-zero vector",
            );
        }
        match &self.layout {
            Layout::Sphere => {}
            Layout::Turntable {
                elevation,
                top,
                top_elevation,
            } => {
                for (name, e) in [("elevation", *elevation), ("top_elevation", *top_elevation)] {
                    if !(e.is_finite() && (-90.0..=90.0).contains(&e)) {
                        return bad(name, e.to_string(), "must be between -90 and 90 degrees");
                    }
                }
                if *top > self.views {
                    return bad(
                        "top",
                        top.to_string(),
                        "must be at most the number of views",
                    );
                }
            }
            Layout::Given(specs) => {
                for s in specs {
                    let finite = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
                    if !finite(&s.position)
                        || s.target.is_some_and(|t| !finite(&t))
                        || s.up.is_some_and(|u| unit(u).is_none())
                    {
                        return bad(
                            "viewpoints",
                            format!("{s:?}"),
                            "positions and targets must be finite, up vectors non-zero",
                        );
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_value_is_named() {
        SimulateParams::default().validate().unwrap();
        let cases: Vec<(SimulateParams, &str)> = vec![
            (
                SimulateParams {
                    views: 0,
                    ..Default::default()
                },
                "parameter views = 0",
            ),
            (
                SimulateParams {
                    width: 1,
                    ..Default::default()
                },
                "parameter width = 1",
            ),
            (
                SimulateParams {
                    fov: 180.0,
                    ..Default::default()
                },
                "parameter fov = 180",
            ),
            (
                SimulateParams {
                    distance: Some(-1.0),
                    ..Default::default()
                },
                "parameter distance = -1",
            ),
            (
                SimulateParams {
                    noise: Some(f64::NAN),
                    ..Default::default()
                },
                "parameter noise = NaN",
            ),
            (
                SimulateParams {
                    max_angle: 95.0,
                    ..Default::default()
                },
                "parameter max_angle = 95",
            ),
            (
                SimulateParams {
                    resolution_spread: 1.0,
                    ..Default::default()
                },
                "parameter resolution_spread = 1",
            ),
            (
                SimulateParams {
                    outliers: 1.5,
                    ..Default::default()
                },
                "parameter outliers = 1.5",
            ),
            (
                SimulateParams {
                    up: [0.0; 3],
                    ..Default::default()
                },
                "parameter up = [0.0, 0.0, 0.0]",
            ),
            (
                SimulateParams {
                    scale: 0.0,
                    ..Default::default()
                },
                "parameter scale = 0",
            ),
            (
                SimulateParams {
                    layout: Layout::Turntable {
                        elevation: 10.0,
                        top: 11,
                        top_elevation: 60.0,
                    },
                    ..Default::default()
                },
                "parameter top = 11",
            ),
            (
                SimulateParams {
                    layout: Layout::Given(vec![]),
                    ..Default::default()
                },
                "parameter views = 0",
            ),
            (
                SimulateParams {
                    noise_spread: 0.5,
                    ..Default::default()
                },
                "parameter noise_spread = 0.5",
            ),
        ];
        for (p, want) in cases {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
    }
}
