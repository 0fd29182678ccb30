//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while configuring or building a controller.
///
/// Nothing in a controller's `step` returns an error: every check happens here, up front.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A parameter is out of its valid range (or not finite).
    #[error("invalid {controller} parameter `{field}` = {value}: {reason}")]
    InvalidParam {
        /// The controller (or parameter group) the field belongs to, e.g. `paper-fuzzy`.
        controller: &'static str,
        /// The field name, as in the parameter struct.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A `.fis` file could not be read or parsed.
    #[error("cannot load fuzzy system {path}: {source}")]
    FisLoad {
        /// The file (or `<shipped NAME>` for an embedded file).
        path: PathBuf,
        /// The fuzzy crate's error, which names the line.
        #[source]
        source: absbench_fuzzy::FisError,
    },
    /// A `.fis` file parsed but does not fit the block it is meant for.
    #[error("fuzzy system {path} does not fit the {block} block: {reason}")]
    FisShape {
        /// The file (or `<shipped NAME>` for an embedded file).
        path: PathBuf,
        /// The block, `road-type` or `pressure`.
        block: &'static str,
        /// What is wrong, e.g. the number of inputs.
        reason: String,
    },
}

/// Checks that `value` is finite and inside `[lo, hi]`.
pub(crate) fn check_range(
    controller: &'static str,
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    reason: &'static str,
) -> Result<(), ControlError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ControlError::InvalidParam {
            controller,
            field,
            value,
            reason,
        })
    }
}

/// The largest value any parameter may take (a bound against absurd inputs such as 1e300).
pub(crate) const MAX_PARAM: f64 = 1e12;

/// The fastest speed a speed parameter (cut-out, gain scheduling, freeze) may name, m/s: well above
/// any bench's belt (200 km/h ≈ 56 m/s).
pub(crate) const MAX_SPEED_MPS: f64 = 100.0;

/// Checks that `value` is finite, strictly positive and at most [`MAX_PARAM`].
pub(crate) fn check_positive(
    controller: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 && value <= MAX_PARAM {
        Ok(())
    } else {
        Err(ControlError::InvalidParam {
            controller,
            field,
            value,
            reason: "must be finite, > 0 and <= 1e12",
        })
    }
}

/// Checks that a speed parameter is finite and in [0, [`MAX_SPEED_MPS`]] m/s.
pub(crate) fn check_speed(
    controller: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), ControlError> {
    check_range(
        controller,
        field,
        value,
        0.0,
        MAX_SPEED_MPS,
        "must be in [0, 100] m/s",
    )
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn check_non_negative(
    controller: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), ControlError> {
    if (0.0..=MAX_PARAM).contains(&value) {
        Ok(())
    } else {
        Err(ControlError::InvalidParam {
            controller,
            field,
            value,
            reason: "must be finite, >= 0 and <= 1e12",
        })
    }
}
