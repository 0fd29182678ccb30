//! Integration tests of absbench-sim (one test binary for the crate).

mod determinism;
mod no_alloc;
mod paper_bands;
mod partial;
mod physics;
mod requirements;
mod scenario_errors;
mod scenario_v2;
mod shipped;
mod sink;
mod util;
