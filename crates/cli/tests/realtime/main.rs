//! End-to-end tests of the `absbench` binary that run against the wall clock: `absbench rig`,
//! `absbench virtual-bench` and `absbench console`.
//!
//! A test binary of their own, apart from `tests/it`: cargo runs test binaries one after the
//! other, so nothing else of the suite shares the two cores with them (the paper's tests in
//! `tests/it` use every core), and each of them takes `virtual_bench::REAL_TIME`, so that two
//! of them never run at once either.

mod bench;
mod console;
mod rig;
// The helpers of `tests/it`, shared; not every one is used here.
#[allow(dead_code)]
#[path = "../it/util.rs"]
mod util;
mod virtual_bench;
