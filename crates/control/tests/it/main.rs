//! The control crate's single integration-test binary.

mod baselines;
mod closed_loop;
mod determinism;
mod faults;
mod fis_files;
mod no_alloc;
mod rls;
mod road_type;
mod util;
