//! The plant crate's one error type.

use crate::fmt::fmt_num;
use crate::limits::{LimitError, Range};
use std::path::PathBuf;

/// Everything that can go wrong while building a bench: invalid parameters, bad friction tables,
/// malformed schedules. Step functions never fail; all checks happen at construction (a value that
/// goes non-finite during a run is reported by [`crate::Bench::non_finite`]).
///
/// Numbers in the messages are written by [`crate::fmt_num`]: exponent form for very large or very
/// small magnitudes (`1e300`, `1e-12`).
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// A parameter is out of its physical range.
    #[error("invalid parameter `{field}` = {}: {reason}", fmt_num(*.value))]
    InvalidParam {
        /// Field name, dotted for nested structs (`hydraulic.dead_time_s`).
        field: String,
        /// The offending value.
        value: f64,
        /// Why it was rejected.
        reason: String,
    },
    /// A parameter lies outside its physical range (a fixed bound of the model, or the bench's
    /// [`crate::BenchLimits`]).
    #[error(
        "invalid parameter `{field}` = {}{}: must lie in {range}{}",
        fmt_num(*.value), unit_suffix(unit), unit_suffix(unit)
    )]
    OutOfRange {
        /// Field name, dotted for nested structs (`hydraulic.dead_time_s`).
        field: String,
        /// The offending value, SI.
        value: f64,
        /// The allowed range, SI.
        range: Range,
        /// The SI unit (`""` for dimensionless quantities).
        unit: &'static str,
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
    /// A friction-curve file is malformed at a line (or as a whole: `path: msg`, no line).
    #[error("{}{}: {msg}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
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

/// ` unit` or nothing for a dimensionless quantity.
fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

impl PlantError {
    /// A [`LimitError`] reported on a field: [`PlantError::OutOfRange`].
    pub(crate) fn limit(field: impl Into<String>, e: LimitError) -> Self {
        Self::OutOfRange {
            field: field.into(),
            value: e.value,
            range: e.range,
            unit: e.unit,
        }
    }

    /// Shorthand for [`PlantError::InvalidParam`].
    pub(crate) fn param(field: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        Self::InvalidParam {
            field: field.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// Checks that `value` lies in `range` (NaN never does).
pub(crate) fn in_range(
    field: &str,
    value: f64,
    range: Range,
    unit: &'static str,
) -> Result<(), PlantError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(PlantError::OutOfRange {
            field: field.into(),
            value,
            range,
            unit,
        })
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
