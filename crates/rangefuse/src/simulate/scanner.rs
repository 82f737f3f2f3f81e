//! The virtual range scanner: ray-casts a mesh from each viewpoint into an organised
//! range grid and applies the scanner's imperfections.
//!
//! Per view, in order: one ray through the centre of every pixel; samples whose ray
//! meets the surface at more than `max_angle` from its normal are dropped; pixels at
//! depth discontinuities are masked; the range along the ray gets normal noise; a
//! fraction of the samples become outliers on their ray. Samples are written in the
//! scan (camera) frame, and each view gets a registered pose: its true pose composed
//! with a drawn [`Misalignment`]. Every random draw is keyed by seed, view and pixel
//! ([`crate::random`]), so the result is identical for any thread count.

use thiserror::Error;

use super::bvh::RayBvh;
use super::camera::Camera;
use super::misalignment::Misalignment;
use super::params::{
    Layout, SimulateParams, ViewSpec, DEFAULT_NOISE, DEFAULT_OUTLIER_RANGE, DEFAULT_TRANSLATION,
};
use super::viewpoints::{sphere_viewpoints, turntable_viewpoints};
use crate::linalg::{dot, unit};
use crate::metrics::{MetricsError, Surface};
use crate::parallel;
use crate::params::ParamError;
use crate::progress::Progress;
use crate::random::Stream;
use crate::scan::{Grid, Transform};

/// Why a simulation could not run. The message is one line saying what to change.
#[derive(Debug, Error)]
pub enum SimulateError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The mesh is malformed (a face index out of range, a NaN vertex).
    #[error("mesh: {0}")]
    Mesh(#[from] MetricsError),
    /// The mesh has no triangle with area, so there is nothing to scan.
    #[error("mesh has no triangles with area: nothing to scan")]
    EmptyMesh,
    /// A view sees nothing of the mesh (every ray misses or every sample is dropped).
    /// Move the viewpoint, widen the field of view, or relax `max_angle`.
    #[error("view {view} at {position:?} sees no part of the mesh (every ray misses or every sample is dropped)")]
    EmptyView {
        /// Index of the view.
        view: usize,
        /// Its centre of projection, world units.
        position: [f64; 3],
    },
}

/// What happened to the pixels of one view.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ScanStats {
    /// Pixels, one ray each.
    pub rays: usize,
    /// Rays that hit the mesh.
    pub hits: usize,
    /// Hits dropped for a grazing angle beyond `max_angle`.
    pub dropped_grazing: usize,
    /// Remaining hits masked at depth discontinuities.
    pub masked_discontinuity: usize,
    /// Samples replaced by outliers.
    pub outliers: usize,
    /// Samples kept: `hits - dropped_grazing - masked_discontinuity`.
    pub samples: usize,
}

/// One simulated range map.
#[derive(Debug, Clone)]
pub struct SimulatedScan {
    /// Name (the file stem of its PLY): `scan_000`, `scan_001`, ...
    pub name: String,
    /// The camera; `camera.pose` is the true scan-to-world pose.
    pub camera: Camera,
    /// Point the camera looks at, world units.
    pub target: [f64; 3],
    /// Up direction asked for, world frame (unit).
    pub up: [f64; 3],
    /// The registration error injected.
    pub misalignment: Misalignment,
    /// The pose a registration would give: `misalignment * camera.pose`.
    pub registered_pose: Transform,
    /// Noise standard deviation at the target distance facing the scanner, world units.
    pub noise_sigma: f64,
    /// `#P by 3` samples in the scan (camera) frame, in grid order (row-major).
    pub points: Vec<[f32; 3]>,
    /// `#P` flags: sample `i` is an outlier.
    pub is_outlier: Vec<bool>,
    /// The `camera.width x camera.height` range grid over `points`.
    pub grid: Grid,
    /// Pixel counts.
    pub stats: ScanStats,
}

/// A simulated scanning campaign.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The parameters with every default resolved (lengths in world units, `views` the
    /// number of views made; each scan holds its viewpoint).
    pub params: SimulateParams,
    /// The views, in order.
    pub scans: Vec<SimulatedScan>,
    /// Bounding box of the (scaled) mesh, world units: `[min, max]`.
    pub bounds: [[f64; 3]; 2],
    /// Diagonal of that box.
    pub diagonal: f64,
}

/// A mesh prepared for scanning (its ray-casting hierarchy), reused across views and
/// campaigns.
#[derive(Debug, Clone)]
pub struct Scanner {
    bvh: RayBvh,
    bounds: [[f64; 3]; 2],
}

impl Scanner {
    /// Prepares `mesh` (world units).
    ///
    /// # Errors
    /// [`SimulateError::Mesh`] for a malformed mesh, [`SimulateError::EmptyMesh`] when
    /// it has no face.
    pub fn new<S: Surface + ?Sized>(mesh: &S) -> Result<Self, SimulateError> {
        let bvh = RayBvh::new(mesh)?;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for f in mesh.faces() {
            for &i in f {
                let p = mesh.vertex(i as usize);
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if bvh.num_faces() == 0 || (0..3).all(|k| hi[k] <= lo[k]) {
            return Err(SimulateError::EmptyMesh);
        }
        Ok(Scanner {
            bvh,
            bounds: [lo, hi],
        })
    }

    /// Bounding box of the mesh's faces: `[min, max]`.
    pub fn bounds(&self) -> [[f64; 3]; 2] {
        self.bounds
    }

    /// Centre of the bounding box.
    pub fn center(&self) -> [f64; 3] {
        [0, 1, 2].map(|k| 0.5 * (self.bounds[0][k] + self.bounds[1][k]))
    }

    /// Diagonal of the bounding box.
    pub fn diagonal(&self) -> f64 {
        (0..3)
            .map(|k| (self.bounds[1][k] - self.bounds[0][k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Runs the campaign `params` describes (validated first).
    ///
    /// # Errors
    /// [`SimulateError::Param`] for a parameter out of range; [`SimulateError::EmptyView`]
    /// when a view sees nothing.
    pub fn simulate(
        &self,
        params: &SimulateParams,
        progress: &dyn Progress,
    ) -> Result<Simulation, SimulateError> {
        params.validate()?;
        let (resolved, specs) = self.resolve(params);
        let up = unit(resolved.up).unwrap_or([0.0, 1.0, 0.0]);
        let cameras: Vec<(Camera, [f64; 3], [f64; 3])> = specs
            .iter()
            .enumerate()
            .map(|(v, s)| {
                let target = s.target.unwrap_or(self.center());
                let view_up = s.up.and_then(unit).unwrap_or(up);
                let f = 1.0
                    + resolved.resolution_spread
                        * (2.0 * Stream::new(resolved.seed, &[v as u64, RESOLUTION]).unit(0) - 1.0);
                let w = ((resolved.width as f64 * f).round() as usize)
                    .clamp(2, super::params::MAX_SIDE);
                let h = ((resolved.height as f64 * f).round() as usize)
                    .clamp(2, super::params::MAX_SIDE);
                let base = Camera::look_at(
                    s.position,
                    target,
                    view_up,
                    resolved.width,
                    resolved.height,
                    resolved.fov,
                );
                (base.resized(w, h), target, view_up)
            })
            .collect();
        let rows: u64 = cameras.iter().map(|c| c.0.height as u64).sum();
        progress.start("ray casting", rows);
        let mut scans = Vec::with_capacity(cameras.len());
        for (v, (camera, target, view_up)) in cameras.into_iter().enumerate() {
            let scan = self.scan_view(v, camera, target, view_up, &resolved, progress);
            match scan {
                Some(s) => scans.push(s),
                None => {
                    progress.finish();
                    return Err(SimulateError::EmptyView {
                        view: v,
                        position: camera.position(),
                    });
                }
            }
        }
        progress.finish();
        Ok(Simulation {
            params: resolved,
            scans,
            bounds: self.bounds,
            diagonal: self.diagonal(),
        })
    }

    /// The parameters with every `None` length resolved, and the viewpoints.
    fn resolve(&self, p: &SimulateParams) -> (SimulateParams, Vec<ViewSpec>) {
        let d = self.diagonal();
        let (hw, hh) = (
            0.5 * p.fov.to_radians(),
            ((0.5 * p.fov.to_radians()).tan() * p.height as f64 / p.width as f64).atan(),
        );
        let distance = p.distance.unwrap_or(0.5 * d / hw.min(hh).sin());
        let c = self.center();
        let specs: Vec<ViewSpec> = match &p.layout {
            Layout::Sphere => sphere_viewpoints(p.views, c, distance, p.up),
            Layout::Turntable {
                elevation,
                top,
                top_elevation,
            } => turntable_viewpoints(p.views, *top, *elevation, *top_elevation, c, distance, p.up),
            Layout::Given(v) => v.clone(),
        };
        let resolved = SimulateParams {
            views: specs.len(),
            distance: Some(distance),
            noise: Some(p.noise.unwrap_or(DEFAULT_NOISE * d)),
            translation: Some(p.translation.unwrap_or(DEFAULT_TRANSLATION * d)),
            outlier_range: Some(p.outlier_range.unwrap_or(DEFAULT_OUTLIER_RANGE * d)),
            ..p.clone()
        };
        (resolved, specs)
    }

    /// One view; `None` when it keeps no sample.
    fn scan_view(
        &self,
        v: usize,
        camera: Camera,
        target: [f64; 3],
        up: [f64; 3],
        p: &SimulateParams,
        progress: &dyn Progress,
    ) -> Option<SimulatedScan> {
        let (w, h) = (camera.width, camera.height);
        let origin = camera.position();
        // 1. One ray per pixel: range along the ray and |cos| of the incidence angle.
        let cast: Vec<Vec<Pixel>> = parallel::map_indexed(h, |r| {
            let row = (0..w)
                .map(|c| {
                    let d = camera.pose.apply_vector(camera.ray(c, r));
                    match self.bvh.intersect(origin, d, f64::INFINITY) {
                        Some(hit) => Pixel {
                            t: hit.t,
                            cos: dot(hit.normal, d).abs(),
                        },
                        None => Pixel::MISS,
                    }
                })
                .collect();
            progress.advance(1);
            row
        });
        let px: Vec<Pixel> = cast.into_iter().flatten().collect();
        let hits = px.iter().filter(|q| q.is_hit()).count();

        // 2. Grazing angles.
        let cos_max = p.max_angle.to_radians().cos();
        let keep: Vec<bool> = px.iter().map(|q| q.is_hit() && q.cos >= cos_max).collect();
        let dropped_grazing = hits - keep.iter().filter(|&&k| k).count();

        // 3. Depth discontinuities between neighbouring hits, both sides, dilated.
        let masked = discontinuity_mask(
            &px,
            w,
            h,
            camera.focal,
            p.discontinuity,
            p.discontinuity_width,
        );

        // 4. Noise and outliers along each ray; samples in the scan frame.
        let sigma0 = p.noise.unwrap_or(0.0)
            * p.noise_spread
                .powf(Stream::new(p.seed, &[v as u64, NOISE_SPREAD]).unit(0) - 0.5);
        let ref_distance = {
            let d = [0, 1, 2].map(|k| target[k] - origin[k]);
            dot(d, d).sqrt().max(f64::MIN_POSITIVE)
        };
        let noise = Stream::new(p.seed, &[v as u64, NOISE]);
        let outlier = Stream::new(p.seed, &[v as u64, OUTLIER]);
        let range = p.outlier_range.unwrap_or(0.0);
        let rows: Vec<Vec<Sample>> = parallel::map_indexed(h, |r| {
            let mut out = Vec::new();
            for c in 0..w {
                let k = r * w + c;
                if !keep[k] || masked[k] {
                    continue;
                }
                let q = px[k];
                let theta = q.cos.min(1.0).acos().min(89.99f64.to_radians());
                let grazing = theta / (std::f64::consts::FRAC_PI_2 - theta);
                let sigma = sigma0
                    * (q.t / ref_distance).powf(p.noise_distance_power)
                    * (1.0 + p.noise_grazing * grazing * grazing);
                let is_outlier = p.outliers > 0.0 && outlier.unit(2 * k as u64) < p.outliers;
                let t = if is_outlier {
                    (q.t + outlier.uniform(2 * k as u64 + 1, -range, range)).max(0.01 * q.t)
                } else if sigma > 0.0 {
                    q.t + sigma * noise.normal(k as u64)
                } else {
                    q.t
                };
                let d = camera.ray(c, r);
                out.push(Sample {
                    col: c as u32,
                    point: d.map(|x| (t * x) as f32),
                    outlier: is_outlier,
                    exact: d.map(|x| q.t * x),
                });
            }
            out
        });
        let mut cells = vec![Grid::HOLE; w * h];
        let mut points = Vec::new();
        let mut is_outlier = Vec::new();
        let mut sum = [0.0f64; 3];
        let mut inliers = 0usize;
        for (r, row) in rows.into_iter().enumerate() {
            for smp in row {
                cells[r * w + smp.col as usize] = points.len() as u32;
                points.push(smp.point);
                is_outlier.push(smp.outlier);
                if !smp.outlier {
                    for k in 0..3 {
                        sum[k] += smp.exact[k];
                    }
                    inliers += 1;
                }
            }
        }
        if points.is_empty() {
            return None;
        }
        let outliers = points.len() - inliers;
        let masked_discontinuity = hits - dropped_grazing - points.len();

        // 5. The registered pose: the true pose moved about the samples' centroid.
        let centroid = if inliers > 0 {
            camera.pose.apply_point(sum.map(|s| s / inliers as f64))
        } else {
            target
        };
        let misalignment = if v == 0 && p.anchor_first {
            Misalignment::none(centroid)
        } else {
            Misalignment::draw(
                &Stream::new(p.seed, &[v as u64, MISALIGN]),
                centroid,
                p.rotation,
                p.translation.unwrap_or(0.0),
            )
        };
        let registered_pose = misalignment.transform().compose(&camera.pose);
        let stats = ScanStats {
            rays: w * h,
            hits,
            dropped_grazing,
            masked_discontinuity,
            outliers,
            samples: points.len(),
        };
        Some(SimulatedScan {
            name: format!("scan_{v:03}"),
            camera,
            target,
            up,
            misalignment,
            registered_pose,
            noise_sigma: sigma0,
            points,
            is_outlier,
            grid: Grid {
                width: w,
                height: h,
                cells,
            },
            stats,
        })
    }
}

/// One kept pixel of a row: its column, the measured sample (scan frame, f32), whether
/// it is an outlier, and the exact surface point on its ray (scan frame).
struct Sample {
    col: u32,
    point: [f32; 3],
    outlier: bool,
    exact: [f64; 3],
}

/// Keys of the random streams of one view.
const NOISE: u64 = 1;
const OUTLIER: u64 = 2;
const MISALIGN: u64 = 3;
const RESOLUTION: u64 = 4;
const NOISE_SPREAD: u64 = 5;

/// What one ray found: the range `t` (world units, NaN for a miss) and `|cos|` of the
/// angle between the ray and the surface normal.
#[derive(Debug, Clone, Copy)]
struct Pixel {
    t: f64,
    cos: f64,
}

impl Pixel {
    const MISS: Pixel = Pixel {
        t: f64::NAN,
        cos: 0.0,
    };

    fn is_hit(&self) -> bool {
        !self.t.is_nan()
    }
}

/// Pixels at a depth discontinuity: both of two 4-neighbouring hits whose ranges differ
/// by more than `threshold` pixel footprints (`t / focal` at the nearer one), then every
/// pixel within `width - 1` of those (a square neighbourhood). All false when `width`
/// or `threshold` is 0.
fn discontinuity_mask(
    px: &[Pixel],
    w: usize,
    h: usize,
    focal: f64,
    threshold: f64,
    width: usize,
) -> Vec<bool> {
    if width == 0 || threshold <= 0.0 {
        return vec![false; px.len()];
    }
    let jump = |a: usize, b: usize| {
        let (ta, tb) = (px[a].t, px[b].t);
        px[a].is_hit() && px[b].is_hit() && (ta - tb).abs() > threshold * ta.min(tb) / focal
    };
    let edge: Vec<bool> = parallel::map_indexed(h, |r| {
        (0..w)
            .map(|c| {
                let k = r * w + c;
                (c > 0 && jump(k, k - 1))
                    || (c + 1 < w && jump(k, k + 1))
                    || (r > 0 && jump(k, k - w))
                    || (r + 1 < h && jump(k, k + w))
            })
            .collect::<Vec<bool>>()
    })
    .into_iter()
    .flatten()
    .collect();
    let grow = width - 1;
    if grow == 0 {
        return edge;
    }
    parallel::map_indexed(h, |r| {
        (0..w)
            .map(|c| {
                let (r0, r1) = (r.saturating_sub(grow), (r + grow).min(h - 1));
                let (c0, c1) = (c.saturating_sub(grow), (c + grow).min(w - 1));
                (r0..=r1).any(|rr| (c0..=c1).any(|cc| edge[rr * w + cc]))
            })
            .collect::<Vec<bool>>()
    })
    .into_iter()
    .flatten()
    .collect()
}

/// Simulates a scanning campaign of `mesh` (world units): a one-off [`Scanner`]. When
/// `params.scale` is not 1 the mesh is scaled about the origin first.
///
/// # Errors
/// As [`Scanner::new`] and [`Scanner::simulate`].
pub fn simulate<S: Surface + ?Sized>(
    mesh: &S,
    params: &SimulateParams,
    progress: &dyn Progress,
) -> Result<Simulation, SimulateError> {
    params.validate()?;
    if params.scale != 1.0 {
        let scaled = scaled_vertices(mesh, params.scale);
        let view = crate::metrics::MeshView::new(&scaled, mesh.faces());
        Scanner::new(&view)?.simulate(params, progress)
    } else {
        Scanner::new(mesh)?.simulate(params, progress)
    }
}

/// The vertices of `mesh` times `scale` (`#V by 3`).
pub fn scaled_vertices<S: Surface + ?Sized>(mesh: &S, scale: f64) -> Vec<[f64; 3]> {
    (0..mesh.num_vertices())
        .map(|i| mesh.vertex(i).map(|c| c * scale))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_marks_both_sides_of_a_jump_and_grows() {
        // A step in range between columns 3 and 4 of an 8 x 5 image, misses in row 0.
        let (w, h) = (8, 5);
        let px: Vec<Pixel> = (0..w * h)
            .map(|k| {
                if k < w {
                    Pixel::MISS
                } else {
                    Pixel {
                        t: if k % w < 4 { 1.0 } else { 1.5 },
                        cos: 1.0,
                    }
                }
            })
            .collect();
        let m = discontinuity_mask(&px, w, h, 100.0, 8.0, 1);
        for r in 0..h {
            for c in 0..w {
                assert_eq!(m[r * w + c], r > 0 && (c == 3 || c == 4), "{r} {c}");
            }
        }
        let m2 = discontinuity_mask(&px, w, h, 100.0, 8.0, 2);
        assert_eq!(m2.iter().filter(|&&b| b).count(), 20);
        assert!(m2[2] && !m2[1]);
        // A gentle slope is no discontinuity.
        let slope: Vec<Pixel> = (0..w * h)
            .map(|k| Pixel {
                t: 1.0 + 0.01 * (k % w) as f64,
                cos: 1.0,
            })
            .collect();
        assert!(!discontinuity_mask(&slope, w, h, 100.0, 8.0, 1)
            .iter()
            .any(|&b| b));
        assert!(!discontinuity_mask(&px, w, h, 100.0, 0.0, 1)
            .iter()
            .any(|&b| b));
    }
}
