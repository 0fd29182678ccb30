//! The tuner's errors.

use std::path::PathBuf;

/// What can go wrong reading a spec or tuning.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The spec file cannot be read.
    #[error("{}: cannot read the tune spec: {source}", path.display())]
    Read {
        /// The spec file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Something in the spec is wrong, at a line and column.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Spec {
        /// The spec file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A scenario of the training or test set cannot be used.
    #[error("{}:{line}:{column}: scenario {}: {message}", spec.display(), scenario.display())]
    Scenario {
        /// The spec file.
        spec: PathBuf,
        /// The line of the scenario's entry in the spec.
        line: usize,
        /// Its column.
        column: usize,
        /// The scenario file.
        scenario: PathBuf,
        /// What is wrong (the scenario reader's message names the scenario's own line).
        message: String,
    },
    /// The optimiser could not be set up.
    #[error("optimiser: {0}")]
    Optimiser(String),
}
