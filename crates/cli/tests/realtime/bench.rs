//! A virtual bench in another process, for the real-time tests.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use crate::util::absbench;

/// A spawned `absbench virtual-bench` on a free loopback port; killed when dropped.
pub struct VirtualBench {
    child: Option<Child>,
    /// `127.0.0.1:PORT`.
    pub addr: String,
    _dir: tempfile::TempDir,
}

impl VirtualBench {
    /// `absbench virtual-bench SCENARIO --listen 127.0.0.1:0 --port-file … EXTRA`.
    pub fn spawn(scenario: &Path, extra: &[&str]) -> VirtualBench {
        Self::spawn_with(absbench(), scenario, extra)
    }

    /// The same, started by `cmd` (the binary itself, or under `chrt`).
    pub fn spawn_with(mut cmd: Command, scenario: &Path, extra: &[&str]) -> VirtualBench {
        let dir = tempfile::tempdir().unwrap();
        let port_file = dir.path().join("port");
        let child = cmd
            .arg("virtual-bench")
            .arg(scenario)
            .args(["--listen", "127.0.0.1:0", "--port-file"])
            .arg(&port_file)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut port = None;
        // At most 10 s for the bench to bind.
        for _ in 0..1000 {
            if let Ok(text) = std::fs::read_to_string(&port_file) {
                port = text.trim().parse::<u16>().ok();
                if port.is_some() {
                    break;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let port = port.expect("the virtual bench wrote its port file");
        VirtualBench {
            child: Some(child),
            addr: format!("127.0.0.1:{port}"),
            _dir: dir,
        }
    }

    /// `udp://127.0.0.1:PORT`, as `absbench rig --bench` takes it.
    pub fn url(&self) -> String {
        format!("udp://{}", self.addr)
    }

    /// The process (to signal or wait for it).
    pub fn child(&self) -> &Child {
        self.child.as_ref().unwrap()
    }

    /// Takes the process out (the caller then waits for it or kills it).
    pub fn take_child(&mut self) -> Child {
        self.child.take().unwrap()
    }

    /// Kills the bench and returns its stdout.
    pub fn kill(mut self) -> String {
        let mut child = self.take_child();
        let _ = child.kill();
        let out = child.wait_with_output().unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
}

impl Drop for VirtualBench {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
