//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong loading or building a [`crate::Fis`].
///
/// Parse errors carry the 1-based line number of the offending line; [`FisError::File`] wraps
/// them with the file name.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum FisError {
    /// A syntax or consistency problem at a line of `.fis` text.
    #[error("line {line}: {msg}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong (lowercase).
        msg: String,
    },
    /// A membership-function type that is not one of MATLAB's built-ins.
    #[error("line {line}: unknown membership function '{name}'")]
    UnknownMf {
        /// The name as written.
        name: String,
        /// 1-based line number.
        line: usize,
    },
    /// A method name (and, or, implication, aggregation, defuzzification, type) that is not
    /// supported.
    #[error("line {line}: unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownMethod {
        /// Which setting (for example `"AndMethod"`).
        kind: &'static str,
        /// The name as written.
        name: String,
        /// The accepted names, comma separated.
        expected: String,
        /// 1-based line number.
        line: usize,
    },
    /// A system built in code (not parsed) is inconsistent.
    #[error("invalid fuzzy system: {0}")]
    Invalid(String),
    /// A number of output samples outside `2..=1_000_000`.
    #[error("number of output points must be in 2..=1000000, got {0}")]
    Points(usize),
    /// The file could not be read. The message names the file and the OS error; the OS error
    /// is not also the [`std::error::Error::source`], so that a reporter printing the chain
    /// (such as `anyhow`'s `{:#}`) names it once, and one printing the message alone still
    /// names it.
    #[error("{}: cannot read file: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A parse error in a named file.
    #[error("{}: {error}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// The error inside it (never itself a [`FisError::File`]).
        error: Box<FisError>,
    },
}

impl FisError {
    /// The 1-based line the error points at, if it has one.
    #[must_use]
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Parse { line, .. }
            | Self::UnknownMf { line, .. }
            | Self::UnknownMethod { line, .. } => Some(*line),
            Self::File { error, .. } => error.line(),
            _ => None,
        }
    }

    pub(crate) fn parse(line: usize, msg: impl Into<String>) -> Self {
        Self::Parse {
            line,
            msg: msg.into(),
        }
    }
}
