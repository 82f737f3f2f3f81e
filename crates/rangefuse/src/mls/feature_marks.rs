//! Where the samples' normals say a sharp edge or corner is (docs/design.md section
//! 6.2, `operator auto`, `extractor auto`): the weighted normal spread of the kernel at
//! a lattice corner, the corners above a threshold dilated by a number of cells, and
//! what that marking did, for the reports.
//!
//! The indicator at a point `p` is
//! `spread(p) = 1 - |sum_i phi_i(p) n_i| / sum_i phi_i(p)`,
//! from the kernel sums every operator takes there ([`KernelSums::normal`] and
//! [`KernelSums::sum`]): 0 where every sample in the support has the same normal, and
//! `1 - cos(theta / 2)` on the line where two planes whose normals differ by `theta`
//! meet with equal weight. On a smooth part it is the normals' noise and the curvature
//! over the kernel: about `<delta^2> / 2` for a normal noise of `delta` radians, and
//! `h^2 / (2 R^2)` on a sphere of radius `R` (the Gaussian's second moment is `h^2`).
//! The threshold ([`FeatureParams::spread`]) is chosen between the two (measured in
//! the design notes), and the marked corners are dilated by
//! [`FeatureParams::dilation`] cells so that the robust operator covers the whole
//! neighbourhood in which the smooth operator rounds an edge (about one support radius
//! either side), not only the corners nearest to it.
//!
//! Locality: a corner's spread depends on the samples within the kernel's reach of it,
//! its mark on the spreads of the corners within [`FeatureParams::dilation`] cells, so
//! a tile that evaluates the spread at the corners of every active cell within
//! `dilation + 1` cells of the cells it needs marks them as the whole lattice does
//! ([`FeatureParams::halo_cells`]).

use std::collections::HashSet;

use super::block::KernelSums;
use super::kernel::Neighborhood;
use super::samples::MlsSamples;
use crate::linalg::{dot, symmetric_eigen3, unit};
use crate::params::{check, ParamError};
use crate::spatial::LatticeBuildHasher;

/// Parameters of the feature marking of `operator auto` and `extractor auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureParams {
    /// A lattice corner is a feature seed when its normal spread is above this
    /// (dimensionless, 0 to 1). Default 0.03: between the spread of the real bunny's
    /// smooth surface (99.9th percentile of the corners near the surface: see the
    /// design notes, section 6.2) and the 0.034 a dihedral of Extended Marching Cubes'
    /// default feature angle (30 degrees between the normals) gives on its edge.
    pub spread: f64,
    /// The seeds are dilated by this many cells (Chebyshev distance on the lattice).
    /// Default 2.
    pub dilation: i32,
    /// A corner above the spread threshold is a seed only when splitting its normals
    /// into two planes ([`two_planes`]) leaves at most this fraction of the spread
    /// within the planes: an edge leaves only the noise, a curved part (normals
    /// turning continuously) about a quarter to a third of it (0.25 for normals spread
    /// evenly over an arc, 0.36 for a Gaussian spread), isolated stray normals most of
    /// it. Default 0.15.
    pub split: f64,
    /// ... and when each of the two planes' samples lie on it: the larger plane
    /// residual ([`TwoPlanes::residual`]) at most this many support radii. Default 0.2.
    pub residual: f64,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            spread: 0.03,
            dilation: 2,
            split: 0.15,
            residual: 0.2,
        }
    }
}

impl FeatureParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "feature_spread",
            self.spread,
            self.spread.is_finite() && self.spread > 0.0 && self.spread < 1.0,
            "must be between 0 and 1 (exclusive)",
        )?;
        check(
            "feature_dilation",
            f64::from(self.dilation),
            (0..=8).contains(&self.dilation),
            "must be between 0 and 8 cells",
        )?;
        check(
            "feature_residual",
            self.residual,
            self.residual.is_finite() && self.residual > 0.0,
            "must be a finite number > 0 (support radii)",
        )?;
        check(
            "feature_split",
            self.split,
            self.split.is_finite() && self.split > 0.0 && self.split <= 1.0,
            "must be in (0, 1]",
        )
    }

    /// True when a corner whose kernel's normal spread is `spread` (from the field's
    /// kernel sums) and whose two-plane split is `t` ([`two_planes`]) is a seed.
    pub fn seed(&self, spread: f64, t: &TwoPlanes) -> bool {
        spread > self.spread && t.within <= self.split * t.spread && t.residual <= self.residual
    }

    /// The cells beyond those a part of the lattice (a tile) extracts whose corners'
    /// spreads it must know to mark its own corners as the whole lattice does: a
    /// corner of a needed cell is within `dilation` of a seed, which is a corner of an
    /// active cell within `dilation + 1` cells.
    pub fn halo_cells(&self) -> i32 {
        self.dilation + 1
    }
}

/// The normal spread `1 - |sum phi_i n_i| / sum phi_i` of the kernel sums `k` (0 where
/// no sample reaches).
pub fn normal_spread(k: &KernelSums) -> f64 {
    if k.sum.is_nan() || k.sum <= 0.0 {
        return 0.0;
    }
    let n = k.normal;
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (1.0 - l / k.sum).clamp(0.0, 1.0)
}

/// The normals of the samples of `nb` split into two planes ([`two_planes`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TwoPlanes {
    /// The weighted spread `1 - |sum phi_i n_i| / sum phi_i`.
    pub spread: f64,
    /// What is left within the two groups, `1 - (|S_1| + |S_2|) / sum phi_i` with
    /// `S_g` the weighted sum of the normals of group `g`.
    pub within: f64,
    /// The larger of the two groups' plane residuals: the weighted RMS of
    /// `(x_i - m_g) . c_g` over group `g` (`m_g` its weighted centroid, `c_g` its mean
    /// normal), in multiples of the samples' mean support radius. Small when each
    /// group's positions lie on the plane its normals say (two faces meeting); large
    /// when a group's normals disagree with its positions (stray normals on a smooth
    /// part, which the robust operator would not help).
    pub residual: f64,
}

/// The normals of the samples of `nb` (a neighbourhood of `samples` at a point, with
/// its kernel values) split into two planes ([`TwoPlanes`]). The groups are two-means
/// clusters of the normals (by the nearer group mean direction, three rounds), started
/// from the sign of each normal's offset from the mean along the normals' principal
/// direction. All zero where no sample reaches. Where two planes meet, `within` is the
/// noise's share only; on a curved part it stays a good fraction of `spread`
/// ([`FeatureParams::split`]).
pub fn two_planes(samples: &MlsSamples, nb: &Neighborhood) -> TwoPlanes {
    let normal = |i: u32| samples.normals[i as usize].map(f64::from);
    let point = |i: u32| samples.points[i as usize].map(f64::from);
    let (mut w, mut s, mut hs) = (0.0f64, [0.0f64; 3], 0.0f64);
    for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
        let n = normal(i);
        w += phi;
        hs += phi * f64::from(samples.radii[i as usize]);
        for a in 0..3 {
            s[a] += phi * n[a];
        }
    }
    if w.is_nan() || w <= 0.0 {
        return TwoPlanes::default();
    }
    let len = |v: [f64; 3]| dot(v, v).sqrt();
    let spread = (1.0 - len(s) / w).clamp(0.0, 1.0);
    let m = s.map(|v| v / w);
    let mut c = [[0.0f64; 3]; 3];
    for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
        let n = normal(i);
        let d = [0, 1, 2].map(|a| n[a] - m[a]);
        for a in 0..3 {
            for b in 0..3 {
                c[a][b] += phi * d[a] * d[b] / w;
            }
        }
    }
    let (_, vecs) = symmetric_eigen3(c);
    let e = vecs[2];
    let mut side: Vec<bool> = nb
        .index
        .iter()
        .map(|&i| {
            let n = normal(i);
            dot([0, 1, 2].map(|a| n[a] - m[a]), e) >= 0.0
        })
        .collect();
    // Per group: the weight, the weighted sums of the normals and of the positions.
    let sums = |side: &[bool]| {
        let mut g = [(0.0f64, [0.0f64; 3], [0.0f64; 3]); 2];
        for ((&i, &phi), &t) in nb.index.iter().zip(&nb.phi).zip(side) {
            let (n, x) = (normal(i), point(i));
            let g = &mut g[usize::from(t)];
            g.0 += phi;
            for a in 0..3 {
                g.1[a] += phi * n[a];
                g.2[a] += phi * x[a];
            }
        }
        g
    };
    let mut g = sums(&side);
    for _ in 0..3 {
        let (Some(c0), Some(c1)) = (unit(g[0].1), unit(g[1].1)) else {
            break;
        };
        for (&i, t) in nb.index.iter().zip(side.iter_mut()) {
            let n = normal(i);
            *t = dot(n, c1) > dot(n, c0);
        }
        g = sums(&side);
    }
    let within = (1.0 - (len(g[0].1) + len(g[1].1)) / w).clamp(0.0, spread);
    // Each group's plane residual.
    let mut r2 = [0.0f64; 2];
    for ((&i, &phi), &t) in nb.index.iter().zip(&nb.phi).zip(&side) {
        let k = usize::from(t);
        let (wg, sn, sx) = g[k];
        let Some(cg) = unit(sn) else { continue };
        let x = point(i);
        let d = [0, 1, 2].map(|a| x[a] - sx[a] / wg);
        r2[k] += phi * dot(d, cg).powi(2) / wg;
    }
    let h = hs / w;
    let residual = r2[0].max(r2[1]).sqrt() / h;
    TwoPlanes {
        spread,
        within,
        residual,
    }
}

/// The marked lattice points: every lattice point within the dilation of a seed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeatureMarks {
    marked: HashSet<[i32; 3], LatticeBuildHasher>,
}

impl FeatureMarks {
    /// The lattice points within `dilation` cells (Chebyshev) of a seed of `seeds`.
    pub fn dilate(seeds: &[[i32; 3]], dilation: i32) -> Self {
        let mut marked = HashSet::with_capacity_and_hasher(
            seeds.len() * (2 * dilation as usize + 1),
            LatticeBuildHasher::default(),
        );
        for s in seeds {
            for dz in -dilation..=dilation {
                for dy in -dilation..=dilation {
                    for dx in -dilation..=dilation {
                        marked.insert([s[0] + dx, s[1] + dy, s[2] + dz]);
                    }
                }
            }
        }
        FeatureMarks { marked }
    }

    /// True when lattice point `k` is marked.
    pub fn contains(&self, k: [i32; 3]) -> bool {
        self.marked.contains(&k)
    }

    /// True when no point is marked.
    pub fn is_empty(&self) -> bool {
        self.marked.is_empty()
    }

    /// True when a corner of cell `c` (corners `c + {0, 1}^3`) is marked.
    pub fn cell(&self, c: [i32; 3]) -> bool {
        !self.marked.is_empty()
            && (0..8).any(|i| self.contains([c[0] + (i & 1), c[1] + (i >> 1 & 1), c[2] + (i >> 2)]))
    }

    /// True when the lattice point nearest to `p` (world units; lattice `origin +
    /// voxel * ijk`) is marked: which operator a mesh vertex takes its normal from
    /// (a crossing's nearest lattice point is an end of its edge, a feature vertex's a
    /// corner of its cell).
    pub fn near(&self, origin: [f64; 3], voxel: f64, p: [f64; 3]) -> bool {
        !self.marked.is_empty()
            && self.contains([0, 1, 2].map(|a| ((p[a] - origin[a]) / voxel).round() as i32))
    }
}

/// What the feature marking did (`operator auto` or `extractor auto`), for the reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeatureReport {
    /// The threshold on the spread.
    pub spread: f64,
    /// The dilation, cells.
    pub dilation: i32,
    /// The two-plane test's share ([`FeatureParams::split`]).
    pub split: f64,
    /// Corners whose spread is above the threshold and whose two-plane split passes
    /// (the seeds).
    pub seeds: usize,
    /// Corners marked (the seeds dilated), of the corners evaluated.
    pub marked: usize,
    /// Corners evaluated with the robust operator (the marked ones, with `operator
    /// auto`; 0 otherwise).
    pub robust_corners: usize,
    /// Active cells with a marked corner (Extended Marching Cubes' feature vertices
    /// only there with `extractor auto`).
    pub feature_cells: usize,
    /// Mesh vertices whose nearest lattice point is marked (their normals from the
    /// robust operator with `operator auto`), counted before the clean-up.
    pub marked_vertices: usize,
    /// Percentiles 50, 90, 99, 99.9 and the largest spread of the corners within one
    /// cell of the surface (defined, `|d| < voxel`).
    pub spread_percentiles: [f64; 5],
    /// Corners within one cell of the surface.
    pub near_corners: usize,
    /// Corners above the spread threshold (before the two-plane test).
    pub above: usize,
    /// Percentiles 10, 50, 90 of `within / spread` ([`two_planes`]) over the corners
    /// above the spread threshold.
    pub split_percentiles: [f64; 3],
    /// The two-plane test's largest plane residual ([`FeatureParams::residual`]).
    pub residual: f64,
    /// Percentiles 10, 50, 90 of the two planes' residual ([`TwoPlanes::residual`])
    /// over the corners above the spread threshold.
    pub residual_percentiles: [f64; 3],
    /// The step between the two fields where they meet: at the marked corners within
    /// one cell of the surface that have an unmarked corner next to them (one cell
    /// along an axis), `|d_robust - d_smooth|` in cells, the median and the largest
    /// (and how many such corners), with `operator auto`.
    pub seam_step: (f64, f64, usize),
    /// The lattice's origin (world position of lattice point (0, 0, 0), scan set
    /// frame) and the marked lattice points, so that a report can tell which operator
    /// made each vertex ([`FeatureMarks::near`]).
    pub origin: [f64; 3],
    /// The marked lattice points.
    pub marks: FeatureMarks,
}

impl FeatureReport {
    /// For each of `vertices` (scan set frame), whether it is marked: its nearest
    /// lattice point on the lattice of cell `voxel` is ([`FeatureMarks::near`]).
    pub fn marked(&self, voxel: f64, vertices: &[[f32; 3]]) -> Vec<bool> {
        vertices
            .iter()
            .map(|v| self.marks.near(self.origin, voxel, v.map(f64::from)))
            .collect()
    }
}

/// Percentiles 50, 90, 99, 99.9 and 100 of `v` (sorted in place; zeros when empty).
pub fn spread_percentiles(v: &mut [f64]) -> [f64; 5] {
    if v.is_empty() {
        return [0.0; 5];
    }
    v.sort_unstable_by(f64::total_cmp);
    [0.5, 0.9, 0.99, 0.999, 1.0].map(|q| {
        let i = ((v.len() - 1) as f64 * q).round() as usize;
        v[i.min(v.len() - 1)]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sums(normals: &[([f64; 3], f64)]) -> KernelSums {
        let mut k = KernelSums {
            sum: 0.0,
            coverage: 0.0,
            nearest: 0.0,
            count: 0.0,
            normal: [0.0; 3],
            plane: 0.0,
        };
        for (n, w) in normals {
            k.sum += w;
            for a in 0..3 {
                k.normal[a] += w * n[a];
            }
        }
        k
    }

    #[test]
    fn the_spread_of_two_planes_is_one_minus_the_half_angle_cosine() {
        assert_eq!(normal_spread(&sums(&[([0.0, 0.0, 1.0], 2.0)])), 0.0);
        for deg in [30.0f64, 90.0] {
            let t = deg.to_radians();
            let k = sums(&[([0.0, 0.0, 1.0], 1.0), ([t.sin(), 0.0, t.cos()], 1.0)]);
            let want = 1.0 - (t / 2.0).cos();
            assert!((normal_spread(&k) - want).abs() < 1e-12, "{deg}");
        }
        assert_eq!(normal_spread(&sums(&[])), 0.0);
    }

    #[test]
    fn marks_are_the_seeds_dilated() {
        let m = FeatureMarks::dilate(&[[0, 0, 0]], 2);
        assert!(m.contains([2, -2, 2]) && !m.contains([3, 0, 0]));
        assert!(m.cell([2, 2, 2]) && m.cell([-3, -3, -3]) && !m.cell([3, 0, 0]));
        assert!(m.near([0.0; 3], 0.5, [1.2, 0.0, -0.9]));
        assert!(!m.near([0.0; 3], 0.5, [1.3, 0.0, 0.0]));
        assert!(!FeatureMarks::default().cell([0, 0, 0]));
        let mut v = vec![3.0, 1.0, 2.0];
        assert_eq!(spread_percentiles(&mut v), [2.0, 3.0, 3.0, 3.0, 3.0]);
    }
}
