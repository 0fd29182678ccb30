//! End-to-end tests of the `absbench` binary (one integration-test binary for the crate).

mod fis;
mod output;
mod robust;
mod signals;
mod sim;
mod sweep;
mod util;
mod virtual_bench;
