//! Errors of the contact library.
//!
//! Every variant names what is wrong and where: the profile line or point, the
//! key of a parameter and what was expected. The orchestrator adds the file
//! name and turns these into its input errors (exit code 2).

/// An error of the contact library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// A profile text could not be read.
    #[error("profile line {line}: {detail}")]
    ProfileSyntax {
        /// One-based line number in the profile text.
        line: usize,
        /// What is wrong and what was expected.
        detail: String,
    },
    /// A profile point is not acceptable (NaN, non-monotone lateral coordinate…).
    #[error("profile point {point} (line {line}, y = {y_mm} mm, z = {z_mm} mm): {detail}")]
    ProfilePoint {
        /// One-based index of the point among the points actually read.
        point: usize,
        /// One-based line number of the point in the profile text.
        line: usize,
        /// Lateral coordinate as written, mm.
        y_mm: f64,
        /// Vertical coordinate as written, mm.
        z_mm: f64,
        /// What is wrong and what was expected.
        detail: String,
    },
    /// A profile has too few points or is otherwise unusable as a whole.
    #[error("profile: {0}")]
    Profile(String),
    /// A parameter is out of its valid range.
    #[error("parameter `{name}` = {}: {expected}", railbridge_schemas::params::number(*value))]
    Parameter {
        /// Name of the parameter (the case-file key where there is one).
        name: String,
        /// The value given.
        value: f64,
        /// What a valid value is.
        expected: String,
    },
    /// The wheel and rail profiles cannot be placed with the given track geometry.
    #[error("geometry: {0}")]
    Geometry(String),
    /// A configuration key (case file or node parameters) is not acceptable.
    #[error("key `{key}`: {detail}")]
    Config {
        /// The key, with its section (e.g. `table.jump_mm`), or the item concerned.
        key: String,
        /// What is wrong and what was expected.
        detail: String,
    },
}

impl ContactError {
    /// A [`ContactError::Parameter`] for parameter `name` with value `value`.
    pub fn parameter(name: &str, value: f64, expected: impl Into<String>) -> Self {
        Self::Parameter {
            name: name.to_string(),
            value,
            expected: expected.into(),
        }
    }
}

impl ContactError {
    /// The same error with a parameter's name prefixed by `section.` (e.g.
    /// `grid.strips` → `sweep.grid.strips`); other errors unchanged.
    pub fn in_section(self, section: &str) -> Self {
        match self {
            Self::Parameter {
                name,
                value,
                expected,
            } => Self::Parameter {
                name: format!("{section}.{name}"),
                value,
                expected,
            },
            e => e,
        }
    }

    /// A [`ContactError::Config`] for `key`.
    pub fn config(key: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Config {
            key: key.into(),
            detail: detail.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, ContactError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ContactError::parameter(
            name,
            value,
            "expected a finite number > 0",
        ))
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &str, value: f64) -> Result<f64, ContactError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ContactError::parameter(
            name,
            value,
            "expected a finite number",
        ))
    }
}
