//! User options by name, as every front end gives them: the errors of a builder from
//! options to parameters ([`OptionError`]), and how a message names parameters so that
//! each front end spells them its own way ([`Spelling`]: the CLI's `--memory-limit`,
//! Python's `memory_limit`). The reconstruction's builder is
//! [`crate::pipeline::ReconstructOptions`]; the weights' rules are
//! [`check_weight_options`].

mod weight_rules;

pub use weight_rules::check_weight_options;

use crate::params::ParamError;
use crate::register::RegisterError;

/// How a front end names a parameter in a message. The library's names are those of
/// the Python keywords (`memory_limit`, `sigma_r`); values are the library's strings
/// (`"true"`, `"false"`, `"rimls"`).
pub trait Spelling {
    /// The parameter `name` alone (CLI: `--memory-limit`).
    fn name(&self, name: &str) -> String;
    /// The parameter `name` set to `value` (CLI: `--align` for `"true"`,
    /// `--no-misalignment` for `"false"`, `--operator rimls`).
    fn setting(&self, name: &str, value: &str) -> String;
}

/// The library's own spelling: the names as they are, a setting as `name=value`. The
/// `Display` of the errors that name parameters uses it.
#[derive(Debug, Clone, Copy, Default)]
pub struct LibraryNames;

impl Spelling for LibraryNames {
    fn name(&self, name: &str) -> String {
        name.to_string()
    }

    fn setting(&self, name: &str, value: &str) -> String {
        format!("{name}={value}")
    }
}

/// A parameter in a message: alone (`value` `None`: "given") or set to a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Setting {
    /// The parameter's library name.
    pub name: &'static str,
    /// Its value as the library's string, or `None` for the parameter given at all.
    pub value: Option<&'static str>,
}

impl Setting {
    /// The parameter given (any value).
    pub const fn given(name: &'static str) -> Self {
        Setting { name, value: None }
    }

    /// The parameter set to `value`.
    pub const fn to(name: &'static str, value: &'static str) -> Self {
        Setting {
            name,
            value: Some(value),
        }
    }

    /// Spelt by `s`.
    pub fn spell(&self, s: &dyn Spelling) -> String {
        match self.value {
            None => s.name(self.name),
            Some(v) => s.setting(self.name, v),
        }
    }
}

/// A piece of a fixed message that names parameters: text, or a parameter spelt by the
/// front end. A message is a `&'static [Piece]`, written out by [`spell`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Piece {
    /// Text as it is.
    Text(&'static str),
    /// A parameter.
    Param(Setting),
}

/// The message `pieces`, with its parameters spelt by `s`.
pub fn spell(pieces: &[Piece], s: &dyn Spelling) -> String {
    pieces
        .iter()
        .map(|p| match p {
            Piece::Text(t) => t.to_string(),
            Piece::Param(p) => p.spell(s),
        })
        .collect()
}

/// Why options could not become parameters. Fix the option named; the cross-option
/// variants name both options.
#[derive(Debug, thiserror::Error)]
pub enum OptionError {
    /// No option of that name.
    #[error("unknown option {name}")]
    Unknown {
        /// The name given.
        name: String,
    },
    /// A value that does not parse as the option's type.
    #[error("parameter {name} = '{value}': {expected}")]
    Value {
        /// The option.
        name: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
    /// An option that has no effect unless another is set: set that one or drop it.
    #[error("{}", self.describe(&LibraryNames))]
    Needs {
        /// The option given.
        option: &'static str,
        /// The setting it needs.
        needs: Setting,
    },
    /// An option that has no effect with another given: drop one of them.
    #[error("{}", self.describe(&LibraryNames))]
    Conflicts {
        /// The option given.
        option: &'static str,
        /// The setting it cannot be used with.
        with: Setting,
    },
    /// A reconstruction parameter out of its range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A registration parameter out of its range.
    #[error(transparent)]
    Align(#[from] RegisterError),
}

impl OptionError {
    /// The message with the options spelt by `s` (one line).
    pub fn describe(&self, s: &dyn Spelling) -> String {
        match self {
            OptionError::Needs { option, needs } => {
                format!("{} needs {}", s.name(option), needs.spell(s))
            }
            OptionError::Conflicts { option, with } => {
                format!("{} cannot be used with {}", s.name(option), with.spell(s))
            }
            e => e.to_string(),
        }
    }
}

/// A command line's spelling, for the tests of the messages: `--name`, `--name value`
/// (a flag set to `true` is the flag alone).
#[cfg(test)]
pub(crate) struct Flags;

#[cfg(test)]
impl Spelling for Flags {
    fn name(&self, name: &str) -> String {
        format!("--{}", name.replace('_', "-"))
    }
    fn setting(&self, name: &str, value: &str) -> String {
        if value == "true" {
            self.name(name)
        } else {
            format!("{} {value}", self.name(name))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_spell_their_parameters() {
        let e = OptionError::Needs {
            option: "sigma_r",
            needs: Setting::to("operator", "rimls"),
        };
        assert_eq!(e.to_string(), "sigma_r needs operator=rimls");
        assert_eq!(e.describe(&Flags), "--sigma-r needs --operator rimls");
        let e = OptionError::Conflicts {
            option: "voxel",
            with: Setting::given("resolution"),
        };
        assert_eq!(
            e.describe(&Flags),
            "--voxel cannot be used with --resolution"
        );
        let m = [
            Piece::Text("raise "),
            Piece::Param(Setting::given("memory_limit")),
        ];
        assert_eq!(spell(&m, &LibraryNames), "raise memory_limit");
        assert_eq!(spell(&m, &Flags), "raise --memory-limit");
    }
}
