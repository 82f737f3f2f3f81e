//! Which aligned pairs the global solve may trust: a pair whose ICP did not converge,
//! or whose residual after its own alignment stays far above the other pairs', is
//! dropped from the pose graph for the round ([`screen_pairs`]), and reported (its
//! `PairStatus::Excluded` reason, a warning).
//!
//! Pulli's global solve (`pose_graph.rs`) is a least-squares fit of every pair's
//! virtual point pairs: one pair aligned to a wrong minimum pulls its two range maps
//! (and through them the whole set) towards it, with the weight of its overlap. Two
//! signs that a pair's alignment is wrong, both from the pair alone:
//!
//! - its ICP ran all its iterations and its last update still moved the source by more
//!   than [`UNCONVERGED_STEP`] (1) spacings: it is sliding, not at a minimum. Running
//!   out of iterations alone is no sign: on the Stanford bunny 4 to 6 of the 28 good
//!   pairs do (their updates alternate as the gate narrows), with last updates of up
//!   to 0.26 spacings (largest displacement of the source's box corners); on the happy
//!   buddha 2 or 3 of 10, up to 0.03; on the simulated campaigns of the tests up to
//!   0.02. One spacing leaves 4 times the largest measured.
//! - its residual after the alignment (the median point-to-plane distance of the
//!   source's drawn samples to the target, within the widest gate, at the pair's own
//!   motion) is more than [`DROP_RESIDUAL_RATIO`] (4) times the median of the round's
//!   usable pairs' (the median at least [`RESIDUAL_FLOOR`] spacings, so that
//!   noise-free data, whose residuals are all near zero, drops nothing). Registered
//!   range maps disagree by their noise and their own distortion, which varies little
//!   between pairs: the largest pair's residual is 1.24 times the median pair's on the
//!   bunny, 1.25 on the buddha, 1.10 to 1.21 on the simulated campaigns of the tests
//!   (`tests/register.rs`); a pair aligned to a wrong minimum, or two surfaces that
//!   are not the same, keeps a residual of the order of their distance (64 times the
//!   median for the rippled copy of `tests/register.rs`). 4 leaves more than 3 times
//!   the spread measured. With fewer than [`MIN_PAIRS_TO_COMPARE`] (3) pairs there is
//!   no majority to compare with and this test is not made.
//!
//! Neither rule drops a pair on the bunny, the buddha or the simulated campaigns: the
//! refinement's poses there are those from before the rules, bit for bit.

use super::icp::IcpResult;
use super::pairs::{matches, summary};
use super::surface::ScanSurface;

/// A pair whose residual after its alignment exceeds this many times the median
/// pair's is dropped (module docs).
pub const DROP_RESIDUAL_RATIO: f64 = 4.0;

/// The smallest median residual the ratio is taken against, in spacings.
pub const RESIDUAL_FLOOR: f64 = 0.005;

/// A pair whose ICP ran all its iterations and whose last update still moved the
/// source by more than this many spacings has not converged (module docs).
pub const UNCONVERGED_STEP: f64 = 1.0;

/// The fewest pairs with a residual for the ratio test to be made.
pub const MIN_PAIRS_TO_COMPARE: usize = 3;

/// One pair's ICP as the screen sees it.
#[derive(Debug, Clone)]
pub(super) struct PairFit {
    /// ICP iterations run.
    pub(super) iterations: usize,
    /// Usable for the global solve, or why not.
    pub(super) verdict: Result<(), String>,
    /// The residual after the pair's own alignment (median absolute point-to-plane
    /// distance, world units), when it could be measured.
    pub(super) residual: Option<f64>,
}

impl PairFit {
    /// The fit of `src` on `dst` by `icp`, judged `verdict` so far (ICP failure, a
    /// motion too large); a fit that did not converge is refused here. The residual
    /// is measured within `radius`, normals within `cos_max` (cosine).
    pub(super) fn measure(
        src: &ScanSurface,
        dst: &ScanSurface,
        icp: &IcpResult,
        verdict: Result<(), String>,
        radius: f64,
        cos_max: f64,
        spacing: f64,
    ) -> Self {
        let verdict = verdict.and_then(|()| {
            if icp.converged || icp.last_step <= UNCONVERGED_STEP * spacing {
                Ok(())
            } else {
                Err(format!(
                    "its ICP did not converge: after {} iterations its last step still moved it by {:.3e} ({:.2} spacings, limit {UNCONVERGED_STEP})",
                    icp.iterations,
                    icp.last_step,
                    icp.last_step / spacing
                ))
            }
        });

        let residual = verdict.is_ok().then(|| {
            summary(
                matches(src, dst, &icp.motion, radius, cos_max)
                    .into_iter()
                    .map(|m| m.2.abs())
                    .collect(),
            )
            .map(|s| s.median)
        });
        PairFit {
            iterations: icp.iterations,
            verdict,
            residual: residual.flatten(),
        }
    }
}

/// Drops from `fits` (one round's pairs) those whose residual after alignment is more
/// than [`DROP_RESIDUAL_RATIO`] times the median of the usable ones' (at least
/// [`RESIDUAL_FLOOR`] times `spacing`); their verdict becomes the reason.
pub(super) fn screen_pairs(fits: &mut [&mut PairFit], spacing: f64) {
    let residuals: Vec<f64> = fits
        .iter()
        .filter(|f| f.verdict.is_ok())
        .filter_map(|f| f.residual)
        .collect();
    if residuals.len() < MIN_PAIRS_TO_COMPARE {
        return;
    }
    let Some(median) = summary(residuals).map(|s| s.median) else {
        return;
    };
    let reference = median.max(RESIDUAL_FLOOR * spacing);
    for f in fits.iter_mut() {
        if let (Ok(()), Some(r)) = (&f.verdict, f.residual) {
            if r > DROP_RESIDUAL_RATIO * reference {
                f.verdict = Err(format!(
                    "its residual after alignment {r:.3e} is {:.1} times the median pair's {median:.3e} (limit {DROP_RESIDUAL_RATIO})",
                    r / median.max(f64::MIN_POSITIVE)
                ));
            }
        }
    }
}
