//! End-to-end tests of the `absbench` binary (one integration-test binary for the crate).

mod fis;
mod output;
mod robust;
mod signals;
mod sim;
mod tune;
mod util;
mod virtual_bench;
