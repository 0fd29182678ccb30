//! The plant crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while building a bench: invalid parameters, bad friction tables,
/// malformed schedules. Step functions never fail; all checks happen at construction.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// A parameter is out of its physical range.
    #[error("invalid parameter `{field}` = {value}: {reason}")]
    InvalidParam {
        /// Field name, dotted for nested structs (`hydraulic.dead_time_s`).
        field: String,
        /// The offending value.
        value: f64,
        /// Why it was rejected.
        reason: String,
    },
    /// A friction-curve file could not be read.
    #[error("{}: cannot read friction curve: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A friction-curve file is malformed at a line.
    #[error("{}:{line}: {msg}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when the problem concerns the whole file).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// A tabulated friction curve given as points is invalid.
    #[error("invalid friction table at point {index}: {msg}")]
    Table {
        /// 0-based index of the offending point.
        index: usize,
        /// What is wrong.
        msg: String,
    },
    /// A surface schedule is invalid.
    #[error("invalid surface schedule at segment {index} ({name}): {msg}")]
    Surface {
        /// 0-based index of the offending segment.
        index: usize,
        /// Its name.
        name: String,
        /// What is wrong.
        msg: String,
    },
    /// A time schedule (load, pad friction, demand) is invalid.
    #[error("invalid schedule at point {index}: {msg}")]
    Schedule {
        /// 0-based index of the offending point.
        index: usize,
        /// What is wrong.
        msg: String,
    },
}

impl PlantError {
    /// Shorthand for [`PlantError::InvalidParam`].
    pub(crate) fn param(field: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        Self::InvalidParam {
            field: field.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), PlantError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlantError::param(field, value, "must be finite and > 0"))
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), PlantError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlantError::param(field, value, "must be finite and >= 0"))
    }
}
