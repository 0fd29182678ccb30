//! absbench-sim: scenarios, the closed-loop runner, traces and metrics (work in progress; the runner
//! and scenario modules are wired in once the plant and control APIs land).

pub mod metrics;
pub mod trace;
