//! Whether a campaign's registration needs refining: the evidence of the range maps
//! themselves, for `--align auto` ([`assess_alignment`]).
//!
//! Where two range maps overlap they disagree by their noise, by what each scanner
//! distorts on its own, and by their misregistration; only the last is what a rigid
//! motion removes. So each overlapping pair is aligned on its own (the robust ICP of
//! [`super::icp_pair`], at most [`CHECK_ITERATIONS`] iterations) and its residual (the
//! median point-to-plane distance of the drawn samples of one range map to the other,
//! [`super::pair_residual`]'s measure) is taken before and after: the pair's *ratio*
//! `before / after` is about 1 for a registered pair whatever its noise (the motion
//! finds nothing to remove) and grows with the misregistration.
//!
//! Why not the noise of each range map alone (its residual against itself, a sample
//! against its nearest neighbour on the same grid): real range maps are smooth at the
//! scale of a few samples, their error correlated between neighbours, so that figure
//! is several times smaller than what another range map sees. On the Stanford bunny as
//! registered by Stanford it put every range map at 1.4 to 2.6 times its own noise,
//! while the whole refinement lowers the median pair residual by 6 %: the disagreement
//! is the scans' own, not a pose.
//!
//! A range map's ratio is the median of the ratios of its pairs, so that one pair on a
//! thin overlap does not decide; the campaign needs refining when some range map's
//! ratio reaches [`REFINE_RATIO`], 2. Pairwise ICP on registered real range maps lowers
//! their residuals by up to about 1.5x by absorbing their own non-rigid error (1.53 on
//! the Stanford bunny as Stanford registered it, where refining makes the merge worse),
//! so the threshold sits above that; a rigid offset of about the residual's own scale
//! already gives 1.5 to 2 (a constant offset `d` between two sheets of residual
//! deviation `s` moves the median of `|r|` from `0.674 s` to `1.01 s` at `d = 0.8 s`),
//! and a misregistration that visibly degrades the merge far more. The figures measured
//! on real and simulated campaigns are in `docs/design.md` section 5.1.

use std::time::Instant;

use super::icp::icp_pair_from;
use super::map_source::{InMemoryMaps, MapSource};
use super::pairs::{candidates, matches, overlap_of, summary, AtRest, ResidualSummary};
use super::params::AlignParams;
use super::surface::Motion;
use super::RegisterError;
use crate::progress::Progress;
use crate::scan::{Aabb, ScanSet};
use crate::weights::Weights;

/// A range map's ratio from which [`assess_alignment`] says the registration needs
/// refining (see the module docs).
pub const REFINE_RATIO: f64 = 2.0;

/// The most ICP iterations of a pair's own alignment in the check.
pub const CHECK_ITERATIONS: usize = 10;

/// The most samples drawn per range map for the check.
pub const CHECK_SAMPLES: usize = 2000;

/// One overlapping pair's evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct PairEvidence {
    /// First range map (index).
    pub a: usize,
    /// Second range map (index).
    pub b: usize,
    /// Overlap: the larger fraction of drawn samples matched.
    pub overlap: f64,
    /// The residual of `a`'s drawn samples on `b` at the given poses.
    pub before: ResidualSummary,
    /// The same after aligning the pair on its own (`before` if that failed).
    pub after: ResidualSummary,
    /// `before.median / after.median`.
    pub ratio: f64,
    /// How far the pair's own alignment moved `a` (largest displacement of its
    /// bounding box's corners), world units.
    pub motion: f64,
}

/// One range map's evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanEvidence {
    /// Its name.
    pub name: String,
    /// The median ratio of its pairs (`None` without a measured pair).
    pub ratio: Option<f64>,
}

/// What [`assess_alignment`] found and decided.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignAssessment {
    /// The scan set's sample spacing, world units.
    pub spacing: f64,
    /// The threshold on a range map's ratio ([`REFINE_RATIO`]).
    pub threshold: f64,
    /// The overlapping pairs with a ratio, in increasing `(a, b)`.
    pub pairs: Vec<PairEvidence>,
    /// The range maps, in input order.
    pub scans: Vec<ScanEvidence>,
    /// The range map with the largest ratio, if any has one.
    pub worst: Option<usize>,
    /// True when the registration should be refined.
    pub needed: bool,
    /// The decision in one sentence, with the figure behind it.
    pub reason: String,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// The median of `v` (`None` when empty).
fn median(v: Vec<f64>) -> Option<f64> {
    summary(v).map(|s| s.median)
}

/// Measures whether `set`'s registration needs refining (module docs), from the range
/// maps' weights (`weights[i]` of range map `i`; the geodesic weights pick the drawn
/// samples away from the borders, as [`super::align`] does) and the matching parameters
/// of `params`. Deterministic for any thread count; the set is not changed.
pub fn assess_alignment(
    set: &ScanSet,
    weights: &[Weights],
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignAssessment, RegisterError> {
    assess_maps(&mut InMemoryMaps { set, weights }, params, progress)
}

/// [`assess_alignment`] on the range maps of any [`MapSource`], pair by pair (the
/// overlap, the residuals and each pair's ICP from the two surfaces alone): the same
/// assessment, bit for bit, whatever the source holds at once.
pub fn assess_maps<S: MapSource>(
    maps: &mut S,
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<AlignAssessment, S::Error> {
    params.validate()?;
    if let Some(name) = maps.without_normals() {
        return Err(RegisterError::NoNormals(name).into());
    }
    let start = Instant::now();
    let n = maps.len();
    let spacing = maps.spacing();
    let radius = params.max_distance * spacing;
    let angle = params.max_normal_angle;
    let cos_max = angle.to_radians().cos();
    progress.start("alignment check", 3);
    // The floor keeps noise-free data (a residual of 0) from dividing by zero.
    let floor = 1e-9 * spacing.max(f64::MIN_POSITIVE);
    let check = AlignParams {
        iterations: params.iterations.min(CHECK_ITERATIONS),
        samples: params.samples.min(CHECK_SAMPLES),
        match_fitted: false,
        ..params.clone()
    };
    let bounds: Vec<Option<Aabb>> = (0..n).map(|k| maps.bounds(k)).collect();
    progress.advance(1);
    let candidates = if n < 2 {
        Vec::new()
    } else {
        candidates(&bounds, radius)
    };
    progress.advance(1);
    let pairs: Vec<PairEvidence> = maps
        .pairwise(&candidates, &check, |pair, a, b| {
            let mut rest = AtRest::of(a, b, radius, cos_max);
            let o = overlap_of(pair, a, b, &rest);
            if !o.is_pair(params.min_overlap, params.min_matches) {
                return None;
            }
            let residual = |m: &Motion| {
                summary(
                    matches(a, b, m, radius, cos_max)
                        .into_iter()
                        .map(|r| r.2.abs())
                        .collect(),
                )
            };
            let before = rest.residual_ab()?;
            let icp = icp_pair_from(a, b, spacing, &check, Some(rest.take_first()));
            let after = if icp.failure.is_some() {
                before
            } else {
                residual(&icp.motion)?
            };
            Some(PairEvidence {
                a: o.a,
                b: o.b,
                overlap: o.fraction(),
                ratio: before.median.max(floor) / after.median.max(floor),
                before,
                after,
                motion: a
                    .bounds
                    .as_ref()
                    .map_or(0.0, |bb| icp.motion.displacement(bb)),
            })
        })?
        .into_iter()
        .flatten()
        .collect();
    progress.advance(1);
    progress.finish();
    let scans: Vec<ScanEvidence> = (0..n)
        .map(|k| ScanEvidence {
            name: maps.name(k),
            ratio: median(
                pairs
                    .iter()
                    .filter(|p| p.a == k || p.b == k)
                    .map(|p| p.ratio)
                    .collect(),
            ),
        })
        .collect();
    let worst = (0..n)
        .filter(|&k| scans[k].ratio.is_some())
        .max_by(|&a, &b| scans[a].ratio.unwrap().total_cmp(&scans[b].ratio.unwrap()));
    let (needed, reason) = match worst {
        _ if n < 2 => (false, "one range map: nothing to register".to_string()),
        None => (
            false,
            "no overlapping pair measured: nothing to register".to_string(),
        ),
        Some(k) => {
            let r = scans[k].ratio.unwrap();
            let typical = median(scans.iter().filter_map(|s| s.ratio).collect()).unwrap_or(r);
            let needed = r >= REFINE_RATIO;
            let verdict = if needed {
                "refining the registration"
            } else {
                "the registration is kept"
            };
            (
                needed,
                format!(
                    "aligning each overlapping pair on its own lowers its residual by {r:.2}x at most (range map {}; {typical:.2}x for the median range map), threshold {REFINE_RATIO}x: {verdict}",
                    scans[k].name
                ),
            )
        }
    };
    Ok(AlignAssessment {
        spacing,
        threshold: REFINE_RATIO,
        pairs,
        scans,
        worst,
        needed,
        reason,
        seconds: start.elapsed().as_secs_f64(),
    })
}

impl AlignAssessment {
    /// The assessment as JSON (the CLI's and Python's report): the decision, its
    /// reason and threshold, each range map's ratio and each pair's figures.
    pub fn to_json(&self) -> crate::io::json::Json {
        use crate::io::json::Json;
        let name = |k: usize| self.scans.get(k).map_or(k.to_string(), |s| s.name.clone());
        let pairs = self
            .pairs
            .iter()
            .map(|p| {
                Json::object()
                    .with("a", name(p.a))
                    .with("b", name(p.b))
                    .with("overlap", p.overlap)
                    .with("before", p.before.median)
                    .with("after", p.after.median)
                    .with("ratio", p.ratio)
                    .with("motion", p.motion)
            })
            .collect();
        let scans = self
            .scans
            .iter()
            .map(|s| {
                Json::object()
                    .with("name", s.name.as_str())
                    .with("ratio", s.ratio.map_or(Json::Null, Json::from))
            })
            .collect();
        Json::object()
            .with("needed", self.needed)
            .with("reason", self.reason.as_str())
            .with("threshold", self.threshold)
            .with(
                "worst",
                self.worst.map_or(Json::Null, |k| Json::from(name(k))),
            )
            .with("spacing", self.spacing)
            .with("scans", Json::Array(scans))
            .with("pairs", Json::Array(pairs))
            .with("seconds", self.seconds)
    }
}
