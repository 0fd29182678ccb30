//! The router: the page, the JSON API and the WebSocket (see `docs/console.md`).

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::Ordering;

use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{
    DefaultBodyLimit, FromRequest, FromRequestParts, OriginalUri, Path, Query, Request, State,
};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};

use crate::error::{ApiError, ApiResult};
use crate::live::{LIVE_CHANNELS, LeaseError, RunInfo, RunMode};
use crate::util::{check_name, clock_text};
use crate::{AppState, Job, MAX_BODY_BYTES, assets, check, surface};

type St = State<Arc<AppState>>;

/// The header that carries the control lease.
pub const LEASE_HEADER: &str = "x-absbench-lease";

/// A JSON body (at most [`MAX_BODY_BYTES`]; an empty body reads as `{}`), every rejection a JSON
/// error: 413 too large, 400 not the JSON expected.
pub struct JsonBody<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let bytes = Bytes::from_request(req, state).await.map_err(|e| {
            if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    format!("the request body is larger than {MAX_BODY_BYTES} bytes (1 MiB)"),
                )
            } else {
                ApiError::bad_request(format!("reading the request body: {e}"))
            }
        })?;
        let bytes: &[u8] = if bytes.iter().all(u8::is_ascii_whitespace) {
            b"{}"
        } else {
            &bytes
        };
        // Every body of this API is a JSON object: serde would also take an array for a struct
        // (`[]` as `{}`, `["text"]` as `{text}`), which no client means.
        if bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
            return Err(ApiError::bad_request(
                "the request body is not the JSON expected: give a JSON object, `{...}`",
            ));
        }
        serde_json::from_slice(bytes).map(JsonBody).map_err(|e| {
            ApiError::bad_request(format!("the request body is not the JSON expected: {e}"))
        })
    }
}

/// Path parameters, a rejection as a JSON 400.
pub struct P<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned + Send> FromRequestParts<S> for P<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        Path::<T>::from_request_parts(parts, state)
            .await
            .map(|Path(t)| P(t))
            .map_err(|e| ApiError::bad_request(format!("bad path: {e}")))
    }
}

/// Query parameters, a rejection as a JSON 400.
pub struct Q<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequestParts<S> for Q<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        Query::<T>::from_request_parts(parts, state)
            .await
            .map(|Query(t)| Q(t))
            .map_err(|e| ApiError::bad_request(format!("bad query: {e}")))
    }
}

/// The router of a server with `state`.
pub fn router(state: Arc<AppState>) -> Router {
    let api = Router::new()
        .route("/info", get(info))
        .route("/examples", get(examples))
        .route("/examples/{*name}", get(example))
        .route("/scenarios", get(list_scenarios))
        .route("/scenarios/validate", post(validate))
        .route(
            "/scenarios/{name}",
            get(get_scenario).put(put_scenario).delete(delete_scenario),
        )
        .route("/control", post(take_control).delete(give_control))
        .route("/runs", get(list_runs).post(start_run))
        .route("/runs/{id}", get(get_run))
        .route("/runs/{id}/stop", post(stop_run))
        .route("/runs/{id}/trace", get(run_trace))
        .route("/runs/{id}/files/{file}", get(run_file))
        .route("/controllers", get(controllers))
        .route(
            "/controllers/{kind}/fis/{role}/surface",
            get(shipped_surface),
        )
        .route("/fis/surface", post(user_surface))
        .route("/live", get(live))
        .fallback(api_not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(Arc::clone(&state), auth));
    Router::new()
        .nest("/api", api)
        .route("/", get(index))
        .fallback(page)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .with_state(state)
}

async fn auth(State(st): St, req: Request, next: Next) -> Response {
    let Some(token) = &st.token else {
        return next.run(req).await;
    };
    let bearer = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::trim);
    let query = Query::<HashMap<String, String>>::try_from_uri(req.uri())
        .ok()
        .and_then(|Query(q)| q.get("token").cloned());
    let given = bearer.map(str::to_owned).or(query);
    match given {
        Some(g) if crate::util::same_secret(&g, token) => next.run(req).await,
        Some(_) => ApiError::new(StatusCode::UNAUTHORIZED, "wrong token").into_response(),
        None => ApiError::new(
            StatusCode::UNAUTHORIZED,
            "this console needs a token: send `Authorization: Bearer TOKEN` or `?token=TOKEN`",
        )
        .into_response(),
    }
}

async fn api_not_found(OriginalUri(uri): OriginalUri) -> ApiError {
    ApiError::not_found(format!("no API endpoint {}", uri.path()))
}

async fn method_not_allowed(OriginalUri(uri): OriginalUri, req: Request) -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        format!("{} is not allowed on {}", req.method(), uri.path()),
    )
}

async fn index() -> ApiResult<Response> {
    assets::page_file("index.html")
}

async fn page(uri: Uri) -> ApiResult<Response> {
    let path = uri.path().trim_start_matches('/');
    if path.split('/').any(|s| s == ".." || s.is_empty()) || path.contains('\\') {
        return Err(ApiError::not_found(format!("no page {}", uri.path())));
    }
    assets::page_file(path)
}

async fn info(State(st): St) -> Json<Value> {
    Json(json!({
        "version": env!("CARGO_PKG_VERSION"),
        "bench": st.runner.bench(),
        "token_required": st.token.is_some(),
        "data_dir": st.store.root().display().to_string(),
        "limits": st.runner.limits(),
        "controller_kinds": surface::controllers().iter().map(|c| c.0).collect::<Vec<_>>(),
        "live": st.hub.live_run().map(|r| json!({"run_id": r.id})),
        "control": st.hub.control(),
        "viewers": st.hub.viewers(),
        "channels": LIVE_CHANNELS,
        "max_body_bytes": MAX_BODY_BYTES,
    }))
}

async fn examples(State(st): St) -> Json<Value> {
    Json(json!(st.examples))
}

async fn example(State(st): St, P(name): P<String>) -> ApiResult<Json<Value>> {
    let parts: Vec<&str> = name.split('/').collect();
    if parts.len() > 2 {
        return Err(ApiError::bad_request(
            "an example's name has at most one `/`",
        ));
    }
    for p in &parts {
        check_name("example name", p)?;
    }
    let e = st
        .examples
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| ApiError::not_found(format!("no example `{name}`")))?;
    Ok(Json(
        json!({"name": e.name, "title": e.title, "description": e.description, "text": e.text}),
    ))
}

async fn list_scenarios(State(st): St) -> ApiResult<Json<Value>> {
    Ok(Json(Value::Array(st.store.list_scenarios()?)))
}

async fn get_scenario(State(st): St, P(name): P<String>) -> ApiResult<Json<Value>> {
    let text = st.store.read_scenario(&name)?;
    Ok(Json(json!({"name": name, "text": text})))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TextBody {
    text: String,
    #[serde(default)]
    mode: Option<RunMode>,
}

async fn put_scenario(
    State(st): St,
    P(name): P<String>,
    JsonBody(b): JsonBody<TextBody>,
) -> ApiResult<Json<Value>> {
    let path = st.store.scenario_path(&name)?;
    let c = tokio::task::block_in_place(|| {
        check::check_text(
            &b.text,
            &path,
            st.runner.as_ref(),
            b.mode.unwrap_or(RunMode::Realtime),
        )
    });
    // Saved when it parses (a test the bench would refuse can still be kept and edited).
    let parse_errors: Vec<_> = c
        .problems
        .iter()
        .filter(|p| p.severity == "error")
        .cloned()
        .collect();
    let parses = c.ready.is_some() || check::parses(&b.text, &path);
    if !parses {
        return Err(ApiError::unprocessable(
            format!("scenario `{name}` does not parse; it was not saved"),
            parse_errors,
        ));
    }
    st.store.save_scenario(&name, &b.text)?;
    Ok(Json(json!({"name": name})))
}

async fn delete_scenario(State(st): St, P(name): P<String>) -> ApiResult<StatusCode> {
    st.store.delete_scenario(&name)?;
    Ok(StatusCode::NO_CONTENT)
}

async fn validate(State(st): St, JsonBody(b): JsonBody<TextBody>) -> Json<Value> {
    let path = st.store.unsaved_path();
    let c = tokio::task::block_in_place(|| {
        check::check_text(
            &b.text,
            &path,
            st.runner.as_ref(),
            b.mode.unwrap_or(RunMode::Realtime),
        )
    });
    let plan = c.ready.as_ref().map(|(s, p)| {
        json!({
            "name": s.name,
            "controller": s.controller_kind().name(),
            "duration_s": s.duration_s,
            "control_period_s": p.control_period_s,
        })
    });
    Json(json!({"ok": c.ok(), "problems": c.problems, "plan": plan}))
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ControlBody {
    #[serde(default)]
    lease: Option<String>,
    #[serde(default)]
    name: Option<String>,
}

/// A character of a console's name that other consoles may be shown: no control characters, and
/// none of the invisible format characters (bidirectional overrides and isolates, zero-width
/// joiners, the byte-order mark) that would make "alice" read as someone else's name.
fn shown_safely(c: char) -> bool {
    !c.is_control()
        && !matches!(
            c,
            '\u{00AD}'
                | '\u{061C}'
                | '\u{180E}'
                | '\u{200B}'..='\u{200F}'
                | '\u{202A}'..='\u{202E}'
                | '\u{2060}'..='\u{206F}'
                | '\u{FEFF}'
                | '\u{FFF9}'..='\u{FFFB}'
        )
}

fn held_message(name: &str, since_s: f64) -> String {
    format!(
        "the bench is controlled by another console ({name}, since {}); you can watch, not control",
        clock_text(since_s)
    )
}

async fn take_control(State(st): St, JsonBody(b): JsonBody<ControlBody>) -> ApiResult<Json<Value>> {
    let name: String = b
        .name
        .as_deref()
        .unwrap_or("a console")
        .chars()
        .filter(|c| shown_safely(*c))
        .take(60)
        .collect();
    let name = if name.trim().is_empty() {
        "a console".to_owned()
    } else {
        name
    };
    match st.hub.acquire(b.lease.as_deref(), &name) {
        Ok(l) => Ok(Json(json!({
            "lease": l.token,
            "expires_s": crate::LEASE_FOR.as_secs(),
            "since_s": l.since_s,
            "name": l.name,
        }))),
        Err(LeaseError::Held { name, since_s }) => Err(ApiError::new(
            StatusCode::CONFLICT,
            held_message(&name, since_s),
        )),
    }
}

fn lease_of(headers: &HeaderMap) -> Option<&str> {
    headers.get(LEASE_HEADER).and_then(|v| v.to_str().ok())
}

async fn give_control(State(st): St, headers: HeaderMap) -> ApiResult<StatusCode> {
    let Some(l) = lease_of(&headers) else {
        return Err(ApiError::bad_request(
            "give the lease to return in the X-Absbench-Lease header",
        ));
    };
    if st.hub.release(l) {
        Ok(StatusCode::NO_CONTENT)
    } else {
        match st.hub.check_lease(l) {
            Err(LeaseError::Held { name, since_s }) => Err(ApiError::new(
                StatusCode::CONFLICT,
                held_message(&name, since_s),
            )),
            _ => Ok(StatusCode::NO_CONTENT),
        }
    }
}

/// The request holds the control lease: else 403 (none, or lapsed) or 409 (another's).
fn need_lease(st: &AppState, headers: &HeaderMap) -> ApiResult<()> {
    let Some(l) = lease_of(headers) else {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "starting or stopping a test needs the control of the bench: take it with POST /api/control and send its lease in the X-Absbench-Lease header",
        ));
    };
    match st.hub.check_lease(l) {
        Ok(true) => Ok(()),
        Ok(false) => Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "this lease is not held (it lapsed or was given back): take the control again with POST /api/control",
        )),
        Err(LeaseError::Held { name, since_s }) => Err(ApiError::new(
            StatusCode::CONFLICT,
            held_message(&name, since_s),
        )),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartBody {
    text: String,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    mode: Option<RunMode>,
}

async fn start_run(
    State(st): St,
    headers: HeaderMap,
    JsonBody(b): JsonBody<StartBody>,
) -> ApiResult<Response> {
    need_lease(&st, &headers)?;
    if let Some(r) = st.hub.live_run() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!("run `{}` is live: stop it or wait for its end", r.id),
        ));
    }
    let mode = b.mode.unwrap_or(RunMode::Realtime);
    let path = match &b.name {
        Some(n) if crate::util::is_safe_name(n) => st.store.scenario_path(n)?,
        _ => st.store.unsaved_path(),
    };
    let st2 = Arc::clone(&st);
    let text = b.text.clone();
    let c = tokio::task::spawn_blocking(move || {
        check::check_text(&text, &path, st2.runner.as_ref(), mode)
    })
    .await
    .map_err(|e| ApiError::internal(format!("checking the scenario: {e}")))?;
    let ok = c.ok();
    let Some((scenario, plan)) = c.ready.filter(|_| ok) else {
        return Err(ApiError::unprocessable(
            "the test has errors; nothing was started",
            c.problems
                .into_iter()
                .filter(|p| p.severity == "error")
                .collect(),
        ));
    };
    let name = b.name.clone().unwrap_or_else(|| scenario.name.clone());
    let id = st
        .store
        .new_run_id(&crate::util::stamp(crate::util::unix_now_s()), &name);
    let dir = st.store.run_dir(&id)?;
    let info = RunInfo {
        id: id.clone(),
        name: scenario.name.clone(),
        mode,
        status: "starting".to_owned(),
        t_end_s: scenario.duration_s,
        channels: LIVE_CHANNELS,
    };
    let controls = st.hub.begin(info, plan.control_period_s).map_err(|live| {
        ApiError::new(
            StatusCode::CONFLICT,
            format!("run `{live}` is live: stop it or wait for its end"),
        )
    })?;
    let job = Job {
        id: id.clone(),
        name: scenario.name.clone(),
        text: b.text,
        scenario,
        plan,
        mode,
        dir,
    };
    let tap = st.hub.tap(&id);
    let st3 = Arc::clone(&st);
    let started = tokio::task::spawn_blocking(move || st3.runner.start(job, tap, controls))
        .await
        .map_err(|e| ApiError::internal(format!("starting the test: {e}")));
    match started {
        Ok(Ok(())) => {
            st.hub.started(&id);
            Ok((StatusCode::CREATED, Json(json!({"id": id}))).into_response())
        }
        Ok(Err(refused)) => {
            st.hub.abort(&id);
            Err(ApiError::unprocessable(refused.message, refused.problems))
        }
        Err(e) => {
            st.hub.abort(&id);
            Err(e)
        }
    }
}

async fn stop_run(State(st): St, headers: HeaderMap, P(id): P<String>) -> ApiResult<Response> {
    check_name("run id", &id)?;
    need_lease(&st, &headers)?;
    match st.hub.controls_of(&id) {
        Some(c) => {
            c.fail_safe.store(true, Ordering::SeqCst);
            Ok((
                StatusCode::ACCEPTED,
                Json(json!({"id": id, "stopping": true})),
            )
                .into_response())
        }
        None => {
            if st.store.run_dir(&id)?.is_dir() {
                Err(ApiError::new(
                    StatusCode::CONFLICT,
                    format!("run `{id}` is not live: it has ended"),
                ))
            } else {
                Err(ApiError::not_found(format!("no run `{id}`")))
            }
        }
    }
}

async fn list_runs(State(st): St) -> ApiResult<Json<Value>> {
    Ok(Json(Value::Array(st.store.list_runs()?)))
}

async fn get_run(State(st): St, P(id): P<String>) -> ApiResult<Json<Value>> {
    Ok(Json(st.store.run(&id)?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceQuery {
    #[serde(default)]
    channels: Option<String>,
    #[serde(default)]
    max_points: Option<usize>,
    #[serde(default)]
    token: Option<String>,
}

async fn run_trace(State(st): St, P(id): P<String>, Q(q): Q<TraceQuery>) -> ApiResult<Json<Value>> {
    let _ = q.token;
    let channels: Vec<String> = match &q.channels {
        Some(c) => c
            .split(',')
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .collect(),
        None => LIVE_CHANNELS.iter().map(|s| (*s).to_owned()).collect(),
    };
    if channels.is_empty() || channels.len() > 64 {
        return Err(ApiError::bad_request(
            "channels: give 1 to 64 channel names, comma-separated",
        ));
    }
    let max = q.max_points.unwrap_or(4000);
    if !(2..=200_000).contains(&max) {
        return Err(ApiError::bad_request(format!(
            "max_points = {max}: must be in 2..=200000"
        )));
    }
    let st2 = Arc::clone(&st);
    tokio::task::spawn_blocking(move || st2.store.trace(&id, &channels, max))
        .await
        .map_err(|e| ApiError::internal(e.to_string()))?
        .map(Json)
}

async fn run_file(State(st): St, P((id, file)): P<(String, String)>) -> ApiResult<Response> {
    let st2 = Arc::clone(&st);
    let (id2, file2) = (id.clone(), file.clone());
    let (f, len) = tokio::task::spawn_blocking(move || st2.store.open_file(&id2, &file2))
        .await
        .map_err(|e| ApiError::internal(e.to_string()))??;
    // Streamed in 64-KiB chunks from a blocking thread, at most 4 ahead of the client: a large
    // trace is never held whole in memory, however many download it at once.
    let (tx, rx) = tokio::sync::mpsc::channel::<std::io::Result<Bytes>>(4);
    tokio::task::spawn_blocking(move || {
        use std::io::Read;
        let mut f = f;
        loop {
            let mut buf = vec![0_u8; 64 * 1024];
            let sent = match f.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    buf.truncate(n);
                    tx.blocking_send(Ok(Bytes::from(buf)))
                }
                Err(e) => {
                    let _ = tx.blocking_send(Err(e));
                    break;
                }
            };
            if sent.is_err() {
                break; // the client went away
            }
        }
    });
    let stream = futures_util::stream::unfold(rx, |mut rx| async move {
        rx.recv().await.map(|chunk| (chunk, rx))
    });
    let mime = match file.rsplit('.').next() {
        Some("csv") => "text/csv; charset=utf-8",
        Some("json") => "application/json",
        Some("toml") => "text/plain; charset=utf-8",
        Some("parquet") => "application/vnd.apache.parquet",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    };
    let mut r = (StatusCode::OK, axum::body::Body::from_stream(stream)).into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_LENGTH, HeaderValue::from(len));
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{id}-{file}\"")) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    Ok(r)
}

async fn controllers() -> Json<Value> {
    Json(surface::controllers_json())
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SurfaceQuery {
    #[serde(default)]
    x: Option<usize>,
    #[serde(default)]
    y: Option<usize>,
    #[serde(default)]
    n: Option<usize>,
    #[serde(default)]
    output: Option<usize>,
    #[serde(default)]
    token: Option<String>,
}

async fn shipped_surface(
    P((kind, role)): P<(String, String)>,
    Q(q): Q<SurfaceQuery>,
) -> ApiResult<Json<Value>> {
    let _ = q.token;
    let fis = surface::shipped_fis(&kind, &role)?;
    surface::surface(
        &fis,
        q.x.unwrap_or(0),
        q.y.unwrap_or(1),
        q.output.unwrap_or(0),
        q.n.unwrap_or(surface::DEFAULT_GRID),
    )
    .map(Json)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SurfaceBody {
    text: String,
    #[serde(default)]
    x: Option<usize>,
    #[serde(default)]
    y: Option<usize>,
    #[serde(default)]
    n: Option<usize>,
    #[serde(default)]
    output: Option<usize>,
}

async fn user_surface(JsonBody(b): JsonBody<SurfaceBody>) -> ApiResult<Json<Value>> {
    let fis = surface::user_fis(&b.text)?;
    tokio::task::block_in_place(|| {
        surface::surface(
            &fis,
            b.x.unwrap_or(0),
            b.y.unwrap_or(1),
            b.output.unwrap_or(0),
            b.n.unwrap_or(surface::DEFAULT_GRID),
        )
    })
    .map(Json)
}

async fn live(
    State(st): St,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    match ws {
        Ok(ws) => ws
            .on_upgrade(move |socket| viewer(st, socket))
            .into_response(),
        Err(e) => ApiError::bad_request(format!("/api/live is a WebSocket: {e}")).into_response(),
    }
}

/// One viewer: `hello` (and `backlog`), then every broadcast message; a fresh `backlog` when it
/// fell behind; ends when the socket closes or the server shuts down.
async fn viewer(st: Arc<AppState>, mut socket: WebSocket) {
    let (mut rx, first) = st.hub.subscribe();
    for m in first {
        if socket.send(Message::Text(m)).await.is_err() {
            return;
        }
    }
    let mut closing = st.closing.subscribe();
    loop {
        tokio::select! {
            m = rx.recv() => match m {
                Ok(m) => {
                    if socket.send(Message::Text(m)).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {
                    let (fresh, backlog) = st.hub.resume(&rx);
                    rx = fresh;
                    if let Some(b) = backlog
                        && socket.send(Message::Text(b)).await.is_err()
                    {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
            },
            incoming = socket.recv() => match incoming {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return,
                Some(Ok(_)) => {}
            },
            _ = closing.changed() => {
                let _ = socket.send(Message::Close(None)).await;
                return;
            }
        }
    }
}
