//! Which range maps overlap, and how far apart their surfaces are where they do.

use super::surface::{Motion, ScanSurface};
use crate::linalg::{dot, sub};
use crate::parallel;
use crate::scan::Aabb;

/// Two range maps that overlap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    /// First range map (index; `a < b`).
    pub a: usize,
    /// Second range map.
    pub b: usize,
    /// Fraction of `a`'s drawn samples with a match on `b`.
    pub fraction_a: f64,
    /// Fraction of `b`'s drawn samples with a match on `a`.
    pub fraction_b: f64,
    /// Matches of `a`'s drawn samples on `b`.
    pub matches_a: usize,
    /// Matches of `b`'s drawn samples on `a`.
    pub matches_b: usize,
}

impl Overlap {
    /// The larger of the two fractions (a small scan lying wholly on a large one
    /// overlaps it fully).
    pub fn fraction(&self) -> f64 {
        self.fraction_a.max(self.fraction_b)
    }
}

/// A match: `(source index, target index, signed point-to-plane residual, point
/// distance)`.
pub(crate) type Match = (u32, u32, f64, f64);

/// Matches of `src`'s drawn samples, moved by `motion`, on `dst`: nearest usable
/// sample within `radius` whose normal is within `cos_max` (cosine) of the moved
/// normal. Returns `(source index, target index, signed point-to-plane residual,
/// point distance)`.
pub(crate) fn matches(
    src: &ScanSurface,
    dst: &ScanSurface,
    motion: &Motion,
    radius: f64,
    cos_max: f64,
) -> Vec<Match> {
    matches_among(src, dst, motion, radius, cos_max, &src.subset).0
}

/// [`matches`] of the samples `among` (indices into `src`), and those of them whose
/// nearest sample on `dst`, usable or not, lies within `radius` (matched or not):
/// the only ones that can match within `radius - d` after a further motion of at most
/// `d` ([`super::icp_pair`] queries only them after its first iteration).
pub(crate) fn matches_among(
    src: &ScanSurface,
    dst: &ScanSurface,
    motion: &Motion,
    radius: f64,
    cos_max: f64,
    among: &[u32],
) -> (Vec<Match>, Vec<u32>) {
    let mut near = Vec::new();
    let found = among
        .iter()
        .filter_map(|&i| {
            let x = motion.apply(src.point(i));
            let (j, d) = dst.nearest_within(x, radius)?;
            near.push(i);
            if !dst.usable[j as usize] {
                return None;
            }
            let nq = dst.normal(j);
            if dot(motion.rotate(src.normal(i)), nq) < cos_max {
                return None;
            }
            Some((i, j, dot(nq, sub(x, dst.point(j))), d))
        })
        .collect();
    (found, near)
}

/// The pairs `(a, b)`, `a < b`, of range maps whose bounding boxes (`bounds`, one per
/// range map) come within `radius`: the only ones that can overlap. In increasing
/// `(a, b)`.
pub(crate) fn candidates(bounds: &[Option<Aabb>], radius: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for a in 0..bounds.len() {
        for b in a + 1..bounds.len() {
            if let (Some(ba), Some(bb)) = (&bounds[a], &bounds[b]) {
                let apart = (0..3)
                    .any(|k| ba.min[k] > bb.max[k] + radius || bb.min[k] > ba.max[k] + radius);
                if !apart {
                    out.push((a, b));
                }
            }
        }
    }
    out
}

/// The matches of a pair as it lies (no motion), both ways, within `radius` with
/// normals within `cos_max` (cosine), and the samples of `a` whose nearest sample on
/// `b` lies within `radius`: what the pair's overlap ([`overlap_of`]), its residual
/// ([`AtRest::residual`]) and the first iteration of its ICP
/// ([`super::icp::icp_pair_from`]) read, computed once for the three (each would
/// otherwise repeat the same nearest-sample queries).
pub(crate) struct AtRest {
    /// `a`'s drawn samples matched on `b`.
    pub ab: Vec<Match>,
    /// `a`'s drawn samples whose nearest sample on `b` lies within `radius`.
    pub near_ab: Vec<u32>,
    /// `b`'s drawn samples matched on `a`.
    pub ba: Vec<Match>,
}

impl AtRest {
    /// The matches of `sa` on `sb` and of `sb` on `sa` as they lie.
    pub(crate) fn of(sa: &ScanSurface, sb: &ScanSurface, radius: f64, cos_max: f64) -> Self {
        let id = Motion::identity();
        let (ab, near_ab) = matches_among(sa, sb, &id, radius, cos_max, &sa.subset);
        let ba = matches(sb, sa, &id, radius, cos_max);
        AtRest { ab, near_ab, ba }
    }

    /// [`pair_residual`] of the pair: both ways pooled, `a`'s first.
    pub(crate) fn residual(&self) -> Option<ResidualSummary> {
        summary(self.ab.iter().chain(&self.ba).map(|m| m.2.abs()).collect())
    }

    /// The residual of `a`'s matches on `b` alone.
    pub(crate) fn residual_ab(&self) -> Option<ResidualSummary> {
        summary(self.ab.iter().map(|m| m.2.abs()).collect())
    }

    /// What the first ICP iteration of `a` onto `b` reads (its matches and the samples
    /// near `b`), taken out of `self`.
    pub(crate) fn take_first(&mut self) -> (Vec<Match>, Vec<u32>) {
        (
            std::mem::take(&mut self.ab),
            std::mem::take(&mut self.near_ab),
        )
    }
}

/// How much range maps `a` and `b` (surfaces `sa`, `sb`) overlap as they lie: their
/// drawn samples matched within `radius`, normals within `cos_max` (cosine), both ways.
pub(crate) fn overlap(
    pair: (usize, usize),
    sa: &ScanSurface,
    sb: &ScanSurface,
    radius: f64,
    cos_max: f64,
) -> Overlap {
    overlap_of(pair, sa, sb, &AtRest::of(sa, sb, radius, cos_max))
}

/// [`overlap`] from the pair's matches as it lies.
pub(crate) fn overlap_of(
    (a, b): (usize, usize),
    sa: &ScanSurface,
    sb: &ScanSurface,
    rest: &AtRest,
) -> Overlap {
    let (ma, mb) = (rest.ab.len(), rest.ba.len());
    let frac = |m: usize, s: &ScanSurface| {
        if s.subset.is_empty() {
            0.0
        } else {
            m as f64 / s.subset.len() as f64
        }
    };
    Overlap {
        a,
        b,
        fraction_a: frac(ma, sa),
        fraction_b: frac(mb, sb),
        matches_a: ma,
        matches_b: mb,
    }
}

impl Overlap {
    /// True when the overlap is a pair: at least `min_overlap` of either range map's
    /// drawn samples and at least `min_matches` matches.
    pub(crate) fn is_pair(&self, min_overlap: f64, min_matches: usize) -> bool {
        self.fraction() >= min_overlap && self.matches_a.max(self.matches_b) >= min_matches
    }
}

/// The pairs of range maps that overlap by at least `min_overlap` (fraction of either
/// one's drawn samples matched within `radius`, normals within `max_normal_angle`
/// degrees) with at least `min_matches` matches; pairs in increasing `(a, b)`. Only
/// pairs whose bounding boxes come within `radius` are tested ([`candidates`]).
pub fn find_pairs(
    surfaces: &[ScanSurface],
    radius: f64,
    max_normal_angle: f64,
    min_overlap: f64,
    min_matches: usize,
) -> Vec<Overlap> {
    let cos_max = max_normal_angle.to_radians().cos();
    let bounds: Vec<Option<Aabb>> = surfaces.iter().map(|s| s.bounds).collect();
    let found = parallel::map_slice(&candidates(&bounds, radius), |&(a, b)| {
        overlap((a, b), &surfaces[a], &surfaces[b], radius, cos_max)
    });
    found
        .into_iter()
        .filter(|o| o.is_pair(min_overlap, min_matches))
        .collect()
}

/// Distance between two overlapping surfaces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResidualSummary {
    /// Median absolute point-to-plane distance, world units.
    pub median: f64,
    /// Mean absolute point-to-plane distance, world units.
    pub mean: f64,
    /// Matches measured.
    pub count: usize,
}

pub(crate) fn summary(mut r: Vec<f64>) -> Option<ResidualSummary> {
    if r.is_empty() {
        return None;
    }
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    let mid = r.len() / 2;
    r.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    Some(ResidualSummary {
        median: r[mid],
        mean,
        count: r.len(),
    })
}

/// The residual of a pair as it lies: absolute point-to-plane distances of the drawn
/// samples of each range map to their matches on the other (within `radius`, normals
/// within `max_normal_angle` degrees), both ways pooled. `None` when nothing matches.
pub fn pair_residual(
    a: &ScanSurface,
    b: &ScanSurface,
    radius: f64,
    max_normal_angle: f64,
) -> Option<ResidualSummary> {
    let cos_max = max_normal_angle.to_radians().cos();
    let id = Motion::identity();
    let mut r: Vec<f64> = matches(a, b, &id, radius, cos_max)
        .into_iter()
        .map(|m| m.2.abs())
        .collect();
    r.extend(
        matches(b, a, &id, radius, cos_max)
            .into_iter()
            .map(|m| m.2.abs()),
    );
    summary(r)
}

/// The residual of a whole set: the median of the pairs' median residuals (each pair
/// counts once however large), and the mean of their means.
pub fn residual_summary(pairs: &[ResidualSummary]) -> ResidualSummary {
    let medians: Vec<f64> = pairs.iter().map(|p| p.median).collect();
    let n = pairs.len();
    match summary(medians) {
        None => ResidualSummary::default(),
        Some(s) => ResidualSummary {
            median: s.median,
            mean: pairs.iter().map(|p| p.mean).sum::<f64>() / n as f64,
            count: pairs.iter().map(|p| p.count).sum(),
        },
    }
}
