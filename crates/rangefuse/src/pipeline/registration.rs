//! The registration step of a reconstruction (`align` `off`, `auto` or `on`): the
//! poses checked against the range maps' own noise ([`assess_alignment`]) and refined
//! ([`align_with_weights`]) when they disagree clearly beyond it, or always, before
//! the merge. The CLI's `reconstruct` and Python's `rangefuse.reconstruct` both run it.
//!
//! The weights computed for the check are the reconstruction's own (every weight is a
//! property of one range map's grid, which a rigid motion does not change): they are
//! handed on to the merge ([`super::reconstruct_with_weights`]) whether the poses are
//! kept or refined, so that `auto` costs only the check and a refinement does not
//! compute them twice. `on` computes them once at the poses given too, so `auto`
//! deciding to refine gives the bytes of `on`.

use std::time::Instant;

use super::params::AlignMode;
use crate::progress::Progress;
use crate::register::{
    align_maps, align_with_weights, assess_alignment, assess_maps, AlignAssessment, AlignParams,
    AlignReport, InMemoryMaps, MovableMaps, PairStatus, RegisterError,
};
use crate::scan::ScanSet;
use crate::weights::{compute_weights, WeightParams, Weights};

/// What the registration step did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Registration {
    /// The evidence and the decision (`auto` only).
    pub assessment: Option<AlignAssessment>,
    /// The refinement's report, when the poses were refined.
    pub refined: Option<AlignReport>,
    /// The check run for the noise alone (`align off` with `smoothing auto`,
    /// [`super::support_rule`]): its pairs' residuals; its decision is not used.
    pub noise_check: Option<AlignAssessment>,
    /// Stages run.
    pub stages: Stages,
}

/// Stages run, `(name, seconds)`.
pub type Stages = Vec<(String, f64)>;

/// The check of `auto` on `set` as it lies: the assessment, the weights (with
/// `weight_params`) and the stages.
pub fn check_registration(
    set: &ScanSet,
    params: &AlignParams,
    weight_params: &WeightParams,
    progress: &dyn Progress,
) -> Result<(AlignAssessment, Vec<Weights>, Stages), RegisterError> {
    let t = Instant::now();
    let weights = compute_weights(set, weight_params, progress);
    let mut stages = vec![("weights".to_string(), t.elapsed().as_secs_f64())];
    let a = assess_alignment(set, &weights, params, progress)?;
    stages.push(("alignment check".to_string(), a.seconds));
    Ok((a, weights, stages))
}

/// The refinement of `set`'s poses (moved in place) with the weights of the poses
/// given: its report, added to `r` with its stage.
pub fn refine_registration(
    set: &mut ScanSet,
    weights: &[Weights],
    params: &AlignParams,
    r: &mut Registration,
    progress: &dyn Progress,
) -> Result<(), RegisterError> {
    let t = Instant::now();
    let rep = align_with_weights(set, weights, params, progress)?;
    r.stages
        .push(("align".to_string(), t.elapsed().as_secs_f64()));
    r.refined = Some(rep);
    Ok(())
}

/// Runs the registration step on `set` (moved in place when refined). Returns what it
/// did and the weights it computed, for the merge to reuse (`None` with `off`).
pub fn register(
    set: &mut ScanSet,
    mode: AlignMode,
    params: &AlignParams,
    weight_params: &WeightParams,
    progress: &dyn Progress,
) -> Result<(Registration, Option<Vec<Weights>>), RegisterError> {
    register_step(set, mode, false, params, weight_params, progress)
}

/// [`register`], and with `measure_noise` the check run with `align off` too, for its
/// pairs' residuals alone (`smoothing auto`: [`Registration::noise_check`]).
pub fn register_step(
    set: &mut ScanSet,
    mode: AlignMode,
    measure_noise: bool,
    params: &AlignParams,
    weight_params: &WeightParams,
    progress: &dyn Progress,
) -> Result<(Registration, Option<Vec<Weights>>), RegisterError> {
    if mode == AlignMode::Off && !measure_noise {
        return Ok((Registration::default(), None));
    }
    let t = Instant::now();
    let weights = compute_weights(set, weight_params, progress);
    let name = match mode {
        AlignMode::On => "align weights",
        _ => "weights",
    };
    let mut stages = vec![(name.to_string(), t.elapsed().as_secs_f64())];
    let mut r = register_maps(
        &mut InMemoryMaps {
            set,
            weights: &weights,
        },
        mode,
        measure_noise,
        params,
        progress,
    )?;
    stages.append(&mut r.stages);
    r.stages = stages;
    Ok((r, Some(weights)))
}

/// The registration step on the range maps of any source (the weights already
/// computed): nothing with `off` (but the check, for its residuals alone, when
/// `measure_noise`); with `auto` the check ([`assess_maps`]) and, when it asks for
/// it, the refinement ([`align_maps`]); with `on` the refinement (and the check first
/// when `measure_noise`). The poses are the same, bit for bit, whatever the source
/// holds at once (the out-of-core plan runs it on its spools,
/// `out_of_core/registration.rs`).
pub fn register_maps<S: MovableMaps>(
    maps: &mut S,
    mode: AlignMode,
    measure_noise: bool,
    params: &AlignParams,
    progress: &dyn Progress,
) -> Result<Registration, S::Error> {
    let mut r = Registration::default();
    if measure_noise && mode != AlignMode::Auto {
        // At the poses given, before any refinement: each pair's residual after its
        // own alignment does not depend on them.
        let a = assess_maps(maps, params, progress)?;
        r.stages.push(("noise check".to_string(), a.seconds));
        r.noise_check = Some(a);
    }
    match mode {
        AlignMode::Off => return Ok(r),
        AlignMode::On => {}
        AlignMode::Auto => {
            let a = assess_maps(maps, params, progress)?;
            r.stages.push(("alignment check".to_string(), a.seconds));
            let needed = a.needed;
            r.assessment = Some(a);
            if !needed {
                return Ok(r);
            }
        }
    }
    let t = Instant::now();
    let rep = align_maps(maps, params, progress)?;
    r.stages
        .push(("align".to_string(), t.elapsed().as_secs_f64()));
    r.refined = Some(rep);
    Ok(r)
}

impl Registration {
    /// The registration as JSON (the reports of the CLI and Python): the mode, the
    /// check's evidence and decision, the refinement's report, and the pairs it dropped
    /// from the pose graph (`[a, b, reason]`, range maps by name).
    pub fn to_json(&self, mode: AlignMode) -> crate::io::json::Json {
        use crate::io::json::Json;
        let names: Vec<String> = match (&self.refined, &self.assessment) {
            (Some(rep), _) => rep.scans.iter().map(|s| s.name.clone()).collect(),
            (None, Some(a)) => a.scans.iter().map(|s| s.name.clone()).collect(),
            (None, None) => Vec::new(),
        };
        let name = |k: usize| names.get(k).cloned().unwrap_or_else(|| k.to_string());
        let dropped = self
            .dropped()
            .into_iter()
            .map(|(a, b, why)| {
                Json::Array(vec![
                    Json::from(name(a)),
                    Json::from(name(b)),
                    Json::from(why.as_str()),
                ])
            })
            .collect();
        Json::object()
            .with("mode", mode.name())
            .with(
                "check",
                self.assessment.as_ref().map_or(Json::Null, |a| a.to_json()),
            )
            .with(
                "refined",
                self.refined
                    .as_ref()
                    .map_or(Json::Null, |a| a.to_json(&names)),
            )
            .with("dropped", Json::Array(dropped))
    }

    /// The evidence of the pairs' residuals: the check of `auto`, or the one run for
    /// the noise alone.
    pub fn evidence(&self) -> Option<&AlignAssessment> {
        self.assessment.as_ref().or(self.noise_check.as_ref())
    }

    /// True when the poses were refined.
    pub fn moved(&self) -> bool {
        self.refined.is_some()
    }

    /// The pairs the refinement dropped from the pose graph, by range map index, with
    /// the reason (empty when it did not run).
    pub fn dropped(&self) -> Vec<(usize, usize, String)> {
        self.refined.as_ref().map_or(Vec::new(), |rep| {
            rep.pairs
                .iter()
                .filter_map(|p| match &p.status {
                    PairStatus::Excluded(why) => Some((p.a, p.b, why.clone())),
                    PairStatus::Used => None,
                })
                .collect()
        })
    }
}
