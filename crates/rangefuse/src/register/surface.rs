//! One range map prepared for matching: its matching surface (each sample on the quadric
//! fitted to its nearest samples), its kd-tree, the samples usable for matching, and a seeded
//! subset of them; and the rigid motions that move it.
//!
//! **The matching surface.** The ICP matches a sample to the nearest sample of the other
//! range map and measures its distance to that sample's tangent plane. With raw samples
//! both the point and the plane carry the scanner's noise, and the plane's tilt does
//! worse than add variance: where a surface is nearly flat, the noise's tilts are the
//! only rows of the ICP's system along the surface, and they pull the pair along it (on
//! the facade campaign of `bench/big.sh`, at 1.5 mm noise over an 8 mm spacing, a pair
//! started at its true poses slid 2 mm in one iteration and up to 12 mm in all, and
//! drawing four times as many samples made the registration worse, not better: a bias,
//! not a variance). So each sample is replaced, for matching only, by its position and
//! normal on the quadric height field fitted by least squares to its [`MATCH_NEIGHBOURS`]
//! nearest samples of the same range map whose normals lie within 45 degrees of its own
//! ([`fit_at`]), which averages the noise of the point along the normal and of the
//! normal over the neighbourhood while keeping the relief at the scale of two spacings
//! (a plane fit would average more, but puts curved surfaces inside by an amount that
//! depends on the range map's density: on the simulated bunny that cost the refined mesh
//! 40 % of its Chamfer distance). A sample with fewer than [`MATCH_MIN_NEIGHBOURS`] such
//! neighbours, or whose neighbours do not span a surface,
//! keeps its own position and normal. The range maps themselves are never changed: the
//! registration's output is motions.

use crate::linalg::{distance, dot, solve_truncated, sub, symmetric_eigen3};
use crate::random::Stream;
use crate::scan::{Aabb, RangeMap, Transform};
use crate::spatial::KdTree;

const SUBSET_STREAM: u64 = 0x7265_6773_7562_7365;

/// Nearest samples (the sample itself among them) whose plane gives a sample's matching
/// position and normal: the weights' neighbourhood size (`k`, section 4 of the design).
pub const MATCH_NEIGHBOURS: usize = 16;

/// Fewest neighbours within 45 degrees of a sample's normal for its surface to be fitted
/// (the quadric's six unknowns and at least six degrees of freedom for its test).
pub const MATCH_MIN_NEIGHBOURS: usize = 12;

/// A range map is matched on its fitted surface when its noise (the median over its
/// drawn samples of the residual about their neighbours' quadric, relative to the
/// neighbourhood's radius) reaches this; below it, on its own samples. Measured: 0.02
/// on the simulated bunny campaigns and the bumpy sphere of the tests (noise 1e-4 of the
/// diagonal), 0.04 on the real bunny scans, 0.10 on the facade of `bench/big.sh` (1.5 mm
/// over 8 mm). Fitting costs precision where the noise is small (on the bumpy sphere it
/// smooths the bumps that hold the rotations: 1.4e-3 RMS offset instead of 1.0e-3) and
/// is what removes the sliding where it is large (facade: mean pose error 3.5 to 1.5 mm),
/// so the threshold sits between the two figures measured.
pub const NOISY_MATCH: f64 = 0.06;

/// Drawn samples at most whose fits measure a range map's noise.
const NOISE_SAMPLES: usize = 512;

/// The matching surface of a range map (module docs): the samples themselves when the
/// range map's noise is below [`NOISY_MATCH`] of its neighbourhoods' radius (measured on
/// at most [`NOISE_SAMPLES`] of the drawn `subset`), else per sample its position and normal on the surface fitted to
/// its neighbours ([`fit_at`]). In sample order; the same for any thread count.
fn matching_surface(
    tree: &KdTree,
    points: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    subset: &[u32],
) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Option<f64>) {
    // Every so many of the drawn samples: a median of a few hundred is precise to a few
    // per cent, and the estimate costs a millisecond or two per range map.
    let step = subset.len().div_ceil(NOISE_SAMPLES).max(1);
    let probe: Vec<u32> = subset.iter().step_by(step).copied().collect();
    let noise: Vec<f64> = crate::parallel::map_slice(&probe, |&i| {
        fit_at(tree, &points, &normals, i as usize).map(|f| f.noise)
    })
    .into_iter()
    .flatten()
    .collect();
    let Some(noise) = median(noise) else {
        return (points, normals, None);
    };
    if noise < NOISY_MATCH {
        return (points, normals, Some(noise));
    }
    let fitted = crate::parallel::map_indexed(points.len(), |i| {
        fit_at(tree, &points, &normals, i).map_or((points[i], normals[i]), |f| (f.point, f.normal))
    });
    let (p, n) = fitted.into_iter().unzip();
    (p, n, Some(noise))
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(v[mid])
}

/// A sample on the surface fitted to its neighbours.
struct Fit {
    point: [f32; 3],
    normal: [f32; 3],
    /// The residual's standard deviation about the quadric, in multiples of the
    /// neighbourhood's RMS radius.
    noise: f64,
}

/// 95th percentile of Fisher's F distribution with 3 and `d` degrees of freedom
/// (`d` from 6 to 10 and beyond: 4.76, 4.35, 4.07, 3.86, 3.71; the neighbourhood holds at
/// most 16 samples, so `d <= 10`).
fn f_crit_3(d: usize) -> f64 {
    match d {
        0..=5 => f64::INFINITY,
        6 => 4.76,
        7 => 4.35,
        8 => 4.07,
        9 => 3.86,
        _ => 3.71,
    }
}

/// Least squares of the heights `w` over the rows `[1, u, v, u^2, u v, v^2]` truncated to
/// their first `n` terms: the coefficients and the residual sum of squares.
fn height_fit(uvw: &[[f64; 3]], rho: f64, n: usize) -> Option<(Vec<f64>, f64)> {
    let mut a = vec![0.0f64; n * n];
    let mut b = vec![0.0f64; n];
    let row = |p: &[f64; 3]| {
        let (u, v) = (p[0] / rho, p[1] / rho);
        [1.0, u, v, u * u, u * v, v * v]
    };
    for p in uvw {
        let r = row(p);
        for i in 0..n {
            b[i] += r[i] * p[2];
            for j in 0..n {
                a[i * n + j] += r[i] * r[j];
            }
        }
    }
    let (k, kept) = solve_truncated(&a, &b, 1e-9)?;
    if kept < n {
        return None;
    }
    let rss = uvw
        .iter()
        .map(|p| {
            let r = row(p);
            (p[2] - (0..n).map(|i| k[i] * r[i]).sum::<f64>()).powi(2)
        })
        .sum();
    Some((k, rss))
}

/// Sample `i` moved onto the surface fitted by least squares to its neighbours within
/// 45 degrees, as a height field `w(u, v)` in the frame of their principal axes centred
/// at the sample (`w` along the axis of least spread, oriented as the sample's normal):
/// the point `x + w(0, 0) n` and the normal of the height field there. The height field
/// is the plane `a + b u + c v` unless the quadric `+ d u^2 + e u v + f v^2` lowers the
/// residual significantly (Fisher's F test of the three terms at 95 %): a plane averages
/// the noise best, but on a curved surface it lies `rho^2 / 4R` inside (neighbours
/// within `rho`, curvature radius `R`), an offset that differs between range maps of
/// different densities; where the curvature shows above the noise, the quadric has no
/// such bias. `None` (the sample kept) with too few neighbours, a degenerate frame, or a
/// fit that moves the point farther than the neighbourhood's radius.
fn fit_at(tree: &KdTree, points: &[[f32; 3]], normals: &[[f32; 3]], i: usize) -> Option<Fit> {
    let own = normals[i].map(f64::from);
    let x = points[i].map(f64::from);
    let near: Vec<[f64; 3]> = tree
        .nearest(&points[i], MATCH_NEIGHBOURS)
        .into_iter()
        .map(|n| n.index as usize)
        .filter(|&j| dot(normals[j].map(f64::from), own) >= std::f64::consts::FRAC_1_SQRT_2)
        .map(|j| sub(points[j].map(f64::from), x))
        .collect();
    if near.len() < MATCH_MIN_NEIGHBOURS {
        return None;
    }
    let m = near.len() as f64;
    let c = [0, 1, 2].map(|a| near.iter().map(|d| d[a]).sum::<f64>() / m);
    let mut cov = [[0.0f64; 3]; 3];
    for d in &near {
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] += (d[a] - c[a]) * (d[b] - c[b]);
            }
        }
    }
    let (vals, vecs) = symmetric_eigen3(cov);
    // Neighbours on a line (or one point) leave the frame undetermined.
    if !(vals[1] > 1e-6 * vals[2]) {
        return None;
    }
    let (e1, e2) = (vecs[2], vecs[1]);
    let n = if dot(vecs[0], own) < 0.0 {
        vecs[0].map(|v| -v)
    } else {
        vecs[0]
    };
    let uvw: Vec<[f64; 3]> = near
        .iter()
        .map(|d| [dot(*d, e1), dot(*d, e2), dot(*d, n)])
        .collect();
    // Lengths in units of the neighbourhood's RMS radius keep the systems well scaled.
    let rho = (uvw.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum::<f64>() / m).sqrt();
    if !(rho > 0.0) {
        return None;
    }
    let (plane, rss_plane) = height_fit(&uvw, rho, 3)?;
    let (quad, rss_quad) = height_fit(&uvw, rho, 6)?;
    let dof = near.len() - 6;
    let curved = (rss_plane - rss_quad) / 3.0 > f_crit_3(dof) * rss_quad / dof as f64;
    let k = if curved { quad } else { plane };
    if !(k[0].abs() <= rho) {
        return None;
    }
    let q = [0, 1, 2].map(|t| (x[t] + k[0] * n[t]) as f32);
    let g = [0, 1, 2].map(|t| n[t] - k[1] / rho * e1[t] - k[2] / rho * e2[t]);
    let l = dot(g, g).sqrt();
    let g = g.map(|v| (v / l) as f32);
    let noise = (rss_quad / dof as f64).sqrt() / rho;
    (q.iter().chain(&g).all(|v| v.is_finite()) && noise.is_finite()).then_some(Fit {
        point: q,
        normal: g,
        noise,
    })
}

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
    /// `#P by 3` positions of the matching surface (module docs).
    pub points: Vec<[f32; 3]>,
    /// `#P by 3` unit normals of the matching surface.
    pub normals: Vec<[f32; 3]>,
    /// Per sample: usable for matching (geodesic weight at least the threshold).
    pub usable: Vec<bool>,
    /// The drawn subset of usable samples (indices, increasing).
    pub subset: Vec<u32>,
    /// Bounding box of the samples.
    pub bounds: Option<Aabb>,
    /// The range map's noise relative to its neighbourhoods ([`NOISY_MATCH`]), when its
    /// drawn samples could be fitted; matched on its fitted surface when at least
    /// [`NOISY_MATCH`].
    pub noise: Option<f64>,
    tree: KdTree,
}

impl ScanSurface {
    /// Prepares range map number `index` (normals required) with its geodesic weights
    /// (`#P`): the samples of weight at least `min_weight` are usable, and about
    /// `samples` of them are drawn from `(seed, index)`; with `fit`, see [`Self::from_parts`].
    pub fn new(
        rm: &RangeMap,
        index: usize,
        geodesic_weight: &[f32],
        min_weight: f32,
        samples: usize,
        seed: u64,
        fit: bool,
    ) -> Self {
        Self::from_parts(
            rm.points.clone(),
            rm.normals.clone(),
            index,
            geodesic_weight,
            min_weight,
            samples,
            seed,
            fit,
        )
    }

    /// [`Self::new`] of a range map given as its `#P by 3` positions and normals
    /// (stored frame), taken over. With `fit`, a noisy range map is matched on its fitted
    /// surface (module docs); without, always on its samples (`noise` is then `None`).
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        points: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        index: usize,
        geodesic_weight: &[f32],
        min_weight: f32,
        samples: usize,
        seed: u64,
        fit: bool,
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
        let (points, normals, noise) = if fit {
            matching_surface(&KdTree::new(&points), points, normals, &subset)
        } else {
            (points, normals, None)
        };
        ScanSurface {
            noise,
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

    /// A noisy grid on the plane z = 0 (spacing 1, Gaussian noise 0.2 along z, normals
    /// tilted by Gaussian 0.15 rad per axis): its noise is measured above
    /// [`NOISY_MATCH`], and on the matching surface the points' heights and the normals'
    /// tilts are several times smaller; a sample whose neighbours all face away keeps its
    /// own position and normal; with a twentieth of the noise the samples are kept.
    #[test]
    fn the_matching_surface_is_fitted_to_the_neighbours() {
        let s = Stream::new(7, &[1]);
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for y in 0..40 {
            for x in 0..40 {
                let i = (y * 40 + x) as u64;
                points.push([x as f32, y as f32, (0.2 * s.normal(3 * i)) as f32]);
                let (a, b) = (0.15 * s.normal(3 * i + 1), 0.15 * s.normal(3 * i + 2));
                let l = (1.0 + a * a + b * b).sqrt();
                normals.push([(a / l) as f32, (b / l) as f32, (1.0 / l) as f32]);
            }
        }
        // One sample facing down among neighbours facing up.
        normals[820] = [0.0, 0.0, -1.0];
        let rms = |v: &[[f32; 3]], f: &dyn Fn(&[f32; 3]) -> f64| {
            // interior samples only: the border's neighbourhoods are one-sided
            let mut sum = 0.0;
            let mut n = 0;
            for y in 4..36 {
                for x in 4..36 {
                    if y * 40 + x != 820 {
                        sum += f(&v[y * 40 + x]).powi(2);
                        n += 1;
                    }
                }
            }
            (sum / n as f64).sqrt()
        };
        let height = |p: &[f32; 3]| p[2] as f64;
        let tilt = |n: &[f32; 3]| (n[0] as f64).hypot(n[1] as f64);
        let w = vec![1.0; points.len()];
        let m = ScanSurface::from_parts(points.clone(), normals.clone(), 0, &w, 0.5, 100, 1, true);
        let noise = m.noise.unwrap();
        println!("noise {noise}");
        assert!(noise > NOISY_MATCH && noise < 0.2, "{noise}");
        let (h0, h1) = (rms(&points, &height), rms(&m.points, &height));
        let (t0, t1) = (rms(&normals, &tilt), rms(&m.normals, &tilt));
        println!("heights {h0} -> {h1}, tilts {t0} -> {t1}");
        assert!(h1 < 0.35 * h0, "heights {h0} -> {h1}");
        assert!(t1 < 0.3 * t0, "tilts {t0} -> {t1}");
        assert_eq!((m.points[820], m.normals[820]), (points[820], normals[820]));
        // In-plane positions move only by the projection along the fitted normal.
        for (a, b) in points.iter().zip(&m.points) {
            assert!(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() < 0.1);
        }
        // The same surface for any thread count.
        let one = crate::parallel::with_threads(1, || {
            ScanSurface::from_parts(points.clone(), normals.clone(), 0, &w, 0.5, 100, 1, true)
        });
        assert_eq!((one.points, one.normals), (m.points, m.normals));
        // A twentieth of the noise: matched on its own samples, unchanged.
        let quiet: Vec<[f32; 3]> = points.iter().map(|p| [p[0], p[1], p[2] / 20.0]).collect();
        let q = ScanSurface::from_parts(quiet.clone(), normals.clone(), 0, &w, 0.5, 100, 1, true);
        assert!(q.noise.unwrap() < 0.5 * NOISY_MATCH, "{:?}", q.noise);
        assert_eq!((q.points, q.normals), (quiet, normals));
    }
}
