//! absbench-fuzzy (work in progress).
