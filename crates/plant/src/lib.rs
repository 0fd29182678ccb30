//! absbench-plant (work in progress).
