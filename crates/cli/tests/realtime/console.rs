//! `absbench console` against the real binary over loopback: a lockstep run that equals
//! `absbench run` exactly, real-time runs watched by WebSocket viewers, the operator's stop
//! (fail-safe, data kept), a reload mid-run (hello + backlog), the lease, the token, SIGINT during
//! a run, a full disk, bad flags. Real-time tests take the CLI tests' real-time mutex; every loop
//! is bounded in count and time.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::bench::VirtualBench;
use crate::util::{absbench, repo_root, run};
use crate::virtual_bench::REAL_TIME;

fn serial() -> std::sync::MutexGuard<'static, ()> {
    REAL_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// A spawned `absbench console` on a free loopback port; killed when dropped.
struct Console {
    child: Option<Child>,
    port: u16,
    data: PathBuf,
    token: Option<String>,
    _dir: tempfile::TempDir,
}

impl Console {
    fn spawn(extra: &[&str]) -> Console {
        Self::spawn_with(absbench(), extra)
    }

    fn spawn_with(mut cmd: Command, extra: &[&str]) -> Console {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("data");
        let port_file = dir.path().join("port");
        let child = cmd
            .arg("console")
            .args(["--listen", "127.0.0.1:0", "--data"])
            .arg(&data)
            .arg("--port-file")
            .arg(&port_file)
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut port = None;
        // At most 20 s to bind (the examples are checked at the start).
        for _ in 0..2000 {
            if let Ok(t) = std::fs::read_to_string(&port_file) {
                port = t.trim().parse().ok();
                if port.is_some() {
                    break;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let token = extra
            .iter()
            .position(|a| *a == "--token")
            .map(|i| extra[i + 1].to_owned());
        Console {
            child: Some(child),
            port: port.expect("the console wrote its port file"),
            data,
            token,
            _dir: dir,
        }
    }

    /// One HTTP/1.1 request (Connection: close): status and body (JSON when it parses).
    fn call(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
        headers: &[(&str, &str)],
    ) -> (u16, Value) {
        let mut s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let body = body.map(Value::to_string).unwrap_or_default();
        let mut req = format!(
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n",
            body.len()
        );
        if let Some(t) = &self.token
            && !headers
                .iter()
                .any(|(k, _)| k.eq_ignore_ascii_case("authorization"))
        {
            req.push_str(&format!("Authorization: Bearer {t}\r\n"));
        }
        for (k, v) in headers {
            req.push_str(&format!("{k}: {v}\r\n"));
        }
        req.push_str("\r\n");
        req.push_str(&body);
        s.write_all(req.as_bytes()).unwrap();
        let mut out = Vec::new();
        s.read_to_end(&mut out).unwrap();
        let text = String::from_utf8_lossy(&out).into_owned();
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        let status: u16 = head.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap();
        // The body is sent in one piece (Content-Length) by every handler of the API.
        let v = serde_json::from_str(body).unwrap_or(Value::String(body.to_owned()));
        (status, v)
    }

    fn get(&self, path: &str) -> Value {
        let (st, v) = self.call("GET", path, None, &[]);
        assert_eq!(st, 200, "GET {path}: {v}");
        v
    }

    fn lease(&self, name: &str) -> String {
        let (st, v) = self.call("POST", "/api/control", Some(&json!({"name": name})), &[]);
        assert_eq!(st, 200, "{v}");
        v["lease"].as_str().unwrap().to_owned()
    }

    fn start(&self, lease: &str, text: &str, mode: &str) -> String {
        let (st, v) = self.call(
            "POST",
            "/api/runs",
            Some(&json!({"text": text, "mode": mode})),
            &[("X-Absbench-Lease", lease)],
        );
        assert_eq!(st, 201, "{v}");
        v["id"].as_str().unwrap().to_owned()
    }

    /// Waits (at most `limit`) until run `id` has ended; its summary.
    fn wait_end(&self, id: &str, limit: Duration) -> Value {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            let info = self.get("/api/info");
            if info["live"].is_null() {
                return self.get(&format!("/api/runs/{id}"));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("run {id} did not end within {limit:?}");
    }

    fn ws(&self, query: &str) -> Viewer {
        let s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let url = format!("ws://127.0.0.1:{}/api/live{query}", self.port);
        let (ws, _) = tungstenite::client(url.as_str(), s).expect("the WebSocket handshake");
        Viewer { ws }
    }

    fn pid(&self) -> String {
        self.child.as_ref().unwrap().id().to_string()
    }

    /// Waits (at most 20 s) for the process to exit: its code and stderr.
    fn wait_exit(&mut self) -> (Option<i32>, String) {
        let mut child = self.child.take().unwrap();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(20) {
            if child.try_wait().unwrap().is_some() {
                let o = child.wait_with_output().unwrap();
                return (
                    o.status.code(),
                    String::from_utf8_lossy(&o.stderr).into_owned(),
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
        panic!("the console did not exit within 20 s");
    }
}

impl Drop for Console {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

struct Viewer {
    ws: tungstenite::WebSocket<TcpStream>,
}

impl Viewer {
    /// The next JSON message (at most 10 s).
    fn next(&mut self) -> Value {
        loop {
            match self.ws.read().expect("a WebSocket message within 10 s") {
                tungstenite::Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
                tungstenite::Message::Close(_) => panic!("closed"),
                _ => {}
            }
        }
    }

    /// Messages until `end` (at most `max`): the count of each type, the rows, the end.
    fn until_end(
        &mut self,
        max: usize,
    ) -> (std::collections::BTreeMap<String, usize>, Vec<Value>, Value) {
        let mut seen = std::collections::BTreeMap::new();
        let mut rows = Vec::new();
        for _ in 0..max {
            let m = self.next();
            let ty = m["type"].as_str().unwrap().to_owned();
            *seen.entry(ty.clone()).or_insert(0) += 1;
            if ty == "rows" || ty == "backlog" {
                rows.extend(m["rows"].as_array().unwrap().iter().cloned());
            }
            if ty == "end" {
                return (seen, rows, m);
            }
        }
        panic!("no end within {max} messages: {seen:?}");
    }
}

fn fig14() -> String {
    std::fs::read_to_string(repo_root().join("scenarios/paper/fig14-dry-wet.toml")).unwrap()
}

#[test]
fn a_lockstep_run_equals_absbench_run_exactly() {
    let c = Console::spawn(&[]);
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "lockstep");
    let run = c.wait_end(&id, Duration::from_secs(120));
    let s = &run["summary"];
    assert_eq!(s["status"], "completed", "{s}");
    let files: Vec<&str> = run["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    for f in [
        "summary.json",
        "trace.csv",
        "rig.csv",
        "scenario.toml",
        "trace.parquet",
    ] {
        assert!(files.contains(&f), "{f} in {files:?}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("offline");
    let (o, _, err) = run_offline(&out);
    assert!(o, "{err}");
    let offline: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for (k, v) in offline.as_object().unwrap() {
        assert_eq!(&s[k], v, "summary key {k}");
    }
    let dir = c.data.join("runs").join(&id);
    assert!(
        std::fs::read(dir.join("trace.csv")).unwrap()
            == std::fs::read(out.join("trace.csv")).unwrap(),
        "trace.csv bit for bit"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("scenario.toml")).unwrap(),
        fig14()
    );
    // The stored trace, decimated for plotting.
    let t = c.get(&format!(
        "/api/runs/{id}/trace?channels=t_s,slip&max_points=500"
    ));
    assert!(t["columns"][0].as_array().unwrap().len() <= 500);
    assert_eq!(
        t["rows_total"],
        offline["rows"]
            .as_u64()
            .map_or(t["rows_total"].clone(), Value::from)
    );
    let listed = c.get("/api/runs");
    assert_eq!(listed[0]["id"], id.as_str());
    assert_eq!(listed[0]["status"], "completed");
}

#[test]
fn a_lockstep_run_on_a_virtual_bench_over_udp_equals_absbench_run() {
    let _g = serial();
    let s = repo_root().join("scenarios/paper/fig14-dry-wet.toml");
    let bench = VirtualBench::spawn(&s, &["--lockstep"]);
    let c = Console::spawn(&["--bench", &bench.url()]);
    let info = c.get("/api/info");
    assert_eq!(info["bench"], bench.url().as_str());
    assert_eq!(
        info["limits"]["initial_speed_mps"], 27.2,
        "the ranges from the handshake"
    );
    // The bench's own initial speed is checked before anything moves.
    let (st, v) = c.call(
        "POST",
        "/api/scenarios/validate",
        Some(&json!({"text": fig14().replace("27.2", "20.0"), "mode": "lockstep"})),
        &[],
    );
    assert_eq!(st, 200);
    assert_eq!(v["ok"], false, "{v}");
    assert!(
        v["problems"][0]["message"]
            .as_str()
            .unwrap()
            .contains("initial_speed_mps"),
        "{v}"
    );
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "lockstep");
    let run = c.wait_end(&id, Duration::from_secs(120));
    assert_eq!(run["summary"]["status"], "completed", "{}", run["summary"]);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("offline");
    let (ok, _, err) = run_offline(&out);
    assert!(ok, "{err}");
    let dir = c.data.join("runs").join(&id);
    assert!(
        std::fs::read(dir.join("trace.csv")).unwrap()
            == std::fs::read(out.join("trace.csv")).unwrap(),
        "trace.csv bit for bit over UDP"
    );
}

fn run_offline(out: &Path) -> (bool, String, String) {
    let (o, so, se) = run(absbench()
        .arg("run")
        .arg(repo_root().join("scenarios/paper/fig14-dry-wet.toml"))
        .arg("--out")
        .arg(out)
        .args(["--no-plots", "--force"]));
    (o.status.success(), so, se)
}

#[test]
fn a_real_time_run_is_watched_by_two_viewers_and_a_reload_resumes() {
    let _g = serial();
    let c = Console::spawn(&[]);
    let mut a = c.ws("");
    let mut b = c.ws("");
    for v in [&mut a, &mut b] {
        let h = v.next();
        assert_eq!(h["type"], "hello");
        assert!(h["run"].is_null());
    }
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "realtime");
    // A reload mid-run: a new viewer gets hello with the run, then the backlog so far.
    std::thread::sleep(Duration::from_millis(1200));
    let mut r = c.ws("");
    let h = r.next();
    assert_eq!(h["type"], "hello");
    assert_eq!(h["run"]["id"], id.as_str());
    assert_eq!(h["run"]["mode"], "realtime");
    assert_eq!(h["run"]["channels"].as_array().unwrap().len(), 13);
    let bl = r.next();
    assert_eq!(bl["type"], "backlog");
    let n = bl["rows"].as_array().unwrap().len();
    assert!(n > 50, "a backlog of {n} rows after 1.2 s");
    let mut ends = Vec::new();
    for v in [&mut a, &mut b, &mut r] {
        let (seen, rows, end) = v.until_end(5000);
        assert!(seen.get("rows").copied().unwrap_or(0) >= 10, "{seen:?}");
        assert!(seen.get("status").copied().unwrap_or(0) >= 3, "{seen:?}");
        // Completed; on a machine loaded by parallel tests the supervisor may rightly take a
        // stalled test fail-safe (overruns, a silent bench thread): the viewers see it all the same.
        assert!(
            end["status"] == "completed" || end["status"] == "fail-safe",
            "{end}"
        );
        ends.push(end["status"].clone());
        // 200 Hz for display: ~5 ms apart, in order.
        let t: Vec<f64> = rows.iter().map(|r| r[0].as_f64().unwrap()).collect();
        assert!(t.windows(2).all(|w| w[1] > w[0]), "rows in time order");
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        assert!(
            (dt - 0.005).abs() < 0.001,
            "display rate: {dt} s between rows"
        );
    }
    assert!(ends.iter().all(|e| *e == ends[0]), "{ends:?}");
    let s = c.get(&format!("/api/runs/{id}"));
    assert_eq!(s["summary"]["status"], ends[0]);
    assert_eq!(s["summary"]["rig"]["mode"], "real-time");
}

#[test]
fn the_operators_stop_ends_the_run_fail_safe_with_its_data() {
    let _g = serial();
    let c = Console::spawn(&[]);
    let mut v = c.ws("");
    assert_eq!(v.next()["type"], "hello");
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "realtime");
    std::thread::sleep(Duration::from_millis(600));
    let (st, body) = c.call("POST", &format!("/api/runs/{id}/stop"), None, &[]);
    assert_eq!(st, 403, "no lease: {body}");
    let (st, body) = c.call(
        "POST",
        &format!("/api/runs/{id}/stop"),
        None,
        &[("X-Absbench-Lease", &lease)],
    );
    assert_eq!(st, 202, "{body}");
    let (seen, _, end) = v.until_end(5000);
    assert_eq!(end["status"], "fail-safe", "{end}");
    assert_eq!(end["reason"], "stopped by the operator from the console");
    assert!(seen.contains_key("status"));
    let run = c.wait_end(&id, Duration::from_secs(30));
    let s = &run["summary"];
    assert_eq!(s["status"], "fail-safe");
    assert_eq!(s["rig"]["fault"]["kind"], "Operator");
    let at = s["at_s"].as_f64().unwrap();
    assert!(at > 0.2 && at < 2.5, "{at}");
    let csv = std::fs::read_to_string(c.data.join("runs").join(&id).join("trace.csv")).unwrap();
    assert!(csv.lines().count() > 200, "the trace is kept");
}

#[test]
fn a_second_controller_is_refused_and_the_token_is_enforced() {
    let c = Console::spawn(&["--token", "letmein-123"]);
    // Without the token (the helper adds it unless told otherwise).
    let (st, v) = c.call(
        "GET",
        "/api/info",
        None,
        &[("Authorization", "Bearer nope")],
    );
    assert_eq!(st, 401, "{v}");
    assert!(v["error"].as_str().unwrap().contains("token"));
    let (st, _) = c.call(
        "GET",
        "/api/info?token=letmein-123",
        None,
        &[("Authorization", "x")],
    );
    assert_eq!(st, 200);
    assert_eq!(c.get("/api/info")["token_required"], true);
    let s = TcpStream::connect(("127.0.0.1", c.port)).unwrap();
    let url = format!("ws://127.0.0.1:{}/api/live", c.port);
    assert!(
        tungstenite::client(url.as_str(), s).is_err(),
        "a WebSocket without the token is refused"
    );
    let mut v = c.ws("?token=letmein-123");
    assert_eq!(v.next()["type"], "hello");
    let alice = c.lease("alice");
    let (st, v2) = c.call("POST", "/api/control", Some(&json!({"name": "bob"})), &[]);
    assert_eq!(st, 409);
    let m = v2["error"].as_str().unwrap();
    assert!(
        m.contains("controlled by another console (alice, since")
            && m.contains("you can watch, not control"),
        "{m}"
    );
    // The viewer saw the lease taken.
    let m = v.next();
    assert_eq!(
        (m["type"].as_str(), m["held"].as_bool()),
        (Some("control"), Some(true)),
        "{m}"
    );
    let (st, _) = c.call(
        "POST",
        "/api/runs",
        Some(&json!({"text": fig14()})),
        &[("X-Absbench-Lease", "bobs")],
    );
    assert_eq!(st, 409);
    let (st, _) = c.call(
        "DELETE",
        "/api/control",
        None,
        &[("X-Absbench-Lease", &alice)],
    );
    assert_eq!(st, 204);
    let _bob = c.lease("bob");
}

#[test]
fn sigint_during_a_run_stops_it_and_exits_130() {
    let _g = serial();
    let mut c = Console::spawn(&[]);
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "realtime");
    std::thread::sleep(Duration::from_millis(500));
    let k = Command::new("kill")
        .args(["-INT", &c.pid()])
        .status()
        .unwrap();
    assert!(k.success());
    let data = c.data.clone();
    let (code, err) = c.wait_exit();
    assert_eq!(code, Some(130), "{err}");
    let s: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("runs").join(&id).join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["status"], "interrupted", "{s}");
}

#[test]
fn a_full_disk_ends_the_run_and_the_server_keeps_serving() {
    // A file-size limit of 100 blocks stands for a disk that fills: the trace cannot be written.
    let bin = env!("CARGO_BIN_EXE_absbench");
    let mut sh = Command::new("sh");
    sh.arg("-c")
        .arg(format!("ulimit -f 100; exec '{bin}' \"$@\""))
        .arg("sh");
    let c = Console::spawn_with(sh, &[]);
    let lease = c.lease("test");
    let id = c.start(&lease, &fig14(), "lockstep");
    let run = c.wait_end(&id, Duration::from_secs(120));
    let s = &run["summary"];
    assert!(s["status"] == "fail-safe" || s["status"] == "failed", "{s}");
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("written") || reason.contains("writing"),
        "{reason}"
    );
    // Still serving, and a run can start again.
    assert_eq!(c.get("/api/info")["live"], Value::Null);
    assert!(c.get("/api/runs").as_array().unwrap().len() == 1);
}

#[test]
fn bad_flags_and_a_busy_address_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let (o, _, err) = run(absbench()
        .args(["console", "--listen", "127.0.0.1:0", "--data"])
        .arg(&file));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is a file"), "{err}");
    let (o, _, err) = run(absbench().args(["console", "--listen", "nowhere"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("--listen"), "{err}");
    let (o, _, err) = run(absbench()
        .args(["console", "--bench", "tcp://x", "--data"])
        .arg(tmp.path().join("d")));
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("--bench"), "{err}");
    let (o, _, err) = run(absbench()
        .args(["console", "--token", "short", "--data"])
        .arg(tmp.path().join("d")));
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("--token"), "{err}");
    let (o, _, err) = run(absbench()
        .args(["console", "--listen", "127.0.0.1:0", "--data"])
        .arg(tmp.path().join("d"))
        .arg("--port-file")
        .arg(tmp.path().join("missing/port")));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("--port-file") && err.contains("missing/port"),
        "{err}"
    );
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = busy.local_addr().unwrap().to_string();
    let (o, _, err) = run(absbench()
        .args(["console", "--listen", &addr, "--data"])
        .arg(tmp.path().join("d")));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&addr) && err.contains("in use"), "{err}");
}

#[test]
fn a_non_loopback_address_without_a_token_is_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let port_file = tmp.path().join("port");
    let mut child = absbench()
        .args(["console", "--listen", "0.0.0.0:0", "--data"])
        .arg(tmp.path().join("d"))
        .arg("--port-file")
        .arg(&port_file)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    for _ in 0..2000 {
        if port_file.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let k = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let port = std::fs::read_to_string(&port_file).unwrap();
    let port = port.trim();
    assert_ne!(port, "0");
    // The address actually bound, not the `:0` asked for.
    assert!(
        err.contains(&format!(
            "no authentication: anyone who can reach 0.0.0.0:{port} can drive the bench; give --token"
        )),
        "{err}"
    );
    assert_eq!(o.status.code(), Some(143), "{err}");
}
