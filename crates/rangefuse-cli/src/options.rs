//! The flags of `reconstruct`, `plan` and `align`, by their library names, into the
//! library's options builder ([`rangefuse::pipeline::ReconstructOptions`]), which holds
//! every cross-option rule; its errors are spelt as flags by [`crate::flags`].

use anyhow::Result;
use clap::ValueEnum;
use rangefuse::options::OptionError;
use rangefuse::pipeline::ReconstructOptions;
use rangefuse::register::AlignParams;

use crate::args::{AlignOptions, ParamArgs};

/// The library's options from the flags: each flag given, by its library name (the
/// registration's only with `align_options`).
pub fn options(
    a: &ParamArgs,
    align: Option<&str>,
    align_options: Option<&AlignOptions>,
) -> Result<ReconstructOptions, OptionError> {
    let mut o = ReconstructOptions::new();
    let m = &a.misalign;
    let given: [(&str, Option<String>); 23] = [
        ("voxel", a.voxel.map(|v| v.to_string())),
        ("resolution", a.resolution.map(|v| v.to_string())),
        ("smoothing", a.smoothing.clone()),
        ("operator", Some(a.operator.clone())),
        ("weights", Some(word(&a.weights))),
        ("min_quality", a.min_quality.map(|v| v.to_string())),
        ("support", a.support.map(|v| v.to_string())),
        ("adaptive", a.adaptive.then(|| "true".to_string())),
        ("kappa", a.kappa.map(|v| v.to_string())),
        ("max_support", a.max_support.map(|v| v.to_string())),
        (
            "misalign_fraction",
            m.misalign_fraction.map(|v| v.to_string()),
        ),
        ("misalign_seed", m.misalign_seed.map(|v| v.to_string())),
        (
            "misalign_neighbors",
            m.misalign_neighbors.map(|v| v.to_string()),
        ),
        (
            "misalign_iterations",
            m.misalign_iterations.map(|v| v.to_string()),
        ),
        ("extractor", Some(word(&a.extractor))),
        ("feature_angle", a.feature_angle.map(|v| v.to_string())),
        ("sigma_r", a.sigma_r.map(|v| v.to_string())),
        ("sigma_n", a.sigma_n.map(|v| v.to_string())),
        (
            "rimls_iterations",
            a.rimls_iterations.map(|v| v.to_string()),
        ),
        ("feature_spread", a.feature_spread.map(|v| v.to_string())),
        ("feature_split", a.feature_split.map(|v| v.to_string())),
        (
            "feature_residual",
            a.feature_residual.map(|v| v.to_string()),
        ),
        (
            "feature_dilation",
            a.feature_dilation.map(|v| v.to_string()),
        ),
    ];
    let w = &a.weight_args;
    let c = &a.cleanup;
    let more: [(&str, Option<String>); 16] = [
        ("border", w.border.as_ref().map(word)),
        ("k", w.k.map(|v| v.to_string())),
        ("epsilon", w.epsilon.map(|v| v.to_string())),
        (
            "border_threshold",
            w.border_threshold.map(|v| v.to_string()),
        ),
        ("coherence", w.no_coherence.then(|| "false".to_string())),
        ("depth_jump", w.depth_jump.map(|v| v.to_string())),
        ("blend", w.blend.map(|v| v.to_string())),
        ("blend_world", w.blend_world.map(|v| v.to_string())),
        ("floor", w.floor.map(|v| v.to_string())),
        ("density", w.density.as_ref().map(word)),
        ("density_h", w.density_h.map(|v| v.to_string())),
        ("confidence", w.no_confidence.then(|| "false".to_string())),
        ("trim", c.trim.map(|v| v.to_string())),
        ("min_component", c.min_component.map(|v| v.to_string())),
        ("target_faces", c.target_faces.map(|v| v.to_string())),
        // The default is not set, so that a plan stores only what was given.
        (
            "color",
            (!matches!(a.color, crate::args::VertexColorArg::Auto)).then(|| word(&a.color)),
        ),
    ];
    let given = given.into_iter().chain(more);
    for (name, value) in given {
        if let Some(v) = value {
            o.set(name, &v)?;
        }
    }
    if let Some(mode) = align {
        o.set("align", mode)?;
    }
    if let Some(ao) = align_options {
        align_entries(ao, &mut o)?;
    }
    Ok(o)
}

/// The word of a value of a choice flag (`rimls`, `emc`), which is the library's.
fn word<T: ValueEnum>(v: &T) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// The registration options given, into `o`.
pub fn align_entries(a: &AlignOptions, o: &mut ReconstructOptions) -> Result<(), OptionError> {
    let given: [(&str, Option<String>); 8] = [
        ("align_rounds", a.align_rounds.map(|v| v.to_string())),
        ("align_samples", a.align_samples.map(|v| v.to_string())),
        ("max_motion", a.max_motion.map(|v| v.to_string())),
        (
            "align_max_distance",
            a.align_max_distance.map(|v| v.to_string()),
        ),
        ("min_overlap", a.min_overlap.map(|v| v.to_string())),
        (
            "align_min_weight",
            a.align_min_weight.map(|v| v.to_string()),
        ),
        ("fixed", a.fixed.map(|v| v.to_string())),
        ("align_seed", a.align_seed.map(|v| v.to_string())),
    ];
    for (name, value) in given {
        if let Some(v) = value {
            o.set(name, &v)?;
        }
    }
    Ok(())
}

/// The registration's parameters from its flags alone (`rangefuse align`), through the
/// library's builder.
pub fn align_params(a: &AlignOptions) -> Result<AlignParams> {
    let mut o = ReconstructOptions::new();
    o.set("align", "on")?;
    align_entries(a, &mut o)?;
    Ok(o.build()?.align.unwrap_or_default())
}
