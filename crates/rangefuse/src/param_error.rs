//! The error of a parameter out of its range, shared by the stages that validate plain
//! numeric parameters (weights, misalignment, the simulator). It sits at the bottom of
//! the crate so that those stages do not import each other for it.

/// A stage parameter out of its range (weights, misalignment, simulation). Fix the value
/// named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value}: {expected}")]
pub struct ParamError {
    /// The parameter (as its CLI flag / Python keyword is called).
    pub name: &'static str,
    /// The value given.
    pub value: String,
    /// What is allowed.
    pub expected: &'static str,
}

impl ParamError {
    /// `Err` of the parameter `name` given as `value`, with what is `expected`; the form
    /// every `validate` returns.
    pub fn reject<T>(
        name: &'static str,
        value: String,
        expected: &'static str,
    ) -> Result<T, ParamError> {
        Err(ParamError {
            name,
            value,
            expected,
        })
    }
}
