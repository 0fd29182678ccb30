//! The router against a fake runner, request by request (`tower::ServiceExt::oneshot`): every
//! 4xx of the API, the lease, the token, the data folder's confinement, the live messages.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use absbench_console::{
    AppState, Job, LiveTap, ProblemOut, Refused, RunControls, RunEnd, RunMode, Store, TestRunner,
};
use absbench_sim::{Channel, RunPlan, TraceSink};
use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tower::ServiceExt;

const SCENARIO: &str = "schema_version = 2\nname = \"dry\"\ninitial_speed_mps = 20.0\nduration_s = 2.0\n\
                        [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n";

/// Refuses a test faster than 40 m/s (check) and one named `start-refused` (start); runs a fake
/// test of 1-kHz rows until its duration or the operator's stop.
struct Fake;

impl TestRunner for Fake {
    fn bench(&self) -> String {
        "fake".into()
    }
    fn limits(&self) -> Value {
        json!({"max_belt_speed_mps": 40.0})
    }
    fn check(&self, plan: &RunPlan, _mode: RunMode) -> Result<(), String> {
        let v = plan.bench.initial_speed_mps;
        if v > 40.0 {
            Err(format!(
                "test refused by the supervisor: initial_speed_mps = {v} m/s is outside [0, 40] m/s"
            ))
        } else {
            Ok(())
        }
    }
    fn start(&self, job: Job, mut live: LiveTap, c: RunControls) -> Result<(), Refused> {
        if job.id.ends_with("start-refused") {
            return Err(Refused {
                message: "the bench is busy".into(),
                problems: vec![ProblemOut::error(0, 0, "the bench is busy")],
            });
        }
        std::fs::create_dir_all(&job.dir).unwrap();
        std::thread::spawn(move || {
            let n = Channel::ALL.len();
            let mut t = 0.0;
            let mut status = "completed";
            while t < job.scenario.duration_s {
                if c.fail_safe.load(Ordering::SeqCst) {
                    status = "fail-safe";
                    break;
                }
                let ts: Vec<f64> = (0..20).map(|i| t + f64::from(i) * 1e-3).collect();
                let cols: Vec<Vec<f64>> = (0..n)
                    .map(|k| if k == 0 { ts.clone() } else { vec![1.0; 20] })
                    .collect();
                let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
                live.write_rows(&refs).unwrap();
                t += 0.02;
                std::thread::sleep(Duration::from_millis(20));
            }
            let summary = json!({"status": status, "scenario": job.name, "controller": "none"});
            std::fs::write(job.dir.join("summary.json"), summary.to_string()).unwrap();
            live.finish(RunEnd {
                status: status.into(),
                reason: (status == "fail-safe")
                    .then(|| "stopped by the operator from the console".into()),
                at_s: Some(t),
                summary,
            });
        });
        Ok(())
    }
}

struct Server {
    state: Arc<AppState>,
    _tmp: tempfile::TempDir,
    root: std::path::PathBuf,
}

fn server(token: Option<&str>) -> Server {
    let tmp = tempfile::tempdir().unwrap();
    // A secret beside the data folder: nothing may ever read it.
    std::fs::write(tmp.path().join("secret.txt"), "TOP-SECRET").unwrap();
    let root = tmp.path().join("data");
    let store = Store::open(&root).unwrap();
    let state = AppState::new(
        Arc::new(Fake),
        store,
        token.map(str::to_owned),
        Duration::from_millis(400),
    );
    Server {
        state,
        _tmp: tmp,
        root,
    }
}

async fn call(
    s: &Server,
    method: &str,
    uri: &str,
    body: Option<Value>,
    headers: &[(&str, &str)],
) -> (StatusCode, Value, axum::http::HeaderMap) {
    let body = body.map_or_else(Body::empty, |b| Body::from(b.to_string()));
    call_raw(s, method, uri, body, headers).await
}

async fn call_raw(
    s: &Server,
    method: &str,
    uri: &str,
    body: Body,
    headers: &[(&str, &str)],
) -> (StatusCode, Value, axum::http::HeaderMap) {
    let mut req = Request::builder().method(method).uri(uri);
    for (k, v) in headers {
        req = req.header(*k, *v);
    }
    let resp = absbench_console::api::router(Arc::clone(&s.state))
        .oneshot(req.body(body).unwrap())
        .await
        .unwrap();
    let status = resp.status();
    let headers = resp.headers().clone();
    let bytes = resp.into_body().collect().await.unwrap().to_bytes();
    let text = String::from_utf8_lossy(&bytes).into_owned();
    assert!(!text.contains("TOP-SECRET"), "{uri} leaked the secret");
    let v = serde_json::from_slice(&bytes).unwrap_or(Value::String(text));
    (status, v, headers)
}

fn error_of(v: &Value) -> &str {
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error message in {v}"))
}

async fn lease(s: &Server, name: &str) -> String {
    let (st, v, _) = call(s, "POST", "/api/control", Some(json!({"name": name})), &[]).await;
    assert_eq!(st, StatusCode::OK, "{v}");
    v["lease"].as_str().unwrap().to_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn info_page_and_examples() {
    let s = server(None);
    let (st, v, _) = call(&s, "GET", "/api/info", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(v["bench"], "fake");
    assert_eq!(v["token_required"], false);
    assert_eq!(v["live"], Value::Null);
    assert_eq!(v["control"]["held"], false);
    assert!(
        v["controller_kinds"]
            .as_array()
            .unwrap()
            .iter()
            .any(|k| k == "paper-fuzzy")
    );
    let (st, v, h) = call(&s, "GET", "/", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    assert!(
        h[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/html"),
        "{h:?}"
    );
    assert_eq!(h[header::CACHE_CONTROL], "no-cache");
    assert!(v.as_str().unwrap().contains("<html"));
    let (st, v, _) = call(&s, "GET", "/assets/nope.js", None, &[]).await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    assert!(error_of(&v).contains("nope.js"));
    let (st, v, _) = call(&s, "GET", "/api/examples", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"paper/fig14-dry-wet"), "{names:?}");
    // Specs that are not scenarios, and scenarios reading files beside them, are not examples.
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("sweeps/speed-road") || *n == "r13h/r13h"),
        "{names:?}"
    );
    assert!(!names.contains(&"examples/custom-fis"), "{names:?}");
    let (st, v, _) = call(&s, "GET", "/api/examples/paper/fig14-dry-wet", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    assert!(v["text"].as_str().unwrap().contains("fig14-dry-wet"));
    let (st, _, _) = call(&s, "GET", "/api/examples/paper/nope", None, &[]).await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    let (st, _, _) = call(&s, "GET", "/api/examples/a/b/c", None, &[]).await;
    assert_eq!(st, StatusCode::BAD_REQUEST);
    let (st, _, _) = call(&s, "GET", "/api/examples/paper/..", None, &[]).await;
    assert_eq!(st, StatusCode::BAD_REQUEST);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scenarios_save_validate_and_refuse_bad_input() {
    let s = server(None);
    let (st, v, _) = call(
        &s,
        "PUT",
        "/api/scenarios/dry",
        Some(json!({"text": SCENARIO})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    let (_, v, _) = call(&s, "GET", "/api/scenarios", None, &[]).await;
    assert_eq!(v[0]["name"], "dry");
    let (st, v, _) = call(&s, "GET", "/api/scenarios/dry", None, &[]).await;
    assert_eq!(
        (st, v["text"].as_str().unwrap()),
        (StatusCode::OK, SCENARIO)
    );
    // Malformed text: 422 with the line and column, not saved.
    let bad = SCENARIO.replace("duration_s = 2.0", "duration_s = -2.0");
    let (st, v, _) = call(
        &s,
        "PUT",
        "/api/scenarios/bad",
        Some(json!({"text": bad})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    let p = &v["problems"][0];
    assert_eq!(p["line"], 4, "{v}");
    assert!(p["col"].as_u64().unwrap() > 0);
    assert!(p["message"].as_str().unwrap().contains("duration_s"), "{v}");
    assert!(!s.root.join("scenarios/bad.toml").exists());
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"text": "name = [\n"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(v["ok"], false);
    assert_eq!(v["problems"][0]["severity"], "error");
    assert!(v["problems"][0]["line"].as_u64().unwrap() >= 1, "{v}");
    // The bench's range check, as the runner gives it.
    let fast = SCENARIO.replace("20.0", "45.0");
    let (_, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"text": fast})),
        &[],
    )
    .await;
    assert_eq!(v["ok"], false);
    assert!(
        v["problems"][0]["message"]
            .as_str()
            .unwrap()
            .contains("refused by the supervisor"),
        "{v}"
    );
    let (_, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"text": SCENARIO})),
        &[],
    )
    .await;
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["plan"]["name"], "dry");
    assert_eq!(v["plan"]["duration_s"], 2.0);
    // A file reference out of the data folder is refused before anything is read.
    let reads =
        format!("{SCENARIO}[controller]\nkind = \"paper-fuzzy\"\nroad_fis = \"../secret.txt\"\n");
    let (_, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"text": reads})),
        &[],
    )
    .await;
    assert_eq!(v["ok"], false);
    assert_eq!(v["problems"][0]["line"], 10, "{v}");
    // Not the JSON expected; oversized.
    let (st, v, _) = call_raw(
        &s,
        "POST",
        "/api/scenarios/validate",
        Body::from("{nope"),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::BAD_REQUEST);
    assert!(error_of(&v).contains("JSON"));
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"txt": "x"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::BAD_REQUEST, "{v}");
    let big = json!({"text": "#".repeat(2 * 1024 * 1024)});
    let (st, v, _) = call(&s, "PUT", "/api/scenarios/big", Some(big), &[]).await;
    assert_eq!(st, StatusCode::PAYLOAD_TOO_LARGE);
    assert!(error_of(&v).contains("1 MiB"), "{v}");
    let (st, _, _) = call(&s, "DELETE", "/api/scenarios/dry", None, &[]).await;
    assert_eq!(st, StatusCode::NO_CONTENT);
    let (st, _, _) = call(&s, "DELETE", "/api/scenarios/dry", None, &[]).await;
    assert_eq!(st, StatusCode::NOT_FOUND);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn path_traversal_never_leaves_the_data_folder() {
    let s = server(None);
    // A run folder with a trace, and a link planted in it that points out.
    let run = s.root.join("runs/20260101-000000-x");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("summary.json"), r#"{"status":"completed"}"#).unwrap();
    std::os::unix::fs::symlink(s.root.join("../secret.txt"), run.join("leak.txt")).unwrap();
    std::os::unix::fs::symlink(s.root.join(".."), s.root.join("runs/outside")).unwrap();
    std::os::unix::fs::symlink(
        s.root.join("../secret.txt"),
        s.root.join("scenarios/linked.toml"),
    )
    .unwrap();
    for uri in [
        "/api/scenarios/..%2Fsecret",
        "/api/scenarios/%2e%2e",
        "/api/scenarios/..%2F..%2Fsecret.txt",
        "/api/scenarios/%2Fetc%2Fpasswd",
        "/api/scenarios/a%5Cb",
        "/api/scenarios/.hidden",
        "/api/runs/..",
        "/api/runs/%2e%2e%2fsecret.txt",
        "/api/runs/%2Fetc/files/passwd",
        "/api/runs/20260101-000000-x/files/..%2F..%2F..%2Fsecret.txt",
        "/api/runs/20260101-000000-x/files/%2e%2e",
        "/api/runs/20260101-000000-x/files/a%5C..%5Csecret.txt",
    ] {
        let (st, v, _) = call(&s, "GET", uri, None, &[]).await;
        assert_eq!(st, StatusCode::BAD_REQUEST, "{uri}: {v}");
        assert!(error_of(&v).contains("not allowed"), "{uri}: {v}");
    }
    for uri in [
        "/api/scenarios/../../secret.txt",
        "/api/runs/../../secret.txt",
        "/../secret.txt",
        "/%2e%2e/secret.txt",
        "/api/runs/20260101-000000-x/files/leak.txt",
        "/api/runs/outside",
        "/api/runs/outside/files/secret.txt",
        "/api/scenarios/linked",
        "/api/runs/nope",
        "/api/runs/nope/trace",
    ] {
        let (st, v, _) = call(&s, "GET", uri, None, &[]).await;
        assert!(
            st == StatusCode::NOT_FOUND || st == StatusCode::BAD_REQUEST,
            "{uri}: {st} {v}"
        );
        error_of(&v);
    }
    let (st, _, _) = call(
        &s,
        "PUT",
        "/api/scenarios/..%2F..%2Fevil",
        Some(json!({"text": SCENARIO})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::BAD_REQUEST);
    assert!(!s.root.join("../evil.toml").exists() && !s.root.join("evil.toml").exists());
    let (st, v, _) = call(&s, "GET", "/api/runs/20260101-000000-x", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(
        v["files"],
        json!(["summary.json"]),
        "the link out is not listed"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wrong_methods_and_unknown_endpoints_are_json() {
    let s = server(None);
    for (m, uri) in [
        ("DELETE", "/api/info"),
        ("PUT", "/api/runs"),
        ("GET", "/api/control"),
        ("POST", "/api/runs/x"),
    ] {
        let (st, v, _) = call(&s, m, uri, None, &[]).await;
        assert_eq!(st, StatusCode::METHOD_NOT_ALLOWED, "{m} {uri}");
        assert!(
            error_of(&v).contains(m) && error_of(&v).contains(uri),
            "{v}"
        );
    }
    let (st, v, _) = call(&s, "GET", "/api/nope", None, &[]).await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    assert!(error_of(&v).contains("/api/nope"));
    let (st, v, _) = call(&s, "GET", "/api/live", None, &[]).await;
    assert_eq!(st, StatusCode::BAD_REQUEST, "not a WebSocket upgrade: {v}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_token_is_enforced_on_the_api() {
    let s = server(Some("s3cret-token"));
    let (st, v, _) = call(&s, "GET", "/api/info", None, &[]).await;
    assert_eq!(st, StatusCode::UNAUTHORIZED);
    assert!(error_of(&v).contains("token"));
    let (st, _, _) = call(&s, "GET", "/api/info?token=wrong", None, &[]).await;
    assert_eq!(st, StatusCode::UNAUTHORIZED);
    let (st, _, _) = call(
        &s,
        "GET",
        "/api/runs",
        None,
        &[("authorization", "Bearer wrong")],
    )
    .await;
    assert_eq!(st, StatusCode::UNAUTHORIZED);
    let (st, _, _) = call(&s, "POST", "/api/control", None, &[]).await;
    assert_eq!(st, StatusCode::UNAUTHORIZED);
    let (st, _, _) = call(&s, "GET", "/api/live?token=nope", None, &[]).await;
    assert_eq!(st, StatusCode::UNAUTHORIZED);
    let (st, v, _) = call(&s, "GET", "/api/info?token=s3cret-token", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(v["token_required"], true);
    let (st, _, _) = call(
        &s,
        "GET",
        "/api/runs",
        None,
        &[("authorization", "Bearer s3cret-token")],
    )
    .await;
    assert_eq!(st, StatusCode::OK);
    // The page itself loads without it (it takes ?token= from its own address).
    let (st, _, _) = call(&s, "GET", "/", None, &[]).await;
    assert_eq!(st, StatusCode::OK);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_controller_at_a_time_and_runs_need_the_lease() {
    let s = server(None);
    let body = json!({"text": SCENARIO, "mode": "realtime"});
    let (st, v, _) = call(&s, "POST", "/api/runs", Some(body.clone()), &[]).await;
    assert_eq!(st, StatusCode::FORBIDDEN, "{v}");
    assert!(error_of(&v).contains("POST /api/control"));
    let alice = lease(&s, "alice").await;
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/control",
        Some(json!({"name": "bob"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::CONFLICT);
    let m = error_of(&v);
    assert!(
        m.starts_with("the bench is controlled by another console (alice, since ")
            && m.ends_with("you can watch, not control"),
        "{m}"
    );
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/control",
        Some(json!({"lease": alice, "name": "alice"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(v["lease"], alice.as_str(), "a renewal keeps the lease");
    assert_eq!(v["expires_s"], 10);
    let (st, _, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(body.clone()),
        &[("x-absbench-lease", "not-alices")],
    )
    .await;
    assert_eq!(st, StatusCode::CONFLICT);
    // Refused by the supervisor: 422, nothing started.
    let fast = json!({"text": SCENARIO.replace("20.0", "45.0")});
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(fast),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        v["problems"][0]["message"]
            .as_str()
            .unwrap()
            .contains("refused"),
        "{v}"
    );
    let refused = json!({"text": SCENARIO, "name": "start-refused"});
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(refused),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(error_of(&v), "the bench is busy");
    assert!(s.state.hub.is_idle());
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(json!({"text": "nope"})),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(v["problems"].as_array().is_some_and(|p| !p.is_empty()));
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(json!({"text": SCENARIO, "mode": "fast"})),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::BAD_REQUEST, "{v}");
    // A run: 201; a second one while it is live: 409; stop without, then with the lease.
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(body.clone()),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::CREATED, "{v}");
    let id = v["id"].as_str().unwrap().to_owned();
    assert!(
        id.ends_with("-dry") && id.len() == "YYYYMMDD-HHMMSS-dry".len(),
        "{id}"
    );
    let (_, info, _) = call(&s, "GET", "/api/info", None, &[]).await;
    assert_eq!(info["live"]["run_id"], id.as_str());
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(body.clone()),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::CONFLICT);
    assert!(error_of(&v).contains(&id));
    let stop = format!("/api/runs/{id}/stop");
    let (st, _, _) = call(&s, "POST", &stop, None, &[]).await;
    assert_eq!(st, StatusCode::FORBIDDEN);
    let (st, _, _) = call(
        &s,
        "POST",
        "/api/runs/nope/stop",
        None,
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    let (st, _, _) = call(&s, "POST", &stop, None, &[("x-absbench-lease", &alice)]).await;
    assert_eq!(st, StatusCode::ACCEPTED);
    // The ticker is not running here: tick by hand until the end is out.
    let (mut rx, _) = s.state.hub.subscribe();
    let mut end = None;
    for n in 0..200 {
        tokio::time::sleep(Duration::from_millis(10)).await;
        s.state.hub.tick(n);
        while let Ok(m) = rx.try_recv() {
            let v: Value = serde_json::from_str(m.as_str()).unwrap();
            if v["type"] == "end" {
                end = Some(v);
            }
        }
        if end.is_some() {
            break;
        }
    }
    let end = end.expect("the run ended");
    assert_eq!(end["status"], "fail-safe");
    assert_eq!(end["reason"], "stopped by the operator from the console");
    let (st, v, _) = call(&s, "POST", &stop, None, &[("x-absbench-lease", &alice)]).await;
    assert_eq!(st, StatusCode::CONFLICT, "{v}");
    let (_, v, _) = call(&s, "GET", "/api/runs", None, &[]).await;
    assert_eq!(v[0]["id"], id.as_str());
    assert_eq!(v[0]["status"], "fail-safe");
    // Giving the lease back; the old lease no longer starts anything; it lapses unrenewed.
    let (st, _, _) = call(
        &s,
        "DELETE",
        "/api/control",
        None,
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::NO_CONTENT);
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(body.clone()),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::FORBIDDEN);
    assert!(error_of(&v).contains("lapsed"));
    let _bob = lease(&s, "bob").await;
    tokio::time::sleep(Duration::from_millis(600)).await;
    let carol = lease(&s, "carol").await;
    assert!(!carol.is_empty(), "bob's lease lapsed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stored_traces_are_decimated_and_files_download() {
    let s = server(None);
    let run = s.root.join("runs/20260101-000000-t");
    std::fs::create_dir_all(&run).unwrap();
    let mut csv = String::from("t_s,slip,mu\n");
    for i in 0..10_000 {
        let t = f64::from(i) * 1e-3;
        csv.push_str(&format!(
            "{t},{},{}\n",
            t * 2.0,
            if i == 5000 { "NaN" } else { "0.5" }
        ));
    }
    std::fs::write(run.join("trace.csv"), &csv).unwrap();
    std::fs::write(
        run.join("summary.json"),
        r#"{"status":"completed","stopping_distance_m":12.5}"#,
    )
    .unwrap();
    let (st, v, _) = call(
        &s,
        "GET",
        "/api/runs/20260101-000000-t/trace?channels=t_s,slip&max_points=100",
        None,
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    assert_eq!(v["rows_total"], 10_000);
    let t = v["columns"][0].as_array().unwrap();
    assert!(t.len() <= 100, "{}", t.len());
    assert_eq!(t[0], 0.0);
    assert_eq!(t.last().unwrap().as_f64().unwrap(), 9.999);
    assert_eq!(v["stride"], 102);
    let (st, v, _) = call(
        &s,
        "GET",
        "/api/runs/20260101-000000-t/trace?channels=nope",
        None,
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::BAD_REQUEST);
    assert!(error_of(&v).contains("nope"));
    for q in ["max_points=1", "max_points=-3", "max_points=abc", "bogus=1"] {
        let (st, _, _) = call(
            &s,
            "GET",
            &format!("/api/runs/20260101-000000-t/trace?{q}"),
            None,
            &[],
        )
        .await;
        assert_eq!(st, StatusCode::BAD_REQUEST, "{q}");
    }
    let (st, v, h) = call(
        &s,
        "GET",
        "/api/runs/20260101-000000-t/files/trace.csv",
        None,
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(v.as_str().unwrap().len(), csv.len());
    assert!(
        h[header::CONTENT_DISPOSITION]
            .to_str()
            .unwrap()
            .contains("attachment")
    );
    let (st, _, _) = call(
        &s,
        "GET",
        "/api/runs/20260101-000000-t/files/nope.csv",
        None,
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    let (_, v, _) = call(&s, "GET", "/api/runs", None, &[]).await;
    assert_eq!(v[0]["stopping_distance_m"], 12.5);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn controllers_and_surfaces() {
    let s = server(None);
    let (_, v, _) = call(&s, "GET", "/api/controllers", None, &[]).await;
    let paper = v
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "paper-fuzzy")
        .unwrap();
    assert!(
        paper["fis"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["role"] == "pressure")
    );
    let (st, v, _) = call(
        &s,
        "GET",
        "/api/controllers/paper-fuzzy/fis/pressure/surface?x=0&y=1&n=5",
        None,
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    assert_eq!(v["x"].as_array().unwrap().len(), 5);
    assert_eq!(v["z"].as_array().unwrap().len(), 5);
    assert_eq!(v["z"][0].as_array().unwrap().len(), 5);
    assert!(v["z_name"].is_string());
    for (uri, code) in [
        (
            "/api/controllers/paper-fuzzy/fis/pressure/surface?x=0&y=0",
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/controllers/paper-fuzzy/fis/pressure/surface?n=1000",
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/controllers/nope/fis/pressure/surface",
            StatusCode::NOT_FOUND,
        ),
        (
            "/api/controllers/pi/fis/pressure/surface",
            StatusCode::NOT_FOUND,
        ),
    ] {
        let (st, v, _) = call(&s, "GET", uri, None, &[]).await;
        assert_eq!(st, code, "{uri}: {v}");
    }
    let text = absbench_control::shipped::PRESSURE_FIS;
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/fis/surface",
        Some(json!({"text": text, "x": 0, "y": 1, "n": 3})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    let broken = text.replacen("[Input1]", "[Input1]\nRange=[oops", 1);
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/fis/surface",
        Some(json!({"text": broken})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert!(v["problems"][0]["line"].as_u64().unwrap() > 0, "{v}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_data_folder_that_is_a_file_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("file");
    std::fs::write(&f, "x").unwrap();
    let e = Store::open(&f).unwrap_err();
    assert!(e.contains("is a file"), "{e}");
    let s = Store::open(&tmp.path().join("new/data")).unwrap();
    assert!(s.root().join("runs").is_dir() && s.root().join("scenarios").is_dir());
    let _ = Path::new("");
}

/// Two WebSocket viewers of a real server: both get hello, the rows, the status and the end; a
/// viewer that joins mid-run gets the backlog.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn viewers_over_websocket_get_hello_backlog_rows_and_end() {
    use futures_util::StreamExt;
    let s = server(None);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let srv = tokio::spawn(absbench_console::serve(
        listener,
        Arc::clone(&s.state),
        async move {
            let _ = stop_rx.await;
        },
        Duration::from_secs(5),
    ));
    let url = format!("ws://{addr}/api/live");
    let (mut a, _) = tokio_tungstenite::connect_async(&url).await.unwrap();
    let (mut b, _) = tokio_tungstenite::connect_async(&url).await.unwrap();
    async fn next(
        ws: &mut (
                 impl StreamExt<
            Item = Result<
                tokio_tungstenite::tungstenite::Message,
                tokio_tungstenite::tungstenite::Error,
            >,
        > + Unpin
             ),
    ) -> Value {
        loop {
            let m = tokio::time::timeout(Duration::from_secs(5), ws.next())
                .await
                .expect("a message in 5 s")
                .unwrap()
                .unwrap();
            if let tokio_tungstenite::tungstenite::Message::Text(t) = m {
                return serde_json::from_str(t.as_str()).unwrap();
            }
        }
    }
    let h = next(&mut a).await;
    assert_eq!(h["type"], "hello");
    assert_eq!(h["run"], Value::Null);
    assert_eq!(next(&mut b).await["type"], "hello");
    let alice = lease(&s, "alice").await;
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(json!({"text": SCENARIO})),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::CREATED, "{v}");
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (mut c, _) = tokio_tungstenite::connect_async(&url).await.unwrap();
    let h = next(&mut c).await;
    assert_eq!(h["type"], "hello");
    assert_eq!(h["run"]["id"], v["id"]);
    assert_eq!(h["run"]["channels"][0], "t_s");
    let bl = next(&mut c).await;
    assert_eq!(bl["type"], "backlog");
    assert!(
        !bl["rows"].as_array().unwrap().is_empty(),
        "the reloaded view resumes from the backlog"
    );
    for ws in [&mut a, &mut b, &mut c] {
        let mut seen = std::collections::BTreeMap::<String, usize>::new();
        let mut last_t = -1.0;
        for _ in 0..2000 {
            let m = next(ws).await;
            let ty = m["type"].as_str().unwrap().to_owned();
            if ty == "rows" {
                for r in m["rows"].as_array().unwrap() {
                    let t = r[0].as_f64().unwrap();
                    assert!(t > last_t, "rows in order");
                    last_t = t;
                }
            }
            *seen.entry(ty.clone()).or_default() += 1;
            if ty == "end" {
                assert_eq!(m["status"], "completed");
                break;
            }
        }
        assert!(seen.get("rows").copied().unwrap_or(0) >= 5, "{seen:?}");
        assert!(
            seen.contains_key("status") && seen.contains_key("end"),
            "{seen:?}"
        );
    }
    let _ = stop_tx.send(());
    tokio::time::timeout(Duration::from_secs(5), srv)
        .await
        .expect("the server stops")
        .unwrap()
        .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_must_be_json_objects() {
    let s = server(None);
    for body in ["[]", "[\"x\"]", "\"text\"", "5", "null"] {
        for uri in [
            "/api/control",
            "/api/scenarios/validate",
            "/api/runs",
            "/api/fis/surface",
        ] {
            let (st, v, _) = call_raw(
                &s,
                "POST",
                uri,
                Body::from(body),
                &[("content-type", "application/json")],
            )
            .await;
            assert_eq!(st, StatusCode::BAD_REQUEST, "{uri} {body}: {v}");
            assert!(error_of(&v).contains("JSON object"), "{uri} {body}: {v}");
        }
    }
    // Nobody took the control with the array body above.
    lease(&s, "alice").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_consoles_name_cannot_hide_behind_invisible_characters() {
    let s = server(None);
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/control",
        Some(json!({"name": "\u{202E}ecila\u{200B}\u{2066}\u{FEFF}\u{7}"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    assert_eq!(v["name"], "ecila");
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/control",
        Some(json!({"name": "bob"})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::CONFLICT);
    assert!(error_of(&v).contains("(ecila, since "), "{v}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_runs_or_scenarios_folder_linked_elsewhere_is_refused() {
    // At the start: the server does not open a data folder whose runs/ leads outside.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&out).unwrap();
    let data = tmp.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::os::unix::fs::symlink(&out, data.join("runs")).unwrap();
    let e = Store::open(&data).unwrap_err();
    assert!(
        e.contains("runs in the data folder is not a folder of its own"),
        "{e}"
    );

    // While serving: scenarios/ and runs/ replaced by links to elsewhere are never written or read.
    let s = server(None);
    let out = s._tmp.path().join("elsewhere");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("x.toml"), SCENARIO).unwrap();
    for sub in ["scenarios", "runs"] {
        std::fs::remove_dir_all(s.root.join(sub)).unwrap();
        std::os::unix::fs::symlink(&out, s.root.join(sub)).unwrap();
    }
    let body = json!({"text": SCENARIO});
    let (st, v, _) = call(&s, "PUT", "/api/scenarios/esc", Some(body.clone()), &[]).await;
    assert_eq!(st, StatusCode::INTERNAL_SERVER_ERROR, "{v}");
    assert!(
        !out.join("esc.toml").exists(),
        "a scenario was written outside the data folder"
    );
    for uri in [
        "/api/scenarios",
        "/api/scenarios/x",
        "/api/runs",
        "/api/runs/x",
    ] {
        let (st, v, _) = call(&s, "GET", uri, None, &[]).await;
        assert_eq!(st, StatusCode::INTERNAL_SERVER_ERROR, "{uri}: {v}");
        assert!(
            error_of(&v).contains("not a folder of its own"),
            "{uri}: {v}"
        );
    }
    let alice = lease(&s, "alice").await;
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/runs",
        Some(body),
        &[("x-absbench-lease", &alice)],
    )
    .await;
    assert_eq!(st, StatusCode::INTERNAL_SERVER_ERROR, "{v}");
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        1,
        "a run was written outside the data folder"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fis_file_linked_outside_the_data_folder_is_never_read() {
    let s = server(None);
    std::os::unix::fs::symlink(
        s._tmp.path().join("secret.txt"),
        s.root.join("scenarios").join("road.fis"),
    )
    .unwrap();
    let text = SCENARIO.replacen(
        "[[surface]]",
        "[controller]\nkind = \"paper-fuzzy\"\nroad_fis = \"road.fis\"\n[[surface]]",
        1,
    );
    assert_ne!(text, SCENARIO, "the scenario has a [[surface]]");
    let (st, v, _) = call(
        &s,
        "POST",
        "/api/scenarios/validate",
        Some(json!({"text": text})),
        &[],
    )
    .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    assert_eq!(v["ok"], false, "{v}");
    let m = v["problems"][0]["message"].as_str().unwrap();
    assert!(m.contains("points outside the data folder: refused"), "{m}");
    assert_eq!(v["problems"][0]["line"], 7, "{v}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_large_file_downloads_streamed_not_refused() {
    let s = server(None);
    let dir = s.root.join("runs").join("20260101-000000-big");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    // A sparse 600-MiB trace: more than a download may hold in memory.
    let len: u64 = 600 * 1024 * 1024;
    std::fs::File::create(dir.join("trace.csv"))
        .unwrap()
        .set_len(len)
        .unwrap();
    let req = Request::builder()
        .uri("/api/runs/20260101-000000-big/files/trace.csv")
        .body(Body::empty())
        .unwrap();
    let resp = absbench_console::api::router(Arc::clone(&s.state))
        .oneshot(req)
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    assert_eq!(resp.headers()["content-length"], len.to_string().as_str());
    // Its first chunk arrives without the whole file being read; then the client goes away.
    let mut body = resp.into_body();
    let first = body.frame().await.unwrap().unwrap().into_data().unwrap();
    assert!(
        !first.is_empty() && first.len() <= 64 * 1024,
        "{}",
        first.len()
    );
    assert!(first.iter().all(|b| *b == 0));
}
