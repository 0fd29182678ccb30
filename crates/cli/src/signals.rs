//! SIGINT and SIGTERM: a cooperative stop.
//!
//! After [`install`], the first SIGINT (Ctrl-C) or SIGTERM only sets [`stop_flag`]: the runs check
//! it, stop, and the command writes what it has (trace files finished and readable, summary of the
//! partial run) before exiting with [`exit_code`] (130 for SIGINT, 143 for SIGTERM, as a shell
//! reports a process killed by them). A second signal while the flag is set ends the process at
//! once with that code, for a user who does not want to wait.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock, OnceLock};

use anyhow::Context;
use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
use signal_hook::flag;

static STOP: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));
/// The last signal received (0 for none).
static LAST: LazyLock<Arc<AtomicUsize>> = LazyLock::new(|| Arc::new(AtomicUsize::new(0)));
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
/// Set by SIGXFSZ (the write that exceeded the limit reports the error itself).
static FILE_SIZE_EXCEEDED: LazyLock<Arc<AtomicBool>> =
    LazyLock::new(|| Arc::new(AtomicBool::new(false)));

/// The exit code for a process ended by `signal` (128 + the signal number).
fn code_for(signal: i32) -> u8 {
    // SIGINT = 2, SIGTERM = 15: 130 and 143.
    u8::try_from(128 + signal).unwrap_or(u8::MAX)
}

/// Installs the handlers for SIGINT and SIGTERM (once; later calls return the first result).
///
/// # Errors
/// If the operating system refuses a handler.
pub fn install() -> anyhow::Result<()> {
    INSTALLED
        .get_or_init(|| {
            let register = || -> std::io::Result<()> {
                for sig in [SIGINT, SIGTERM] {
                    // Registered first, so it runs first: ends the process on a second signal, while
                    // the flag is already set.
                    flag::register_conditional_shutdown(
                        sig,
                        i32::from(code_for(sig)),
                        Arc::clone(&STOP),
                    )?;
                    flag::register_usize(sig, Arc::clone(&LAST), sig as usize)?;
                    flag::register(sig, Arc::clone(&STOP))?;
                }
                // A file-size limit (`ulimit -f`) would kill the process with SIGXFSZ mid-write;
                // handled, the write fails with EFBIG instead and the run ends `failed`, with its
                // summary, like any other write error (a full disk).
                flag::register(SIGXFSZ, Arc::clone(&FILE_SIZE_EXCEEDED))?;
                Ok(())
            };
            register().map_err(|e| e.to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
        .context("installing the SIGINT/SIGTERM handlers")
}

/// Set once SIGINT or SIGTERM has arrived (after [`install`]).
pub fn stop_flag() -> &'static AtomicBool {
    &STOP
}

/// The exit code the process should end with after a signal: 130 for SIGINT, 143 for SIGTERM
/// (the last one received); `None` if none arrived.
pub fn exit_code() -> Option<u8> {
    match LAST.load(Ordering::SeqCst) {
        0 => None,
        s => i32::try_from(s).ok().map(code_for),
    }
}
