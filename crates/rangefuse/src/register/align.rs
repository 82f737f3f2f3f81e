//! The registration refinement: rounds of pairwise ICP and the global solve.

use std::time::Instant;

use super::icp::icp_pair_from;
use super::map_source::{InMemoryMaps, MapSource, MovableMaps};
use super::pair_screen::{screen_pairs, PairFit};
use super::pairs::{
    candidates, overlap_of, pair_residual, residual_summary, AtRest, Overlap, ResidualSummary,
};
use super::params::AlignParams;
use super::pose_graph::{solve_poses, PointPairs};
use super::surface::{Motion, ScanSurface};
use super::RegisterError;
use crate::progress::Progress;
use crate::scan::{Aabb, ScanSet};
use crate::weights::{compute_weights, WeightParams, Weights};

/// What became of a pair in the last round.
#[derive(Debug, Clone, PartialEq)]
pub enum PairStatus {
    /// Aligned and used in the global solve.
    Used,
    /// Left out: the reason (ICP diverged, too few matches or inliers, a motion
    /// beyond the limit).
    Excluded(String),
}

/// One overlapping pair in the report.
#[derive(Debug, Clone, PartialEq)]
pub struct PairReport {
    /// First range map (index).
    pub a: usize,
    /// Second range map (index).
    pub b: usize,
    /// Overlap at the input poses: the larger fraction of drawn samples matched.
    pub overlap: f64,
    /// Residual at the input poses.
    pub before: Option<ResidualSummary>,
    /// Residual at the refined poses.
    pub after: Option<ResidualSummary>,
    /// ICP iterations in the last round.
    pub iterations: usize,
    /// Used or excluded, and why.
    pub status: PairStatus,
}

/// One range map in the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanReport {
    /// Its name.
    pub name: String,
    /// Its total motion (stored frame), the identity when held or unpaired.
    pub motion: Motion,
    /// Largest displacement of its bounding box's corners by the motion, world units.
    pub displacement: f64,
    /// Rotation angle of the motion, degrees.
    pub rotation_deg: f64,
    /// Why it was held at its input pose, if it was (the fixed one, the first of a
    /// group not linked to the fixed one, a motion over the limit, no overlap).
    pub held: Option<String>,
}

/// Everything [`align`] found, to print as a table.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignReport {
    /// The scan set's sample spacing, world units (the unit of the parameters).
    pub spacing: f64,
    /// Rounds run.
    pub rounds: usize,
    /// The overlapping pairs found at the input poses, in increasing `(a, b)`.
    pub pairs: Vec<PairReport>,
    /// The range maps, in input order.
    pub scans: Vec<ScanReport>,
    /// Median over the pairs of their median residual, at the input poses.
    pub residual_before: ResidualSummary,
    /// The same at the refined poses.
    pub residual_after: ResidualSummary,
    /// One line per thing the user should know (pairs left out, range maps held).
    pub warnings: Vec<String>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Refines the poses of `set`'s range maps (normals required), computing their
/// geodesic weights with the default weight parameters; see [`align_with_weights`].
pub fn align(
    set: &mut ScanSet,
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignReport, RegisterError> {
    check(
        &InMemoryMaps {
            set: &*set,
            weights: &[],
        },
        params,
    )?;
    let weights = compute_weights(set, &WeightParams::default(), progress);
    align_with_weights(set, &weights, params, progress)
}

fn check<S: MapSource>(maps: &S, params: &AlignParams) -> Result<(), RegisterError> {
    params.validate()?;
    let n = maps.len();
    if n < 2 {
        return Err(RegisterError::TooFewRangeMaps(n));
    }
    if params.fixed >= n {
        return Err(RegisterError::NoSuchFixed {
            index: params.fixed,
            count: n,
        });
    }
    if let Some(name) = maps.without_normals() {
        return Err(RegisterError::NoNormals(name));
    }
    Ok(())
}

/// Refines the poses of `set`'s range maps in place (points, normals, viewpoints and
/// transforms move), given their weights (`weights[i]` of range map `i`; only the
/// geodesic weights are used, which a rigid motion does not change). The range map
/// `params.fixed` stays put. Deterministic for any thread count.
pub fn align_with_weights(
    set: &mut ScanSet,
    weights: &[Weights],
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignReport, RegisterError> {
    align_maps(&mut InMemoryMaps { set, weights }, params, progress)
}

/// One pair's work in a round of [`align_maps`], from the two surfaces alone.
struct RoundPair {
    overlap: Overlap,
    /// The residual at the input poses (first round only).
    before: Option<ResidualSummary>,
    fit: PairFit,
    /// The virtual point pairs of an aligned pair, for the global solve.
    points: Option<PointPairs>,
}

/// The pair `(a, b)` as it lies: `None` unless it overlaps ([`Overlap::is_pair`]);
/// else its overlap, its residual when `first`, its ICP, judged ([`PairFit`]), and
/// the virtual point pairs of a usable fit.
fn round_pair(
    (a, b): (usize, usize),
    sa: &ScanSurface,
    sb: &ScanSurface,
    first: bool,
    spacing: f64,
    params: &AlignParams,
) -> Option<RoundPair> {
    let radius = params.max_distance * spacing;
    let max_motion = params.max_motion * spacing;
    let angle = params.max_normal_angle;
    let cos_max = angle.to_radians().cos();
    let mut rest = AtRest::of(sa, sb, radius, cos_max);
    let overlap = overlap_of((a, b), sa, sb, &rest);
    if !overlap.is_pair(params.min_overlap, params.min_matches) {
        return None;
    }
    let before = if first { rest.residual() } else { None };
    // The larger side of a pair is the target: more of the source lies on it.
    let r = icp_pair_from(sa, sb, spacing, params, Some(rest.take_first()));
    let verdict = if let Some(f) = &r.failure {
        Err(f.clone())
    } else if let Some(bb) = &sa.bounds {
        let d = r.motion.displacement(bb);
        if d > 2.0 * max_motion {
            Err(format!(
                "ICP moved it by {d:.3e}, more than twice the largest motion {max_motion:.3e}"
            ))
        } else {
            Ok(())
        }
    } else {
        Err("no samples".into())
    };
    let fit = PairFit::measure(sa, sb, &r, verdict, radius, cos_max, spacing);
    let points = fit.verdict.is_ok().then(|| {
        let step = (r.inliers.len() / params.pair_points).max(1);
        let pa: Vec<[f64; 3]> = r
            .inliers
            .iter()
            .step_by(step)
            .map(|&i| sa.point(i))
            .collect();
        let nb = r
            .inliers
            .iter()
            .step_by(step)
            .map(|&i| r.motion.rotate(sa.normal(i)))
            .collect();
        let pb = pa.iter().map(|p| r.motion.apply(*p)).collect();
        let weight = r.inliers.len() as f64 / pa.len().max(1) as f64;
        PointPairs {
            a,
            b,
            pa,
            pb,
            nb,
            weight,
        }
    });
    Some(RoundPair {
        overlap,
        before,
        fit,
        points,
    })
}

/// [`align_with_weights`] on the range maps of any [`MapSource`]: the range maps are
/// touched pair by pair (the overlap, the residuals and each pair's ICP, from the two
/// surfaces alone) and moved one at a time, so a source that holds only the surfaces
/// of a few pairs at once gives the same poses, bit for bit, as one that holds all.
/// Each round, pairs whose ICP is not to be trusted are dropped from the global solve
/// ([`screen_pairs`]) and reported (their [`PairStatus::Excluded`] and a warning).
pub fn align_maps<S: MovableMaps>(
    maps: &mut S,
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignReport, S::Error> {
    check(maps, params)?;
    let start = Instant::now();
    let n = maps.len();
    let spacing = maps.spacing();
    let radius = params.max_distance * spacing;
    let max_motion = params.max_motion * spacing;
    let angle = params.max_normal_angle;
    let input_bounds: Vec<Option<Aabb>> = (0..n).map(|k| maps.bounds(k)).collect();
    let mut warnings = Vec::new();

    let mut pairs0: Vec<Overlap> = Vec::new();
    let mut before: Vec<Option<ResidualSummary>> = Vec::new();
    let mut total = vec![Motion::identity(); n];
    let mut held: Vec<Option<String>> = vec![None; n];
    held[params.fixed] = Some("the fixed range map".into());
    let mut last_status: Vec<(PairStatus, usize)> = Vec::new();
    let mut rounds = 0;
    progress.start("align", params.rounds as u64);
    for round in 0..params.rounds {
        rounds += 1;
        let first = round == 0;
        let bounds: Vec<Option<Aabb>> = (0..n).map(|k| maps.bounds(k)).collect();
        let mut found: Vec<RoundPair> = maps
            .pairwise(&candidates(&bounds, radius), params, |pair, sa, sb| {
                round_pair(pair, sa, sb, first, spacing, params)
            })?
            .into_iter()
            .flatten()
            .collect();
        if first {
            // The pairs at the input poses, which the report follows.
            pairs0 = found.iter().map(|p| p.overlap).collect();
            before = found.iter().map(|p| p.before).collect();
            last_status = vec![(PairStatus::Excluded("not aligned".into()), 0); pairs0.len()];
        }
        screen_pairs(
            &mut found.iter_mut().map(|p| &mut p.fit).collect::<Vec<_>>(),
            spacing,
        );
        let mut pp = Vec::new();
        for p in found {
            let o = p.overlap;
            let status = match (p.fit.verdict, p.points) {
                (Ok(()), Some(points)) => {
                    pp.push(points);
                    PairStatus::Used
                }
                (Ok(()), None) => PairStatus::Excluded("no point pairs".into()),
                (Err(why), _) => PairStatus::Excluded(why),
            };
            if let Some(k) = pairs0.iter().position(|q| q.a == o.a && q.b == o.b) {
                last_status[k] = (status, p.fit.iterations);
            }
        }
        // Every group of range maps linked by used pairs needs one held pose.
        let mut group: Vec<usize> = (0..n).collect();
        fn root(g: &mut [usize], mut x: usize) -> usize {
            while g[x] != x {
                g[x] = g[g[x]];
                x = g[x];
            }
            x
        }
        for p in &pp {
            let (ra, rb) = (root(&mut group, p.a), root(&mut group, p.b));
            if ra != rb {
                group[ra.max(rb)] = ra.min(rb);
            }
        }
        let mut anchored = vec![false; n];
        let mut linked = vec![false; n];
        for p in &pp {
            linked[p.a] = true;
            linked[p.b] = true;
        }
        for k in 0..n {
            if held[k].is_some() {
                let r = root(&mut group, k);
                anchored[r] = true;
            }
        }
        for k in 0..n {
            let r = root(&mut group, k);
            if !linked[k] && held[k].is_none() {
                held[k] = Some("no usable overlap with another range map".into());
            } else if !anchored[r] && held[k].is_none() {
                held[k] = Some(format!(
                    "first of a group of range maps not linked to the fixed range map {}",
                    maps.name(params.fixed)
                ));
                anchored[r] = true;
            }
        }
        // The global solve; range maps that would move too far are held, then again.
        let g = loop {
            let is_held: Vec<bool> = held.iter().map(Option::is_some).collect();
            let Some(g) = solve_poses(n, &pp, &is_held, 8) else {
                warnings.push("the global solve was degenerate; poses of this round kept".into());
                break vec![Motion::identity(); n];
            };
            let mut again = false;
            for k in 0..n {
                if is_held[k] {
                    continue;
                }
                let cum = g[k].after(&total[k]);
                let d = input_bounds[k]
                    .as_ref()
                    .map_or(0.0, |b| cum.displacement(b));
                if d > max_motion {
                    held[k] = Some(format!(
                        "the refinement would move it by {d:.3e}, more than the largest motion {max_motion:.3e} ({} spacings); raise max_motion to allow it",
                        params.max_motion
                    ));
                    again = true;
                }
            }
            if !again {
                break g;
            }
        };
        let mut step: f64 = 0.0;
        for k in 0..n {
            // A range map held this round after moving in earlier ones goes back.
            let m = if held[k].is_some() {
                total[k].inverse()
            } else {
                g[k]
            };
            if m == Motion::identity() {
                continue;
            }
            if let Some(b) = bounds[k] {
                step = step.max(m.displacement(&b));
            }
            maps.move_map(k, &m)?;
            total[k] = if held[k].is_some() {
                Motion::identity()
            } else {
                m.after(&total[k])
            };
        }
        progress.advance(1);
        if step < 0.01 * spacing {
            break;
        }
    }
    progress.finish();

    let pair_ids: Vec<(usize, usize)> = pairs0.iter().map(|o| (o.a, o.b)).collect();
    let after = maps.pairwise(&pair_ids, params, |_, sa, sb| {
        pair_residual(sa, sb, radius, angle)
    })?;
    let mut pair_reports = Vec::with_capacity(pairs0.len());
    for (k, o) in pairs0.iter().enumerate() {
        let (status, iterations) = last_status[k].clone();
        if let PairStatus::Excluded(why) = &status {
            warnings.push(format!(
                "pair {} - {} left out: {why}",
                maps.name(o.a),
                maps.name(o.b)
            ));
        }
        pair_reports.push(PairReport {
            a: o.a,
            b: o.b,
            overlap: o.fraction(),
            before: before[k],
            after: after[k],
            iterations,
            status,
        });
    }
    let mut scans = Vec::with_capacity(n);
    for k in 0..n {
        let m = total[k];
        if let Some(why) = &held[k] {
            if k != params.fixed {
                warnings.push(format!(
                    "range map {} held at its input pose: {why}",
                    maps.name(k)
                ));
            }
        }
        scans.push(ScanReport {
            name: maps.name(k),
            motion: m,
            displacement: input_bounds[k].as_ref().map_or(0.0, |b| m.displacement(b)),
            rotation_deg: m.angle().to_degrees(),
            held: held[k].clone(),
        });
    }
    let pooled = |v: &[Option<ResidualSummary>]| {
        residual_summary(&v.iter().flatten().copied().collect::<Vec<_>>())
    };
    Ok(AlignReport {
        spacing,
        rounds,
        residual_before: pooled(&before),
        residual_after: pooled(&after),
        pairs: pair_reports,
        scans,
        warnings,
        seconds: start.elapsed().as_secs_f64(),
    })
}

impl AlignReport {
    /// The report as JSON (`rangefuse align --json`): lengths in world units, range
    /// maps named by `names` (in input order).
    pub fn to_json(&self, names: &[String]) -> crate::io::json::Json {
        use crate::io::json::Json;
        let res = |r: &Option<ResidualSummary>| match r {
            None => Json::Null,
            Some(r) => Json::object()
                .with("median", r.median)
                .with("mean", r.mean)
                .with("count", r.count),
        };
        let name = |k: usize| names.get(k).cloned().unwrap_or_else(|| k.to_string());
        let pairs = self
            .pairs
            .iter()
            .map(|p| {
                let (status, why) = match &p.status {
                    PairStatus::Used => ("used", Json::Null),
                    PairStatus::Excluded(w) => ("excluded", Json::from(w.as_str())),
                };
                Json::object()
                    .with("a", name(p.a))
                    .with("b", name(p.b))
                    .with("overlap", p.overlap)
                    .with("before", res(&p.before))
                    .with("after", res(&p.after))
                    .with("iterations", p.iterations)
                    .with("status", status)
                    .with("reason", why)
            })
            .collect();
        let scans = self
            .scans
            .iter()
            .map(|s| {
                Json::object()
                    .with("name", s.name.as_str())
                    .with("displacement", s.displacement)
                    .with("rotation_deg", s.rotation_deg)
                    .with(
                        "translation",
                        Json::Array(s.motion.t.iter().map(|v| Json::from(*v)).collect()),
                    )
                    .with("held", s.held.as_deref().map_or(Json::Null, Json::from))
            })
            .collect();
        Json::object()
            .with("spacing", self.spacing)
            .with("rounds", self.rounds)
            .with("residual_before", res(&Some(self.residual_before)))
            .with("residual_after", res(&Some(self.residual_after)))
            .with("pairs", Json::Array(pairs))
            .with("scans", Json::Array(scans))
            .with(
                "warnings",
                Json::Array(
                    self.warnings
                        .iter()
                        .map(|w| Json::from(w.as_str()))
                        .collect(),
                ),
            )
            .with("seconds", self.seconds)
    }
}
