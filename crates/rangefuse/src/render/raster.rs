//! The z-buffer and the two primitives drawn into it: triangles and round point
//! splats.
//!
//! The frame is cut into bands of [`BAND`] rows; primitives are first binned by the
//! bands their rows touch, then every band is rasterised on its own (in parallel). A
//! fragment wins a pixel when it is nearer, and among equally near ones when its
//! primitive index is smaller: the result is the lexicographic minimum of (depth,
//! index) over the fragments of each pixel, which does not depend on the order in which
//! they arrive, so the picture is bit-identical for any number of threads.

use crate::parallel;

/// Rows per band.
pub const BAND: usize = 16;

/// Primitives per binning chunk (fixed, so that binning does not depend on threads).
const CHUNK: usize = 1 << 15;

/// What a pixel holds: the nearest fragment's depth, its primitive and (triangles) the
/// barycentric weights of the primitive's second and third vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragment {
    /// Depth along the view (smaller is nearer); +inf when empty.
    pub depth: f32,
    /// Primitive index; `u32::MAX` when empty.
    pub id: u32,
    /// Barycentric weights of vertices 1 and 2 (vertex 0 has `1 - b[0] - b[1]`).
    pub b: [f32; 2],
}

/// An empty pixel.
pub const EMPTY: Fragment = Fragment {
    depth: f32::INFINITY,
    id: u32::MAX,
    b: [0.0; 2],
};

impl Fragment {
    /// True when nothing was drawn here.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.id == u32::MAX
    }

    #[inline]
    fn offer(&mut self, depth: f32, id: u32, b: [f32; 2]) {
        if depth < self.depth || (depth == self.depth && id < self.id) {
            *self = Fragment { depth, id, b };
        }
    }
}

/// Rows `y0 .. y0 + rows` of the frame.
#[derive(Debug, Clone)]
pub struct Band {
    /// First row.
    pub y0: usize,
    /// Number of rows.
    pub rows: usize,
    /// `#rows * width` fragments, row-major.
    pub frags: Vec<Fragment>,
}

/// A `width x height` z-buffer in bands.
#[derive(Debug, Clone)]
pub struct ZBuffer {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The bands, top to bottom.
    pub bands: Vec<Band>,
}

impl ZBuffer {
    /// An empty buffer.
    pub fn new(width: usize, height: usize) -> Self {
        let nb = height.div_ceil(BAND);
        let bands = parallel::map_indexed(nb, |b| {
            let y0 = b * BAND;
            let rows = BAND.min(height - y0);
            Band {
                y0,
                rows,
                frags: vec![EMPTY; rows * width],
            }
        });
        ZBuffer {
            width,
            height,
            bands,
        }
    }

    /// The fragment at column `x`, row `y` (both in range).
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> Fragment {
        let b = &self.bands[y / BAND];
        b.frags[(y - b.y0) * self.width + x]
    }

    /// Draws triangles `faces` (`#F by 3` indices into `proj`) whose vertices are at
    /// `proj` (`#V by 3`: column, row, depth). Triangles with a non-finite vertex or no
    /// area are skipped. Both orientations are drawn.
    pub fn triangles(&mut self, proj: &[[f32; 3]], faces: &[[u32; 3]]) {
        let h = self.height as f32;
        let bins = bin(faces.len(), self.bands.len(), |f| {
            let [a, b, c] = faces[f].map(|i| proj[i as usize]);
            if !(a.iter().chain(&b).chain(&c)).all(|v| v.is_finite()) {
                return None;
            }
            let lo = a[1].min(b[1]).min(c[1]);
            let hi = a[1].max(b[1]).max(c[1]);
            row_span(lo, hi, h)
        });
        let width = self.width;
        parallel::for_each_mut(&mut self.bands, |band| {
            for &f in &bins[band.y0 / BAND] {
                let [a, b, c] = faces[f as usize].map(|i| proj[i as usize]);
                triangle(band, width, a, b, c, f);
            }
        });
    }

    /// Draws a round splat of `radius` pixels at every point of `proj` (`#P by 3`:
    /// column, row, depth), flat at the point's depth. Non-finite points are skipped.
    pub fn discs(&mut self, proj: &[[f32; 3]], radius: f32) {
        let h = self.height as f32;
        let r = radius.max(0.5);
        let bins = bin(proj.len(), self.bands.len(), |i| {
            let p = proj[i];
            if !p.iter().all(|v| v.is_finite()) {
                return None;
            }
            row_span(p[1] - r, p[1] + r, h)
        });
        let width = self.width;
        parallel::for_each_mut(&mut self.bands, |band| {
            for &i in &bins[band.y0 / BAND] {
                disc(band, width, proj[i as usize], r, i);
            }
        });
    }
}

/// The rows whose pixel centres `y + 0.5` lie in `[lo, hi]`, clipped to the frame.
#[inline]
fn row_span(lo: f32, hi: f32, height: f32) -> Option<(usize, usize)> {
    let y0 = (lo - 0.5).ceil().max(0.0);
    let y1 = (hi - 0.5).floor().min(height - 1.0);
    (y0 <= y1).then_some((y0 as usize, y1 as usize))
}

/// For each band, the primitives (in index order) whose row span meets it.
fn bin(
    n: usize,
    bands: usize,
    rows: impl Fn(usize) -> Option<(usize, usize)> + Sync + Send,
) -> Vec<Vec<u32>> {
    let chunks = parallel::map_indexed(n.div_ceil(CHUNK), |c| {
        let mut local: Vec<Vec<u32>> = vec![Vec::new(); bands];
        for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
            if let Some((y0, y1)) = rows(i) {
                for b in local.iter_mut().take(y1 / BAND + 1).skip(y0 / BAND) {
                    b.push(i as u32);
                }
            }
        }
        local
    });
    parallel::map_indexed(bands, |b| {
        let len = chunks.iter().map(|c| c[b].len()).sum();
        let mut v = Vec::with_capacity(len);
        for c in &chunks {
            v.extend_from_slice(&c[b]);
        }
        v
    })
}

#[inline]
fn edge(u: [f32; 3], v: [f32; 3], x: f32, y: f32) -> f32 {
    (v[0] - u[0]) * (y - u[1]) - (v[1] - u[1]) * (x - u[0])
}

/// Rasterises one triangle into the rows of `band`: every pixel whose centre lies inside
/// or on an edge.
fn triangle(band: &mut Band, width: usize, a: [f32; 3], b: [f32; 3], c: [f32; 3], id: u32) {
    let area = edge(a, b, c[0], c[1]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    let inv = 1.0 / area;
    let lo_y = a[1].min(b[1]).min(c[1]);
    let hi_y = a[1].max(b[1]).max(c[1]);
    let y0 = ((lo_y - 0.5).ceil().max(band.y0 as f32)) as usize;
    let y1 = (hi_y - 0.5).floor().min((band.y0 + band.rows - 1) as f32);
    if y1 < y0 as f32 {
        return;
    }
    let y1 = y1 as usize;
    let lo_x = a[0].min(b[0]).min(c[0]);
    let hi_x = a[0].max(b[0]).max(c[0]);
    let x0 = (lo_x - 0.5).ceil().max(0.0);
    let x1 = (hi_x - 0.5).floor().min(width as f32 - 1.0);
    if x1 < x0 {
        return;
    }
    let (x0, x1) = (x0 as usize, x1 as usize);
    for y in y0..=y1 {
        let py = y as f32 + 0.5;
        let row = &mut band.frags[(y - band.y0) * width..(y - band.y0 + 1) * width];
        for (x, frag) in row.iter_mut().enumerate().take(x1 + 1).skip(x0) {
            let px = x as f32 + 0.5;
            let l0 = edge(b, c, px, py) * inv;
            let l1 = edge(c, a, px, py) * inv;
            let l2 = edge(a, b, px, py) * inv;
            if l0 >= 0.0 && l1 >= 0.0 && l2 >= 0.0 {
                let z = l0 * a[2] + l1 * b[2] + l2 * c[2];
                frag.offer(z, id, [l1, l2]);
            }
        }
    }
}

/// Rasterises one round splat into the rows of `band`.
fn disc(band: &mut Band, width: usize, p: [f32; 3], r: f32, id: u32) {
    let y0 = (p[1] - r - 0.5).ceil().max(band.y0 as f32);
    let y1 = (p[1] + r - 0.5)
        .floor()
        .min((band.y0 + band.rows - 1) as f32);
    if y1 < y0 {
        return;
    }
    let r2 = r * r;
    for y in y0 as usize..=y1 as usize {
        let dy = y as f32 + 0.5 - p[1];
        let half = (r2 - dy * dy).max(0.0).sqrt();
        let x0 = (p[0] - half - 0.5).ceil().max(0.0);
        let x1 = (p[0] + half - 0.5).floor().min(width as f32 - 1.0);
        if x1 < x0 {
            continue;
        }
        let row = &mut band.frags[(y - band.y0) * width..(y - band.y0 + 1) * width];
        for frag in &mut row[x0 as usize..=x1 as usize] {
            frag.offer(p[2], id, [0.0; 2]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_tile_a_square_without_gaps_or_overlap_in_coverage() {
        let mut zb = ZBuffer::new(40, 40);
        let v = [
            [4.0, 4.0, 1.0],
            [36.0, 4.0, 1.0],
            [36.0, 36.0, 1.0],
            [4.0, 36.0, 1.0],
        ];
        zb.triangles(&v, &[[0, 1, 2], [0, 2, 3]]);
        let mut n = 0;
        for y in 0..40 {
            for x in 0..40 {
                if !zb.at(x, y).is_empty() {
                    n += 1;
                }
            }
        }
        assert_eq!(n, 32 * 32);
        // The diagonal belongs to both: the smaller index wins.
        assert_eq!(zb.at(20, 20).id, 0);
        assert_eq!(zb.at(5, 30).id, 1);
    }

    #[test]
    fn nearer_wins_and_ties_go_to_the_smaller_index() {
        let pts = [[10.0, 10.0, 2.0], [11.0, 10.0, 1.0], [10.5, 10.0, 1.0]];
        let mut a = ZBuffer::new(20, 20);
        a.discs(&pts, 3.0);
        assert_eq!(a.at(10, 9).id, 1);
        let rev = [pts[2], pts[1], pts[0]];
        let mut b = ZBuffer::new(20, 20);
        b.discs(&rev, 3.0);
        // Two points at the same depth cover the pixel: the smaller index wins.
        assert_eq!(b.at(10, 9).id, 0);
        assert_eq!(a.at(10, 9).depth, b.at(10, 9).depth);
    }

    #[test]
    fn disc_area_matches_pi_r_squared() {
        let mut zb = ZBuffer::new(200, 200);
        zb.discs(&[[100.0, 100.0, 0.0]], 40.0);
        let n = (0..200)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| !zb.at(x, y).is_empty())
            .count() as f64;
        let want = std::f64::consts::PI * 1600.0;
        assert!((n / want - 1.0).abs() < 0.01, "{n} vs {want}");
    }
}
