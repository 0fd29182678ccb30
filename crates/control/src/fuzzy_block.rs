//! A two-input, one-output fuzzy block with its preallocated scratch.

use std::path::{Path, PathBuf};

use absbench_fuzzy::{Fis, Scratch};

use crate::error::ControlError;

/// A loaded `.fis` with the buffers its evaluation needs, so that [`FuzzyBlock::eval`] does not
/// allocate.
pub(crate) struct FuzzyBlock {
    fis: Fis,
    scratch: Scratch,
    out: [f64; 1],
    /// Range of the second input (used to clamp the slope variant's input).
    second_range: [f64; 2],
}

impl std::fmt::Debug for FuzzyBlock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FuzzyBlock")
            .field("second_range", &self.second_range)
            .finish_non_exhaustive()
    }
}

impl FuzzyBlock {
    /// Wraps `fis`, checking it has two inputs and one output.
    pub fn new(fis: Fis, path: &Path, block: &'static str) -> Result<Self, ControlError> {
        let (n_in, n_out) = (fis.inputs().len(), fis.outputs().len());
        if n_in != 2 || n_out != 1 {
            return Err(ControlError::FisShape {
                path: path.to_path_buf(),
                block,
                reason: format!("expected 2 inputs and 1 output, found {n_in} and {n_out}"),
            });
        }
        let second_range = fis.inputs()[1].range;
        let scratch = fis.scratch();
        Ok(Self {
            fis,
            scratch,
            out: [f64::NAN],
            second_range,
        })
    }

    /// Loads the user's file, or parses the shipped text when `path` is `None`.
    pub fn load(
        path: Option<&Path>,
        shipped_text: &str,
        shipped_name: &str,
        block: &'static str,
    ) -> Result<Self, ControlError> {
        match path {
            Some(p) => {
                let fis = Fis::from_path(p).map_err(|source| ControlError::FisLoad {
                    path: p.to_path_buf(),
                    source,
                })?;
                Self::new(fis, p, block)
            }
            None => {
                let name = PathBuf::from(format!("<shipped {shipped_name}>"));
                let fis = Fis::parse(shipped_text).map_err(|source| ControlError::FisLoad {
                    path: name.clone(),
                    source,
                })?;
                Self::new(fis, &name, block)
            }
        }
    }

    /// Evaluates the block at `(a, b)`. No allocation.
    pub fn eval(&mut self, a: f64, b: f64) -> f64 {
        self.fis
            .eval_into(&[a, b], &mut self.scratch, &mut self.out);
        self.out[0]
    }

    /// The range of the second input.
    pub fn second_range(&self) -> [f64; 2] {
        self.second_range
    }
}
