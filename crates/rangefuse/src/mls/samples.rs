//! The samples an MLS operator works on: all range maps merged, each sample keeping its
//! own weight and support radius.

use crate::scan::{Aabb, ScanSet};
use crate::spatial::KdTree;

/// Oriented, weighted samples with per-sample support radii, indexed for neighbour
/// queries. Coordinates in the scan set's frame.
pub struct MlsSamples {
    /// `#P by 3` positions.
    pub points: Vec<[f32; 3]>,
    /// `#P by 3` unit normals.
    pub normals: Vec<[f32; 3]>,
    /// `#P` sample weights `w_i` (docs/design.md section 6), >= 0.
    pub weights: Vec<f32>,
    /// `#P` support radii `h_i` (world units).
    pub radii: Vec<f32>,
    /// Largest radius.
    pub h_max: f32,
    /// Smallest radius.
    pub h_min: f32,
    /// Indexes over `points`, one per class of similar radii.
    pub classes: Vec<RadiusClass>,
}

/// The samples whose radii lie within a factor [`CLASS_RATIO`] of each other, indexed
/// together. A neighbourhood query searches each class out to the reach of its own
/// largest kernel, so that a few samples with a wide support (the adaptive support of
/// misaligned regions) do not widen the search for every point.
pub struct RadiusClass {
    /// Largest radius in the class.
    pub h_max: f32,
    /// Index over the class's samples.
    pub tree: KdTree,
    /// Sample index (into [`MlsSamples::points`]) of each indexed point; `None` when the
    /// class holds every sample in order.
    pub index: Option<Vec<u32>>,
}

impl RadiusClass {
    /// The sample index of the class's `k`-th point.
    #[inline]
    pub fn sample(&self, k: u32) -> u32 {
        match &self.index {
            Some(ix) => ix[k as usize],
            None => k,
        }
    }
}

/// Radii within this factor of each other share a class.
pub const CLASS_RATIO: f32 = 1.5;

impl MlsSamples {
    /// Samples from explicit arrays (each `#P` long). Samples with a non-finite
    /// position, normal or weight, a zero normal, or a weight <= 0 are left out.
    pub fn new(points: &[[f32; 3]], normals: &[[f32; 3]], weights: &[f32], radii: &[f32]) -> Self {
        let (points, normals, weights, radii) = usable_samples(points, normals, weights, radii);
        Self::from_normalized(points, normals, weights, radii)
    }

    /// Samples from arrays that already passed the checks of [`Self::new`] (finite,
    /// unit normals, weights and radii > 0), taken as they are: the normals are not
    /// normalised again, so a subset of a set's samples keeps their exact bits.
    pub fn from_normalized(
        points: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        weights: Vec<f32>,
        radii: Vec<f32>,
    ) -> Self {
        let h_max = radii.iter().cloned().fold(0.0, f32::max);
        let h_min = radii.iter().cloned().fold(f32::INFINITY, f32::min);
        let classes = classify(&points, &radii, h_min, h_max);
        MlsSamples {
            points,
            normals,
            weights,
            radii,
            h_max,
            h_min: if h_min.is_finite() { h_min } else { 0.0 },
            classes,
        }
    }

    /// All samples of `set` (which must have normals), with per-range-map weights
    /// (`weights[r]` has one value per sample of range map `r`; `None` = all 1) and
    /// support radii (`radii[r]` likewise; `None` = `h` for every sample).
    pub fn from_scan_set(
        set: &ScanSet,
        weights: Option<&[&[f32]]>,
        radii: Option<&[&[f32]]>,
        h: f32,
    ) -> Self {
        let mut p = Vec::with_capacity(set.num_samples());
        let mut n = Vec::with_capacity(set.num_samples());
        let mut w = Vec::with_capacity(set.num_samples());
        let mut r = Vec::with_capacity(set.num_samples());
        for (m, rm) in set.range_maps.iter().enumerate() {
            if !rm.has_normals() {
                continue;
            }
            p.extend_from_slice(&rm.points);
            n.extend_from_slice(&rm.normals);
            match weights {
                Some(ws) => w.extend_from_slice(ws[m]),
                None => w.extend(std::iter::repeat_n(1.0f32, rm.len())),
            }
            match radii {
                Some(rs) => r.extend_from_slice(rs[m]),
                None => r.extend(std::iter::repeat_n(h, rm.len())),
            }
        }
        Self::new(&p, &n, &w, &r)
    }

    /// The samples `index` (`#S` indices into these samples, in increasing order so
    /// that the subset keeps the set's order), bit for bit, with the set's smallest and
    /// largest radius (which the kernel and the radius classes depend on).
    pub fn subset(&self, index: &[u32]) -> Self {
        let pick = |v: &Vec<[f32; 3]>| index.iter().map(|&i| v[i as usize]).collect();
        let sub = Self::from_normalized(
            pick(&self.points),
            pick(&self.normals),
            index.iter().map(|&i| self.weights[i as usize]).collect(),
            index.iter().map(|&i| self.radii[i as usize]).collect(),
        );
        sub.with_radius_range(self.h_min, self.h_max)
    }

    /// The same samples with `h_min` and `h_max` set to those of a larger set they
    /// were taken from (so that a tile's kernel is the whole set's).
    pub fn with_radius_range(self, h_min: f32, h_max: f32) -> Self {
        if self.points.is_empty() || (self.h_min == h_min && self.h_max == h_max) {
            return self;
        }
        let classes = classify(&self.points, &self.radii, h_min, h_max);
        MlsSamples {
            h_min,
            h_max,
            classes,
            ..self
        }
    }

    /// Replaces the support radii (one per sample, in the order of [`Self::points`]).
    pub fn with_radii(self, radii: Vec<f32>) -> Self {
        assert_eq!(radii.len(), self.points.len(), "one radius per sample");
        let h_max = radii.iter().cloned().fold(0.0, f32::max);
        let h_min = radii.iter().cloned().fold(f32::INFINITY, f32::min);
        let classes = classify(&self.points, &radii, h_min, h_max);
        MlsSamples {
            radii,
            h_max,
            h_min: if h_min.is_finite() { h_min } else { 0.0 },
            classes,
            ..self
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// True when a sample of position `p`, normal `n` and weight `w` is usable (with any
/// finite radius > 0): finite, a non-zero normal and a weight > 0.
fn is_usable(p: &[f32; 3], n: &[f32; 3], w: f32) -> bool {
    let l = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    p.iter().all(|v| v.is_finite()) && l.is_finite() && l > 1e-12 && w.is_finite() && w > 0.0
}

/// Per-sample values of each range map (`values[r]`, one per sample of range map `r`,
/// or `None` for a range map without them) in the order of the samples
/// [`MlsSamples::from_scan_set`] keeps from `set` with the same `weights`, `radii` and
/// `h`: what carries a property the kernel does not need (colour) alongside them.
pub fn along_samples<T: Copy>(
    set: &ScanSet,
    weights: Option<&[&[f32]]>,
    radii: Option<&[&[f32]]>,
    h: f32,
    values: &[Option<&[T]>],
) -> Vec<Option<T>> {
    let mut out = Vec::new();
    for (m, rm) in set.range_maps.iter().enumerate() {
        if !rm.has_normals() {
            continue;
        }
        for (i, (p, n)) in rm.points.iter().zip(&rm.normals).enumerate() {
            let w = weights.map_or(1.0, |ws| ws[m][i]);
            let r = radii.map_or(h, |rs| rs[m][i]);
            if is_usable(p, n, w) && r.is_finite() && r > 0.0 {
                out.push(values[m].map(|v| v[i]));
            }
        }
    }
    out
}

/// The bounds of the samples [`MlsSamples::from_scan_set`] keeps from `set` with the
/// per-range-map `weights` (any radius > 0), without building them: what the voxel of a
/// `--resolution` is measured on, needed before the support radius and so before the
/// samples. `None` when it keeps none.
pub fn usable_bounds(set: &ScanSet, weights: Option<&[&[f32]]>) -> Option<Aabb> {
    let mut b: Option<Aabb> = None;
    for (m, rm) in set.range_maps.iter().enumerate() {
        if !rm.has_normals() {
            continue;
        }
        for (i, (p, n)) in rm.points.iter().zip(&rm.normals).enumerate() {
            let w = weights.map_or(1.0, |ws| ws[m][i]);
            if !is_usable(p, n, w) {
                continue;
            }
            let q = p.map(f64::from);
            match &mut b {
                Some(b) => b.grow(q),
                None => b = Some(Aabb { min: q, max: q }),
            }
        }
    }
    b
}

/// The samples [`MlsSamples::new`] keeps, in order, with unit normals: those with a
/// finite position, normal and weight, a non-zero normal, a weight > 0 and a radius > 0.
/// Each sample is judged alone, so the samples of a set can be filtered range map by
/// range map (the out-of-core path) with the same result.
#[allow(clippy::type_complexity)]
pub fn usable_samples(
    points: &[[f32; 3]],
    normals: &[[f32; 3]],
    weights: &[f32],
    radii: &[f32],
) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<f32>, Vec<f32>) {
    let keep: Vec<usize> = (0..points.len())
        .filter(|&i| {
            is_usable(&points[i], &normals[i], weights[i]) && radii[i].is_finite() && radii[i] > 0.0
        })
        .collect();
    let points: Vec<[f32; 3]> = keep.iter().map(|&i| points[i]).collect();
    let normals: Vec<[f32; 3]> = keep
        .iter()
        .map(|&i| {
            let n = normals[i];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            [n[0] / l, n[1] / l, n[2] / l]
        })
        .collect();
    let weights: Vec<f32> = keep.iter().map(|&i| weights[i]).collect();
    let radii: Vec<f32> = keep.iter().map(|&i| radii[i]).collect();
    (points, normals, weights, radii)
}

/// Splits the samples into classes of radii within [`CLASS_RATIO`] of each other.
fn classify(points: &[[f32; 3]], radii: &[f32], h_min: f32, h_max: f32) -> Vec<RadiusClass> {
    if points.is_empty() || h_max <= CLASS_RATIO * h_min {
        return vec![RadiusClass {
            h_max,
            tree: KdTree::new(points),
            index: None,
        }];
    }
    let class_of = |r: f32| ((r / h_min).ln() / CLASS_RATIO.ln()).floor().max(0.0) as usize;
    let count = class_of(h_max) + 1;
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (i, &r) in radii.iter().enumerate() {
        members[class_of(r).min(count - 1)].push(i as u32);
    }
    members
        .into_iter()
        .filter(|m| !m.is_empty())
        .map(|m| {
            let pts: Vec<[f32; 3]> = m.iter().map(|&i| points[i as usize]).collect();
            let h = m.iter().map(|&i| radii[i as usize]).fold(0.0, f32::max);
            RadiusClass {
                h_max: h,
                tree: KdTree::new(&pts),
                index: Some(m),
            }
        })
        .collect()
}
