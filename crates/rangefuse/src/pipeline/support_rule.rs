//! The support radius from the data (`smoothing auto`, docs/design.md section 6,
//! "Support from the data"): h chosen from the scanner noise that overlapping range
//! maps show once each pair is aligned on its own, and from the sample spacing.
//!
//! **The estimate.** The registration check ([`crate::register::assess_maps`], run by
//! `align auto` and, for this rule, by `align off` too) aligns each overlapping pair
//! on its own by ICP and measures the median point-to-plane distance of one range
//! map's drawn samples to the other (`PairEvidence::after`). With the pose error
//! removed, what is left is the two range maps' noise as the other sees it: for
//! independent Gaussian noise of deviation `sigma` along the normal on both, the
//! median of `|e_a - e_b|` is `0.674 sqrt(2) sigma = 0.954 sigma`; the simulated
//! scanner's noise is along the ray, so less along the normal, and the nearest sample
//! of the other range map is up to half a spacing aside. The factor
//! [`RESIDUAL_PER_NOISE`] is measured on `rangefuse simulate` campaigns of known
//! `--noise` (module constant). A range map's residual against itself (each sample
//! against its own neighbours) was rejected: real range maps' error is correlated
//! between neighbours, so it underestimates the noise several times (docs/design.md
//! section 5.1).
//!
//! **Global, not per range map.** The campaign's noise is the median of the pairs'
//! residuals: one figure, robust to a thin overlap or a pair whose ICP failed, and a
//! single h keeps the field, the tiles' halo and the radius classes as they are. A
//! per-range-map h would need the pairs' residuals split between their two range maps
//! (each pair measures both noises at once) and per-sample radii; not done.
//!
//! **The rule.** On the simulated bunny the best h grows as the cube root of the noise
//! (a local plane fit's bias grows as `h^2`, its averaged noise falls as `1 / h`):
//! `h / s = GAIN (sigma / s)^(1/3)`, at least [`FLOOR`] (nearly noise-free data: below
//! it the holes between samples open) and at most [`CEILING`] (the cost grows as
//! `h^2`). Without a measured pair (one range map, no overlap) h is the fixed default,
//! [`FALLBACK`].

use crate::io::json::Json;
use crate::register::AlignAssessment;

/// The median pair residual after each pair's own alignment at zero noise, in
/// spacings (the other range map's nearest sample aside on a curved surface): 0.0084
/// on the simulated bunny, subtracted in quadrature.
pub const RESIDUAL_FLOOR: f64 = 0.0084;

/// The residual per unit of the scanner's noise (`rangefuse simulate --noise`, along
/// the ray) at low noise: 0.773 on the simulated bunny (module docs).
pub const RESIDUAL_PER_NOISE: f64 = 0.773;

/// How the residual falls short of proportional as the noise grows (per spacing of
/// residual): the nearest sample of the other range map is the one whose noise
/// brought it nearest. Measured: residual `y = a x / (1 + c x)` with `a` =
/// [`RESIDUAL_PER_NOISE`] and `c = 0.826` for the noise `x` (both in spacings), so
/// `x = y / (a (1 - SATURATION y))`, `SATURATION = c / a = 1.069`.
pub const SATURATION: f64 = 1.069;

/// The largest noise the estimate reports, in spacings (a residual near a spacing
/// means more than the rule's ceiling anyway).
pub const MAX_NOISE: f64 = 10.0;

/// `h / s = GAIN (sigma / s)^(1/3)`.
pub const GAIN: f64 = 2.6;

/// The smallest h of the rule, in spacings.
pub const FLOOR: f64 = 0.75;

/// The largest h of the rule, in spacings.
pub const CEILING: f64 = 4.0;

/// h in spacings when nothing was measured (the fixed default, docs/design.md section 12).
pub const FALLBACK: f64 = 1.5;

/// How h is chosen: `smoothing` given (or its default), or `smoothing auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SmoothingMode {
    /// `smoothing` spacings ([`crate::pipeline::ReconstructParams::smoothing`]).
    #[default]
    Fixed,
    /// From the measured noise ([`support_from_evidence`]).
    Auto,
}

impl SmoothingMode {
    /// The option's word for the mode (`auto`) or `fixed`.
    pub fn name(self) -> &'static str {
        match self {
            SmoothingMode::Fixed => "fixed",
            SmoothingMode::Auto => "auto",
        }
    }
}

/// What `smoothing auto` measured and chose.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSupport {
    /// The h chosen, in spacings.
    pub smoothing: f64,
    /// The estimated noise `sigma`, world units (`None`: nothing measured).
    pub noise: Option<f64>,
    /// The median residual of the pairs after their own alignment, world units.
    pub residual: Option<f64>,
    /// The scan set's spacing `s`, world units.
    pub spacing: f64,
    /// The pairs measured.
    pub pairs: usize,
    /// The decision in one sentence, with its figures.
    pub reason: String,
}

/// The rule's h in spacings for a noise of `noise_per_spacing` spacings:
/// `clamp(GAIN x^(1/3), FLOOR, CEILING)`.
pub fn smoothing_for_noise(noise_per_spacing: f64) -> f64 {
    (GAIN * noise_per_spacing.max(0.0).cbrt()).clamp(FLOOR, CEILING)
}

/// The noise, in spacings, that a median pair residual of `residual` spacings means:
/// the floor removed in quadrature, then the measured relation inverted (constants
/// above), at most [`MAX_NOISE`].
pub fn noise_of_residual(residual: f64) -> f64 {
    let y = (residual * residual - RESIDUAL_FLOOR * RESIDUAL_FLOOR)
        .max(0.0)
        .sqrt();
    let d = 1.0 - SATURATION * y;
    if d <= y / (RESIDUAL_PER_NOISE * MAX_NOISE) {
        return MAX_NOISE;
    }
    y / (RESIDUAL_PER_NOISE * d)
}

/// `smoothing auto`'s choice from the registration check's evidence (`None` when it
/// did not run: no range map with normals).
pub fn support_from_evidence(evidence: Option<&AlignAssessment>) -> NoiseSupport {
    let spacing = evidence.map_or(0.0, |a| a.spacing);
    let mut residuals: Vec<f64> = evidence
        .map(|a| a.pairs.iter().map(|p| p.after.median).collect())
        .unwrap_or_default();
    residuals.retain(|r| r.is_finite());
    residuals.sort_by(f64::total_cmp);
    let pairs = residuals.len();
    if pairs == 0 || spacing <= 0.0 {
        return NoiseSupport::new(FALLBACK, None, spacing, 0);
    }
    // The lower median, so that the figure is one pair's (the same bits whatever the
    // order the pairs were measured in: they are sorted).
    let residual = residuals[(pairs - 1) / 2];
    let noise = noise_of_residual(residual / spacing) * spacing;
    NoiseSupport::new(
        smoothing_for_noise(noise / spacing),
        Some(residual),
        spacing,
        pairs,
    )
}

impl NoiseSupport {
    /// The choice of h `smoothing` (spacings) from the median pair residual `residual`
    /// (world units; `None` when nothing was measured) of `pairs` pairs, on a set of
    /// spacing `spacing`: the figures and the sentence (a plan file rebuilds it from
    /// its record).
    pub fn new(smoothing: f64, residual: Option<f64>, spacing: f64, pairs: usize) -> Self {
        let noise = residual.map(|r| noise_of_residual(r / spacing) * spacing);
        let reason = match (noise, residual) {
            (Some(noise), Some(residual)) => format!(
                "h = {smoothing:.3} spacings from the measured noise {noise:.3e} ({:.3} spacings: median residual {residual:.3e} of {pairs} pairs after their own alignment)",
                noise / spacing
            ),
            _ => format!(
                "h = {smoothing} spacings, the default: no overlapping pair to measure the noise on"
            ),
        };
        NoiseSupport {
            smoothing,
            noise,
            residual,
            spacing,
            pairs,
            reason,
        }
    }
}

impl NoiseSupport {
    /// The choice as JSON (the CLI's and Python's report).
    pub fn to_json(&self) -> Json {
        let opt = |v: Option<f64>| v.map_or(Json::Null, Json::from);
        Json::object()
            .with("mode", "auto")
            .with("smoothing", self.smoothing)
            .with("noise", opt(self.noise))
            .with(
                "noise_spacings",
                opt(self
                    .noise
                    .filter(|_| self.spacing > 0.0)
                    .map(|n| n / self.spacing)),
            )
            .with("residual", opt(self.residual))
            .with("spacing", self.spacing)
            .with("pairs", self.pairs)
            .with("reason", self.reason.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_grows_as_the_cube_root_between_its_bounds() {
        assert_eq!(smoothing_for_noise(0.0), FLOOR);
        assert_eq!(smoothing_for_noise(1e9), CEILING);
        assert!((smoothing_for_noise(0.125) - GAIN * 0.5).abs() < 1e-12);
        let mut last = 0.0;
        for k in 0..50 {
            let h = smoothing_for_noise(k as f64 * 0.02);
            assert!(h >= last);
            last = h;
        }
    }

    #[test]
    fn nothing_measured_is_the_fallback() {
        let s = support_from_evidence(None);
        assert_eq!((s.smoothing, s.noise, s.pairs), (FALLBACK, None, 0));
    }
}
