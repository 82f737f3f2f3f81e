//! Pictures of point clouds and triangle meshes: the free function [`render`].
//!
//! Points are splatted as round discs into a z-buffer; triangles are rasterised with
//! barycentric interpolation of depth, normal and attribute. Surfaces are lit by a
//! light fixed to the camera (Lambert's cosine law plus a little ambient light, both
//! sides of a surface lit alike, since scans and reconstructions are open surfaces seen
//! from either side), flat (one normal per triangle) or smooth (normals interpolated
//! from the vertices). An attribute colours the picture through a perceptual ramp
//! with a legend. Edges are anti-aliased by supersampling: the frame is drawn `s`
//! times larger each way and each output pixel is the mean of its `s x s` samples.
//!
//! Every stage writes its own slots (bands of rows, output rows) and the z-test breaks
//! ties by primitive index ([`super::raster`]), so the picture is the same bytes for
//! any number of threads.

use super::camera::{Camera, Orientation, View};
use super::error::RenderError;
use super::font::{draw_text, text_height};
use super::image::Image;
use super::legend::Legend;
use super::ramp::Ramp;
use super::raster::ZBuffer;
use crate::linalg::{cross, dot, normalize};
use crate::metrics::Position;
use crate::parallel;
use crate::scan::Aabb;

/// How triangles are lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shading {
    /// One normal per triangle (facets visible: shows the tessellation).
    Flat,
    /// Normals interpolated from the vertices (the file's, or area-weighted face
    /// normals when it has none).
    #[default]
    Smooth,
}

/// What to draw: `#V` positions, optionally `#V by 3` normals, `#F by 3` triangles
/// (empty: a point cloud) and `#V` attribute values.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a, P: Position> {
    /// `#V by 3` positions, world units (f32 or f64).
    pub positions: &'a [P],
    /// `#V by 3` unit normals, when known. Points without normals are drawn unlit.
    pub normals: Option<&'a [[f32; 3]]>,
    /// `#F by 3` triangles, 0-based; empty for a point cloud.
    pub faces: &'a [[u32; 3]],
    /// `#V` values of an attribute that colours the picture (non-finite values: +inf
    /// takes the top colour, NaN and -inf the bottom one).
    pub values: Option<&'a [f32]>,
    /// `#V` RGB colours of the vertices (a scan's or a reconstruction's), drawn as they
    /// are, lit like grey surfaces, when there are no `values` (which win: an
    /// attribute asked for is what the picture is of).
    pub colors: Option<&'a [[u8; 3]]>,
}

/// Parameters of [`render`]. Sizes are in output pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderParams {
    /// Image width. Default 1024.
    pub width: usize,
    /// Image height. Default 1024.
    pub height: usize,
    /// One picture per view, laid out in a grid of `ceil(sqrt(n))` columns. Default
    /// `[View::Front]`.
    pub views: Vec<View>,
    /// Up axis and front direction of the named views. Default +y up, front +z.
    pub orientation: Orientation,
    /// Supersampling factor per axis, 1 to 4. Default 2 (four samples per pixel).
    pub supersample: usize,
    /// Triangle shading. Default smooth.
    pub shading: Shading,
    /// Ambient light, 0 to 1: the brightness of surfaces facing away from the light.
    /// Default 0.2.
    pub ambient: f32,
    /// How much lighting darkens attribute colours, 0 (flat colours that match the
    /// legend) to 1 (lit like grey surfaces). Default 0.35.
    pub value_shading: f32,
    /// Direction towards the light in the camera frame (right, up, towards the
    /// viewer). Default `[-0.35, 0.45, 1.0]`: from the upper left, behind the viewer.
    pub light: [f64; 3],
    /// Radius of point splats, output pixels. Default: from the density of the
    /// projected points, so that a surface's samples close up.
    pub point_size: Option<f64>,
    /// Value range mapped onto the ramp. Default the 2nd to 98th percentile of the
    /// finite values ([`crate::color::robust_range`]).
    pub range: Option<(f32, f32)>,
    /// The colour ramp. Default viridis.
    pub ramp: Ramp,
    /// Name of the attribute, drawn above the legend. Default "value".
    pub title: String,
    /// Draw the legend when there are values. Default true.
    pub legend: bool,
    /// Draw the view names when there are several views. Default true.
    pub labels: bool,
    /// Margin around the object in each picture, fraction of its side. Default 0.04.
    pub margin: f64,
    /// Background colour. Default white.
    pub background: [u8; 3],
    /// Colour of surfaces without attribute. Default light grey.
    pub base_color: [u8; 3],
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            width: 1024,
            height: 1024,
            views: vec![View::Front],
            orientation: Orientation::default(),
            supersample: 2,
            shading: Shading::Smooth,
            ambient: 0.2,
            value_shading: 0.35,
            light: [-0.35, 0.45, 1.0],
            point_size: None,
            range: None,
            ramp: Ramp::Viridis,
            title: "value".into(),
            legend: true,
            labels: true,
            margin: 0.04,
            background: [255, 255, 255],
            base_color: [205, 205, 200],
        }
    }
}

/// Largest image side accepted, pixels.
pub const MAX_SIDE: usize = 16384;

fn param(name: &'static str, value: String, expected: &'static str) -> RenderError {
    RenderError::Param {
        name,
        value,
        expected,
    }
}

impl RenderParams {
    /// Checks every parameter before any work is done.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !(16..=MAX_SIDE).contains(&self.width) || !(16..=MAX_SIDE).contains(&self.height) {
            return Err(RenderError::Size {
                width: self.width,
                height: self.height,
                reason: "each side must be 16 to 16384 pixels",
            });
        }
        if self.views.is_empty() || self.views.len() > 64 {
            return Err(param(
                "views",
                self.views.len().to_string(),
                "must be 1 to 64 views",
            ));
        }
        if !(1..=4).contains(&self.supersample) {
            return Err(param(
                "supersample",
                self.supersample.to_string(),
                "must be 1 to 4",
            ));
        }
        for (name, v) in [
            ("ambient", self.ambient),
            ("value_shading", self.value_shading),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(param(name, v.to_string(), "must be between 0 and 1"));
            }
        }
        if !self.light.iter().all(|v| v.is_finite()) || dot(self.light, self.light) == 0.0 {
            return Err(param(
                "light",
                format!("{:?}", self.light),
                "must be a non-zero finite direction",
            ));
        }
        if let Some(r) = self.point_size {
            if !(r.is_finite() && r > 0.0 && r <= 64.0) {
                return Err(param(
                    "point_size",
                    r.to_string(),
                    "must be a radius of more than 0 and at most 64 pixels",
                ));
            }
        }
        if let Some((lo, hi)) = self.range {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(param(
                    "range",
                    format!("{lo},{hi}"),
                    "must be two finite values, low < high",
                ));
            }
        }
        if !(self.margin.is_finite() && (0.0..0.45).contains(&self.margin)) {
            return Err(param(
                "margin",
                self.margin.to_string(),
                "must be at least 0 and less than 0.45",
            ));
        }
        Ok(())
    }
}

/// Where each part of the picture goes.
struct Layout {
    cols: usize,
    cell_w: usize,
    cell_h: usize,
    legend_w: usize,
    font: usize,
}

/// Draws `scene` as one image: the views in a grid and, when there are values, a legend
/// on the right.
///
/// # Errors
/// [`RenderError::Param`] / [`RenderError::Size`] for bad parameters or an image too
/// small for its views and legend, [`RenderError::Length`] when normals, values or colours do
/// not have one entry per vertex, [`RenderError::FaceIndex`] for a triangle naming a
/// missing vertex, [`RenderError::Empty`] when no position is finite.
pub fn render<P: Position>(
    scene: &Scene<'_, P>,
    params: &RenderParams,
) -> Result<Image, RenderError> {
    params.validate()?;
    let n = scene.positions.len();
    for (what, len) in [
        ("normals", scene.normals.map(|v| v.len())),
        ("values", scene.values.map(|v| v.len())),
        ("colors", scene.colors.map(|v| v.len())),
    ] {
        if let Some(got) = len {
            if got != n {
                return Err(RenderError::Length {
                    what,
                    got,
                    expected: n,
                });
            }
        }
    }
    if let Some((face, index)) = scene
        .faces
        .iter()
        .enumerate()
        .find_map(|(f, t)| t.iter().find(|&&i| i as usize >= n).map(|&i| (f, i)))
    {
        return Err(RenderError::FaceIndex {
            face,
            index,
            vertices: n,
        });
    }
    let bounds = finite_bounds(scene.positions)
        .ok_or(RenderError::Empty("no vertex with finite coordinates"))?;
    let legend = scene.values.map(|v| {
        let (lo, hi) = params.range.unwrap_or_else(|| robust_range(v));
        Legend {
            title: params.title.clone(),
            lo,
            hi,
            ramp: params.ramp,
        }
    });
    let layout = layout(params, legend.as_ref().filter(|_| params.legend))?;
    let normals: Option<Vec<[f32; 3]>> = match (scene.faces.is_empty(), scene.normals) {
        (false, None) if params.shading == Shading::Smooth => {
            Some(vertex_normals(scene.positions, scene.faces))
        }
        _ => None,
    };
    let normals = normals.as_deref().or(scene.normals);
    let colors: Option<Vec<[u8; 3]>> = match (&legend, scene.values) {
        (Some(l), Some(v)) if scene.faces.is_empty() => {
            let span = (l.hi - l.lo).max(f32::MIN_POSITIVE);
            Some(parallel::map_slice(v, |&x| {
                l.ramp.color(ramp_t(x, l.lo, span))
            }))
        }
        _ => None,
    };
    let rgb = scene.colors.filter(|_| scene.values.is_none());
    let ctx = Context {
        scene,
        normals,
        colors: colors.as_deref(),
        rgb,
        legend: legend.as_ref(),
        params,
    };
    let mut img = Image::new(params.width, params.height, params.background);
    for (k, view) in params.views.iter().enumerate() {
        let (cx, cy) = (k % layout.cols, k / layout.cols);
        let cam = Camera::fit(
            *view,
            &params.orientation,
            &bounds,
            layout.cell_w,
            layout.cell_h,
            params.margin,
        );
        let cell = ctx.view(&cam);
        let (x, y) = ((cx * layout.cell_w) as i64, (cy * layout.cell_h) as i64);
        img.blit(&cell, x, y);
        if params.views.len() > 1 {
            let grid = [225, 225, 225];
            img.stroke_rect(
                x,
                y,
                x + layout.cell_w as i64,
                y + layout.cell_h as i64,
                grid,
            );
            if params.labels {
                let s = layout.font;
                draw_text(
                    &mut img,
                    x + 4 * s as i64,
                    y + 4 * s as i64,
                    &view.label(),
                    s,
                    [90; 3],
                );
            }
        }
    }
    if let (Some(l), true) = (&legend, params.legend) {
        let x0 = (params.width - layout.legend_w) as i64;
        l.draw(&mut img, x0, 0, layout.legend_w, params.height, layout.font);
    }
    Ok(img)
}

/// The camera of each picture, for callers that want to know where things land: the
/// same cameras [`render`] uses for `params` and `bounds`, with the grid cell's offset.
pub fn cameras(
    params: &RenderParams,
    bounds: &Aabb,
    with_legend: Option<&Legend>,
) -> Result<Vec<(Camera, [usize; 2])>, RenderError> {
    params.validate()?;
    let layout = layout(params, with_legend.filter(|_| params.legend))?;
    Ok(params
        .views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let cam = Camera::fit(
                *v,
                &params.orientation,
                bounds,
                layout.cell_w,
                layout.cell_h,
                params.margin,
            );
            (
                cam,
                [
                    (k % layout.cols) * layout.cell_w,
                    (k / layout.cols) * layout.cell_h,
                ],
            )
        })
        .collect())
}

fn layout(params: &RenderParams, legend: Option<&Legend>) -> Result<Layout, RenderError> {
    let font = if params.height.min(params.width) >= 480 {
        2
    } else {
        1
    };
    // The legend takes at most a third of the width (a long title is cut).
    let legend_w = legend
        .map(|l| l.width(font).min(params.width / 3))
        .unwrap_or(0);
    let n = params.views.len();
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let avail = params.width.saturating_sub(legend_w);
    let (cell_w, cell_h) = (avail / cols, params.height / rows);
    if cell_w < 16 || cell_h < 16 || legend.is_some() && params.height < 8 * text_height(font) {
        return Err(RenderError::Size {
            width: params.width,
            height: params.height,
            reason: "too small for the views and the legend asked for",
        });
    }
    Ok(Layout {
        cols,
        cell_w,
        cell_h,
        legend_w,
        font,
    })
}

/// [`crate::color::robust_range`] (the 2nd and 98th percentiles of the finite values)
/// by selection instead of a full sort: the same values in linear time.
fn robust_range(values: &[f32]) -> (f32, f32) {
    let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    let n = v.len();
    let idx = |q: f64| ((n - 1) as f64 * q).round() as usize;
    let (i, j) = (idx(0.02), idx(0.98));
    let lo = *v.select_nth_unstable_by(i, |a, b| a.total_cmp(b)).1;
    // Everything after position i is >= lo: select the upper percentile there.
    let hi = *v[i..]
        .select_nth_unstable_by(j - i, |a, b| a.total_cmp(b))
        .1;
    if hi > lo {
        (lo, hi)
    } else {
        let min = v.iter().copied().fold(f32::INFINITY, f32::min);
        let max = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        (min, max.max(min + f32::EPSILON))
    }
}

#[inline]
fn ramp_t(v: f32, lo: f32, span: f32) -> f32 {
    if v == f32::INFINITY {
        1.0
    } else if v.is_nan() || v == f32::NEG_INFINITY {
        0.0
    } else {
        (v - lo) / span
    }
}

/// Bounds of the finite positions (parallel over fixed chunks, then merged in order).
fn finite_bounds<P: Position>(pos: &[P]) -> Option<Aabb> {
    const C: usize = 1 << 16;
    let parts = parallel::map_indexed(pos.len().div_ceil(C), |c| {
        let mut b: Option<Aabb> = None;
        for p in &pos[c * C..((c + 1) * C).min(pos.len())] {
            let q = p.to_f64();
            if q.iter().all(|v| v.is_finite()) {
                match &mut b {
                    Some(b) => b.grow(q),
                    None => {
                        b = Some(Aabb { min: q, max: q });
                    }
                }
            }
        }
        b
    });
    parts.into_iter().flatten().reduce(|a, b| a.union(&b))
}

/// Area-weighted vertex normals (`#V by 3`; zero for vertices of no triangle).
fn vertex_normals<P: Position>(pos: &[P], faces: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut acc = vec![[0.0f64; 3]; pos.len()];
    for f in faces {
        let [a, b, c] = f.map(|i| pos[i as usize].to_f64());
        let n = cross(
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        for &i in f {
            for k in 0..3 {
                acc[i as usize][k] += n[k];
            }
        }
    }
    parallel::map_slice(&acc, |n| normalize(*n).map(|c| c as f32))
}

/// Everything a view needs.
struct Context<'a, 'b, P: Position> {
    scene: &'a Scene<'b, P>,
    normals: Option<&'a [[f32; 3]]>,
    colors: Option<&'a [[u8; 3]]>,
    rgb: Option<&'a [[u8; 3]]>,
    legend: Option<&'a Legend>,
    params: &'a RenderParams,
}

impl<P: Position> Context<'_, '_, P> {
    /// One picture of `cam.width x cam.height` pixels.
    fn view(&self, cam: &Camera) -> Image {
        let s = self.params.supersample;
        let ss = cam.scaled(s);
        let proj = parallel::map_slice(self.scene.positions, |p| ss.project(p.to_f64()));
        let mut zb = ZBuffer::new(ss.width, ss.height);
        let points = self.scene.faces.is_empty();
        if points {
            let r = match self.params.point_size {
                Some(r) => (r * s as f64) as f32,
                None => auto_radius(&proj, ss.width, ss.height, s),
            };
            zb.discs(&proj, r);
        } else {
            zb.triangles(&proj, self.scene.faces);
        }
        drop(proj);
        let l = self.params.light;
        let light = normalize(
            [0, 1, 2].map(|a| l[0] * cam.right[a] + l[1] * cam.up[a] - l[2] * cam.forward[a]),
        );
        let bg = self.params.background.map(|c| c as f32);
        let (w, h) = (cam.width, cam.height);
        let rows: Vec<Vec<[u8; 3]>> = parallel::map_indexed(h, |oy| {
            let mut row = Vec::with_capacity(w);
            for ox in 0..w {
                let mut sum = [0.0f32; 3];
                for sy in 0..s {
                    for sx in 0..s {
                        let f = zb.at(ox * s + sx, oy * s + sy);
                        let c = if f.is_empty() {
                            bg
                        } else if points {
                            self.point_color(f.id as usize, cam, light)
                        } else {
                            self.face_color(f.id as usize, f.b, cam, light)
                        };
                        for k in 0..3 {
                            sum[k] += c[k];
                        }
                    }
                }
                let inv = 1.0 / (s * s) as f32;
                // Sums are >= 0: adding one half and truncating rounds to nearest.
                row.push(sum.map(|v| (v * inv + 0.5).min(255.0) as u8));
            }
            row
        });
        Image {
            width: w,
            height: h,
            pixels: rows.into_iter().flatten().collect(),
        }
    }

    /// Lambert factor of normal `n` (turned to face the viewer) under `light`.
    #[inline]
    fn lambert(n: [f64; 3], cam: &Camera, light: [f64; 3]) -> f32 {
        let n = if dot(n, cam.forward) > 0.0 {
            n.map(|c| -c)
        } else {
            n
        };
        dot(n, light).max(0.0) as f32
    }

    #[inline]
    fn lit(&self, base: [u8; 3], lambert: Option<f32>, colored: bool) -> [f32; 3] {
        let p = self.params;
        let k = match (lambert, colored) {
            (None, _) => 1.0,
            (Some(l), false) => p.ambient + (1.0 - p.ambient) * l,
            (Some(l), true) => 1.0 - p.value_shading + p.value_shading * l,
        };
        base.map(|c| c as f32 * k)
    }

    fn point_color(&self, i: usize, cam: &Camera, light: [f64; 3]) -> [f32; 3] {
        let lambert = self
            .normals
            .map(|n| Self::lambert(n[i].map(f64::from), cam, light));
        match (self.colors, self.rgb) {
            (Some(c), _) => self.lit(c[i], lambert, true),
            (None, Some(c)) => self.lit(c[i], lambert, false),
            (None, None) => self.lit(self.params.base_color, lambert, false),
        }
    }

    fn face_color(&self, f: usize, b: [f32; 2], cam: &Camera, light: [f64; 3]) -> [f32; 3] {
        let t = self.scene.faces[f].map(|i| i as usize);
        let w = [1.0 - b[0] - b[1], b[0], b[1]];
        let n = match (self.params.shading, self.normals) {
            (Shading::Smooth, Some(vn)) => {
                let mut n = [0.0f64; 3];
                for k in 0..3 {
                    for a in 0..3 {
                        n[a] += w[k] as f64 * vn[t[k]][a] as f64;
                    }
                }
                normalize(n)
            }
            _ => {
                let [p, q, r] = t.map(|i| self.scene.positions[i].to_f64());
                normalize(cross(
                    [q[0] - p[0], q[1] - p[1], q[2] - p[2]],
                    [r[0] - p[0], r[1] - p[1], r[2] - p[2]],
                ))
            }
        };
        let lambert = Self::lambert(n, cam, light);
        match (self.legend, self.scene.values) {
            (Some(l), Some(v)) => {
                let x: f32 = (0..3).map(|k| w[k] * v[t[k]]).sum();
                // A vertex at +inf (or NaN) makes the sum non-finite: take the vertex
                // nearest to the pixel instead.
                let x = if x.is_finite() {
                    x
                } else {
                    let k = (0..3).fold(0, |m, k| if w[k] > w[m] { k } else { m });
                    v[t[k]]
                };
                let span = (l.hi - l.lo).max(f32::MIN_POSITIVE);
                self.lit(l.ramp.color(ramp_t(x, l.lo, span)), Some(lambert), true)
            }
            _ => match self.rgb {
                Some(c) => {
                    let mut rgb = [0u8; 3];
                    for (a, v) in rgb.iter_mut().enumerate() {
                        let x: f32 = (0..3).map(|k| w[k] * c[t[k]][a] as f32).sum();
                        *v = x.round().clamp(0.0, 255.0) as u8;
                    }
                    self.lit(rgb, Some(lambert), false)
                }
                None => self.lit(self.params.base_color, Some(lambert), false),
            },
        }
    }
}

/// A splat radius (supersampled pixels) that closes up a surface's samples: the
/// projected points are counted on a coarse grid; the occupied cells give the area the
/// object covers, and its points (assumed to lie on two layers, front and back) give the
/// spacing.
fn auto_radius(proj: &[[f32; 3]], w: usize, h: usize, s: usize) -> f32 {
    const G: usize = 128;
    let mut occupied = vec![false; G * G];
    let mut inside = 0usize;
    for p in proj {
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        if p[0] < 0.0 || p[1] < 0.0 || p[0] >= w as f32 || p[1] >= h as f32 {
            continue;
        }
        inside += 1;
        let gx = ((p[0] / w as f32) * G as f32) as usize;
        let gy = ((p[1] / h as f32) * G as f32) as usize;
        occupied[gy.min(G - 1) * G + gx.min(G - 1)] = true;
    }
    let cells = occupied.iter().filter(|o| **o).count().max(1);
    let cell_area = (w as f64 / G as f64) * (h as f64 / G as f64);
    let spacing = (2.0 * cell_area * cells as f64 / inside.max(1) as f64).sqrt();
    (0.75 * spacing).clamp(0.6 * s as f64, 16.0 * s as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_range_by_selection_matches_the_sorted_one() {
        let mut x = 12345u64;
        for n in [1usize, 2, 3, 10, 101, 5000] {
            let v: Vec<f32> = (0..n)
                .map(|i| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    if i % 97 == 5 {
                        f32::INFINITY
                    } else {
                        ((x >> 40) % 1000) as f32 / 7.0
                    }
                })
                .collect();
            assert_eq!(robust_range(&v), crate::color::robust_range(&v), "n = {n}");
        }
        assert_eq!(
            robust_range(&[2.0; 9]),
            crate::color::robust_range(&[2.0; 9])
        );
        assert_eq!(robust_range(&[]), (0.0, 1.0));
    }
}
