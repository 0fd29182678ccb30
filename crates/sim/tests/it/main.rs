//! Integration tests of absbench-sim (one test binary for the crate).

mod curve;
mod determinism;
mod movements;
mod no_alloc;
mod paper_bands;
mod partial;
mod physics;
mod regression;
mod requirements;
mod scenario_errors;
mod scenario_v2;
mod shipped;
mod sink;
mod util;
