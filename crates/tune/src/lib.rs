//! Automatic tuning of the paper controller's fuzzy membership functions.
//!
//! A tune spec (TOML, [`TuneSpec::from_path`]) names a training set and a held-out test set of
//! scenarios, which variables of the two fuzzy systems (road type, pressure) to tune, the
//! optimiser's budget and the objective's weights. [`tune`] runs CMA-ES (the `cmaes` crate) over
//! the membership-function parameters of those variables, each candidate run on every training
//! scenario (in parallel, with rayon), and reports the best systems' scores on both sets against
//! the paper's systems and the oracle.
//!
//! - [`param::Parameterisation`]: the search space. Every point of ℝⁿ maps to valid systems: each
//!   parameter moves around its starting value by at most `spread` × the variable's range, is
//!   clamped into the range, and the parameters of each term are sorted, so that every candidate
//!   is a `trimf`/`trapmf` with ordered feet inside its variable's range (nothing is rejected).
//! - [`objective`]: the documented weighted cost of one run and of a set.
//! - [`tune`]: the optimisation, deterministic for a given seed (the candidates are drawn from a
//!   seeded generator; the runs are pure functions of the scenario and its seed).

pub mod error;
pub mod objective;
pub mod param;
pub mod run;
pub mod spec;

pub use error::TuneError;
pub use objective::{RunMetrics, Weights};
pub use param::{Parameterisation, VarRef};
pub use run::{CaseReport, Generation, SetReport, TuneResult, tune};
pub use spec::{OptimiserSpec, TuneSpec};
