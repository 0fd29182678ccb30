//! Baseline controllers, so that every comparison has a reference.
//!
//! All of them see the same measurements as the paper's controller (measured ω, measured pressure,
//! driver demand), except [`Oracle`], which is allowed the ground truth. [`BangBang`], [`Pi`] and
//! [`Bosch`] take their slip from the same estimator chain as the paper's controller
//! ([`crate::estimate::Observer`]: RLS µ̂ → v̂ by eq. 6 → ŝ), so that a comparison measures the
//! control law, not a better speed sensor.

mod bang_bang;
mod bosch;
mod oracle;
mod pass_through;
mod pi;

pub use bang_bang::{BangBang, BangBangParams};
pub use bosch::{Bosch, BoschParams, BoschPhase};
pub use oracle::{Oracle, OracleParams, TRUTH_MISSING};
pub use pass_through::{PassThrough, PassThroughParams};
pub use pi::{Pi, PiParams};

/// `1.0` when the command is below the ceiling (the controller lowers the driver's demand).
pub(crate) fn modulating(command_pa: f64, ceiling_pa: f64) -> f64 {
    if command_pa < ceiling_pa - 1.0 {
        1.0
    } else {
        0.0
    }
}
