//! End-to-end tests of the `absbench` binary (one integration-test binary for the crate).

mod fis;
mod sim;
mod util;
