//! SIGINT/SIGTERM (`src/signals.rs`, compiled into this test binary): the first signal sets the stop
//! flag and the exit code; a second one ends the process with that code.

use std::process::Command;
use std::sync::atomic::Ordering;

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::low_level::raise;

#[allow(dead_code)]
#[path = "../../src/signals.rs"]
mod imp;

/// Set in the child process that [`child_receives_signals`] runs.
const CHILD_ENV: &str = "ABSBENCH_SIGNAL_TEST_CHILD";

/// In a child process only (it ends that process): install, one signal sets the flag and the code,
/// a second one exits with the code.
#[test]
fn child_receives_signals() {
    let Ok(which) = std::env::var(CHILD_ENV) else {
        return;
    };
    let sig = if which == "INT" { SIGINT } else { SIGTERM };
    imp::install().unwrap();
    imp::install().unwrap(); // idempotent
    assert!(!imp::stop_flag().load(Ordering::SeqCst));
    assert_eq!(imp::exit_code(), None);
    raise(sig).unwrap();
    assert!(imp::stop_flag().load(Ordering::SeqCst));
    let code = imp::exit_code().unwrap();
    println!("CHILD-CODE {code}");
    // The second signal ends the process with the code; reaching the next line is a failure.
    raise(sig).unwrap();
    std::thread::sleep(std::time::Duration::from_secs(5));
    panic!("still alive after the second signal");
}

#[test]
fn sigint_and_sigterm_stop_then_exit_with_130_and_143() {
    let exe = std::env::current_exe().unwrap();
    for (which, code) in [("INT", 130), ("TERM", 143)] {
        let out = Command::new(&exe)
            .args([
                "--exact",
                "signals::child_receives_signals",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, which)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains(&format!("CHILD-CODE {code}")),
            "{which}: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(code), "{which}: {stdout}");
    }
}
