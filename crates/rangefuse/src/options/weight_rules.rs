//! The cross-option rules of the weights: an option given that has no effect with the
//! others is an error naming both (see [`super`]).

use super::{OptionError, Setting};
use crate::weights::{BorderMode, DensityMode, WeightParams};

/// The misalignment measure's options, which need the measure.
const MISALIGN_OPTIONS: [&str; 4] = [
    "misalign_fraction",
    "misalign_seed",
    "misalign_neighbors",
    "misalign_iterations",
];

/// Checks the options given (`given`: their library names, the Python keywords) against
/// the weight parameters `p` and whether the misalignment measure runs: the measure's
/// options need it, `density_h` needs `density=paper`, `border_threshold` (the point
/// criteria's) cannot be used with `border=topology`, and `blend` (in spacings) cannot
/// be used with `blend_world` (in world units), which replaces it.
pub fn check_weight_options(
    p: &WeightParams,
    misalignment: bool,
    given: &[&str],
) -> Result<(), OptionError> {
    let has = |n: &str| given.contains(&n);
    if !misalignment {
        if let Some(option) = MISALIGN_OPTIONS.into_iter().find(|n| has(n)) {
            return Err(OptionError::Conflicts {
                option,
                with: Setting::to("misalignment", "false"),
            });
        }
    }
    if has("density_h") && p.density != DensityMode::Paper {
        return Err(OptionError::Needs {
            option: "density_h",
            needs: Setting::to("density", "paper"),
        });
    }
    if has("blend") && has("blend_world") {
        return Err(OptionError::Conflicts {
            option: "blend",
            with: Setting::given("blend_world"),
        });
    }
    if has("border_threshold") && p.border == BorderMode::Topology {
        return Err(OptionError::Conflicts {
            option: "border_threshold",
            with: Setting::to("border", "topology"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_without_effect_name_both() {
        let d = WeightParams::default();
        for n in MISALIGN_OPTIONS {
            let e = check_weight_options(&d, false, &[n]).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("{n} cannot be used with misalignment=false")
            );
            assert!(check_weight_options(&d, true, &[n]).is_ok());
        }
        let e = check_weight_options(&d, true, &["density_h"]).unwrap_err();
        assert_eq!(e.to_string(), "density_h needs density=paper");
        let paper = WeightParams {
            density: DensityMode::Paper,
            ..Default::default()
        };
        assert!(check_weight_options(&paper, true, &["density_h"]).is_ok());
        let topology = WeightParams {
            border: BorderMode::Topology,
            ..Default::default()
        };
        let e = check_weight_options(&topology, true, &["border_threshold"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "border_threshold cannot be used with border=topology"
        );
        assert!(check_weight_options(&d, true, &["border_threshold"]).is_ok());
        let e = check_weight_options(&d, true, &["blend", "blend_world"]).unwrap_err();
        assert_eq!(e.to_string(), "blend cannot be used with blend_world");
        assert!(check_weight_options(&d, true, &["blend_world"]).is_ok());
    }
}
