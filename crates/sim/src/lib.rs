//! absbench-sim (work in progress).
