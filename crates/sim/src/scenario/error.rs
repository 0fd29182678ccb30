//! Scenario errors: every problem names the file, the line and the column.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One problem found in a scenario file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// 1-based line (0 when the problem concerns the whole file).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub col: usize,
    /// What is wrong (lowercase, names the key).
    pub msg: String,
}

/// Everything that can go wrong while loading a scenario.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("{}: cannot read scenario", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, has unknown keys, or has invalid values. Holds every problem found.
    #[error("{}", ProblemList { path, problems })]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every problem, in file order.
        problems: Vec<Problem>,
    },
}

impl ScenarioError {
    /// The problems of an [`ScenarioError::Invalid`] error (empty for I/O errors).
    #[must_use]
    pub fn problems(&self) -> &[Problem] {
        match self {
            ScenarioError::Invalid { problems, .. } => problems,
            ScenarioError::Io { .. } => &[],
        }
    }
}

struct ProblemList<'a> {
    path: &'a Path,
    problems: &'a [Problem],
}

impl fmt::Display for ProblemList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.problems.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            match (p.line, p.col) {
                (0, _) => write!(f, "{}: {}", self.path.display(), p.msg)?,
                (l, 0) => write!(f, "{}:{l}: {}", self.path.display(), p.msg)?,
                (l, c) => write!(f, "{}:{l}:{c}: {}", self.path.display(), p.msg)?,
            }
        }
        Ok(())
    }
}

/// Maps byte offsets of a text to 1-based line and column numbers.
#[derive(Debug, Clone)]
pub(crate) struct LineIndex {
    starts: Vec<usize>,
    text_len: usize,
}

impl LineIndex {
    pub(crate) fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            starts,
            text_len: text.len(),
        }
    }

    /// Line and column (1-based, column in bytes) of `offset`.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text_len);
        let line = self.starts.partition_point(|&s| s <= offset);
        let col = offset - self.starts[line - 1] + 1;
        (line, col)
    }
}

/// Collects problems while validating.
#[derive(Debug)]
pub(crate) struct Problems<'a> {
    index: &'a LineIndex,
    pub(crate) list: Vec<(usize, Problem)>,
}

impl<'a> Problems<'a> {
    pub(crate) fn new(index: &'a LineIndex) -> Self {
        Self {
            index,
            list: Vec::new(),
        }
    }

    /// Records a problem at a byte span (`None`: whole file).
    pub(crate) fn at(&mut self, span: Option<Range<usize>>, msg: impl Into<String>) {
        let (offset, (line, col)) = match span {
            Some(s) => (s.start, self.index.line_col(s.start)),
            None => (usize::MAX, (0, 0)),
        };
        self.list.push((
            offset,
            Problem {
                line,
                col,
                msg: msg.into(),
            },
        ));
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Problems sorted by position in the file (whole-file problems last).
    pub(crate) fn into_sorted(mut self) -> Vec<Problem> {
        self.list.sort_by_key(|(o, _)| *o);
        self.list.into_iter().map(|(_, p)| p).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_of_offsets() {
        let idx = LineIndex::new("ab\ncd\n\nx");
        assert_eq!(idx.line_col(0), (1, 1));
        assert_eq!(idx.line_col(1), (1, 2));
        assert_eq!(idx.line_col(3), (2, 1));
        assert_eq!(idx.line_col(6), (3, 1));
        assert_eq!(idx.line_col(7), (4, 1));
        assert_eq!(idx.line_col(100), (4, 2));
    }

    #[test]
    fn display_names_file_and_line() {
        let e = ScenarioError::Invalid {
            path: PathBuf::from("a/b.toml"),
            problems: vec![
                Problem {
                    line: 3,
                    col: 5,
                    msg: "bad".into(),
                },
                Problem {
                    line: 0,
                    col: 0,
                    msg: "worse".into(),
                },
            ],
        };
        assert_eq!(e.to_string(), "a/b.toml:3:5: bad\na/b.toml: worse");
    }
}
