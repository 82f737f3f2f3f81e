//! The one mapping from user options to a reconstruction's parameters: options by
//! their library names (the Python keywords; the CLI's flags without `--` and with `_`)
//! and string values, every cross-option rule in one place, and the entries in a
//! canonical order (for a plan file to store and parse again).
//!
//! ```
//! use rangefuse::pipeline::ReconstructOptions;
//! let mut o = ReconstructOptions::new();
//! o.set("operator", "rimls")?.set("sigma_r", "0.4")?;
//! let built = o.build()?;
//! assert_eq!(built.params.operators.rimls.sigma_r, 0.4);
//! assert_eq!(built.align_mode, rangefuse::pipeline::AlignMode::Auto);
//! # Ok::<(), rangefuse::options::OptionError>(())
//! ```

use std::str::FromStr;

use crate::extract::Extractor;
use crate::mls::OperatorKind;
use crate::options::{check_weight_options, OptionError, Setting};
use crate::register::{AlignAssessment, AlignParams};
use crate::weights::{BorderMode, DensityMode, MisalignParams};

use super::params::{
    AdaptiveSupport, AlignMode, ColorSource, ReconstructParams, VoxelSize, WeightUse,
};
use super::support_rule::{support_from_evidence, NoiseSupport, SmoothingMode};

/// The type of an option's value.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// A 64-bit float.
    Real,
    /// A 64-bit float or `auto`.
    RealOrAuto,
    /// A 32-bit float.
    Real32,
    /// A count or an index.
    Count,
    /// A 64-bit seed.
    Seed,
    /// `true` or `false`.
    Flag,
    /// One of these words.
    Choice(&'static [&'static str], &'static str),
}

const OPERATORS: Kind = Kind::Choice(
    &["surfel", "imls", "rimls", "auto"],
    "expected 'surfel', 'imls', 'rimls' or 'auto'",
);
const WEIGHTS: Kind = Kind::Choice(
    &["all", "geodesic", "sampling", "none"],
    "expected 'all', 'geodesic', 'sampling' or 'none'",
);
const EXTRACTORS: Kind = Kind::Choice(&["mc", "emc", "auto"], "expected 'mc', 'emc' or 'auto'");
const ALIGN: Kind = Kind::Choice(&["off", "auto", "on"], "expected 'off', 'auto' or 'on'");
const COLORS: Kind = Kind::Choice(
    &["auto", "rgb", "intensity", "none"],
    "expected 'auto', 'rgb', 'intensity' or 'none'",
);
const BORDERS: Kind = Kind::Choice(
    &["auto", "topology", "points"],
    "expected 'auto', 'topology' or 'points'",
);
const DENSITIES: Kind = Kind::Choice(
    &["paper", "area", "none"],
    "expected 'paper', 'area' or 'none'",
);

/// The weights' options (those of `rangefuse weights` and `compute_weights`, but
/// `use_confidence`, which is `confidence` here so that `false` is spelt
/// `--no-confidence` as the weights' flag is).
const WEIGHT_OPTIONS: [&str; 12] = [
    "border",
    "k",
    "epsilon",
    "border_threshold",
    "coherence",
    "depth_jump",
    "blend",
    "blend_world",
    "floor",
    "density",
    "density_h",
    "confidence",
];

/// Every option, in the canonical order.
const OPTIONS: [(&str, Kind); 48] = [
    ("voxel", Kind::Real),
    ("resolution", Kind::Count),
    ("smoothing", Kind::RealOrAuto),
    ("operator", OPERATORS),
    ("weights", WEIGHTS),
    ("border", BORDERS),
    ("k", Kind::Count),
    ("epsilon", Kind::Real32),
    ("border_threshold", Kind::Real32),
    ("coherence", Kind::Flag),
    ("depth_jump", Kind::Real32),
    ("blend", Kind::Real32),
    ("blend_world", Kind::Real32),
    ("floor", Kind::Real32),
    ("density", DENSITIES),
    ("density_h", Kind::Real32),
    ("confidence", Kind::Flag),
    ("min_quality", Kind::Real32),
    ("trim", Kind::Real),
    ("min_component", Kind::Real),
    ("target_faces", Kind::Count),
    ("color", COLORS),
    ("support", Kind::Real),
    ("adaptive", Kind::Flag),
    ("kappa", Kind::Real),
    ("max_support", Kind::Real),
    ("misalign_fraction", Kind::Real),
    ("misalign_seed", Kind::Seed),
    ("misalign_neighbors", Kind::Count),
    ("misalign_iterations", Kind::Count),
    ("extractor", EXTRACTORS),
    ("feature_angle", Kind::Real),
    ("sigma_r", Kind::Real),
    ("sigma_n", Kind::Real),
    ("rimls_iterations", Kind::Count),
    ("feature_spread", Kind::Real),
    ("feature_dilation", Kind::Count),
    ("feature_split", Kind::Real),
    ("feature_residual", Kind::Real),
    ("align", ALIGN),
    ("align_rounds", Kind::Count),
    ("align_samples", Kind::Count),
    ("max_motion", Kind::Real),
    ("align_max_distance", Kind::Real),
    ("min_overlap", Kind::Real),
    ("align_min_weight", Kind::Real32),
    ("fixed", Kind::Count),
    ("align_seed", Kind::Seed),
];

/// Options that have an effect only with another set: (option, the setting it needs).
const NEEDS: [(&str, Setting); 14] = [
    ("kappa", Setting::to("adaptive", "true")),
    ("max_support", Setting::to("adaptive", "true")),
    ("misalign_fraction", Setting::to("adaptive", "true")),
    ("misalign_seed", Setting::to("adaptive", "true")),
    ("misalign_neighbors", Setting::to("adaptive", "true")),
    ("misalign_iterations", Setting::to("adaptive", "true")),
    ("feature_angle", Setting::to("extractor", "emc")),
    ("sigma_r", Setting::to("operator", "rimls")),
    ("sigma_n", Setting::to("operator", "rimls")),
    ("rimls_iterations", Setting::to("operator", "rimls")),
    // Or `extractor auto` (the check below).
    ("feature_spread", Setting::to("operator", "auto")),
    ("feature_dilation", Setting::to("operator", "auto")),
    ("feature_split", Setting::to("operator", "auto")),
    ("feature_residual", Setting::to("operator", "auto")),
];

/// The registration's options, which have no effect with `align off`.
const ALIGN_OPTIONS: [&str; 8] = [
    "align_rounds",
    "align_samples",
    "max_motion",
    "align_max_distance",
    "min_overlap",
    "align_min_weight",
    "fixed",
    "align_seed",
];

impl ReconstructOptions {
    /// The first of the registration's options given (`align_rounds`, ...), if any.
    pub fn registration_option_given(&self) -> Option<&'static str> {
        ALIGN_OPTIONS
            .iter()
            .copied()
            .find(|o| self.get(o).is_some())
    }
}

/// The parameters built from the options.
#[derive(Debug, Clone)]
pub struct BuiltParams {
    /// The reconstruction's parameters, validated.
    pub params: ReconstructParams,
    /// The registration's parameters, validated: `Some` unless `align` is `off`
    /// (`auto` uses them to check the registration, and to refine it when needed).
    pub align: Option<AlignParams>,
    /// Whether to check and refine the registration before merging.
    pub align_mode: AlignMode,
    /// True when `align` was given (not the default): the out-of-core path, which
    /// cannot register, refuses a request but runs the default as `off`.
    pub align_given: bool,
    /// How h is chosen: `smoothing` spacings (given), or from the measured noise
    /// (`smoothing auto`, the default, [`super::support_rule`]; `params.smoothing` is
    /// then the fallback until [`Self::resolved`]).
    pub smoothing: SmoothingMode,
}

impl BuiltParams {
    /// True when the registration step must run the check for the noise
    /// (`smoothing auto`), whatever the registration's mode.
    pub fn measures_noise(&self) -> bool {
        self.smoothing == SmoothingMode::Auto
    }

    /// The reconstruction's parameters with h chosen: with `smoothing auto`, from the
    /// pairs' residuals of the registration check `evidence`
    /// ([`support_from_evidence`]), and that choice; else the parameters as built.
    pub fn resolved(
        &self,
        evidence: Option<&AlignAssessment>,
    ) -> (ReconstructParams, Option<NoiseSupport>) {
        let mut p = self.params.clone();
        if self.smoothing != SmoothingMode::Auto {
            return (p, None);
        }
        let s = support_from_evidence(evidence);
        p.smoothing = s.smoothing;
        (p, Some(s))
    }

    /// True when a registration was requested explicitly (`align` `auto` or `on`).
    pub fn align_requested(&self) -> bool {
        self.align_given && self.align_mode != AlignMode::Off
    }
}

/// Options of a reconstruction (and of its registration refinement) by name, with
/// string values; unset options keep the library's defaults. [`build`](Self::build)
/// applies every cross-option rule and validates the parameters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReconstructOptions {
    /// The value of each option of [`OPTIONS`], by position.
    values: Vec<Option<String>>,
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        ReconstructOptions::new()
    }
}

fn position(name: &str) -> Option<usize> {
    OPTIONS.iter().position(|(n, _)| *n == name)
}

/// Checks that `value` parses as `kind`.
fn check_value(name: &'static str, kind: Kind, value: &str) -> Result<(), OptionError> {
    let bad = |expected| {
        Err(OptionError::Value {
            name,
            value: value.to_string(),
            expected,
        })
    };
    match kind {
        Kind::Real if value.parse::<f64>().is_err() => bad("expected a number"),
        Kind::RealOrAuto if value != "auto" && value.parse::<f64>().is_err() => {
            bad("expected a number or 'auto'")
        }
        Kind::Real32 if value.parse::<f32>().is_err() => bad("expected a number"),
        Kind::Count if value.parse::<usize>().is_err() => bad("expected a whole number >= 0"),
        Kind::Seed if value.parse::<u64>().is_err() => bad("expected a whole number >= 0"),
        Kind::Flag if value.parse::<bool>().is_err() => bad("expected 'true' or 'false'"),
        Kind::Choice(words, expected) if !words.contains(&value) => bad(expected),
        _ => Ok(()),
    }
}

impl ReconstructOptions {
    /// No option set: the library's defaults.
    pub fn new() -> Self {
        ReconstructOptions {
            values: vec![None; OPTIONS.len()],
        }
    }

    /// Every option name, in the canonical order.
    pub fn names() -> impl Iterator<Item = &'static str> {
        OPTIONS.iter().map(|(n, _)| *n)
    }

    /// Sets option `name` to `value` (numbers as Rust parses them, flags `true` or
    /// `false`, choices by their word). Fails on an unknown name or a value that does
    /// not parse, naming it.
    pub fn set(&mut self, name: &str, value: &str) -> Result<&mut Self, OptionError> {
        let i = position(name).ok_or_else(|| OptionError::Unknown {
            name: name.to_string(),
        })?;
        let (name, kind) = OPTIONS[i];
        check_value(name, kind, value)?;
        self.values[i] = Some(value.to_string());
        Ok(self)
    }

    /// The value of option `name`, when set.
    pub fn get(&self, name: &str) -> Option<&str> {
        position(name).and_then(|i| self.values.get(i)?.as_deref())
    }

    /// The options set, in the canonical order (that of [`names`](Self::names)): setting
    /// them again in any order gives the same options.
    pub fn entries(&self) -> Vec<(&'static str, &str)> {
        OPTIONS
            .iter()
            .zip(&self.values)
            .filter_map(|((n, _), v)| Some((*n, v.as_deref()?)))
            .collect()
    }

    /// The value of `name` parsed (it was checked by `set`).
    fn value<T: FromStr>(&self, name: &'static str) -> Result<Option<T>, OptionError> {
        match self.get(name) {
            None => Ok(None),
            Some(v) => v.parse().map(Some).map_err(|_| OptionError::Value {
                name,
                value: v.to_string(),
                expected: "a value of the option's type",
            }),
        }
    }

    fn flag(&self, name: &'static str) -> Result<bool, OptionError> {
        Ok(self.value::<bool>(name)?.unwrap_or(false))
    }

    /// The first option given that has no effect with the others, as the error naming
    /// both.
    fn check_rules(&self) -> Result<(), OptionError> {
        if self.get("voxel").is_some() && self.get("resolution").is_some() {
            return Err(OptionError::Conflicts {
                option: "voxel",
                with: Setting::given("resolution"),
            });
        }
        // The percentile trim is the relative form of the absolute one: one of them.
        if self.get("trim").is_some() && self.get("min_quality").is_some() {
            return Err(OptionError::Conflicts {
                option: "trim",
                with: Setting::given("min_quality"),
            });
        }
        if self.get("align") == Some("off") {
            if let Some(option) = ALIGN_OPTIONS.iter().find(|o| self.get(o).is_some()) {
                return Err(OptionError::Conflicts {
                    option,
                    with: Setting::to("align", "off"),
                });
            }
        }
        for (option, needs) in NEEDS.iter().copied() {
            if self.get(option).is_none() {
                continue;
            }
            let have = match (needs.name, needs.value) {
                (n, Some("true")) => self.flag(n)?,
                // `auto` runs the robust operator and Extended Marching Cubes where it
                // finds features, so their parameters have an effect with it too.
                (n, Some(v)) => {
                    self.get(n) == Some(v)
                        || (self.get(n) == Some("auto")
                            && matches!((n, v), ("operator", "rimls") | ("extractor", "emc")))
                        || ((n, v) == ("operator", "auto") && self.get("extractor") == Some("auto"))
                }
                (n, None) => self.get(n).is_some(),
            };
            if !have {
                return Err(OptionError::Needs { option, needs });
            }
        }
        Ok(())
    }

    /// The parameters: every cross-option rule checked (an option with no effect with
    /// the others is an [`OptionError::Needs`] or [`OptionError::Conflicts`] naming
    /// both), then every parameter validated.
    pub fn build(&self) -> Result<BuiltParams, OptionError> {
        self.check_rules()?;
        let mut p = ReconstructParams::default();
        if let Some(v) = self.value("voxel")? {
            p.voxel = VoxelSize::World(v);
        }
        if let Some(n) = self.value("resolution")? {
            p.voxel = VoxelSize::Resolution(n);
        }
        let smoothing = match self.get("smoothing") {
            Some("auto") => SmoothingMode::Auto,
            Some(_) => {
                p.smoothing = self.value("smoothing")?.expect("given");
                SmoothingMode::Fixed
            }
            // The default: h from the measured noise (docs/design.md section 6).
            None => SmoothingMode::Auto,
        };
        // The word was checked against OPERATORS, which names every OperatorKind.
        p.operator = self
            .get("operator")
            .and_then(OperatorKind::from_name)
            .unwrap_or(OperatorKind::Surfel);
        p.weights = match self.get("weights") {
            Some("geodesic") => WeightUse::Geodesic,
            Some("sampling") => WeightUse::Sampling,
            Some("none") => WeightUse::None,
            _ => WeightUse::All,
        };
        p.min_quality = self.value("min_quality")?;
        p.cleanup.trim = self.value("trim")?;
        p.cleanup.min_component = self.value("min_component")?;
        p.cleanup.target_faces = self.value("target_faces")?;
        // The word was checked against COLORS, which names every ColorSource.
        p.color = self
            .get("color")
            .and_then(ColorSource::from_name)
            .unwrap_or_default();
        self.weight_params(&mut p.weight_params)?;
        if let Some(s) = self.value("support")? {
            p.support_fraction = s;
        }
        if self.flag("adaptive")? {
            let mut measure = MisalignParams::default();
            if let Some(v) = self.value("misalign_fraction")? {
                measure.fraction = v;
            }
            if let Some(v) = self.value("misalign_seed")? {
                measure.seed = v;
            }
            if let Some(v) = self.value("misalign_neighbors")? {
                measure.neighbors = v;
            }
            if let Some(v) = self.value("misalign_iterations")? {
                measure.iterations = v;
            }
            let mut a = AdaptiveSupport {
                measure,
                ..Default::default()
            };
            if let Some(k) = self.value("kappa")? {
                a.kappa = k;
            }
            if let Some(m) = self.value("max_support")? {
                a.max_factor = m;
            }
            p.adaptive = Some(a);
        }
        p.extractor = match self.get("extractor") {
            Some("emc") => Extractor::Extended,
            Some("auto") => Extractor::Auto,
            _ => Extractor::MarchingCubes,
        };
        if let Some(f) = self.value("feature_angle")? {
            p.extractors.emc.feature_angle = f;
        }
        if let Some(s) = self.value("sigma_r")? {
            p.operators.rimls.sigma_r = s;
        }
        if let Some(s) = self.value("sigma_n")? {
            p.operators.rimls.sigma_n = s;
        }
        if let Some(n) = self.value("rimls_iterations")? {
            p.operators.rimls.iterations = n;
        }
        if let Some(s) = self.value("feature_spread")? {
            p.operators.features.spread = s;
        }
        if let Some(s) = self.value("feature_split")? {
            p.operators.features.split = s;
        }
        if let Some(r) = self.value("feature_residual")? {
            p.operators.features.residual = r;
        }
        if let Some(d) = self.value::<usize>("feature_dilation")? {
            p.operators.features.dilation = d.min(i32::MAX as usize) as i32;
        }
        p.validate()?;
        let align_mode = match self.get("align") {
            Some("off") => AlignMode::Off,
            Some("on") => AlignMode::On,
            _ => AlignMode::Auto,
        };
        let align = if align_mode == AlignMode::Off {
            None
        } else {
            let a = self.align_params()?;
            a.validate()?;
            Some(a)
        };
        Ok(BuiltParams {
            params: p,
            align,
            align_mode,
            align_given: self.get("align").is_some(),
            smoothing,
        })
    }

    /// The weights' options into `w`, with their cross-option rules (those of
    /// `rangefuse weights`: [`check_weight_options`]; the misalignment measure's options
    /// are the adaptive support's here, checked with the others).
    fn weight_params(&self, w: &mut crate::weights::WeightParams) -> Result<(), OptionError> {
        match self.get("border") {
            Some("topology") => w.border = BorderMode::Topology,
            Some("points") => w.border = BorderMode::Points,
            _ => {}
        }
        match self.get("density") {
            Some("paper") => w.density = DensityMode::Paper,
            Some("none") => w.density = DensityMode::None,
            _ => {}
        }
        if let Some(v) = self.value("k")? {
            w.k = v;
        }
        if let Some(v) = self.value("epsilon")? {
            w.epsilon = v;
        }
        if let Some(v) = self.value("border_threshold")? {
            w.point_border.threshold = v;
        }
        if let Some(v) = self.value("coherence")? {
            w.point_border.coherence = v;
        }
        if let Some(v) = self.value("depth_jump")? {
            w.topology_border.depth_jump = v;
        }
        if let Some(v) = self.value("blend")? {
            w.blend = v;
        }
        w.blend_world = self.value("blend_world")?;
        if let Some(v) = self.value("floor")? {
            w.geodesic_floor = v;
        }
        if let Some(v) = self.value("density_h")? {
            w.density_h = v;
        }
        if let Some(v) = self.value("confidence")? {
            w.use_confidence = v;
        }
        let given: Vec<&str> = WEIGHT_OPTIONS
            .into_iter()
            .filter(|n| self.get(n).is_some())
            .collect();
        check_weight_options(w, true, &given)
    }

    fn align_params(&self) -> Result<AlignParams, OptionError> {
        let mut p = AlignParams::default();
        if let Some(v) = self.value("align_rounds")? {
            p.rounds = v;
        }
        if let Some(v) = self.value("align_samples")? {
            p.samples = v;
        }
        if let Some(v) = self.value("max_motion")? {
            p.max_motion = v;
        }
        if let Some(v) = self.value::<f64>("align_max_distance")? {
            p.max_distance = v;
            p.min_distance = p.min_distance.min(v);
        }
        if let Some(v) = self.value("min_overlap")? {
            p.min_overlap = v;
        }
        if let Some(v) = self.value("align_min_weight")? {
            p.min_weight = v;
        }
        if let Some(v) = self.value("fixed")? {
            p.fixed = v;
        }
        if let Some(v) = self.value("align_seed")? {
            p.seed = v;
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The operator words the options accept are the operators' own names.
    #[test]
    fn operator_words_are_the_operator_names() {
        let Kind::Choice(words, _) = OPERATORS else {
            panic!("operator is a choice")
        };
        let names: Vec<&str> = OperatorKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(words, &names[..]);
    }

    fn options(pairs: &[(&str, &str)]) -> Result<ReconstructOptions, OptionError> {
        let mut o = ReconstructOptions::new();
        for (n, v) in pairs {
            o.set(n, v)?;
        }
        Ok(o)
    }

    fn needs(pairs: &[(&str, &str)]) -> (String, String) {
        match options(pairs).unwrap().build() {
            Err(OptionError::Needs { option, needs }) => (
                option.to_string(),
                format!("{}={}", needs.name, needs.value.unwrap_or("")),
            ),
            other => panic!("{pairs:?}: {other:?}"),
        }
    }

    #[test]
    fn no_options_are_the_defaults() {
        let b = ReconstructOptions::new().build().unwrap();
        let d = ReconstructParams::default();
        assert_eq!(b.params.voxel, d.voxel);
        assert_eq!(b.params.operator, d.operator);
        assert_eq!(b.params.extractor, d.extractor);
        assert!(b.params.adaptive.is_none());
        assert_eq!((b.align_mode, b.align_given), (AlignMode::Auto, false));
        assert_eq!(b.smoothing, SmoothingMode::Auto);
        assert_eq!(b.params.smoothing, d.smoothing);
        assert_eq!(b.align, Some(AlignParams::default()));
    }

    #[test]
    fn options_reach_their_fields() {
        let b = options(&[
            ("resolution", "120"),
            ("smoothing", "2.5"),
            ("operator", "rimls"),
            ("weights", "geodesic"),
            ("min_quality", "0.1"),
            ("support", "0.3"),
            ("adaptive", "true"),
            ("kappa", "8"),
            ("max_support", "3"),
            ("misalign_fraction", "0.2"),
            ("misalign_seed", "7"),
            ("misalign_neighbors", "20"),
            ("misalign_iterations", "2"),
            ("extractor", "emc"),
            ("feature_angle", "40"),
            ("sigma_r", "0.4"),
            ("sigma_n", "0.6"),
            ("rimls_iterations", "3"),
        ])
        .unwrap()
        .build()
        .unwrap();
        let p = b.params;
        assert_eq!(p.voxel, VoxelSize::Resolution(120));
        assert_eq!(p.smoothing, 2.5);
        assert_eq!(p.operator, OperatorKind::Rimls);
        assert_eq!(p.weights, WeightUse::Geodesic);
        assert_eq!(p.min_quality, Some(0.1f32));
        assert_eq!(p.support_fraction, 0.3);
        let a = p.adaptive.unwrap();
        assert_eq!((a.kappa, a.max_factor), (8.0, 3.0));
        assert_eq!(a.measure.fraction, 0.2);
        assert_eq!(a.measure.seed, 7);
        assert_eq!(a.measure.neighbors, 20);
        assert_eq!(a.measure.iterations, 2);
        assert_eq!(p.extractor, Extractor::Extended);
        assert_eq!(p.extractors.emc.feature_angle, 40.0);
        assert_eq!(
            (p.operators.rimls.sigma_r, p.operators.rimls.sigma_n),
            (0.4, 0.6)
        );
        assert_eq!(p.operators.rimls.iterations, 3);
        let v = options(&[("voxel", "0.002")]).unwrap().build().unwrap();
        assert_eq!(v.params.voxel, VoxelSize::World(0.002));
    }

    #[test]
    fn align_options_reach_the_registration() {
        let b = options(&[
            ("align", "on"),
            ("align_rounds", "2"),
            ("align_samples", "500"),
            ("max_motion", "4"),
            ("align_max_distance", "1"),
            ("min_overlap", "0.1"),
            ("align_min_weight", "0.25"),
            ("fixed", "1"),
            ("align_seed", "9"),
        ])
        .unwrap()
        .build()
        .unwrap();
        let a = b.align.clone().unwrap();
        assert_eq!((a.rounds, a.samples, a.fixed, a.seed), (2, 500, 1, 9));
        assert_eq!((a.max_motion, a.max_distance), (4.0, 1.0));
        // The smallest match distance follows a largest one below it.
        assert_eq!(a.min_distance, 1.0);
        assert_eq!((a.min_overlap, a.min_weight), (0.1, 0.25));
        assert_eq!(b.align_mode, AlignMode::On);
        assert!(b.align_given && b.align_requested());
        let d = options(&[("align", "auto")]).unwrap().build().unwrap();
        assert_eq!(
            d.align.as_ref().unwrap().rounds,
            AlignParams::default().rounds
        );
        assert!(d.align_requested());
        let off = options(&[("align", "off")]).unwrap().build().unwrap();
        assert!(off.align.is_none() && !off.align_requested());
        assert_eq!(off.align_mode, AlignMode::Off);
    }

    #[test]
    fn unknown_names_and_bad_values_are_named() {
        let mut o = ReconstructOptions::new();
        let e = o.set("sigma", "1").unwrap_err();
        assert!(
            matches!(&e, OptionError::Unknown { name } if name == "sigma"),
            "{e}"
        );
        for (n, v) in [
            ("sigma_r", "wide"),
            ("operator", "robust"),
            ("align", "yes"),
            ("resolution", "-3"),
            ("misalign_seed", "1.5"),
        ] {
            let e = o.set(n, v).unwrap_err();
            assert!(
                matches!(&e, OptionError::Value { name, .. } if *name == n),
                "{e}"
            );
            assert!(
                e.to_string().contains(n) && e.to_string().contains(v),
                "{e}"
            );
        }
        assert_eq!(o, ReconstructOptions::new().clone());
        assert!(o.entries().is_empty());
    }

    #[test]
    fn options_without_effect_name_both() {
        for (o, v, needs_) in [
            ("kappa", "6", "adaptive=true"),
            ("max_support", "2", "adaptive=true"),
            ("misalign_fraction", "0.1", "adaptive=true"),
            ("misalign_seed", "1", "adaptive=true"),
            ("misalign_neighbors", "16", "adaptive=true"),
            ("misalign_iterations", "2", "adaptive=true"),
            ("feature_angle", "30", "extractor=emc"),
            ("sigma_r", "0.5", "operator=rimls"),
            ("sigma_n", "0.5", "operator=rimls"),
            ("rimls_iterations", "2", "operator=rimls"),
        ] {
            assert_eq!(needs(&[(o, v)]), (o.to_string(), needs_.to_string()));
        }
        // The registration's options serve `auto` (the default) and `on`, not `off`.
        for (o, v) in [
            ("align_rounds", "2"),
            ("align_samples", "100"),
            ("max_motion", "3"),
            ("align_max_distance", "3"),
            ("min_overlap", "0.1"),
            ("align_min_weight", "0.1"),
            ("fixed", "1"),
            ("align_seed", "3"),
        ] {
            assert!(options(&[(o, v)]).unwrap().build().is_ok());
            assert!(options(&[("align", "on"), (o, v)]).unwrap().build().is_ok());
            let e = options(&[("align", "off"), (o, v)])
                .unwrap()
                .build()
                .unwrap_err();
            assert!(
                matches!(&e, OptionError::Conflicts { option, with }
                    if *option == o && with.name == "align" && with.value == Some("off")),
                "{e}"
            );
        }
        // An explicit `false` does not count as the flag.
        assert_eq!(
            needs(&[("adaptive", "false"), ("kappa", "6")]),
            ("kappa".into(), "adaptive=true".into())
        );
        assert_eq!(
            needs(&[("operator", "imls"), ("sigma_r", "0.5")]),
            ("sigma_r".into(), "operator=rimls".into())
        );
        let e = options(&[("voxel", "0.1"), ("resolution", "10")])
            .unwrap()
            .build()
            .unwrap_err();
        assert_eq!(e.to_string(), "voxel cannot be used with resolution");
        let e = options(&[("align", "off"), ("align_seed", "3")])
            .unwrap()
            .build()
            .unwrap_err();
        assert_eq!(e.to_string(), "align_seed cannot be used with align=off");
    }

    #[test]
    fn out_of_range_values_are_parameter_errors() {
        let e = options(&[("adaptive", "true"), ("kappa", "-1")])
            .unwrap()
            .build()
            .unwrap_err();
        assert!(matches!(e, OptionError::Param(_)), "{e}");
        assert!(e.to_string().contains("parameter kappa = -1"), "{e}");
        let e = options(&[("align", "on"), ("align_rounds", "0")])
            .unwrap()
            .build()
            .unwrap_err();
        assert!(matches!(e, OptionError::Align(_)), "{e}");
    }

    #[test]
    fn clean_up_options_build_and_the_two_trims_exclude_each_other() {
        let b = options(&[
            ("trim", "5"),
            ("min_component", "0.01"),
            ("target_faces", "50000"),
        ])
        .unwrap()
        .build()
        .unwrap();
        let c = b.params.cleanup;
        assert_eq!(
            (c.trim, c.min_component, c.target_faces),
            (Some(5.0), Some(0.01), Some(50000))
        );
        assert!(ReconstructOptions::new().build().unwrap().params.cleanup == Default::default());
        let e = options(&[("trim", "5"), ("min_quality", "0.1")])
            .unwrap()
            .build()
            .unwrap_err();
        assert_eq!(e.to_string(), "trim cannot be used with min_quality");
        assert_eq!(
            e.describe(&crate::options::Flags),
            "--trim cannot be used with --min-quality"
        );
        for (n, v, m) in [
            ("trim", "100", "parameter trim = 100: must be a percentile"),
            (
                "min_component",
                "2",
                "parameter min_component = 2: must be a fraction",
            ),
            (
                "target_faces",
                "0",
                "parameter target_faces = 0: must be a whole number",
            ),
        ] {
            let e = options(&[(n, v)]).unwrap().build().unwrap_err();
            assert!(matches!(e, OptionError::Param(_)), "{e}");
            assert!(e.to_string().starts_with(m), "{e}");
        }
        let e = ReconstructOptions::new()
            .set("target_faces", "1.5")
            .unwrap_err();
        assert!(e.to_string().contains("target_faces"), "{e}");
    }

    #[test]
    fn weight_options_are_those_of_the_weights() {
        let d = ReconstructOptions::new()
            .build()
            .unwrap()
            .params
            .weight_params;
        let w = options(&[
            ("border", "points"),
            ("k", "12"),
            ("epsilon", "1.5"),
            ("border_threshold", "0.4"),
            ("coherence", "false"),
            ("depth_jump", "6"),
            ("blend", "4"),
            ("floor", "0.01"),
            ("density", "paper"),
            ("density_h", "3"),
            ("confidence", "false"),
        ])
        .unwrap()
        .build()
        .unwrap()
        .params
        .weight_params;
        assert_eq!(
            (w.border, w.density),
            (BorderMode::Points, DensityMode::Paper)
        );
        assert_eq!((w.k, w.epsilon, w.point_border.threshold), (12, 1.5, 0.4));
        assert!(!w.point_border.coherence && !w.use_confidence);
        assert_eq!(
            (
                w.topology_border.depth_jump,
                w.blend,
                w.geodesic_floor,
                w.density_h
            ),
            (6.0, 4.0, 0.01, 3.0)
        );
        assert_eq!(w.blend_world, None);
        // Unset, the weights' own defaults.
        let wd = crate::weights::WeightParams::default();
        assert_eq!(
            (d.k, d.blend, d.border, d.density),
            (wd.k, wd.blend, wd.border, wd.density)
        );
        let b = options(&[("blend_world", "0.002")])
            .unwrap()
            .build()
            .unwrap();
        assert_eq!(b.params.weight_params.blend_world, Some(0.002));
        // The weights' cross-option rules.
        for (pairs, m) in [
            (vec![("density_h", "3")], "density_h needs density=paper"),
            (
                vec![("border", "topology"), ("border_threshold", "0.3")],
                "border_threshold cannot be used with border=topology",
            ),
            (
                vec![("blend", "4"), ("blend_world", "0.002")],
                "blend cannot be used with blend_world",
            ),
        ] {
            let e = options(&pairs).unwrap().build().unwrap_err();
            assert_eq!(e.to_string(), m);
        }
        let e = options(&[("k", "0")]).unwrap().build().unwrap_err();
        assert!(e.to_string().starts_with("parameter k = 0"), "{e}");
        let e = options(&[("floor", "2")]).unwrap().build().unwrap_err();
        assert!(e.to_string().starts_with("parameter floor = 2"), "{e}");
        let e = ReconstructOptions::new().set("border", "grid").unwrap_err();
        assert!(
            e.to_string()
                .contains("expected 'auto', 'topology' or 'points'"),
            "{e}"
        );
    }

    #[test]
    fn entries_come_back_in_canonical_order_and_parse_again() {
        let o = options(&[
            ("align_seed", "4"),
            ("sigma_r", "0.25"),
            ("align", "on"),
            ("operator", "rimls"),
            ("voxel", "0.001"),
        ])
        .unwrap();
        let e = o.entries();
        assert_eq!(
            e,
            vec![
                ("voxel", "0.001"),
                ("operator", "rimls"),
                ("sigma_r", "0.25"),
                ("align", "on"),
                ("align_seed", "4"),
            ]
        );
        let mut again = ReconstructOptions::new();
        for (n, v) in e.iter().rev() {
            again.set(n, v).unwrap();
        }
        assert_eq!(again, o);
        let names: Vec<_> = ReconstructOptions::names().collect();
        assert_eq!(names.len(), OPTIONS.len());
        assert_eq!(names[0], "voxel");
    }
}
