//! The PLY `camera` element of the VCG library (MeshLab's PLY reader and writer): one row
//! holding a pinhole camera's pose and intrinsics.
//!
//! Layout, all `float` but the two `int` viewport sizes: `view_px view_py view_pz`
//! (centre of projection), `x_axisx ... z_axisz` (the rows of the world-to-camera
//! rotation: the camera's axes in the file's frame), `focal` (mm), `scalex scaley`
//! (pixel size, mm), `centerx centery` (principal point, pixels), `viewportx
//! viewporty` (image size, pixels), `k1 k2 k3 k4` (radial distortion). rangefuse reads
//! `view_p` as the scanner's position, which orients a range map's normals toward a
//! perspective scanner exactly.

/// One pinhole camera, in the frame of the PLY file's vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlyCamera {
    /// Centre of projection.
    pub position: [f64; 3],
    /// The camera's x, y and z axes (unit rows).
    pub axes: [[f64; 3]; 3],
    /// Focal length, mm.
    pub focal_mm: f64,
    /// Pixel width and height, mm.
    pub pixel_mm: [f64; 2],
    /// Principal point, pixels.
    pub center: [f64; 2],
    /// Image width and height, pixels.
    pub viewport: [u32; 2],
}

/// Property names of the element, in order.
pub const CAMERA_PROPERTIES: [&str; 23] = [
    "view_px",
    "view_py",
    "view_pz",
    "x_axisx",
    "x_axisy",
    "x_axisz",
    "y_axisx",
    "y_axisy",
    "y_axisz",
    "z_axisx",
    "z_axisy",
    "z_axisz",
    "focal",
    "scalex",
    "scaley",
    "centerx",
    "centery",
    "viewportx",
    "viewporty",
    "k1",
    "k2",
    "k3",
    "k4",
];

impl PlyCamera {
    /// A camera at the origin with the frame's axes, `focal_px` pixels of focal length,
    /// principal point `center` and `viewport` pixels (pixels of 0.01 mm).
    pub fn at_origin(focal_px: f64, center: [f64; 2], viewport: [u32; 2]) -> Self {
        PlyCamera {
            position: [0.0; 3],
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            focal_mm: 0.01 * focal_px,
            pixel_mm: [0.01, 0.01],
            center,
            viewport,
        }
    }

    /// The 23 values in [`CAMERA_PROPERTIES`] order (distortion 0).
    pub fn values(&self) -> [f64; 23] {
        let a = &self.axes;
        [
            self.position[0],
            self.position[1],
            self.position[2],
            a[0][0],
            a[0][1],
            a[0][2],
            a[1][0],
            a[1][1],
            a[1][2],
            a[2][0],
            a[2][1],
            a[2][2],
            self.focal_mm,
            self.pixel_mm[0],
            self.pixel_mm[1],
            self.center[0],
            self.center[1],
            self.viewport[0] as f64,
            self.viewport[1] as f64,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    }

    /// The property's PLY type: `int` for the viewport, else `float`.
    pub fn property_type(name: &str) -> &'static str {
        if name.starts_with("viewport") {
            "int"
        } else {
            "float"
        }
    }
}
