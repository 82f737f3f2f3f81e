//! The global misalignment measure (docs/design.md section 5; paper section 4.3): how far the
//! unweighted MLS operator moves a sample. Where two range maps of the same surface
//! disagree, projecting a sample of either sheet lands between them, so the shift is
//! about half their distance; where they agree (or where only one range map covers the
//! surface) it is about the scanner noise.
//!
//! 1. A random subset of all samples (a fraction, seeded; the draw of sample `i` is a
//!    hash of the seed and `i`, so the subset does not depend on the thread count) is
//!    projected with the surfel operator (c = 1/2, unweighted) over its `n` nearest
//!    samples of the whole scan set, with the Gaussian width set to half the distance
//!    to the `n`-th of them; the shift is the distance from the sample to the tangent
//!    plane at its projection, `|(x - p*) . n*|`.
//! 2. Spread: `k` times, every sample takes the largest value among itself and its
//!    nearest neighbours (Jacobi sweeps: each sweep reads the previous one, so the
//!    result is the same for any order and thread count).
//! 3. Fill: a sample still without a value takes the mean of the valued samples in its
//!    octree leaf (a cube of `leaf` spacings: the leaves of a one-level octree, hashed
//!    by their integer coordinates like the bricks of the sparse grid), or the value of
//!    the nearest valued sample when its leaf has none.
//!
//! The result is a length (world units) per sample. The adaptive support of the MLS
//! surface turns it into per-sample radii ([`adaptive_radii`]).

use std::collections::HashMap;
use std::time::Instant;

use crate::parallel;
use crate::progress::Progress;
use crate::random::Stream;
use crate::scan::ScanSet;
use crate::spatial::LatticeBuildHasher;
use crate::spatial::{KdTree, Neighbor};

use crate::params::ParamError;

/// Key of the [`crate::random`] stream that picks the measured samples.
const SUBSET_STREAM: u64 = 0x6d69_7361_6c69_676e;

/// Parameters of the misalignment measure.
#[derive(Debug, Clone)]
pub struct MisalignParams {
    /// Fraction of the samples that are projected. Default 0.1.
    pub fraction: f64,
    /// Seed of the random subset. Default 0.
    pub seed: u64,
    /// Neighbourhood size n of the projection. Default 32.
    pub neighbors: usize,
    /// Spreading sweeps k. Default 3.
    pub iterations: usize,
    /// Nearest neighbours each sample takes the maximum over while spreading. Default 8.
    pub spread_k: usize,
    /// Edge of an octree leaf for the fill, in median sample spacings. Default 8.
    pub leaf: f64,
}

impl Default for MisalignParams {
    fn default() -> Self {
        MisalignParams {
            fraction: 0.1,
            seed: 0,
            neighbors: 32,
            iterations: 3,
            spread_k: 8,
            leaf: 8.0,
        }
    }
}

impl MisalignParams {
    /// Checks every parameter before any work is done.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = ParamError::reject;
        if !(self.fraction.is_finite() && self.fraction > 0.0 && self.fraction <= 1.0) {
            return bad(
                "misalign_fraction",
                self.fraction.to_string(),
                "must be in (0, 1]",
            );
        }
        if !(3..=1024).contains(&self.neighbors) {
            return bad(
                "misalign_neighbors",
                self.neighbors.to_string(),
                "must be between 3 and 1024",
            );
        }
        if self.iterations > 1000 {
            return bad(
                "misalign_iterations",
                self.iterations.to_string(),
                "must be at most 1000",
            );
        }
        if !(1..=256).contains(&self.spread_k) {
            return bad(
                "misalign_spread_k",
                self.spread_k.to_string(),
                "must be between 1 and 256",
            );
        }
        if !(self.leaf.is_finite() && self.leaf > 0.0) {
            return bad(
                "misalign_leaf",
                self.leaf.to_string(),
                "must be a finite multiple of the spacing > 0",
            );
        }
        Ok(())
    }
}

/// The measure for every sample of a scan set.
#[derive(Debug, Clone, Default)]
pub struct Misalignment {
    /// Per range map, one value per sample (world units). Range maps without normals
    /// take no part and get zeros.
    pub values: Vec<Vec<f32>>,
    /// Samples projected.
    pub measured: usize,
    /// Samples valued by spreading (besides the measured ones).
    pub spread: usize,
    /// Samples valued from their octree leaf.
    pub from_leaf: usize,
    /// Samples valued from the nearest valued sample.
    pub from_nearest: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

impl Misalignment {
    /// All values of the scan set, range map after range map.
    pub fn flat(&self) -> Vec<f32> {
        self.values.iter().flatten().copied().collect()
    }
}

/// Computes the misalignment measure of `set` (whose range maps need normals), with
/// `spacing` the scan set's median sample spacing (world units).
pub fn misalignment(
    set: &ScanSet,
    spacing: f64,
    params: &MisalignParams,
    progress: &dyn Progress,
) -> Result<Misalignment, ParamError> {
    params.validate()?;
    Ok(measure_misalignment(set, spacing, params, progress))
}

/// [`misalignment`] with `params` already checked (by the caller's own parameters'
/// `validate`, so that a run checks them once).
pub(crate) fn measure_misalignment(
    set: &ScanSet,
    spacing: f64,
    params: &MisalignParams,
    progress: &dyn Progress,
) -> Misalignment {
    let t = Instant::now();
    let mut points = Vec::with_capacity(set.num_samples());
    let mut normals = Vec::with_capacity(set.num_samples());
    for rm in set.range_maps.iter().filter(|r| r.has_normals()) {
        points.extend_from_slice(&rm.points);
        normals.extend_from_slice(&rm.normals);
    }
    let n = points.len();
    let mut out = Misalignment::default();
    let mut value = vec![f32::NAN; n];
    if n > 0 {
        progress.start("misalignment", 4);
        let tree = KdTree::new(&points);
        let draws = Stream::new(params.seed, &[SUBSET_STREAM]);
        let chosen: Vec<u32> = (0..n as u32)
            .filter(|&i| draws.unit(i as u64) < params.fraction)
            .collect();
        let shifts = parallel::map_slice(&chosen, |&i| {
            let x = points[i as usize];
            let nb = tree.nearest(&x, params.neighbors);
            mls_shift(x, &nb, &points, &normals)
        });
        for (&i, s) in chosen.iter().zip(shifts) {
            value[i as usize] = s;
        }
        out.measured = chosen.len();
        progress.advance(1);

        if params.iterations > 0 && out.measured > 0 {
            let k = params.spread_k;
            let (knn, _) = tree.knn_of_indexed(&points, k);
            for _ in 0..params.iterations {
                value = parallel::map_indexed(n, |i| {
                    let mut m = value[i];
                    for &j in &knn[i * k..(i + 1) * k] {
                        if j != u32::MAX {
                            let v = value[j as usize];
                            // NaN (no value yet) never wins: f32::max ignores it.
                            m = m.max(v);
                        }
                    }
                    m
                });
            }
        }
        let valued = value.iter().filter(|v| !v.is_nan()).count();
        out.spread = valued - out.measured;
        progress.advance(1);

        if valued > 0 && valued < n {
            let (leaf, near) = fill(&points, &mut value, params.leaf * spacing.max(0.0));
            out.from_leaf = leaf;
            out.from_nearest = near;
        } else if valued == 0 {
            value.iter_mut().for_each(|v| *v = 0.0);
        }
        progress.advance(2);
        progress.finish();
    }
    let mut at = 0;
    for rm in &set.range_maps {
        if rm.has_normals() {
            out.values.push(value[at..at + rm.len()].to_vec());
            at += rm.len();
        } else {
            out.values.push(vec![0.0; rm.len()]);
        }
    }
    out.seconds = t.elapsed().as_secs_f64();
    out
}

/// Distance from `x` to the tangent plane of its projection with the unweighted surfel
/// operator over `nb` (its nearest samples, sorted by distance).
fn mls_shift(x: [f32; 3], nb: &[Neighbor], points: &[[f32; 3]], normals: &[[f32; 3]]) -> f32 {
    let Some(last) = nb.last() else {
        return 0.0;
    };
    let h = last.dist2.sqrt() as f64 / 2.0;
    if h.is_nan() || h <= 0.0 {
        return 0.0;
    }
    let c = 0.5;
    let inv_h2 = 1.0 / (h * h);
    let x64 = x.map(f64::from);
    let mut p = x64;
    let mut n = [0.0f64; 3];
    for it in 0..=8 {
        let mut phi = Vec::with_capacity(nb.len());
        let mut m = [0.0f64; 3];
        for e in nb {
            let xi = points[e.index as usize];
            let d2: f64 = (0..3).map(|a| (p[a] - xi[a] as f64).powi(2)).sum();
            let w = (-d2 * inv_h2).exp();
            let ni = normals[e.index as usize];
            for a in 0..3 {
                m[a] += w * ni[a] as f64;
            }
            phi.push(w);
        }
        let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        if l.is_nan() || l <= 1e-12 {
            return 0.0;
        }
        n = m.map(|v| v / l);
        if it == 8 {
            break;
        }
        let (mut num, mut den) = (0.0, 0.0);
        for (e, &w) in nb.iter().zip(&phi) {
            let (xi, ni) = (points[e.index as usize], normals[e.index as usize]);
            let d = [0, 1, 2].map(|a| p[a] - xi[a] as f64);
            let a = (0..3).map(|k| d[k] * ni[k] as f64).sum::<f64>();
            let b = (0..3).map(|k| n[k] * ni[k] as f64).sum::<f64>();
            let dn = (0..3).map(|k| d[k] * n[k]).sum::<f64>();
            num += w * ((1.0 - c) * a * b + c * dn);
            den += w * ((1.0 - c) * b * b + c);
        }
        if den.is_nan() || den <= 0.0 {
            return 0.0;
        }
        let t = -num / den;
        p = [0, 1, 2].map(|a| p[a] + t * n[a]);
        if t.abs() < 1e-4 * h {
            break;
        }
    }
    let s = ((x64[0] - p[0]) * n[0] + (x64[1] - p[1]) * n[1] + (x64[2] - p[2]) * n[2]).abs();
    if s.is_finite() {
        s as f32
    } else {
        0.0
    }
}

/// Gives every sample without a value (NaN) the mean of the valued samples of its leaf
/// (a cube of edge `leaf`), or the value of the nearest valued sample. Returns how many
/// came from leaves and how many from the nearest sample.
fn fill(points: &[[f32; 3]], value: &mut [f32], leaf: f64) -> (usize, usize) {
    let leaf = if leaf.is_finite() && leaf > 0.0 {
        leaf
    } else {
        f64::INFINITY
    };
    let key = |p: &[f32; 3]| -> [i32; 3] {
        if leaf.is_infinite() {
            return [0; 3];
        }
        p.map(|v| {
            (v as f64 / leaf)
                .floor()
                .clamp(i32::MIN as f64, i32::MAX as f64) as i32
        })
    };
    // Summed in index order, so the means are the same for any thread count.
    let mut leaves: HashMap<[i32; 3], (f64, u32), LatticeBuildHasher> = HashMap::default();
    for (p, v) in points.iter().zip(value.iter()) {
        if !v.is_nan() {
            let e = leaves.entry(key(p)).or_insert((0.0, 0));
            e.0 += *v as f64;
            e.1 += 1;
        }
    }
    let mut valued_idx = Vec::new();
    let mut valued_pts = Vec::new();
    for (i, v) in value.iter().enumerate() {
        if !v.is_nan() {
            valued_idx.push(i);
            valued_pts.push(points[i]);
        }
    }
    let mut from_leaf = 0;
    let mut orphans = Vec::new();
    for i in 0..points.len() {
        if value[i].is_nan() {
            match leaves.get(&key(&points[i])) {
                Some(&(sum, count)) if count > 0 => {
                    value[i] = (sum / count as f64) as f32;
                    from_leaf += 1;
                }
                _ => orphans.push(i),
            }
        }
    }
    if !orphans.is_empty() {
        let tree = KdTree::new(&valued_pts);
        let found = parallel::map_slice(&orphans, |&i| {
            tree.nearest(&points[i], 1)
                .first()
                .map(|nb| valued_idx[nb.index as usize])
        });
        for (&i, j) in orphans.iter().zip(found) {
            value[i] = j.map(|j| value[j]).unwrap_or(0.0);
        }
    }
    (from_leaf, orphans.len())
}

/// Per-sample support radii `h_i = clamp(kappa * m_i, h, h_max)` (docs/design.md section 5).
pub fn adaptive_radii(m: &[f32], kappa: f64, h: f64, h_max: f64) -> Vec<f32> {
    m.iter()
        .map(|&v| {
            let r = kappa * v as f64;
            if r.is_nan() {
                h as f32
            } else {
                r.clamp(h, h_max.max(h)) as f32
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use crate::scan::RangeMap;

    fn sheet(x0: f32, x1: f32, z: f32, s: f32) -> RangeMap {
        let mut pts = Vec::new();
        let w = ((x1 - x0) / s).round() as usize + 1;
        for j in 0..40 {
            for i in 0..w {
                pts.push([x0 + i as f32 * s, j as f32 * s, z]);
            }
        }
        let mut rm = RangeMap::from_points("sheet", pts);
        rm.normals = vec![[0.0, 0.0, 1.0]; rm.len()];
        rm
    }

    #[test]
    fn a_single_plane_has_no_shift_and_every_sample_gets_a_value() {
        let set = ScanSet {
            range_maps: vec![sheet(0.0, 1.0, 0.0, 0.01)],
            ..Default::default()
        };
        let m = misalignment(&set, 0.01, &MisalignParams::default(), &NoProgress).unwrap();
        assert_eq!(m.values[0].len(), set.num_samples());
        assert!(m.values[0].iter().all(|v| v.is_finite() && *v < 1e-6));
        assert!(m.measured > 0 && m.measured < set.num_samples() / 5);
    }

    #[test]
    fn deterministic_for_a_seed_and_any_thread_count() {
        let set = ScanSet {
            range_maps: vec![sheet(0.0, 0.6, 0.0, 0.01), sheet(0.4, 1.0, 0.004, 0.012)],
            ..Default::default()
        };
        let p = MisalignParams::default();
        let one = parallel::with_threads(1, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        let two = parallel::with_threads(2, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        let four = parallel::with_threads(4, || misalignment(&set, 0.01, &p, &NoProgress).unwrap());
        assert_eq!(one.values, two.values);
        assert_eq!(one.values, four.values);
        let other = misalignment(
            &set,
            0.01,
            &MisalignParams {
                seed: 5,
                ..p.clone()
            },
            &NoProgress,
        )
        .unwrap();
        assert_ne!(one.values, other.values);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let set = ScanSet::default();
        for p in [
            MisalignParams {
                fraction: 0.0,
                ..Default::default()
            },
            MisalignParams {
                fraction: f64::NAN,
                ..Default::default()
            },
            MisalignParams {
                neighbors: 1,
                ..Default::default()
            },
            MisalignParams {
                leaf: -1.0,
                ..Default::default()
            },
        ] {
            assert!(misalignment(&set, 0.01, &p, &NoProgress).is_err());
        }
    }

    #[test]
    fn radii_are_clamped() {
        let r = adaptive_radii(&[0.0, 0.1, 1.0, f32::NAN], 4.0, 0.5, 2.0);
        assert_eq!(r, vec![0.5, 0.5, 2.0, 0.5]);
        let r = adaptive_radii(&[0.3], 4.0, 0.5, 2.0);
        assert!((r[0] - 1.2).abs() < 1e-6);
    }
}
