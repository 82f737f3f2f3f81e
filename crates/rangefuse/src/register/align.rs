//! The registration refinement: rounds of pairwise ICP and the global solve.

use std::time::Instant;

use super::icp::icp_pair;
use super::pairs::{find_pairs, pair_residual, residual_summary, Overlap, ResidualSummary};
use super::params::AlignParams;
use super::pose_graph::{solve_poses, PointPairs};
use super::surface::{Motion, ScanSurface};
use super::RegisterError;
use crate::parallel;
use crate::progress::Progress;
use crate::scan::{move_range_map, Aabb, ScanSet};
use crate::weights::{compute_weights, scan_set_spacing, WeightParams, Weights};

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

pub(super) fn surfaces(
    set: &ScanSet,
    weights: &[Weights],
    params: &AlignParams,
) -> Vec<ScanSurface> {
    let idx: Vec<usize> = (0..set.range_maps.len()).collect();
    parallel::map_slice(&idx, |&i| {
        ScanSurface::new(
            &set.range_maps[i],
            i,
            &weights[i].geodesic_weight,
            params.min_weight,
            params.samples,
            params.seed,
        )
    })
}

pub(super) fn residuals(
    s: &[ScanSurface],
    pairs: &[Overlap],
    radius: f64,
    angle: f64,
) -> Vec<Option<ResidualSummary>> {
    parallel::map_slice(pairs, |o| pair_residual(&s[o.a], &s[o.b], radius, angle))
}

/// Refines the poses of `set`'s range maps (normals required), computing their
/// geodesic weights with the default weight parameters; see [`align_with_weights`].
pub fn align(
    set: &mut ScanSet,
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignReport, RegisterError> {
    check(set, params)?;
    let weights = compute_weights(set, &WeightParams::default(), progress);
    align_with_weights(set, &weights, params, progress)
}

fn check(set: &ScanSet, params: &AlignParams) -> Result<(), RegisterError> {
    params.validate()?;
    let n = set.range_maps.len();
    if n < 2 {
        return Err(RegisterError::TooFewRangeMaps(n));
    }
    if params.fixed >= n {
        return Err(RegisterError::NoSuchFixed {
            index: params.fixed,
            count: n,
        });
    }
    if let Some(rm) = set
        .range_maps
        .iter()
        .find(|r| !r.has_normals() && !r.is_empty())
    {
        return Err(RegisterError::NoNormals(rm.name.clone()));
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
    check(set, params)?;
    let start = Instant::now();
    let n = set.range_maps.len();
    let spacing = scan_set_spacing(weights);
    let radius = params.max_distance * spacing;
    let max_motion = params.max_motion * spacing;
    let angle = params.max_normal_angle;
    let input_bounds: Vec<Option<Aabb>> = set.range_maps.iter().map(|r| r.bounds()).collect();
    let mut warnings = Vec::new();

    let input = surfaces(set, weights, params);
    let pairs0 = find_pairs(
        &input,
        radius,
        angle,
        params.min_overlap,
        params.min_matches,
    );
    let before = residuals(&input, &pairs0, radius, angle);
    // The first round starts from the input poses: its surfaces and pairs are these.
    let mut first = Some((input, pairs0.clone()));

    let mut total = vec![Motion::identity(); n];
    let mut held: Vec<Option<String>> = vec![None; n];
    held[params.fixed] = Some("the fixed range map".into());
    let mut last_status: Vec<(PairStatus, usize)> =
        vec![(PairStatus::Excluded("not aligned".into()), 0); pairs0.len()];
    let mut rounds = 0;
    progress.start("align", params.rounds as u64);
    for _round in 0..params.rounds {
        rounds += 1;
        let (surf, pairs) = first.take().unwrap_or_else(|| {
            let surf = surfaces(set, weights, params);
            let pairs = find_pairs(&surf, radius, angle, params.min_overlap, params.min_matches);
            (surf, pairs)
        });
        let results = parallel::map_slice(&pairs, |o| {
            // The larger side of a pair is the target: more of the source lies on it.
            let r = icp_pair(&surf[o.a], &surf[o.b], spacing, params);
            let verdict = if let Some(f) = &r.failure {
                Err(f.clone())
            } else if let Some(b) = &surf[o.a].bounds {
                let d = r.motion.displacement(b);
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
            (r, verdict)
        });
        let mut pp = Vec::new();
        for (o, (r, verdict)) in pairs.iter().zip(&results) {
            let status = match verdict {
                Ok(()) => {
                    let step = (r.inliers.len() / params.pair_points).max(1);
                    let pa: Vec<[f64; 3]> = r
                        .inliers
                        .iter()
                        .step_by(step)
                        .map(|&i| surf[o.a].point(i))
                        .collect();
                    let nb = r
                        .inliers
                        .iter()
                        .step_by(step)
                        .map(|&i| r.motion.rotate(surf[o.a].normal(i)))
                        .collect();
                    let pb = pa.iter().map(|p| r.motion.apply(*p)).collect();
                    let weight = r.inliers.len() as f64 / pa.len().max(1) as f64;
                    pp.push(PointPairs {
                        a: o.a,
                        b: o.b,
                        pa,
                        pb,
                        nb,
                        weight,
                    });
                    PairStatus::Used
                }
                Err(why) => PairStatus::Excluded(why.clone()),
            };
            if let Some(k) = pairs0.iter().position(|q| q.a == o.a && q.b == o.b) {
                last_status[k] = (status, r.iterations);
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
                    set.range_maps[params.fixed].name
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
        let origin = set.origin;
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
            if let Some(b) = set.range_maps[k].bounds() {
                step = step.max(m.displacement(&b));
            }
            move_range_map(&mut set.range_maps[k], origin, &m.to_world(origin));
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

    let fin = surfaces(set, weights, params);
    let after = residuals(&fin, &pairs0, radius, angle);
    let mut pair_reports = Vec::with_capacity(pairs0.len());
    for (k, o) in pairs0.iter().enumerate() {
        let (status, iterations) = last_status[k].clone();
        if let PairStatus::Excluded(why) = &status {
            warnings.push(format!(
                "pair {} - {} left out: {why}",
                set.range_maps[o.a].name, set.range_maps[o.b].name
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
                    set.range_maps[k].name
                ));
            }
        }
        scans.push(ScanReport {
            name: set.range_maps[k].name.clone(),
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
