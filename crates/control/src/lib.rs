//! absbench-control (work in progress).
