//! End-to-end tests of the `absbench` binary (those against the wall clock are in `tests/realtime`).

mod fis;
mod fmu;
mod output;
mod r13h;
mod robust;
mod signals;
mod sim;
mod sweep;
mod tune;
mod util;
