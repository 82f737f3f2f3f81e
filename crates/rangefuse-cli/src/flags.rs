//! The command line's names of the library's parameters: `memory_limit` is
//! `--memory-limit`, `align=true` is `--align`, `misalignment=false` is
//! `--no-misalignment`, `operator=rimls` is `--operator rimls`. Errors that name
//! parameters are written with these.

use rangefuse::options::{OptionError, Spelling};
use rangefuse::pipeline::{OutOfCoreError, ReconstructError};

/// The flags' spelling of parameter names.
#[derive(Debug, Clone, Copy, Default)]
pub struct Flags;

impl Spelling for Flags {
    fn name(&self, name: &str) -> String {
        format!("--{}", name.replace('_', "-"))
    }

    fn setting(&self, name: &str, value: &str) -> String {
        match value {
            "true" => self.name(name),
            "false" => format!("--no-{}", name.replace('_', "-")),
            v => format!("{} {v}", self.name(name)),
        }
    }
}

/// The message of `e` with the parameters it names spelt as flags.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    if let Some(o) = e.downcast_ref::<OptionError>() {
        o.describe(&Flags)
    } else if let Some(r) = e.downcast_ref::<ReconstructError>() {
        r.describe(&Flags)
    } else if let Some(o) = e.downcast_ref::<OutOfCoreError>() {
        o.describe(&Flags)
    } else if let Some(rangefuse::Error::Reconstruct(r)) = e.downcast_ref::<rangefuse::Error>() {
        r.describe(&Flags)
    } else if let Some(rangefuse::Error::OutOfCore(o)) = e.downcast_ref::<rangefuse::Error>() {
        o.describe(&Flags)
    } else {
        e.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rangefuse::options::Setting;

    #[test]
    fn parameters_become_flags() {
        let e = OptionError::Conflicts {
            option: "align_rounds",
            with: Setting::to("align", "off"),
        };
        assert_eq!(
            message(&e),
            "--align-rounds cannot be used with --align off"
        );
        let e = OptionError::Conflicts {
            option: "misalign_seed",
            with: Setting::to("misalignment", "false"),
        };
        assert_eq!(
            message(&e),
            "--misalign-seed cannot be used with --no-misalignment"
        );
        let e = OptionError::Needs {
            option: "sigma_r",
            needs: Setting::to("operator", "rimls"),
        };
        assert_eq!(message(&e), "--sigma-r needs --operator rimls");
    }
}
