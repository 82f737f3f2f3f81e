//! Robust point-to-plane ICP of one pair of range maps.
//!
//! Chen and Medioni, "Object modelling by registration of multiple range images"
//! (1992): minimise the distances of one range map's samples to the tangent planes of
//! their nearest samples on the other, linearised for small rotations and solved as a
//! 6 x 6 least-squares system per iteration. The samples and normals are those of the
//! range maps' matching surfaces ([`ScanSurface`]: a noisy range map's samples on the
//! surface fitted to their neighbours). Robustness: only samples away from both
//! scans' borders are matched (geodesic weight), matches with disagreeing normals are
//! dropped, the distance gate narrows to four times the median match distance, and the
//! residuals are weighted by Tukey's biweight with a scale of 1.4826 times their
//! median absolute value (an M-estimator; Zhang 1994 and Rusinkiewicz and Levoy 2001
//! discuss these choices).

use super::pairs::{matches_among, Match};
use super::params::AlignParams;
use super::surface::{Motion, ScanSurface};
use crate::linalg::{cross, distance, rotation_from_vector, solve_truncated};
use crate::scan::Aabb;

/// Directions of the 6 x 6 system with an eigenvalue below this fraction of the largest
/// are left unchanged (see [`icp_pair`]).
pub(crate) const STABLE: f64 = 1e-3;

/// What the ICP of a pair found.
#[derive(Debug, Clone)]
pub struct IcpResult {
    /// The motion that brings the source onto the target (stored frame).
    pub motion: Motion,
    /// Iterations run.
    pub iterations: usize,
    /// True when the last update was below the tolerance.
    pub converged: bool,
    /// Matches in the last iteration.
    pub matches: usize,
    /// Source samples with a non-zero robust weight in the last iteration.
    pub inliers: Vec<u32>,
    /// Why the ICP stopped early without a usable result, if it did.
    pub failure: Option<String>,
    /// How far the last iteration's update moved the source: the largest displacement
    /// of its bounding box's corners, world units (0 before any update).
    pub last_step: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    v[mid]
}

/// The largest distance by which `update` moves a corner of the box `b` moved by `m`
/// (a rigid motion moves no point of the moved box farther than one of its corners).
fn step_size(update: &Motion, m: &Motion, b: &Aabb) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 0..8 {
        let p = [0, 1, 2].map(|a| if k >> a & 1 == 0 { b.min[a] } else { b.max[a] });
        let x = m.apply(p);
        worst = worst.max(distance(update.apply(x), x));
    }
    worst
}

/// Aligns `src` to `dst` (which stays put) from their current positions; `spacing` is
/// the scan set's sample spacing (world units), the unit of the lengths in `params`.
/// Sequential and deterministic.
pub fn icp_pair(
    src: &ScanSurface,
    dst: &ScanSurface,
    spacing: f64,
    params: &AlignParams,
) -> IcpResult {
    icp_pair_from(src, dst, spacing, params, None)
}

/// [`icp_pair`], with the first iteration's matches given when the caller has them:
/// `first`, `src`'s drawn samples matched on `dst` as they lie within
/// `params.max_distance` spacings (normals within `params.max_normal_angle`) and
/// those whose nearest sample on `dst` lies that near
/// ([`super::pairs::AtRest::take_first`]), which are what the first iteration
/// computes; the result is the same, bit for bit.
pub(crate) fn icp_pair_from(
    src: &ScanSurface,
    dst: &ScanSurface,
    spacing: f64,
    params: &AlignParams,
    mut first: Option<(Vec<Match>, Vec<u32>)>,
) -> IcpResult {
    let cos_max = params.max_normal_angle.to_radians().cos();
    let (gate_min, gate_max) = (params.min_distance * spacing, params.max_distance * spacing);
    let mut gate = gate_max;
    let mut m = Motion::identity();
    let mut out = IcpResult {
        motion: m,
        iterations: 0,
        converged: false,
        matches: 0,
        inliers: Vec::new(),
        failure: None,
        last_step: 0.0,
    };
    // The samples whose nearest sample on `dst` lay within `gate_max` at the start:
    // after a motion that moves no sample farther than `d`, a sample outside them is
    // farther than `gate_max - d` from every sample of `dst`, so while that exceeds
    // the gate it cannot match and is not queried (the same matches as querying all).
    let mut near: Option<Vec<u32>> = None;
    for it in 0..params.iterations {
        out.iterations = it + 1;
        let found = match &near {
            None => {
                let (found, n) = first
                    .take()
                    .unwrap_or_else(|| matches_among(src, dst, &m, gate, cos_max, &src.subset));
                near = Some(n);
                found
            }
            Some(n) => {
                let moved = src
                    .bounds
                    .as_ref()
                    .map_or(f64::INFINITY, |b| m.displacement(b));
                let among = if gate_max * (1.0 - 1e-4) - moved >= gate {
                    n
                } else {
                    &src.subset
                };
                matches_among(src, dst, &m, gate, cos_max, among).0
            }
        };
        out.matches = found.len();
        if found.len() < params.min_matches {
            out.failure = Some(format!(
                "{} matches in iteration {} (at least {} needed)",
                found.len(),
                it + 1,
                params.min_matches
            ));
            return out;
        }
        let sigma =
            (1.4826 * median(found.iter().map(|f| f.2.abs()).collect())).max(0.01 * spacing);
        let c = 4.685 * sigma;
        // Weighted centroid of the moved samples: the rotation is linearised about it.
        let mut centre = [0.0; 3];
        let mut wsum = 0.0;
        let mut rows = Vec::with_capacity(found.len());
        for &(i, j, r, _) in &found {
            let u = r / c;
            if u.abs() >= 1.0 {
                continue;
            }
            let w = (1.0 - u * u).powi(2);
            let x = m.apply(src.point(i));
            for k in 0..3 {
                centre[k] += w * x[k];
            }
            wsum += w;
            rows.push((i, x, dst.normal(j), r, w));
        }
        if rows.len() < 6 || wsum <= 0.0 {
            out.failure = Some(format!("{} inliers in iteration {}", rows.len(), it + 1));
            return out;
        }
        let centre = centre.map(|v| v / wsum);
        // Rotations are scaled by the RMS lever arm so that the six unknowns are on one
        // scale; directions the pair does not constrain (a plane sliding on a plane, a
        // cylinder turning about its axis: eigenvalues below STABLE of the largest,
        // Gelfand et al., "Geometrically stable sampling for the ICP algorithm", 3DIM
        // 2003) get no update, so that the pair never drifts along them.
        let arm2 = rows
            .iter()
            .map(|r| (0..3).map(|k| (r.1[k] - centre[k]).powi(2)).sum::<f64>() * r.4)
            .sum::<f64>()
            / wsum;
        let scale = arm2.sqrt().max(spacing);
        let mut a = [0.0f64; 36];
        let mut b = [0.0f64; 6];
        for &(_, x, n, r, w) in &rows {
            let arm = [x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]];
            let rc = cross(arm, n);
            let jrow = [
                rc[0] / scale,
                rc[1] / scale,
                rc[2] / scale,
                n[0],
                n[1],
                n[2],
            ];
            for p in 0..6 {
                b[p] -= w * r * jrow[p];
                for q in 0..6 {
                    a[p * 6 + q] += w * jrow[p] * jrow[q];
                }
            }
        }
        let Some((mut d, _)) = solve_truncated(&a, &b, STABLE) else {
            out.failure = Some(format!("singular system in iteration {}", it + 1));
            return out;
        };
        for v in d.iter_mut().take(3) {
            *v /= scale;
        }
        let omega = [d[0], d[1], d[2]];
        let tau = [d[3], d[4], d[5]];
        let update = Motion::about(rotation_from_vector(omega), centre, tau);
        out.last_step = src
            .bounds
            .as_ref()
            .map_or(0.0, |b| step_size(&update, &m, b));
        m = update.after(&m);
        out.motion = m;
        out.inliers = rows.iter().map(|r| r.0).collect();
        gate = (4.0 * median(found.iter().map(|f| f.3).collect())).clamp(gate_min, gate_max);
        let step_rot = (omega[0].powi(2) + omega[1].powi(2) + omega[2].powi(2)).sqrt();
        let step_t = (tau[0].powi(2) + tau[1].powi(2) + tau[2].powi(2)).sqrt();
        if step_rot < 1e-5 && step_t < 1e-3 * spacing {
            out.converged = true;
            break;
        }
    }
    out
}
