//! End-to-end tests of the `absbench` binary (one integration-test binary for the crate).

mod console;
mod fis;
mod fmu;
mod output;
mod r13h;
mod rig;
mod robust;
mod signals;
mod sim;
mod sweep;
mod tune;
mod util;
mod virtual_bench;
