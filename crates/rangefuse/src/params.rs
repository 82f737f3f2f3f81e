//! Parameter checking shared by every stage: one error type for a value out of its
//! range, named as the library's parameter is named (`memory_limit`, `sigma_r`), so
//! that each front end (the CLI's flags, Python's keywords) can spell it its own way.

/// A parameter out of its range. Fix the value named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value}: {expected}")]
pub struct ParamError {
    /// The parameter, as the library's field is named.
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

/// `Ok` when `ok`, else the [`ParamError`] naming `name` with value `v`.
pub fn check(
    name: &'static str,
    v: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        ParamError::reject(name, v.to_string(), expected)
    }
}
